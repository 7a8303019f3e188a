# C unit tests, one program per module, run by `meson test` (and by `make test`
# before pytest).
foreach t : ['pair', 'cells', 'params', 'contacts']
  exe = executable('test_' + t, 'c/test_' + t + '.c', dependencies : dem2d_core_dep)
  test(t, exe, workdir : meson.current_source_dir())
endforeach
