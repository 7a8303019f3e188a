# C unit tests, one program per module, run by `meson test` (and by `make test`
# before pytest).
foreach t : ['pair', 'cells', 'params', 'contacts', 'particles', 'thermostat', 'crc32c', 'pack',
          'contact_loop']
  exe = executable('test_' + t, 'c/test_' + t + '.c', dependencies : dem2d_core_dep)
  # cells compares every kernel set with the brute force: under ASan at -O0
  # that takes about 30 s on a loaded machine
  test(t, exe, workdir : meson.current_source_dir(), timeout : t == 'cells' ? 180 : 30)
endforeach

# The fuzz targets (tests/fuzz/run.sh fuzzes them with libFuzzer) replayed on
# their seed corpora and on every input kept from a crash fuzzing found.
# The checkpoint reader's inputs reach libhdf5, which asks malloc for the
# sizes a crafted file states and leaks some of its own allocations when it
# gives up: under ASan such a malloc fails as it would outside it, and the
# library's leaks are suppressed (tests/fuzz/lsan.supp, run.sh).
hdf5_inputs = ['ASAN_OPTIONS=allocator_may_return_null=1:fast_unwind_on_malloc=0:halt_on_error=1:abort_on_error=1',
               'LSAN_OPTIONS=suppressions=' + meson.current_source_dir() / 'fuzz' / 'lsan.supp']
foreach t : ['config', 'csv', 'log', 'checkpoint']
  exe = executable('fuzz_' + t + '_replay', 'fuzz/fuzz_' + t + '.c', 'fuzz/replay.c',
                   dependencies : dem2d_core_dep)
  test('fuzz_' + t, exe, workdir : meson.current_source_dir(),
       env : t == 'checkpoint' ? hdf5_inputs : [],
       args : [meson.current_source_dir() / 'fuzz' / 'corpus_' + t,
               meson.current_source_dir() / 'fuzz' / 'regressions' / t])
endforeach
