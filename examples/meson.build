# Thin programs on the public API (they include only <granjet/...>).
granjet_theory = executable('granjet-theory', 'granjet-theory.c',
  dependencies : [granjet_dep, m_dep],
  install : true)

granjet_gas = executable('granjet-gas', 'granjet-gas.c',
  dependencies : [granjet_dep, m_dep],
  install : true)

# The main job. cairo draws its pictures when found: an optional dependency
# of this example only, never of the library.
cairo_dep = dependency('cairo', required : false)
granjet_jet = executable('granjet-jet', 'granjet-jet.c',
  c_args : cairo_dep.found() ? ['-DGJ_HAVE_CAIRO'] : [],
  dependencies : [granjet_dep, m_dep, cairo_dep],
  install : true)
