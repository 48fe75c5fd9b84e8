gj_sources = files(
  'common.c',
  'afile.c',
  'bhist.c',
  'active.c',
  'boundary.c',
  'cells.c',
  'checkpoint.c',
  'chisq.c',
  'ckpt.c',
  'collide.c',
  'cone.c',
  'corr.c',
  'dissipation.c',
  'euler.c',
  'fit.c',
  'field.c',
  'fit_stats.c',
  'file.c',
  'grains.c',
  'impact.c',
  'impact_ckpt.c',
  'impact_output.c',
  'jet.c',
  'object.c',
  'pack.c',
  'pairlist.c',
  'pb.c',
  'quad.c',
  'separate.c',
  'step.c',
  'stepper.c',
  'rng.c',
  'target.c',
  'vtk.c',
)

gj_inc = include_directories('..' / 'include')
gj_map = meson.current_source_dir() / 'granjet.map'
gj_link_args = []
if cc.has_link_argument('-Wl,--version-script=' + gj_map)
  gj_link_args += '-Wl,--version-script=' + gj_map
endif

gj_c_args = ['-D_DEFAULT_SOURCE']

libgranjet = library('granjet', gj_sources, version_h,
  include_directories : gj_inc,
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
  include_directories : gj_inc,
  c_args : gj_c_args,
  dependencies : [gsl_dep, m_dep],
  install : false,
  build_by_default : false)

granjet_dep = declare_dependency(link_with : libgranjet,
  include_directories : gj_inc,
  sources : version_h)
granjet_internal_dep = declare_dependency(link_with : libgranjet_static_for_tests,
  include_directories : [gj_inc, include_directories('.')],
  dependencies : [gsl_dep, m_dep],
  sources : version_h)
