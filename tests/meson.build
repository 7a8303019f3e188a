# C unit tests, one program per module, run by `meson test` (and by `make test`
# before pytest).
foreach t : ['pair', 'cells', 'params', 'contacts', 'particles', 'crc32c']
  exe = executable('test_' + t, 'c/test_' + t + '.c', dependencies : dem2d_core_dep)
  test(t, exe, workdir : meson.current_source_dir())
endforeach

# The fuzz targets (tests/fuzz/run.sh fuzzes them with libFuzzer) replayed on
# their seed corpora and on every input kept from a crash fuzzing found.
foreach t : ['config', 'csv', 'log', 'checkpoint']
  exe = executable('fuzz_' + t + '_replay', 'fuzz/fuzz_' + t + '.c', 'fuzz/replay.c',
                   dependencies : dem2d_core_dep)
  test('fuzz_' + t, exe, workdir : meson.current_source_dir(),
       args : [meson.current_source_dir() / 'fuzz' / 'corpus_' + t,
               meson.current_source_dir() / 'fuzz' / 'regressions' / t])
endforeach
