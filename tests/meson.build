# Each cmocka binary holds named groups; each group is its own meson test.
# Add a module's tests as: 'binary-name': [files('source.c'), ['group', ...], extra_deps].
# A test that needs private symbols lists granjet_internal_dep in extra_deps
# and then links the library's objects statically instead of the shared
# library (never both: the same code twice in one process).
# unit/ cmocka tests, python/ tests of the module and the programs, bench/
# benchmarks, fuzz/ libFuzzer targets, install/ checks of the installed
# library; support/ holds the scene helpers they share.
gj_test_inc = include_directories('support')
gj_test_c_args = ['-D_DEFAULT_SOURCE',
  '-DGJ_TEST_PROJECT_VERSION="' + meson.project_version() + '"']
# Tests the valgrind run of .ci/run leaves out (suite 'slow' too; they run
# under ASan): those that take minutes there (measured: nomem-jet 885 s,
# step-physics 393 s, nomem-impact over 700 s, jet-determinism 86 s,
# impact-restart 80 s, jet-flight 75 s), and
# checkpoint-atomic, whose forked child (it drops root to meet an
# unwritable directory) exits holding the parent's heap, which valgrind
# reports as the child's leaks and turns into its exit status.
gj_slow_under_valgrind = ['nomem-jet', 'step-physics', 'jet-determinism', 'jet-flight',
                          'checkpoint-atomic', 'nomem-impact', 'impact-restart']
gj_unit_tests = {
  'test_base': [files('unit/test_base.c'), ['status', 'params']],
  'test_pb': [files('unit/test_pb.c'), ['density', 'montecarlo', 'errors']],
  'test_dissipation': [files('unit/test_dissipation.c'), ['gamma', 'integral', 'errors'], [gsl_dep]],
  'test_fit': [files('unit/test_fit.c'),
    ['exact', 'covariance', 'conditioning', 'noise', 'joint', 'slope_test', 'relative',
     'tails', 'errors'],
    [granjet_internal_dep]],
  'test_euler': [files('unit/test_euler.c'), ['values', 'inverse', 'limits', 'api']],
  'test_cone': [files('unit/test_cone.c'), ['convert', 'estimate', 'windows', 'errors']],
  'test_field': [files('unit/test_field.c'), ['fields', 'profiles', 'deadzone', 'errors']],
  'test_corr': [files('unit/test_corr.c'), ['lattice', 'gas', 'decay', 'errors']],
  'test_bhist': [files('unit/test_bhist.c'), ['gamma', 'histogram', 'compare', 'errors'],
    [granjet_internal_dep]],
  'test_gsl_guard': [files('unit/test_gsl_guard.c'), ['handler'], [gsl_dep]],
  'test_cells': [files('unit/test_cells.c'), ['pairs'], [granjet_internal_dep]],
  'test_pairlist': [files('unit/test_pairlist.c'), ['reuse'], [granjet_internal_dep]],
  'test_collide': [files('unit/test_collide.c'), ['solve'], [granjet_internal_dep]],
  'test_separate': [files('unit/test_separate.c'), ['separate'], [granjet_internal_dep]],
  'test_step': [files('unit/test_step.c'), ['step', 'physics'], [granjet_internal_dep]],
  'test_stepper': [files('unit/test_stepper.c'), ['api']],
  'test_checkpoint': [files('unit/test_checkpoint.c'), ['restart', 'format', 'atomic', 'corrupt'],
    [granjet_internal_dep]],
  'test_grains': [files('unit/test_grains.c'),
    ['add', 'remove', 'bulk', 'frozen', 'sort', 'kinetic', 'errors']],
  'test_jet': [files('unit/test_jet.c'), ['flight', 'determinism', 'errors']],
  'test_stress': [files('unit/test_stress.c'), ['engine']],
  'test_target': [files('unit/test_target.c'), ['box', 'disc', 'gradient', 'array', 'errors']],
  'test_engine_internal': [files('unit/test_engine_internal.c'),
    ['grains_layout', 'grains_random', 'target_kernels'], [granjet_internal_dep]],
  'test_vtk': [files('unit/test_vtk.c'), ['grains', 'field', 'pvd', 'errors']],
  'test_impact': [files('unit/test_impact.c'), ['api', 'guard', 'restart']],
}
foreach name, spec : gj_unit_tests
  extra = spec.length() > 2 ? spec[2] : []
  internal = extra.contains(granjet_internal_dep)
  exe = executable(name, spec[0],
    c_args : gj_test_c_args,
    include_directories : gj_test_inc,
    dependencies : [cmocka_dep, m_dep] + extra + (internal ? [] : [granjet_dep]),
    build_by_default : true)
  foreach group : spec[1]
    test(name.substring(5) + '-' + group, exe, args : [group],
      suite : gj_slow_under_valgrind.contains(name.substring(5) + '-' + group) ? ['unit', 'slow'] : 'unit',
      timeout : 120)
  endforeach
  if name == 'test_stress'
    # A small jet for a million steps: its own suite, left out of the
    # sanitized run (minutes there; the engine group covers the same code).
    test('stress-jet-1e6-steps', exe, args : ['jet'], suite : 'stress', timeout : 900)
  endif
  if name == 'test_jet'
    # 10^5 jet blocks over widths and seeds, none failing, each column's
    # phi and largest overlap checked (about 3 minutes on one core).
    test('stress-jet-1e5-blocks', exe, args : ['blocks'], suite : 'stress', timeout : 900)
  endif
  if name in ['test_base', 'test_vtk']
    test(name.substring(5) + '-locale', find_program('unit/with_comma_locale.sh'),
      args : [exe, 'locale'], suite : 'unit')
  endif
endforeach

# Allocation failures: the library's objects linked statically, so that
# -Wl,--wrap reaches the malloc/realloc calls inside them (it cannot reach
# calls made inside a shared library).
gj_wrap_args = ['-Wl,--wrap=malloc', '-Wl,--wrap=realloc', '-Wl,--wrap=calloc',
                '-Wl,--wrap=aligned_alloc']
# The engine's other fallible calls from the step (timestep.c), so that the
# step group can make each of them fail in turn.
foreach f : ['gj_pairlist_stage', 'gj_pairlist_filter', 'gj_active_reserve', 'gj_active_build',
             'gj_separate_accel_reserve']
  gj_wrap_args += '-Wl,--wrap=' + f
endforeach
if cc.has_multi_link_arguments(gj_wrap_args)
  nomem_exe = executable('test_nomem', files('unit/test_nomem.c'),
    c_args : gj_test_c_args,
    include_directories : gj_test_inc,
    link_args : gj_wrap_args,
    dependencies : [granjet_internal_dep, cmocka_dep, m_dep],
    build_by_default : true)
  foreach group : ['cone', 'theory', 'grains', 'cells', 'field', 'corr', 'bhist', 'jet', 'vtk',
                   'checkpoint', 'step', 'impact']
    test('nomem-' + group, nomem_exe, args : [group],
      suite : gj_slow_under_valgrind.contains('nomem-' + group) ? ['unit', 'slow'] : 'unit',
      timeout : 120)
  endforeach
endif

# The fuzzers' seed corpus: written by fuzz_make_corpus (tests/fuzz), and
# every checkpoint seed must still load (a format change must refresh them).
fuzz_make_corpus = executable('fuzz_make_corpus', files('fuzz/make_corpus.c'),
  c_args : gj_test_c_args,
  include_directories : gj_test_inc,
  dependencies : [granjet_internal_dep, m_dep],
  build_by_default : true)
test('fuzz-seeds', fuzz_make_corpus,
  args : ['check', meson.current_source_dir() / 'fuzz' / 'corpus'], suite : 'unit')
# (suite install: a shell script, which valgrind's run of the unit suite
# would wrap and blame for the shell's own leaks)
test('fuzz-seeds-current', find_program('install/corpus_current.sh'),
  args : [fuzz_make_corpus, meson.current_source_dir() / 'fuzz' / 'corpus'], suite : 'install')

# The example program's command line: outputs and errors.
python3 = find_program('/usr/bin/python3', 'python3')
foreach group : ['output', 'errors']
  test('cli-' + group, python3, args : [files('python/test_cli.py'), granjet_theory, group],
    suite : 'examples', timeout : 120)
endforeach

test('gas-cli', python3, args : [files('python/test_gas_cli.py'), granjet_gas],
  suite : 'examples', timeout : 120)

# The main job: argument errors, a small stick jet to a steady cone, slip,
# determinism, a long run (each group its own test, so that they run in parallel).
foreach group : ['errors', 'stick', 'slip', 'determinism', 'long']
  test('jet-cli-' + group, python3,
    args : [files('python/test_jet_cli.py'), granjet_jet, group, cairo_dep.found() ? '1' : '0'],
    suite : 'examples', timeout : 600)
endforeach

# granjet-jet --checkpoint-every and --resume: runs stopped (--stop-after-steps)
# or killed (SIGKILL) and resumed against the same run straight through, byte
# for byte; missing, cut, flipped and crafted checkpoints and conflicting
# options refused with exit 2 (doc/jet.md, "Checkpoints and --resume").
foreach group : ['stick', 'slip', 'kill', 'errors', 'hostile']
  test('jet-resume-' + group, python3,
    args : [files('python/test_jet_resume.py'), granjet_jet, group],
    suite : 'examples', timeout : 300)
endforeach

# The experiment's C and Python examples against granjet-jet (the Python one
# needs the module: not in a static build, nor in a sanitized one, whose
# library a plain interpreter cannot load: suite python).
if get_option('default_library') != 'static'
  gj_ex_env = environment()
  gj_ex_env.set('GRANJET_LIBRARY', libgranjet.full_path())
  gj_ex_env.set('PYTHONPATH', meson.project_source_root() / 'python')
  test('examples-impact', python3, args : [files('python/test_examples.py'), impact_example, granjet_jet],
    env : gj_ex_env, depends : [libgranjet], suite : ['examples', 'python'], timeout : 300)
endif

# D(mu) against an independent 30-digit mpmath quadrature (through ctypes,
# so not in the sanitized run: a sanitized library cannot be dlopen'ed by a
# plain interpreter).
if get_option('default_library') != 'static'
  test('dissipation-mpmath', python3,
    args : [files('python/check_dissipation_mpmath.py'), libgranjet.full_path()],
    depends : [libgranjet], suite : 'ctypes', timeout : 300)
endif

# The Python module (python/granjet) from /usr/bin/python3, on the
# built library (GRANJET_LIBRARY); one test per group. The -nonumpy tests run
# their group on plain lists (GRANJET_NO_NUMPY=1); arrays is a SKIP (77)
# where numpy is not installed. Not in a sanitized build (see above).
if get_option('default_library') != 'static'
  gj_py_env = environment()
  gj_py_env.set('GRANJET_LIBRARY', libgranjet.full_path())
  gj_py_env.set('PYTHONPATH', meson.project_source_root() / 'python')
  foreach group : ['bindings', 'errors', 'handles', 'arrays', 'theory', 'jet', 'progress', 'analysis',
                 'checkpoint', 'loading']
    test('python-' + group, python3,
      args : [files('python/test_python_bindings.py'), group] +
        (group == 'theory' ? [granjet_theory] : []),
      env : gj_py_env, depends : [libgranjet, granjet_theory], suite : 'python',
      timeout : 300)
  endforeach
  # The VTK output read back by VTK's own readers (python3-vtk9); SKIP (77)
  # where VTK or numpy is missing.
  foreach group : ['vtp', 'vti', 'pvd']
    test('python-vtk-' + group, python3, args : [files('python/test_python_vtk.py'), group],
      env : gj_py_env, depends : [libgranjet], suite : 'python', timeout : 300)
  endforeach
  test('python-impact', python3, args : [files('python/test_python_bindings.py'), 'impact', granjet_jet],
    env : gj_py_env, depends : [libgranjet, granjet_jet], suite : 'python', timeout : 300)
  test('python-outputs', python3,
    args : [files('python/test_outputs.py'), meson.project_source_root() / 'include' / 'granjet'],
    env : gj_py_env, depends : [libgranjet], suite : 'python', timeout : 120)
  test('api-sweep', python3, args : [files('python/test_api_sweep.py')], env : gj_py_env,
    depends : [libgranjet], suite : 'python', timeout : 600)
  gj_py_env_nonumpy = environment()
  gj_py_env_nonumpy.set('GRANJET_LIBRARY', libgranjet.full_path())
  gj_py_env_nonumpy.set('PYTHONPATH', meson.project_source_root() / 'python')
  gj_py_env_nonumpy.set('GRANJET_NO_NUMPY', '1')
  foreach group : ['arrays', 'analysis']
    test('python-' + group + '-nonumpy', python3,
      args : [files('python/test_python_bindings.py'), group],
      env : gj_py_env_nonumpy, depends : [libgranjet], suite : 'python', timeout : 300)
  endforeach
  # The paper-figure scripts (tools/figures) in --quick mode: the theory
  # figures, and Fig. 2 with two tiny granjet-jet runs; SKIP (77) without
  # matplotlib or numpy.
  foreach group : ['theory', 'jet']
    test('python-figures-' + group, python3,
      args : [files('python/test_figures.py'), group, meson.project_build_root()],
      env : gj_py_env, depends : [libgranjet, granjet_jet], suite : 'python',
      timeout : 300)
  endforeach
endif

# Install into a temporary prefix and build C and C++ consumers with pkg-config.
if get_option('default_library') != 'static'
  test('install-consume', find_program('install/install_consume.sh'),
    args : [meson.project_build_root(), meson.current_source_dir() / 'install' / 'consumer'],
    depends : [libgranjet], suite : 'install', timeout : 120, is_parallel : false)
endif

# The layers of lib/: no include or call from a folder to a later one.
test('layers', python3,
  args : [files('install/check_layers.py'), meson.project_source_root(), meson.project_build_root()],
  depends : [libgranjet], suite : 'install')

# Only gj_ symbols may be exported (a static archive exports nothing).
if get_option('default_library') != 'static'
  test('exports-gj-only', find_program('install/check_exports.sh'), args : [libgranjet],
    suite : 'install')
endif

# Benchmarks: `meson test -C build --benchmark` (timings never go in tests).
bench_theory = executable('bench_theory', 'bench/bench_theory.c', c_args : gj_test_c_args,
  include_directories : gj_test_inc,
  dependencies : [granjet_dep, m_dep], build_by_default : true)
benchmark('theory', bench_theory, timeout : 300)
bench_stepper = executable('bench_stepper', 'bench/bench_stepper.c', c_args : gj_test_c_args,
  include_directories : gj_test_inc,
  dependencies : [granjet_dep, m_dep], build_by_default : true)
benchmark('stepper', bench_stepper, timeout : 600)
bench_engine = executable('bench_engine', 'bench/bench_engine.c', c_args : gj_test_c_args,
  include_directories : gj_test_inc,
  dependencies : [granjet_dep, m_dep], build_by_default : true)
benchmark('engine', bench_engine, timeout : 300)
bench_jet = executable('bench_jet', 'bench/bench_jet.c', c_args : gj_test_c_args,
  include_directories : gj_test_inc,
  dependencies : [granjet_internal_dep, m_dep], build_by_default : true)
benchmark('jet', bench_jet, timeout : 1200)
bench_vtk = executable('bench_vtk', 'bench/bench_vtk.c', c_args : gj_test_c_args,
  include_directories : gj_test_inc,
  dependencies : [granjet_dep, m_dep], build_by_default : true)
benchmark('vtk', bench_vtk, timeout : 300)
