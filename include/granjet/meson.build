version_conf = configuration_data()
version_conf.set('GJ_VERSION_MAJOR', gj_version_parts[0])
version_conf.set('GJ_VERSION_MINOR', gj_version_parts[1])
version_conf.set('GJ_VERSION_PATCH', gj_version_parts[2])
version_conf.set('GJ_VERSION_STRING', gj_version)
version_h = configure_file(input : 'version.h.in', output : 'version.h',
  configuration : version_conf,
  install : true, install_dir : get_option('includedir') / 'granjet')

gj_public_headers = files(
  'granjet.h',
  'boundary.h',
  'checkpoint.h',
  'common.h',
  'dissipation.h',
  'field.h',
  'fit.h',
  'cone.h',
  'corr.h',
  'bhist.h',
  'euler.h',
  'pb.h',
  'stepper.h',
  'grains.h',
  'jet.h',
  'target.h',
  'vtk.h',
  'file.h',
  'impact.h',
)
install_headers(gj_public_headers, subdir : 'granjet')
