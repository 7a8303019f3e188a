# The engine as a static library that the program and the C tests link.
# The core (particles, cells, lists, contact history, the step) at the top,
# the physics (pair kernels' loops, walls, integration, materials) and the
# input and output (configuration, particle setup, writers, checkpoints) in
# folders of their own.
core_sources = files(
  'util.c',
  'sha256.c',
  'particles.c',
  'cells.c',
  'disk_grid.c',
  'contacts.c',
  'neighbours.c',
  'state.c',
  'ledger.c',
  'sim.c',
  'sim_state.c',
  'physics/probes.c',
  'physics/materials.c',
  'physics/forces.c',
  'physics/kernels.c',
  'physics/contact_loop.c',
  'physics/walls.c',
  'physics/integrate.c',
  'physics/thermostat.c',
  'physics/growth.c',
  'physics/growth_book.c',
  'io/params.c',
  'io/crc32c.c',
  'io/h5util.c',
  'io/setup.c',
  'io/setup_from.c',
  'io/setup_csv.c',
  'io/setup_generators.c',
  'io/pack.c',
  'io/output.c',
  'io/output_hdf5.c',
  'io/output_csv.c',
  'io/output_views.c',
  'io/summary.c',
  'io/checkpoint.c',
)
# The Mie kernel once more for each x86-64 vector instruction set, each
# file with its own flags whatever the building machine has: the binary
# carries them all and picks one when a run starts (kernels.c). Every path
# is compiled in every build, so CI compiles the ones its machine cannot run.
# The portable one passes 32-byte vectors between its static inline
# helpers, which GCC warns changes the ABI without AVX: no call crosses it.
kernel_libs = [static_library('dem2d_kernels_portable', 'physics/kernels_portable.c',
  include_directories : inc, dependencies : deps, c_args : cc.get_supported_arguments('-Wno-psabi'))]
kernel_args = []
if host_machine.cpu_family() == 'x86_64'
  foreach k : [['avx2', ['-mavx2', '-mfma']], ['avx512', ['-mavx512f', '-mavx2', '-mfma']]]
    if cc.has_multi_arguments(k[1])
      kernel_libs += static_library('dem2d_kernels_' + k[0], 'physics/kernels_' + k[0] + '.c',
        include_directories : inc, dependencies : deps, c_args : k[1])
      kernel_args += '-DDEM2D_KERNEL_' + k[0].to_upper()
    endif
  endforeach
endif
dem2d_core = static_library('dem2d_core', core_sources,
  include_directories : inc, dependencies : deps, c_args : kernel_args, link_whole : kernel_libs)
dem2d_core_dep = declare_dependency(link_with : dem2d_core,
  include_directories : inc, dependencies : deps)
