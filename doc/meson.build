# API reference from the header comments: meson setup -Ddocs=true, then
# `meson compile docs`; the HTML lands in <build>/doc/api/html.
if get_option('docs')
  doxygen = find_program('doxygen')
  doxy_conf = configuration_data()
  doxy_conf.set('VERSION', gj_version)
  doxy_conf.set('INPUT', meson.project_source_root() / 'include' / 'granjet' + ' ' +
    meson.project_build_root() / 'include' / 'granjet')
  doxy_conf.set('OUTPUT', meson.current_build_dir() / 'api')
  doxyfile = configure_file(input : 'Doxyfile.in', output : 'Doxyfile',
    configuration : doxy_conf)
  run_target('docs', command : [doxygen, doxyfile])
endif
