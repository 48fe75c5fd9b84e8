# Each cmocka binary holds named groups; each group is its own meson test.
# Add a module's tests as: 'binary-name': [['source.c'], ['group', ...], extra_deps]
gj_test_c_args = ['-D_DEFAULT_SOURCE',
  '-DGJ_TEST_PROJECT_VERSION="' + meson.project_version() + '"']
gj_unit_tests = {
  'test_base': [files('test_base.c'), ['status', 'params']],
  'test_euler': [files('test_euler.c'), ['values', 'inverse', 'limits', 'api']],
  'test_cone': [files('test_cone.c'), ['convert', 'estimate', 'windows', 'errors']],
}
foreach name, spec : gj_unit_tests
  exe = executable(name, spec[0],
    c_args : gj_test_c_args,
    dependencies : [granjet_dep, cmocka_dep, m_dep] + (spec.length() > 2 ? spec[2] : []),
    build_by_default : true)
  foreach group : spec[1]
    test(name.substring(5) + '-' + group, exe, args : [group],
      suite : 'unit', timeout : 120)
  endforeach
endforeach

# Allocation failures: the library's objects linked statically, so that
# -Wl,--wrap reaches the malloc/realloc calls inside them (TOOLCHAIN.md).
gj_wrap_args = ['-Wl,--wrap=malloc', '-Wl,--wrap=realloc']
if cc.has_multi_link_arguments(gj_wrap_args)
  nomem_exe = executable('test_nomem', files('test_nomem.c'),
    c_args : gj_test_c_args,
    link_args : gj_wrap_args,
    dependencies : [granjet_internal_dep, cmocka_dep, m_dep],
    build_by_default : true)
  foreach group : ['cone']
    test('nomem-' + group, nomem_exe, args : [group], suite : 'unit', timeout : 120)
  endforeach
endif

# Install into a temporary prefix and build C and C++ consumers with pkg-config.
if get_option('default_library') != 'static'
  test('install-consume', find_program('install_consume.sh'),
    args : [meson.project_build_root(), meson.current_source_dir() / 'consumer'],
    depends : [libgranjet], suite : 'install', timeout : 120, is_parallel : false)
endif

# Only gj_ symbols may be exported (a static archive exports nothing).
if get_option('default_library') != 'static'
  test('exports-gj-only', find_program('check_exports.sh'), args : [libgranjet],
    suite : 'install')
endif
