pkg = import('pkgconfig')
# Headers live in <includedir>/granjet and are included as <granjet/...>:
# no `subdirs`, so Cflags points at <includedir> (with subdirs : 'granjet' it
# would point inside it, and #include <granjet/...> would fail for users).
pkg.generate(libgranjet,
  name : 'granjet',
  filebase : 'granjet',
  description : 'Hard-disc granular flow simulation and mean-field dissipation theory',
  url : 'https://example.invalid/libgranjet')
