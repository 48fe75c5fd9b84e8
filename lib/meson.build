# One folder per layer; a folder uses only the folders listed before it
# (doc/method.md, "Source layout"; checked by tests/install/check_layers.py).
gj_sources = files(
  'base/status.c', 'base/object.c', 'base/rng.c', 'base/quad.c', 'base/stats.c',
  'base/ckpt_format.c',
  'theory/pb.c', 'theory/dissipation.c', 'theory/euler.c', 'theory/fit.c',
  'engine/grains.c', 'engine/target.c', 'engine/boundary.c', 'engine/cells.c',
  'engine/pairlist.c', 'engine/active.c', 'engine/collide.c', 'engine/separate.c',
  'engine/timestep.c', 'engine/stepper.c',
  'source/pack.c', 'source/jet.c',
  'analysis/cone.c', 'analysis/field.c', 'analysis/corr.c', 'analysis/bhist.c',
  'io/atomic_file.c', 'io/file.c', 'io/checkpoint.c', 'io/vtk.c',
  'experiment/impact.c', 'experiment/impact_ckpt.c', 'experiment/impact_output.c',
)

gj_inc = include_directories('..' / 'include')
gj_priv_inc = include_directories('.')
gj_map = meson.current_source_dir() / 'granjet.map'
gj_link_args = []
if cc.has_link_argument('-Wl,--version-script=' + gj_map)
  gj_link_args += '-Wl,--version-script=' + gj_map
endif

gj_c_args = ['-D_DEFAULT_SOURCE']

libgranjet = library('granjet', gj_sources, version_h,
  include_directories : [gj_inc, gj_priv_inc],
  c_args : gj_c_args,
  dependencies : [gsl_dep, m_dep],
  gnu_symbol_visibility : 'hidden',
  link_args : gj_link_args,
  link_depends : gj_map,
  version : gj_version,
  soversion : gj_abi_major,
  install : true)

# The objects linked statically, for tests that must reach private symbols
# or interpose allocation (-Wl,--wrap cannot reach calls made inside a .so).
libgranjet_static_for_tests = static_library('granjet_internal', gj_sources, version_h,
  include_directories : [gj_inc, gj_priv_inc],
  c_args : gj_c_args,
  dependencies : [gsl_dep, m_dep],
  install : false,
  build_by_default : false)

granjet_dep = declare_dependency(link_with : libgranjet,
  include_directories : gj_inc,
  sources : version_h)
granjet_internal_dep = declare_dependency(link_with : libgranjet_static_for_tests,
  include_directories : [gj_inc, gj_priv_inc],
  dependencies : [gsl_dep, m_dep],
  sources : version_h)
