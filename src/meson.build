# The engine as a static library that the program and the C tests link.
# The core (particles, cells, lists, contact history, the step) at the top,
# the physics (pair kernels' loops, walls, integration, materials) and the
# input and output (configuration, particle setup, writers, checkpoints) in
# folders of their own.
core_sources = files(
  'util.c',
  'particles.c',
  'cells.c',
  'contacts.c',
  'neighbours.c',
  'state.c',
  'ledger.c',
  'sim.c',
  'sim_state.c',
  'physics/probes.c',
  'physics/materials.c',
  'physics/forces.c',
  'physics/contact_loop.c',
  'physics/walls.c',
  'physics/integrate.c',
  'physics/thermostat.c',
  'physics/growth.c',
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
  'io/checkpoint.c',
)
dem2d_core = static_library('dem2d_core', core_sources,
  include_directories : inc, dependencies : deps)
dem2d_core_dep = declare_dependency(link_with : dem2d_core,
  include_directories : inc, dependencies : deps)
