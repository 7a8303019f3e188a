core_sources = files(
  'util.c',
  'params.c',
  'materials.c',
  'particles.c',
  'particles_csv.c',
  'generators.c',
  'cells.c',
  'contacts.c',
  'neighbours.c',
  'walls.c',
  'forces.c',
  'integrate.c',
  'output.c',
  'output_hdf5.c',
  'output_csv.c',
  'sim.c',
  'checkpoint.c',
)
dem2d_core = static_library('dem2d_core', core_sources,
  include_directories : inc, dependencies : deps)
dem2d_core_dep = declare_dependency(link_with : dem2d_core,
  include_directories : inc, dependencies : deps)
