# libFuzzer targets (tools/fuzz.sh): built only with -Dfuzz=true, by clang,
# whose -fsanitize=fuzzer links libFuzzer's main. The library's objects are
# linked statically (granjet_internal_dep): the checkpoint target calls the
# in-memory loader, and the coverage instrumentation (-fsanitize=fuzzer-no-link
# in c_args) must reach the library's code.
if cc.get_id() != 'clang'
  error('-Dfuzz=true needs clang (CC=clang meson setup ...; tools/fuzz.sh does it)')
endif
gj_fuzz_link = ['-fsanitize=fuzzer']
foreach name : ['fuzz_checkpoint', 'fuzz_params', 'fuzz_impact']
  executable(name, name + '.c',
    c_args : ['-D_DEFAULT_SOURCE'],
    include_directories : include_directories('../support'),
    link_args : gj_fuzz_link,
    dependencies : [granjet_internal_dep, m_dep])
endforeach
