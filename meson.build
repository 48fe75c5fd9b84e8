project('granjet', 'c',
  version : '1.0.0',
  license : 'MIT',
  meson_version : '>=1.0',
  default_options : [
    'c_std=c11',
    'warning_level=3',
    'buildtype=debugoptimized',
    'default_library=shared',
  ])

# One source of truth for the version: the project version above.
gj_version = meson.project_version()
gj_version_parts = gj_version.split('.')
gj_abi_major = gj_version_parts[0]

cc = meson.get_compiler('c')
m_dep = cc.find_library('m', required : false)
gsl_dep = dependency('gsl', version : '>=2.6')
cmocka_dep = dependency('cmocka', required : get_option('tests'))

subdir('include/granjet')
subdir('lib')
subdir('pc')
subdir('examples')
subdir('python')
if get_option('tests')
  subdir('tests')
endif
if get_option('fuzz')
  subdir('tests/fuzz')
endif
subdir('doc')
