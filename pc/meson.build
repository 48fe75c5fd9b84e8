pkg = import('pkgconfig')
# Headers live in <includedir>/granjet and are included as <granjet/...>:
# no `subdirs`, so Cflags points at <includedir> (TOOLCHAIN.md pitfall).
pkg.generate(libgranjet,
  name : 'granjet',
  filebase : 'granjet',
  description : 'Hard-disc granular flow simulation and mean-field dissipation theory',
  url : 'https://example.invalid/libgranjet')
