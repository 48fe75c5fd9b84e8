# Thin programs on the public API (they include only <granjet/...>).
granjet_theory = executable('granjet-theory', 'granjet-theory.c',
  dependencies : [granjet_dep, m_dep],
  install : true)

granjet_gas = executable('granjet-gas', 'granjet-gas.c',
  dependencies : [granjet_dep, m_dep],
  install : true)

# The main job. cairo draws its pictures when found: an optional dependency
# of this example only, never of the library.
# fontconfig (which cairo's text uses) only to free its caches at exit.
cairo_dep = dependency('cairo', required : false)
fontconfig_dep = dependency('fontconfig', required : false)
jet_args = []
if cairo_dep.found()
  jet_args += ['-DGJ_HAVE_CAIRO']
  if fontconfig_dep.found()
    jet_args += ['-DGJ_HAVE_FONTCONFIG']
  endif
endif
granjet_jet = executable('granjet-jet', 'granjet-jet.c', 'jet_pictures.c',
  c_args : jet_args,
  dependencies : [granjet_dep, m_dep, cairo_dep, fontconfig_dep],
  install : true)

# The experiment in a few lines of C (also compiled against the installed
# library by tests/install/install_consume.sh); run as a smoke test.
impact_example = executable('impact', 'impact.c',
  dependencies : [granjet_dep],
  install : false)
