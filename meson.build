project('dem2d', 'c',
  version : '0.5.0',
  license : 'MIT',
  meson_version : '>=1.0',
  default_options : ['c_std=c99', 'warning_level=3', 'buildtype=release', 'b_ndebug=if-release'])

cc = meson.get_compiler('c')
gsl = dependency('gsl')
hdf5 = dependency('hdf5', language : 'c')
inih = dependency('inih')
openmp = dependency('openmp')
m = cc.find_library('m', required : false)

add_project_arguments('-D_POSIX_C_SOURCE=200809L', language : 'c')
# sqrt() may then be one instruction, also in vectorised loops (dem2d never reads errno from libm)
add_project_arguments('-fno-math-errno', language : 'c')
# a * b + c is fused only where the code says so (k_fma in the kernels): the
# compiler may not fuse one copy of an expression and not another, so a
# kernel's forces have the same bits whatever else a step computes
add_project_arguments('-ffp-contract=off', language : 'c')
if get_option('native')
  add_project_arguments('-march=native', language : 'c')
endif

conf = configuration_data()
conf.set_quoted('DEM2D_VERSION', meson.project_version())
configure_file(output : 'dem2d_version.h', configuration : conf)

inc = include_directories('include', '.')
deps = [gsl, hdf5, inih, openmp, m]

subdir('src')
# at the top of the build directory: build/dem2d
dem2d = executable('dem2d', 'src/main.c', dependencies : dem2d_core_dep, install : true)
# meson install: the binary into bindir, the man page, and the example
# configurations with their particle files and the campaigns (not the runs
# a campaign leaves in configs/campaigns/runs) into datadir/dem2d/configs
install_man('docs/dem2d.1')
install_subdir('configs', install_dir : get_option('datadir') / 'dem2d',
  exclude_directories : ['campaigns/runs', 'campaigns/.snakemake'])
subdir('tests')
