# Thin programs on the public API (they include only <granjet/...>).
granjet_theory = executable('granjet-theory', 'granjet-theory.c',
  dependencies : [granjet_dep, m_dep],
  install : true)

granjet_gas = executable('granjet-gas', 'granjet-gas.c',
  dependencies : [granjet_dep, m_dep],
  install : true)
