/** @file params.c
 * The configuration descriptor table, the INI reader built on inih, strict
 * value parsing, defaults, cross-field validation and the resolved echo.
 *
 * inih (Debian r55) gives its handler no line number, so the reader below
 * counts the lines it hands to inih; the handler runs right after inih has
 * read the line it reports, so the count is that key's line.
 */
/* realpath(): POSIX, but glibc declares it only for X/Open */
#define _XOPEN_SOURCE 700
#include "dem2d/params.h"

#include <assert.h>
#include <ctype.h>
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include <ini.h>
#include <sys/stat.h>
#include <unistd.h>

#define OFF(type, field) offsetof(struct type, field)
#define BIG 1e300

static const struct param_key run_keys[] = {
    {"steps", PARAM_INT, OFF(run_params, steps), NULL, 0, 1e15, PARAM_REQUIRED | PARAM_RESUME_SAFE, "1", NULL,
     "number of time steps to run (0 writes only the initial state with its forces); --resume goes on to it"},
    {"dt", PARAM_REAL, OFF(run_params, dt), NULL, 0, BIG, PARAM_REQUIRED | PARAM_MIN_OPEN | PARAM_AUTO, "s", NULL,
     "time step, or auto: dt_safety times the critical mass-spring step, re-estimated as contacts change"},
    {"dt_safety", PARAM_REAL, OFF(run_params, dt_safety), "0.8", 0, 1, PARAM_MIN_OPEN, "1", NULL,
     "safety factor on the critical time step (dt = auto, and the warning for a fixed dt)"},
    {"seed", PARAM_INT, OFF(run_params, seed), "1", 0, 4294967295.0, 0, "1", NULL,
     "seed of the random generator (initial velocities, random fills)"},
    {"skin", PARAM_REAL, OFF(run_params, skin), "auto", 0, BIG, PARAM_MIN_OPEN | PARAM_AUTO, "m", NULL,
     "neighbour-list skin; auto: 0.3 times the smallest disk diameter (with growth: 0.9 times the diameter of the smallest child a split makes)"},
    {"rebuild_every", PARAM_INT, OFF(run_params, rebuild_every), "0", 0, 1e15, 0, "1", NULL,
     "also rebuild the neighbour lists (and sort the particles) every N steps (0: only when the skin "
     "requires); results do not depend on it beyond rounding"},
    {"threads", PARAM_INT, OFF(run_params, threads), "1", 0, 4096, PARAM_RESUME_SAFE, "1", NULL,
     "OpenMP threads for the force loop (0: all cores); the same count gives bit-identical results, and any count on one cell grid (radii within a factor of 4)"},
    {"stop_ratio", PARAM_REAL, OFF(run_params, stop_ratio), NULL, 0, 1, PARAM_OPTIONAL | PARAM_MIN_OPEN, "1", NULL,
     "end the run early, at the first step where the mean unbalanced force on the free disks is below this "
     "fraction of the mean contact force (PFC's solve ratio, e.g. 1e-5 for a settled pack); steps stays the "
     "limit; default: off"},
    {"simd", PARAM_CHOICE, OFF(run_params, simd), "auto", 0, 0, PARAM_RESUME_SAFE, "", "auto|portable|avx2|avx512",
     "the instruction set of the pair kernels: auto takes the best this processor runs (avx512, avx2 with "
     "FMA, portable); a lower one may be forced to compare them; the environment variable DEM2D_SIMD, when "
     "set, takes precedence; each gives the same bits run after run, and forces that agree between sets to "
     "about 1e-15"},
    {"max_overlap", PARAM_REAL, OFF(run_params, max_overlap), "1.9", 0, 2, 0, "1", NULL,
     "an overlap beyond this fraction of the smaller radius stops the run as a blow-up (time step too "
     "large, stiffness too low); a hot Mie fluid, with its soft overlap spring, reaches a radius now and "
     "then; 0: no check"},
};

static const struct param_key domain_keys[] = {
    {"xmin", PARAM_REAL, OFF(domain_params, xmin), NULL, -BIG, BIG, PARAM_REQUIRED, "m", NULL, "left edge"},
    {"xmax", PARAM_REAL, OFF(domain_params, xmax), NULL, -BIG, BIG, PARAM_REQUIRED, "m", NULL, "right edge"},
    {"ymin", PARAM_REAL, OFF(domain_params, ymin), NULL, -BIG, BIG, PARAM_REQUIRED, "m", NULL, "bottom edge"},
    {"ymax", PARAM_REAL, OFF(domain_params, ymax), NULL, -BIG, BIG, PARAM_REQUIRED, "m", NULL, "top edge"},
    {"periodic_x", PARAM_BOOL, OFF(domain_params, periodic_x), "false", 0, 1, 0, "", NULL,
     "periodic in x; otherwise the left and right edges are rigid, non-attracting walls"},
    {"periodic_y", PARAM_BOOL, OFF(domain_params, periodic_y), "false", 0, 1, 0, "", NULL,
     "periodic in y; otherwise the bottom and top edges are rigid, non-attracting walls"},
    {"wall_stiffness", PARAM_REAL, OFF(domain_params, wall_stiffness), NULL, 0, BIG,
     PARAM_OPTIONAL | PARAM_MIN_OPEN, "N/m", NULL,
     "spring stiffness of the edge walls (force = stiffness * overlap); required when an edge is a wall"},
    {"gravity_x", PARAM_REAL, OFF(domain_params, gravity_x), "0", -BIG, BIG, 0, "m/s^2", NULL,
     "gravitational acceleration, x component"},
    {"gravity_y", PARAM_REAL, OFF(domain_params, gravity_y), "0", -BIG, BIG, 0, "m/s^2", NULL,
     "gravitational acceleration, y component (-9.81 for the usual downwards)"},
};

static const struct param_key output_keys[] = {
    {"dir", PARAM_STRING, OFF(output_params, dir), "output", 0, 0, PARAM_RESUME_SAFE, "", NULL,
     "output directory (relative to the working directory); -o overrides it"},
    {"snapshot_every", PARAM_INT, OFF(output_params, snapshot_every), "0", 0, 1e15, PARAM_RESUME_SAFE, "1", NULL,
     "write a snapshot at step 0, every N-th step and the last step; 0: step 0 and the last step only"},
    {"log_every", PARAM_INT, OFF(output_params, log_every), "100", 1, 1e15, PARAM_RESUME_SAFE, "1", NULL,
     "append a row to energy.csv every N-th step (step 0 and the last step always)"},
    {"checkpoint_every", PARAM_INT, OFF(output_params, checkpoint_every), "10000", 0, 1e15, PARAM_RESUME_SAFE,
     "1", NULL,
     "write a checkpoint (for --resume) every N-th step; one is always written at the end and on SIGINT or "
     "SIGTERM; 0: only those"},
    {"format", PARAM_SET, OFF(output_params, format), "hdf5", 0, 0, 0, "", OUTPUT_FORMAT_NAMES,
     "snapshot formats, a comma-separated list that holds hdf5 (what --resume, [particles] from and dem2d-analysis "
     "read): vtk adds VTK XML PolyData for ParaView (DIR/vtk/snap_<step>.vtp and the time index "
     "DIR/snapshots.pvd), xyz extended XYZ for OVITO (DIR/xyz/snap_<step>.xyz)"},
};

/* the help of a PARAM_PATH key; a resumed run reads its particles from the
 * checkpoint, so the key may differ then (a run's config.ini from before
 * the paths were absolute resumes) */
#define PATH_NOTE                                                                                          \
    "; the resolved configuration (config.ini, --check) holds its absolute path, the file's realpath when it " \
    "exists, so that it runs again from any folder; a resumed run does not read it"

static const struct param_key particles_keys[] = {
    {"from", PARAM_STRING, OFF(particles_params, from), NULL, 0, 0, PARAM_OPTIONAL | PARAM_PATH | PARAM_RESUME_SAFE, "", NULL,
     "start from the particles of an earlier run: its directory (its newest complete checkpoint: positions, "
     "velocities, spins, radii, ids, materials, groups, motions and the contact histories), one of its "
     "checkpoints/ckpt_*.h5, or one of its snapshots/snap_*.h5 (the same without contact histories); relative "
     "to the config file" PATH_NOTE "; this run's own physics, walls and groups apply (see docs/model.md)"},
    {"file", PARAM_STRING, OFF(particles_params, file), NULL, 0, 0, PARAM_OPTIONAL | PARAM_PATH | PARAM_RESUME_SAFE, "", NULL,
     "particle CSV (header x,y,radius,material[,vx,vy,omega,motion,group,id]; ids, when given, are unique "
     "whole numbers), relative to the config file" PATH_NOTE},
    {"edge_tolerance", PARAM_REAL, OFF(particles_params, edge_tolerance), "0.1", 0, 1, 0, "1", NULL,
     "a disk read from a file or an earlier run may reach past a wall edge of the domain by up to this fraction "
     "of its radius (a settled pack presses into its floor); one beyond it is an error that says by how much"},
};

#define LAW_KEYS(type, g_flags, o_flags, g_def, c_def, cf_def, sf_def, es_def, what)                  \
    {"gamma", PARAM_REAL, OFF(type, law.gamma), g_def, 0, BIG, g_flags, "J/m^2", NULL,                  \
     "surface energy" what},                                                                           \
    {"correction", PARAM_REAL, OFF(type, law.correction), c_def, 0, BIG, (o_flags) | PARAM_MIN_OPEN,    \
     "1", NULL, "factor on gamma for the long-range part: 1/1.329 close packing, 1/1.25 fluid" what},    \
    {"cutoff_factor", PARAM_REAL, OFF(type, law.cutoff_factor), cf_def, 1, 1000,                       \
     (o_flags) | PARAM_MIN_OPEN, "1", NULL, "Mie attraction acts for r < cutoff_factor * sigma" what},     \
    {"stiffness_factor", PARAM_REAL, OFF(type, law.stiffness_factor), sf_def, 0, BIG,                 \
     (o_flags) | PARAM_MIN_OPEN, "1", NULL, "overlap spring k_rep = stiffness_factor * 42 g / sigma" what}, \
    {"energy_shift", PARAM_BOOL, OFF(type, law.energy_shift), es_def, 0, 1, o_flags, "", NULL,          \
     "shift the pair energy to zero at the cutoff" what}

#define M_OFF(field) OFF(material_params, field)
static const struct param_key material_keys[] = {
    {"density", PARAM_REAL, M_OFF(density), NULL, 0, BIG, PARAM_REQUIRED | PARAM_MIN_OPEN,
     "kg/m^3", NULL, "density; a disk of radius r has mass density * pi * r^2 (unit thickness)"},
    {"attraction", PARAM_BOOL, M_OFF(attraction), "true", 0, 1, 0, "", NULL,
     "carries the Mie attraction (hydrate); false for sediment grains, which need kn"},
    LAW_KEYS(material_params, PARAM_OPTIONAL, 0, NULL, "1", "6", "4", "false", " (required with attraction)"),
    {"kn", PARAM_REAL, M_OFF(kn), NULL, 0, BIG, PARAM_OPTIONAL | PARAM_MIN_OPEN, "N/m", NULL,
     "normal stiffness of a disk; a contact takes the two in series (PFC) unless its [pair.NAME1.NAME2] "
     "gives kn; default for attracting materials: stiffness_factor * 42 g / (2 r)"},
    {"ks", PARAM_REAL, M_OFF(ks), "0", 0, BIG, 0, "N/m", NULL,
     "shear stiffness of a disk, in series like kn (unless the pair gives ks); 0: no shear force"},
    {"friction", PARAM_REAL, M_OFF(friction), "0", 0, BIG, 0, "1", NULL,
     "Coulomb friction coefficient; a pair takes the smaller of the two"},
    {"normal_damping", PARAM_REAL, M_OFF(normal_damping), "0", 0, 1, 0, "1", NULL,
     "viscous normal contact damping as a fraction of critical; a pair takes the mean of the two"},
    {"local_damping", PARAM_REAL, M_OFF(local_damping), "0", 0, 1, 0, "1", NULL,
     "PFC local damping alpha: each force component gets -alpha |F| sign(v) (0.7 for quasi-static work)"},
    {"viscous_damping", PARAM_REAL, M_OFF(viscous_damping), "0", 0, BIG, 0, "1/s", NULL,
     "viscous damping c: force -c m v"},
    {"rotation", PARAM_BOOL, M_OFF(rotation), "true", 0, 1, 0, "", NULL,
     "disks rotate; false locks their spin"},
};

static const struct param_key pair_keys[] = {
    {"law", PARAM_CHOICE, OFF(pair_params, kind), NULL, 0, 0, PARAM_OPTIONAL, "", "mie|repulsive|contact|none",
     "the pair's law; default: mie when both materials attract, contact when neither does, "
     "repulsive (spring only, the hydrate is non-wetting) when one does"},
    LAW_KEYS(pair_params, PARAM_OPTIONAL, PARAM_OPTIONAL, NULL, NULL, NULL, NULL, NULL, " (default: the mixing rule)"),
    {"friction", PARAM_REAL, OFF(pair_params, friction), NULL, 0, BIG, PARAM_OPTIONAL, "1", NULL,
     "friction coefficient of the pair (default: the smaller of the two materials')"},
    {"kn", PARAM_REAL, OFF(pair_params, kn), NULL, 0, BIG, PARAM_OPTIONAL | PARAM_MIN_OPEN, "N/m", NULL,
     "normal stiffness of the pair's contacts (law = contact or repulsive), instead of the two disks' kn in "
     "series; a hydrate-grain pair needs it, as the hydrate's own spring is crushed through at a confining "
     "stress (docs/model.md, Hydrate against grains); dt = auto follows it"},
    {"ks", PARAM_REAL, OFF(pair_params, ks), NULL, 0, BIG, PARAM_OPTIONAL, "N/m", NULL,
     "shear stiffness of the pair's contacts (law = contact, or repulsive with friction), instead of the two "
     "disks' ks in series (a hydrate has ks = 0 unless given)"},
    {"adhesion", PARAM_REAL, OFF(pair_params, adhesion), NULL, 0, 1e3, PARAM_OPTIONAL, "J/m^2", NULL,
     "law = repulsive: the work of adhesion W that wets the grain, an attraction over the last adhesion_range "
     "of the contact distance that binds the attracting disk of radius a by 2 pi W a^2 / l at contact "
     "(l = adhesion_range * sigma); its contact angle is measured, not set (docs/model.md §5); at most 1e3, "
     "a thousand times any mineral's; default: none"},
    {"adhesion_range", PARAM_REAL, OFF(pair_params, adhesion_range), NULL, 1e-4, 1, PARAM_OPTIONAL, "1", NULL,
     "the reach of adhesion beyond contact as a fraction of the contact distance sigma, 1e-4 to 1 (required "
     "with adhesion; the shortest tails need the shortest steps: dt = auto follows)"},
};

#define W_OFF(field) OFF(wall_params, field)
static const struct param_key wall_keys[] = {
    {"x1", PARAM_REAL, W_OFF(x1), NULL, -BIG, BIG, PARAM_REQUIRED, "m", NULL, "first end of the segment"},
    {"y1", PARAM_REAL, W_OFF(y1), NULL, -BIG, BIG, PARAM_REQUIRED, "m", NULL, "first end of the segment"},
    {"x2", PARAM_REAL, W_OFF(x2), NULL, -BIG, BIG, PARAM_REQUIRED, "m", NULL,
     "second end; the wall's normal points to the left of the way from end 1 to end 2"},
    {"y2", PARAM_REAL, W_OFF(y2), NULL, -BIG, BIG, PARAM_REQUIRED, "m", NULL, "second end of the segment"},
    {"kn", PARAM_REAL, W_OFF(kn), NULL, 0, BIG, PARAM_REQUIRED | PARAM_MIN_OPEN, "N/m", NULL,
     "normal stiffness, in series with the disk's"},
    {"ks", PARAM_REAL, W_OFF(ks), "0", 0, BIG, 0, "N/m", NULL, "shear stiffness, in series with the disk's"},
    {"friction", PARAM_REAL, W_OFF(friction), "0", 0, BIG, 0, "1", NULL,
     "friction coefficient; a contact takes the smaller of the wall's and the disk's"},
    {"motion", PARAM_CHOICE, W_OFF(motion), "fixed", 0, 0, 0, "", "fixed|velocity|servo",
     "fixed; velocity: moves with (vx, vy); servo: moves along its normal to hold target_stress"},
    {"vx", PARAM_REAL, W_OFF(vx), "0", -BIG, BIG, 0, "m/s", NULL, "velocity (motion = velocity)"},
    {"vy", PARAM_REAL, W_OFF(vy), "0", -BIG, BIG, 0, "m/s", NULL, "velocity (motion = velocity)"},
    {"target_stress", PARAM_REAL, W_OFF(target_stress), NULL, 0, BIG, PARAM_OPTIONAL, "Pa", NULL,
     "normal stress the servo holds: normal force on the wall / its length (unit thickness)"},
    {"gain", PARAM_REAL, W_OFF(gain), "auto", 0, BIG, PARAM_MIN_OPEN | PARAM_AUTO, "m/(s Pa)", NULL,
     "servo: wall speed = gain * (target_stress - measured stress), towards the side its normal points to; "
     "auto: relaxation * length / (the normal stiffness of its contacts * dt), which holds the stress for any "
     "contact stiffness (PFC's servo)"},
    {"relaxation", PARAM_REAL, W_OFF(relaxation), "0.5", 0, 1, PARAM_MIN_OPEN, "1", NULL,
     "servo with gain = auto: the fraction of the stress error one step's move removes if the disks stood still; "
     "the wall moves at most this fraction of its contacts' overlap at the target in a step"},
    {"max_speed", PARAM_REAL, W_OFF(max_speed), NULL, 0, BIG, PARAM_OPTIONAL | PARAM_MIN_OPEN, "m/s", NULL,
     "servo: the largest wall speed (default: none); with gain = auto, the speed of a wall without a contact"},
};

#define G_OFF(field) OFF(group_params, field)
static const struct param_key group_keys[] = {
    {"motion", PARAM_CHOICE, G_OFF(motion), NULL, 0, 0, PARAM_REQUIRED, "", "free|fixed|prescribed",
     "free; fixed: never moves; prescribed: moves as one rigid body with (vx, vy) from start_step "
     "to stop_step and is held still outside them; the forces on it are measured"},
    {"vx", PARAM_REAL, G_OFF(vx), "0", -BIG, BIG, 0, "m/s", NULL, "prescribed velocity"},
    {"vy", PARAM_REAL, G_OFF(vy), "0", -BIG, BIG, 0, "m/s", NULL, "prescribed velocity"},
    {"start_step", PARAM_INT, G_OFF(start_step), "0", 0, 1e15, 0, "1", NULL, "first step of the prescribed motion"},
    {"stop_step", PARAM_INT, G_OFF(stop_step), NULL, 0, 1e15, PARAM_OPTIONAL, "1", NULL,
     "step at which the prescribed motion stops (default: never)"},
    {"layers", PARAM_INT, G_OFF(layers), "0", 0, 100000, 0, "1", NULL,
     "prescribed: divide the group into this many horizontal layers and write the force on each at every "
     "step to probes.h5 (0: none)"},
};

#define T_OFF(field) OFF(thermostat_params, field)
static const struct param_key thermostat_keys[] = {
    {"method", PARAM_CHOICE, T_OFF(method), NULL, 0, 0, PARAM_REQUIRED, "", "kick|langevin",
     "kick: while the disks' mean kinetic energy is below the target, disks chosen at random get a velocity "
     "of random direction carrying the target energy (the paper's method; their damping removes energy); "
     "langevin: friction and matching Gaussian noise (docs/model.md §11)"},
    {"material", PARAM_STRING, T_OFF(material), NULL, 0, 0, PARAM_OPTIONAL, "", NULL,
     "act on the free disks of this material (default: every free disk)"},
    {"group", PARAM_STRING, T_OFF(group), NULL, 0, 0, PARAM_OPTIONAL, "", NULL,
     "act on the free disks of this [group.NAME] (default: every free disk)"},
    {"kinetic_energy", PARAM_REAL, T_OFF(kinetic_energy), NULL, 0, BIG, PARAM_OPTIONAL | PARAM_MIN_OPEN, "J", NULL,
     "target mean translational kinetic energy per disk (k_B T in 2D); this or reduced_temperature"},
    {"reduced_temperature", PARAM_REAL, T_OFF(reduced_temperature), NULL, 0, BIG, PARAM_OPTIONAL | PARAM_MIN_OPEN,
     "1", NULL,
     "or the target as kT / (g sigma): g of the like pair of its material (a Mie law), sigma the mean diameter "
     "of its disks at each step, so that a growing material's liquid keeps its state whatever its disks' size "
     "(docs/model.md §11)"},
    {"damping", PARAM_REAL, T_OFF(damping), NULL, 0, BIG, PARAM_OPTIONAL | PARAM_MIN_OPEN, "1/s", NULL,
     "langevin: the friction rate gamma of F = -gamma m v + sqrt(2 gamma m kT / dt) xi"},
    {"start_step", PARAM_INT, T_OFF(start_step), "0", 0, 1e15, 0, "1", NULL, "first step it acts at"},
    {"stop_step", PARAM_INT, T_OFF(stop_step), NULL, 0, 1e15, PARAM_OPTIONAL, "1", NULL,
     "step from which it no longer acts (default: never)"},
    {"remove_drift", PARAM_BOOL, T_OFF(remove_drift), "true", 0, 0, 0, "", NULL,
     "remove the centre-of-mass velocity of its disks after it acts, every step it acts"},
};

#define GR_OFF(field) OFF(growth_params, field)
static const struct param_key growth_keys[] = {
    {"material", PARAM_STRING, GR_OFF(material), NULL, 0, 0, PARAM_REQUIRED, "", NULL,
     "the material that grows: its free disks (from the particle file or blocks) are the seeds; a seed may be "
     "tiny"},
    {"rule", PARAM_CHOICE, GR_OFF(rule), "paper", 0, 0, 0, "", "paper|capillary",
     "paper: every disk expands each step by min(dr_E, dr_t) whatever presses on it (eq. 15-17); capillary: each "
     "disk's area grows at area_rate (a spread of 0.5-1.5 per disk), bounded by fract, and dissolves where the "
     "face presses a grain harder than crystallisation_pressure: for a hydrate kept a liquid by a thermostat, which "
     "relaxes to its Laplace pressure as it grows (docs/model.md §13)"},
    {"area_rate", PARAM_REAL, GR_OFF(area_rate), NULL, 0, BIG, PARAM_OPTIONAL | PARAM_MIN_OPEN, "1/s", NULL,
     "capillary: each disk's area grows at this rate relative to itself, times its spread factor (0.5-1.5, "
     "keyed by seed and id); required by rule = capillary"},
    {"crystallisation_pressure", PARAM_REAL, GR_OFF(crystallisation_pressure), NULL, 0, BIG,
     PARAM_OPTIONAL | PARAM_MIN_OPEN, "Pa", NULL,
     "capillary: the crystal-face bound, two-way: a disk at a grain grows at area_rate (1 - p / this), and "
     "above it dissolves at that rate (at most area_rate) down to a split's child, p the material's normal force "
     "on that grain over the arc of its perimeter it wets (its condensed phase, not its vapour), averaged "
     "over face_window steps; the other disks by the same factor with p of all the grains together (Correns: "
     "(R T / V_m) ln S, about 18 MPa ln S for methane hydrate; docs/model.md §13.2; default: none)"},
    {"nucleus", PARAM_INT, GR_OFF(nucleus), "10", 1, 1e15, 0, "1", NULL,
     "capillary: once a cluster of this many disks (within 1.25 contact distances of each other) exists, only "
     "the disks of such clusters grow (the liquid's vapour does not), and only they press the face of "
     "crystallisation_pressure; before, every disk grows and none has a face (a lone seed wanders as the "
     "liquid's vapour does); 1: every disk grows and has a face"},
    {"face_window", PARAM_INT, GR_OFF(face_window), "5000", 1, 1e15, 0, "1", NULL,
     "capillary with crystallisation_pressure: the face's force and arc are exponential averages over this many "
     "steps (a liquid's contacts with a grain come and go)"},
    {"fract", PARAM_REAL, GR_OFF(fract), "0.2", 0, 1, PARAM_MIN_OPEN, "1", NULL,
     "energy limit of one expansion: the overlap energy of two expanding disks is this fraction of g sigma "
     "(docs/model.md §13, eq. 15-16)"},
    {"max_radius_fraction", PARAM_REAL, GR_OFF(max_radius_fraction), "0.03333333333333333", 0, 1, PARAM_MIN_OPEN,
     "1", NULL,
     "a disk splits into three when its radius passes this fraction of the smallest radius of the non-growing "
     "disks within grain_search of it (the paper's 1/30)"},
    {"grain_search", PARAM_REAL, GR_OFF(grain_search), "auto", 0, BIG, PARAM_MIN_OPEN | PARAM_AUTO, "m", NULL,
     "a non-growing disk is near a growing one when the gap between their surfaces is at most this; auto: the "
     "largest radius of the non-growing disks at the start (a pore of a pack lies within one grain radius of "
     "the grains around it)"},
    {"max_radius", PARAM_REAL, GR_OFF(max_radius), NULL, 0, BIG, PARAM_OPTIONAL | PARAM_MIN_OPEN, "m", NULL,
     "absolute split radius, the rule when no grain is near; with both rules the smaller radius wins; required "
     "when the system has no non-growing disk"},
    {"target_area", PARAM_REAL, GR_OFF(target_area), NULL, 0, BIG, PARAM_OPTIONAL | PARAM_MIN_OPEN, "m^2", NULL,
     "growth stops for good at the first step after which the growing material's total area is at least this "
     "(default: it grows until stop_step)"},
    {"max_pressure", PARAM_REAL, GR_OFF(max_pressure), NULL, 0, BIG, PARAM_OPTIONAL | PARAM_MIN_OPEN, "Pa", NULL,
     "crystallisation pressure: no disk of the growing material expands in a step in which (before any grows) "
     "the material presses the other materials' disks harder than this (the repulsive normal forces of its "
     "overlaps with them over the summed width 2 r of its disks that touch them; rule = paper only; docs/model.md "
     "§13.3; default: none, the paper's rule: a disk expands whatever presses on it)"},
    {"start_step", PARAM_INT, GR_OFF(start_step), "0", 0, 1e15, 0, "1", NULL, "first step it grows at"},
    {"stop_step", PARAM_INT, GR_OFF(stop_step), NULL, 0, 1e15, PARAM_OPTIONAL, "1", NULL,
     "step from which it no longer grows (default: never)"},
    {"control", PARAM_BOOL, GR_OFF(control), "false", 0, 1, 0, "", NULL,
     "true: a no-growth control run, everything else as configured: the seeds do not grow and no thermostat "
     "acts on them (a seed kept at a temperature pushes the grains), the grains settle under the same stress; "
     "the texture map measures each growth run against its control (docs/model.md §15)"},
};

#define DE_OFF(field) OFF(decay_params, field)
static const struct param_key decay_keys[] = {
    {"material", PARAM_STRING, DE_OFF(material), NULL, 0, 0, PARAM_REQUIRED, "", NULL,
     "the material whose free disks shrink"},
    {"rate", PARAM_REAL, DE_OFF(rate), NULL, 0, BIG, PARAM_REQUIRED | PARAM_MIN_OPEN, "m/s", NULL,
     "each step every such disk's radius shrinks by rate * dt"},
    {"min_radius", PARAM_REAL, DE_OFF(min_radius), NULL, 0, BIG, PARAM_REQUIRED | PARAM_MIN_OPEN, "m", NULL,
     "a disk whose radius falls below this is deleted"},
    {"start_step", PARAM_INT, DE_OFF(start_step), "0", 0, 1e15, 0, "1", NULL, "first step it acts at"},
};

static const struct param_key block_keys[] = {
    {"generator", PARAM_CHOICE, OFF(block_params, generator), NULL, 0, 0, PARAM_REQUIRED, "",
     "hex|random|file|expand|shells",
     "hex lattice, random non-overlapping fill, particle CSV, a dense random packing grown to area_fraction "
     "(radius expansion, docs/model.md), or the shells of a close-packed half-lattice around a probe's site (the "
     "paper's 3.1)"},
    {"material", PARAM_STRING, OFF(block_params, material), NULL, 0, 0, PARAM_OPTIONAL, "", NULL,
     "material name (hex, random, expand)"},
    {"file", PARAM_STRING, OFF(block_params, file), NULL, 0, 0, PARAM_OPTIONAL | PARAM_PATH | PARAM_RESUME_SAFE, "", NULL,
     "particle CSV, relative to the config file (file)" PATH_NOTE},
    {"xmin", PARAM_REAL, OFF(block_params, xmin), NULL, -BIG, BIG, PARAM_OPTIONAL, "m", NULL,
     "region left edge (default: the domain's)"},
    {"xmax", PARAM_REAL, OFF(block_params, xmax), NULL, -BIG, BIG, PARAM_OPTIONAL, "m", NULL,
     "region right edge (default: the domain's)"},
    {"ymin", PARAM_REAL, OFF(block_params, ymin), NULL, -BIG, BIG, PARAM_OPTIONAL, "m", NULL,
     "region bottom edge (default: the domain's)"},
    {"ymax", PARAM_REAL, OFF(block_params, ymax), NULL, -BIG, BIG, PARAM_OPTIONAL, "m", NULL,
     "region top edge (default: the domain's)"},
    {"radius", PARAM_REAL, OFF(block_params, radius), NULL, 0, BIG, PARAM_OPTIONAL | PARAM_MIN_OPEN, "m", NULL,
     "disk radius (hex)"},
    {"spacing", PARAM_REAL, OFF(block_params, spacing), NULL, 0, BIG, PARAM_OPTIONAL | PARAM_MIN_OPEN, "m",
     NULL, "lattice constant (hex; default 2 * radius)"},
    {"radius_min", PARAM_REAL, OFF(block_params, radius_min), NULL, 0, BIG, PARAM_OPTIONAL | PARAM_MIN_OPEN,
     "m", NULL,
     "smallest radius, radii uniform in [radius_min, radius_max] (random, expand; for expand with count only "
     "radius_max / radius_min counts: the radii are scaled by one factor to reach area_fraction)"},
    {"radius_max", PARAM_REAL, OFF(block_params, radius_max), NULL, 0, BIG, PARAM_OPTIONAL | PARAM_MIN_OPEN,
     "m", NULL, "largest radius (random, expand)"},
    {"count", PARAM_INT, OFF(block_params, count), NULL, 1, 1e12, PARAM_OPTIONAL, "1", NULL,
     "number of disks to place (random; expand: optional, by default as many of the radii given as fill "
     "area_fraction)"},
    {"max_attempts", PARAM_INT, OFF(block_params, max_attempts), "1000", 1, 1e9, 0, "1", NULL,
     "tries per disk before a random fill gives up with an error (random)"},
    {"area_fraction", PARAM_REAL, OFF(block_params, area_fraction), NULL, 0, 1, PARAM_OPTIONAL | PARAM_MIN_OPEN, "1",
     NULL, "the disks' area over the region's, reached exactly by scaling the radii (expand)"},
    {"overlap_tolerance", PARAM_REAL, OFF(block_params, overlap_tolerance), "1e-4", 0, 0.1, PARAM_MIN_OPEN, "1", NULL,
     "the relaxation ends when the mean overlap of the overlapping pairs is below this fraction of the mean radius "
     "(expand)"},
    {"max_iterations", PARAM_INT, OFF(block_params, max_iterations), "1000000", 1, 1e12, 0, "1", NULL,
     "relaxation iterations before the packing gives up with an error (expand)"},
    {"max_seconds", PARAM_REAL, OFF(block_params, max_seconds), "600", 0, 1e9, 0, "s", NULL,
     "wall-clock seconds before the packing gives up with an error, whatever max_iterations allows; 0: no bound "
     "(expand)"},
    {"kinetic_energy", PARAM_REAL, OFF(block_params, kinetic_energy), "0", 0, BIG, 0, "J", NULL,
     "mean translational kinetic energy per disk, as random velocities with zero block momentum (hex, random, expand)"},
    {"motion", PARAM_CHOICE, OFF(block_params, motion), "free", 0, 0, 0, "", "free|fixed|prescribed",
     "free: integrated; fixed: never moves; prescribed: keeps velocity (vx, vy) (hex, random, expand)"},
    {"vx", PARAM_REAL, OFF(block_params, vx), "0", -BIG, BIG, 0, "m/s", NULL,
     "velocity added to every disk of the block (hex, random, expand)"},
    {"vy", PARAM_REAL, OFF(block_params, vy), "0", -BIG, BIG, 0, "m/s", NULL,
     "velocity added to every disk of the block (hex, random, expand)"},
    {"group", PARAM_STRING, OFF(block_params, group), NULL, 0, 0, PARAM_OPTIONAL, "", NULL,
     "the [group.NAME] the block's disks belong to (hex, random, expand, shells)"},
    {"shells", PARAM_INT, OFF(block_params, shells), NULL, 1, 1000, PARAM_OPTIONAL, "1", NULL,
     "shells: the lattice sites within this many neighbour steps of the probe's site, on the -x side of it: a "
     "close packing with a flat face (columns along y) whose shell 1 is the two disks the probe touches"},
    {"probe_x", PARAM_REAL, OFF(block_params, probe_x), NULL, -BIG, BIG, PARAM_OPTIONAL, "m", NULL,
     "shells: the probe's site, x"},
    {"probe_y", PARAM_REAL, OFF(block_params, probe_y), NULL, -BIG, BIG, PARAM_OPTIONAL, "m", NULL,
     "shells: the probe's site, y"},
    {"probe_group", PARAM_STRING, OFF(block_params, probe_group), NULL, 0, 0, PARAM_OPTIONAL, "", NULL,
     "shells: make a probe disk of the block's material and radius at the probe's site, in this [group.NAME] "
     "(its motion is the group's); default: no probe disk"},
};

#define N_OF(a) (sizeof(a) / sizeof((a)[0]))

static const struct section_desc sections[SECTION_N] = {
    {"run", 0, "run", sizeof(struct run_params), run_keys, N_OF(run_keys), "Length and time step of the run"},
    {"domain", 0, "domain", sizeof(struct domain_params), domain_keys, N_OF(domain_keys),
     "The simulation box; a non-periodic edge is a rigid, non-attracting wall"},
    {"output", 0, "output", sizeof(struct output_params), output_keys, N_OF(output_keys),
     "Where and how often results are written"},
    {"particles", 0, "particles", sizeof(struct particles_params), particles_keys, N_OF(particles_keys),
     "Particles read from a CSV file"},
    {"material", 1, "material.NAME", sizeof(struct material_params), material_keys, N_OF(material_keys),
     "A material and its own pair law (docs/model.md §2)"},
    {"pair", 2, "pair.NAME1.NAME2", sizeof(struct pair_params), pair_keys, N_OF(pair_keys),
     "Overrides the law between two materials; unset keys follow the mixing rule "
     "(gamma, correction, stiffness_factor: geometric mean; cutoff_factor: larger; energy_shift: either)"},
    {"particles", 1, "particles.NAME", sizeof(struct block_params), block_keys, N_OF(block_keys),
     "A block of particles from a generator; several blocks add to one system"},
    {"wall", 1, "wall.NAME", sizeof(struct wall_params), wall_keys, N_OF(wall_keys),
     "A straight rigid wall (segment) with the linear contact law and no attraction (docs/model.md §6)"},
    {"group", 1, "group.NAME", sizeof(struct group_params), group_keys, N_OF(group_keys),
     "A named set of particles (CSV column group, or a block's group key) and how it moves"},
    {"thermostat", 1, "thermostat.NAME", sizeof(struct thermostat_params), thermostat_keys, N_OF(thermostat_keys),
     "Holds the mean kinetic energy of a set of disks at a target: melts the fluid (docs/model.md §11)"},
    {"growth", 0, "growth", sizeof(struct growth_params), growth_keys, N_OF(growth_keys),
     "Gas-hydrate growth: the disks of one material expand every step and split into three (docs/model.md §13)"},
    {"decay", 0, "decay", sizeof(struct decay_params), decay_keys, N_OF(decay_keys),
     "The disks of one material shrink at a bounded rate and are deleted below a minimum radius"},
};

const struct section_desc *params_section_desc(enum section_kind kind)
{
    return &sections[kind];
}

/* ------------------------------------------------------------------ errors */

void params_error(struct params *p, const char *file, int line, const char *section, const char *key,
                  const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    int n;
    if (p->n_errors >= PARAMS_MAX_SHOWN) {
        /* a binary or runaway input: the first ones say what is wrong */
        p->n_hidden++;
        return;
    }
    va_start(ap, fmt);
    n = vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (n < 0)
        snprintf(msg, sizeof msg, "(a problem whose message cannot be formatted)");
    {
        /* one problem, one line: control characters of a path, a name or a value are shown as \xNN */
        struct textbuf t = {0};
        const char *c;
        if (line > 0)
            textbuf_printf(&t, "%s:%d: ", file, line);
        else
            textbuf_printf(&t, "%s: ", file);
        if (section)
            textbuf_printf(&t, "[%s] ", section);
        if (key)
            textbuf_printf(&t, "%s: ", key);
        textbuf_printf(&t, "%s", msg);
        for (c = t.s ? t.s : ""; *c; c++) {
            unsigned char u = (unsigned char)*c;
            if (u < 0x20 || u == 0x7f)
                textbuf_printf(&p->errors, "\\x%02x", u);
            else
                textbuf_printf(&p->errors, "%c", *c);
        }
        textbuf_printf(&p->errors, "\n");
        textbuf_free(&t);
    }
    p->n_errors++;
}

void params_key_error(struct params *p, const struct param_section *s, const char *key, const char *fmt, ...)
{
    const struct param_origin *o = params_origin(s, key);
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    if (vsnprintf(msg, sizeof msg, fmt, ap) < 0)
        snprintf(msg, sizeof msg, "(a problem whose message cannot be formatted)");
    va_end(ap);
    params_error(p, o->line ? o->file : p->path, o->line ? o->line : s->line, s->name, key, "%s", msg);
}

void params_hidden(struct params *p, const char *file, size_t n, const char *what)
{
    textbuf_printf(&p->errors, "%s: ... and %zu more %s not shown\n", file, n, what);
    p->n_hidden += n;
}

const char *params_quote(char *out, size_t size, const char *s)
{
    size_t n = 0;
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        size_t need = c < 0x20 || c == 0x7f ? 4 : 1;
        if (n + need + 4 > size) {
            /* cut before a UTF-8 continuation byte's sequence ends, then mark the cut */
            while (n > 0 && ((unsigned char)out[n - 1] & 0xC0) == 0x80)
                n--;
            if (n > 0 && ((unsigned char)out[n - 1] & 0xC0) == 0xC0)
                n--;
            memcpy(out + n, "...", 3);
            n += 3;
            break;
        }
        if (need == 4)
            n += (size_t)sprintf(out + n, "\\x%02x", c);
        else
            out[n++] = (char)c;
    }
    out[n] = '\0';
    return out;
}

/* Length of the UTF-8 sequence at s (1 to 4), 0 if it is not one. */
static size_t utf8_length(const unsigned char *s)
{
    size_t n, k;
    if (s[0] < 0x80)
        return 1;
    if (s[0] >= 0xC2 && s[0] <= 0xDF)
        n = 2;
    else if (s[0] >= 0xE0 && s[0] <= 0xEF)
        n = 3;
    else if (s[0] >= 0xF0 && s[0] <= 0xF4)
        n = 4;
    else
        return 0;
    for (k = 1; k < n; k++)
        if ((s[k] & 0xC0) != 0x80)
            return 0;
    /* no overlong forms, surrogates or code points past U+10FFFF */
    if ((s[0] == 0xE0 && s[1] < 0xA0) || (s[0] == 0xED && s[1] > 0x9F) || (s[0] == 0xF0 && s[1] < 0x90) ||
        (s[0] == 0xF4 && s[1] > 0x8F))
        return 0;
    return n;
}

/* The resolved configuration (config.ini) is read back by this reader and
 * by Python's configparser with inline comments (';' and '#'): both strip
 * the spaces around a value and cut it at a ';' or '#' after a space, and
 * neither has an escape. A value they would change is refused instead. */
const char *params_text_problem(const char *s, char *buf, size_t size)
{
    const unsigned char *u = (const unsigned char *)s;
    size_t len = strlen(s), i;
    if (len > PARAMS_MAX_TEXT) {
        snprintf(buf, size, "is %zu characters long; a text value has at most %d", len, PARAMS_MAX_TEXT);
        return buf;
    }
    for (i = 0; i < len; i++) {
        if (u[i] < 0x20 || u[i] == 0x7f) {
            if (u[i] == '\n' || u[i] == '\r')
                snprintf(buf, size, "holds a %s (character %zu): config.ini keeps a value on one line",
                         u[i] == '\n' ? "newline" : "carriage return", i + 1);
            else if (u[i] == '\t')
                snprintf(buf, size, "holds a tab (character %zu): a text value has no control characters", i + 1);
            else
                snprintf(buf, size, "holds the control character 0x%02x (character %zu)", u[i], i + 1);
            return buf;
        }
        if (u[i] >= 0x80) {
            size_t n = utf8_length(u + i);
            if (n == 0) {
                snprintf(buf, size, "holds the byte 0x%02x (character %zu), which is not UTF-8 text", u[i], i + 1);
                return buf;
            }
            i += n - 1;
        }
    }
    if (len > 0 && (s[0] == ' ' || s[len - 1] == ' ')) {
        snprintf(buf, size, "%s with a space, which config.ini would drop", s[0] == ' ' ? "begins" : "ends");
        return buf;
    }
    if (s[0] == ';' || s[0] == '#') {
        snprintf(buf, size, "begins with '%c', which config.ini would read as a comment", s[0]);
        return buf;
    }
    for (i = 1; i < len; i++)
        if ((s[i] == ';' || s[i] == '#') && s[i - 1] == ' ') {
            snprintf(buf, size, "holds ' %c' (character %zu), which config.ini would read as the start of a comment",
                     s[i], i);
            return buf;
        }
    return NULL;
}

/* ------------------------------------------------------------- sections */

static const struct param_key *find_key(const struct section_desc *d, const char *key, size_t *index)
{
    size_t k;
    for (k = 0; k < d->n_keys; k++)
        if (strcmp(d->keys[k].key, key) == 0) {
            if (index)
                *index = k;
            return &d->keys[k];
        }
    return NULL;
}

static int valid_name(const char *s)
{
    if (!*s)
        return 0;
    for (; *s; s++)
        if (!isalnum((unsigned char)*s) && *s != '_' && *s != '-')
            return 0;
    return 1;
}

static struct param_section *find_section(const struct params *p, const char *name)
{
    size_t i;
    for (i = 0; i < p->n_sections; i++)
        if (strcmp(p->sections[i].name, name) == 0)
            return &p->sections[i];
    return NULL;
}

/* The [kind.NAME] section of that NAME, NULL if none. */
static const struct param_section *params_find(const struct params *p, enum section_kind kind, const char *name)
{
    size_t i;
    for (i = 0; i < params_count(p, kind); i++)
        if (strcmp(params_nth(p, kind, i)->sub[0], name) == 0)
            return params_nth(p, kind, i);
    return NULL;
}

/* Split "pair.a.b" into its kind and NAME parts; -1 if no kind matches. */
static int classify_section(const char *name, char sub[2][256])
{
    char buf[512];
    char *part[4];
    int n = 0, k;
    char *s;
    if (strlen(name) >= sizeof buf)
        return -1;
    strcpy(buf, name);
    s = buf;
    part[n++] = s;
    while ((s = strchr(s, '.')) != NULL) {
        *s++ = '\0';
        if (n == 4)
            return -1;
        part[n++] = s;
    }
    for (k = 0; k < SECTION_N; k++) {
        int j;
        if (strcmp(sections[k].prefix, part[0]) != 0 || sections[k].n_names != n - 1)
            continue;
        for (j = 1; j < n; j++) {
            if (!valid_name(part[j]) || strlen(part[j]) >= 256)
                return -1;
            strcpy(sub[j - 1], part[j]);
        }
        return k;
    }
    return -1;
}

static int set_value(struct params *p, struct param_section *s, const struct param_key *k, const char *value,
                     const char *file, int line);

static void section_free(struct param_section *s)
{
    size_t k;
    if (s->data)
        for (k = 0; k < sections[s->kind].n_keys; k++)
            if (sections[s->kind].keys[k].type == PARAM_STRING)
                free(*(char **)((char *)s->data + sections[s->kind].keys[k].offset));
    if (s->resolved)
        for (k = 0; k < sections[s->kind].n_keys; k++)
            free(s->resolved[k]);
    free(s->resolved);
    free(s->data);
    free(s->origin);
    free(s->name);
    free(s->sub[0]);
    free(s->sub[1]);
}

/* Add a section with its defaults; NULL on memory failure. */
static struct param_section *add_section(struct params *p, enum section_kind kind, const char *name,
                                         char sub[2][256], const char *file, int line)
{
    const struct section_desc *d = &sections[kind];
    struct param_section *arr, *s;
    size_t k;
    int i;
    arr = util_realloc(p->sections, p->n_sections + 1, sizeof *arr);
    if (!arr)
        return NULL;
    p->sections = arr;
    s = &arr[p->n_sections];
    memset(s, 0, sizeof *s);
    s->kind = kind;
    s->file = file;
    s->line = line;
    s->name = util_strdup(name);
    s->data = util_calloc(1, d->size);
    s->origin = util_calloc(d->n_keys, sizeof *s->origin);
    for (i = 0; i < d->n_names; i++)
        s->sub[i] = util_strdup(sub[i]);
    if (!s->name || !s->data || !s->origin || (d->n_names > 0 && !s->sub[0]) || (d->n_names > 1 && !s->sub[1])) {
        section_free(s);
        return NULL;
    }
    p->n_sections++;
    for (k = 0; k < d->n_keys; k++) {
        s->origin[k].file = file;
        if (d->keys[k].def && set_value(p, s, &d->keys[k], d->keys[k].def, "(default)", 0) != DEM2D_OK)
            return NULL;
    }
    return s;
}

size_t params_count(const struct params *p, enum section_kind kind)
{
    size_t i, n = 0;
    for (i = 0; i < p->n_sections; i++)
        n += p->sections[i].kind == kind;
    return n;
}

struct param_section *params_nth(const struct params *p, enum section_kind kind, size_t n)
{
    size_t i;
    for (i = 0; i < p->n_sections; i++)
        if (p->sections[i].kind == kind && n-- == 0)
            return &p->sections[i];
    return NULL;
}

const struct run_params *params_run(const struct params *p)
{
    return params_nth(p, SECTION_RUN, 0)->data;
}

const struct domain_params *params_domain(const struct params *p)
{
    return params_nth(p, SECTION_DOMAIN, 0)->data;
}

const struct output_params *params_output(const struct params *p)
{
    return params_nth(p, SECTION_OUTPUT, 0)->data;
}

const struct param_origin *params_origin(const struct param_section *s, const char *key)
{
    size_t k;
    if (!find_key(&sections[s->kind], key, &k))
        return NULL;
    return &s->origin[k];
}

int params_is_set(const struct param_section *s, const char *key)
{
    const struct param_origin *o = params_origin(s, key);
    return o && o->set;
}

/* --------------------------------------------------------------- values */

static void allowed_text(const struct param_key *k, char *out, size_t size)
{
    char lo[64], hi[64];
    switch (k->type) {
    case PARAM_BOOL:
        snprintf(out, size, "true, false");
        return;
    case PARAM_CHOICE:
    case PARAM_SET: {
        size_t i, n = 0;
        if (k->type == PARAM_SET)
            n = (size_t)snprintf(out, size, "a comma-separated list of ");
        for (i = 0; k->choices[i] && n + 3 < size; i++)
            if (k->choices[i] == '|') {
                out[n++] = ',';
                out[n++] = ' ';
            } else
                out[n++] = k->choices[i];
        out[n] = '\0';
        return;
    }
    case PARAM_STRING:
        snprintf(out, size, "a non-empty text");
        return;
    default:
        break;
    }
    util_format_double(lo, sizeof lo, k->min);
    util_format_double(hi, sizeof hi, k->max);
    /* the bound of every open-ended key, BIG, is said: 1e301 is refused, and the message says why */
    if (k->max >= BIG && k->min <= -BIG)
        snprintf(out, size, "a number of magnitude <= %s", hi);
    else if (k->max >= BIG)
        snprintf(out, size, "%s %s %s and <= %s", k->type == PARAM_INT ? "an integer" : "a number",
                 k->flags & PARAM_MIN_OPEN ? ">" : ">=", lo, hi);
    else if (k->min <= -BIG)
        snprintf(out, size, "%s >= -%s and <= %s", k->type == PARAM_INT ? "an integer" : "a number", hi, hi);
    else
        snprintf(out, size, "%s %s %s and <= %s", k->type == PARAM_INT ? "an integer" : "a number",
                 k->flags & PARAM_MIN_OPEN ? ">" : ">=", lo, hi);
    if (k->unit && *k->unit && strcmp(k->unit, "1") != 0) {
        size_t n = strlen(out);
        snprintf(out + n, size - n, ", in %s", k->unit);
    }
    if (k->flags & PARAM_AUTO) {
        size_t n = strlen(out);
        snprintf(out + n, size - n, ", or auto");
    }
}

static int parse_choice(const char *choices, const char *v)
{
    int idx = 0;
    size_t lv = strlen(v);
    const char *c = choices;
    while (*c) {
        const char *e = strchr(c, '|');
        size_t len = e ? (size_t)(e - c) : strlen(c);
        if (len == lv && strncmp(c, v, len) == 0)
            return idx;
        idx++;
        if (!e)
            break;
        c = e + 1;
    }
    return -1;
}

static int choice_name(const char *choices, int idx, char *out, size_t size)
{
    const char *c = choices;
    while (idx-- > 0) {
        c = strchr(c, '|');
        if (!c)
            return -1;
        c++;
    }
    {
        const char *e = strchr(c, '|');
        size_t len = e ? (size_t)(e - c) : strlen(c);
        if (len >= size)
            len = size - 1;
        memcpy(out, c, len);
        out[len] = '\0';
    }
    return 0;
}

/* A comma-separated list of choices as bits 1 << index; 0, or -1 with
 * what is wrong in why. */
static int parse_set(const char *choices, const char *v, int *bits, char *why, size_t size)
{
    *bits = 0;
    for (;;) {
        const char *e = strchr(v, ','), *end = e ? e : v + strlen(v);
        char word[64];
        size_t len;
        int c;
        while (v < end && (*v == ' ' || *v == '\t'))
            v++;
        while (end > v && (end[-1] == ' ' || end[-1] == '\t'))
            end--;
        len = (size_t)(end - v);
        if (len == 0) {
            snprintf(why, size, "has an empty item");
            return -1;
        }
        if (len >= sizeof word) {
            snprintf(why, size, "has an item of %zu characters, none is known", len);
            return -1;
        }
        memcpy(word, v, len);
        word[len] = '\0';
        if ((c = parse_choice(choices, word)) < 0) {
            snprintf(why, size, "names '%s', which is not a known choice", word);
            return -1;
        }
        if (*bits & (1 << c)) {
            snprintf(why, size, "names '%s' twice", word);
            return -1;
        }
        *bits |= 1 << c;
        if (!e)
            return 0;
        v = e + 1;
    }
}

static int parse_bool(const char *v)
{
    /* the two words the docs and the resolved configuration use, and no
     * others (yes, on, 1), so that every file reads one way */
    if (strcmp(v, "true") == 0)
        return 1;
    if (strcmp(v, "false") == 0)
        return 0;
    return -1;
}

/* Parse and store one value; problems are recorded, not returned, except
 * memory failure (DEM2D_ERUN). */
static int set_value(struct params *p, struct param_section *s, const struct param_key *k, const char *value,
                     const char *file, int line)
{
    void *field = (char *)s->data + k->offset;
    char allowed[256], bad[160];
    allowed_text(k, allowed, sizeof allowed);
    if (*value == '\0') {
        params_error(p, file, line, s->name, k->key, "empty value (allowed: %s)", allowed);
        return DEM2D_OK;
    }
    switch (k->type) {
    case PARAM_INT:
    case PARAM_REAL: {
        double x;
        char shown[96];
        enum util_number got;
        if ((k->flags & PARAM_AUTO) && strcmp(value, "auto") == 0) {
            *(double *)field = 0.0;
            break;
        }
        got = util_parse_double(value, &x);
        params_quote(shown, sizeof shown, value);
        if (got == UTIL_NUMBER_BAD) {
            params_error(p, file, line, s->name, k->key, "'%s' is not a number (allowed: %s)", shown, allowed);
            return DEM2D_OK;
        }
        if (got == UTIL_NUMBER_INFINITE) {
            params_error(p, file, line, s->name, k->key, "'%s' is not a finite number (allowed: %s)", shown,
                         allowed);
            return DEM2D_OK;
        }
        if (got == UTIL_NUMBER_SUBNORMAL) {
            /* no physical value of any key is that small in SI units; as a
             * subnormal it has lost precision, and products with it are 0 */
            params_error(p, file, line, s->name, k->key,
                         "'%s' is below the smallest normal double 2.2250738585072014e-308 (give 0 or a "
                         "larger value; allowed: %s)",
                         shown, allowed);
            return DEM2D_OK;
        }
        if (k->type == PARAM_INT && x != floor(x)) {
            params_error(p, file, line, s->name, k->key, "'%s' is not an integer (allowed: %s)", shown, allowed);
            return DEM2D_OK;
        }
        if (x < k->min || x > k->max || ((k->flags & PARAM_MIN_OPEN) && x == k->min)) {
            params_error(p, file, line, s->name, k->key, "%s is out of range (allowed: %s)", shown, allowed);
            return DEM2D_OK;
        }
        if (k->type == PARAM_INT)
            *(long long *)field = (long long)x;
        else
            *(double *)field = x;
        break;
    }
    case PARAM_BOOL: {
        int b = parse_bool(value);
        char shown[96];
        if (b < 0) {
            params_error(p, file, line, s->name, k->key, "'%s' is not a boolean (allowed: %s)",
                         params_quote(shown, sizeof shown, value), allowed);
            return DEM2D_OK;
        }
        *(int *)field = b;
        break;
    }
    case PARAM_CHOICE: {
        int c = parse_choice(k->choices, value);
        char shown[96];
        if (c < 0) {
            params_error(p, file, line, s->name, k->key, "'%s' is not a known choice (allowed: %s)",
                         params_quote(shown, sizeof shown, value), allowed);
            return DEM2D_OK;
        }
        *(int *)field = c;
        break;
    }
    case PARAM_SET: {
        int bits = 0;
        if (parse_set(k->choices, value, &bits, bad, sizeof bad) != 0) {
            char shown[96];
            params_error(p, file, line, s->name, k->key, "'%s' %s (allowed: %s)",
                         params_quote(shown, sizeof shown, value), bad, allowed);
            return DEM2D_OK;
        }
        *(int *)field = bits;
        break;
    }
    case PARAM_STRING: {
        char why[160], shown[96];
        char *copy;
        if (params_text_problem(value, why, sizeof why)) {
            params_error(p, file, line, s->name, k->key, "'%s' %s", params_quote(shown, sizeof shown, value), why);
            return DEM2D_OK;
        }
        if (!(copy = util_strdup(value)))
            return DEM2D_ERUN;
        free(*(char **)field);
        *(char **)field = copy;
        break;
    }
    }
    return DEM2D_OK;
}

/* ------------------------------------------------------------ the parser */

struct reader {
    struct params *p;
    FILE *f;
    const char *file;
    int line;
    int from_set;     /* 1 while applying --set */
    int unsetting;    /* 1 while applying an --unset */
    int header_line;  /* line of the last [section] header read */
    int failed;       /* memory failure */
    char **bad_sections;
    size_t n_bad;
    /* the file's lines, read here in bounded memory (inih takes lines of
     * fewer than 200 bytes, the longest it was built for) */
    char *buf;        /* the line being handed to inih, up to PARAMS_MAX_LINE bytes */
    size_t cap;
    long total;       /* bytes read so far */
    int stopped;      /* the file is not a configuration (binary, too large): read no further */
    int skip_section; /* the last header was bad: its keys are not reported one by one */
    const char *value;  /* the full value of the key line handed to inih (the handler takes it) */
    int whole;        /* 1: inih got that line whole (and found the same value) */
};

static int already_reported(struct reader *r, const char *section)
{
    size_t i;
    char **a;
    for (i = 0; i < r->n_bad; i++)
        if (strcmp(r->bad_sections[i], section) == 0)
            return 1;
    a = util_realloc(r->bad_sections, r->n_bad + 1, sizeof *a);
    if (!a || !(a[r->n_bad] = util_strdup(section))) {
        if (a)
            r->bad_sections = a;
        r->failed = 1;
        return 1;
    }
    r->bad_sections = a;
    r->n_bad++;
    return 0;
}

static void suggest_section(const char *name, char *out, size_t size)
{
    char prefix[256];
    size_t best = (size_t)-1, k, n = strcspn(name, ".");
    const char *best_s = NULL;
    out[0] = '\0';
    if (n >= sizeof prefix)
        return;
    memcpy(prefix, name, n);
    prefix[n] = '\0';
    for (k = 0; k < SECTION_N; k++) {
        size_t d = util_edit_distance(prefix, sections[k].prefix);
        if (d < best) {
            best = d;
            best_s = sections[k].pattern;
        }
    }
    if (best_s && best <= 2)
        snprintf(out, size, " (did you mean [%s]?)", best_s);
    else {
        size_t len = 0;
        len += (size_t)snprintf(out, size, " (allowed:");
        for (k = 0; k < SECTION_N && len < size; k++)
            len += (size_t)snprintf(out + len, size - len, " [%s]", sections[k].pattern);
        if (len < size)
            snprintf(out + len, size - len, ")");
    }
}

static void suggest_key(const struct section_desc *d, const char *key, char *out, size_t size)
{
    size_t best = (size_t)-1, k, len;
    const char *best_k = NULL;
    for (k = 0; k < d->n_keys; k++) {
        size_t dist = util_edit_distance(key, d->keys[k].key);
        if (dist < best) {
            best = dist;
            best_k = d->keys[k].key;
        }
    }
    if (best_k && best <= 2 + strlen(key) / 4) {
        snprintf(out, size, " (did you mean %s?)", best_k);
        return;
    }
    len = (size_t)snprintf(out, size, " (allowed:");
    for (k = 0; k < d->n_keys && len < size; k++)
        len += (size_t)snprintf(out + len, size - len, " %s", d->keys[k].key);
    if (len < size)
        snprintf(out + len, size - len, ")");
}

/* The nearest section of that kind the configuration has, as a hint. */
static void suggest_existing(const struct params *p, enum section_kind kind, const char *name, char *out,
                             size_t size)
{
    size_t i, best = (size_t)-1;
    const char *best_s = NULL;
    out[0] = '\0';
    for (i = 0; i < p->n_sections; i++) {
        size_t d;
        if (p->sections[i].kind != kind)
            continue;
        d = util_edit_distance(name, p->sections[i].name);
        if (d < best) {
            best = d;
            best_s = p->sections[i].name;
        }
    }
    if (best_s && best <= 2 + strlen(name) / 4)
        snprintf(out, size, " (did you mean [%s]?)", best_s);
}

static int handle(void *user, const char *section, const char *key, const char *value)
{
    struct reader *r = user;
    struct params *p = r->p;
    struct param_section *s;
    const struct param_key *k;
    size_t ki;
    char sub[2][256], hint[512], shown[2][96];
    int kind;

    if (r->failed)
        return 1;
    if (!r->from_set) {
        if (r->skip_section)
            return 1;
        /* the reader parsed the line too; for a line inih got whole both must agree */
        assert(r->value && (!r->whole || strcmp(value, r->value) == 0));
        value = r->value;
        if (section[0] == '\0') {
            params_error(p, r->file, r->line, NULL, params_quote(shown[0], sizeof shown[0], key),
                         "a key before the first [section] header");
            return 1;
        }
    }
    s = find_section(p, section);
    if (!s) {
        kind = classify_section(section, sub);
        if (kind < 0) {
            if (!already_reported(r, section)) {
                suggest_section(section, hint, sizeof hint);
                params_error(p, r->file, r->from_set ? r->line : r->header_line,
                             params_quote(shown[0], sizeof shown[0], section), NULL, "unknown section%s", hint);
            }
            return 1;
        }
        if (r->from_set && sections[kind].n_names > 0) {
            /* --set changes a key; a [kind.NAME] the file does not have is most likely a misspelt NAME */
            suggest_existing(p, (enum section_kind)kind, section, hint, sizeof hint);
            params_error(p, r->file, r->line, section, NULL,
                         "unknown section: %s has no [%s]%s (--set changes keys of the sections a file has)",
                         params_quote(shown[1], sizeof shown[1], p->path), section, hint);
            return 1;
        }
        s = add_section(p, (enum section_kind)kind, section, sub, r->file, r->from_set ? 0 : r->header_line);
        if (!s) {
            r->failed = 1;
            return 1;
        }
    } else if (s->line == 0 && !r->from_set) {
        s->line = r->header_line;
        s->file = r->file;
    }
    k = find_key(&sections[s->kind], key, &ki);
    if (!k) {
        suggest_key(&sections[s->kind], key, hint, sizeof hint);
        params_error(p, r->file, r->line, section, params_quote(shown[0], sizeof shown[0], key), "unknown key%s",
                     hint);
        return 1;
    }
    if (s->origin[ki].set && !r->from_set && s->origin[ki].file == r->file) {
        params_error(p, r->file, r->line, section, key, "duplicate key (first given on line %d)",
                     s->origin[ki].line);
        return 1;
    }
    if (set_value(p, s, k, value, r->file, r->line) != DEM2D_OK) {
        r->failed = 1;
        return 1;
    }
    s->origin[ki].set = 1;
    s->origin[ki].file = r->file;
    s->origin[ki].line = r->line;
    return 1;
}

/* The next physical line into r->buf (without its '\n'), in bounded memory:
 * 0 at the end of the file or where reading stopped. A NUL byte (a binary
 * file), a line longer than PARAMS_MAX_LINE or a file larger than
 * PARAMS_MAX_BYTES (a stream that never ends) stops the reading with an
 * error at that line. */
static int next_line(struct reader *r)
{
    size_t len = 0;
    int c, any = 0;
    if (r->stopped)
        return 0;
    if (!r->buf) {
        r->cap = PARAMS_MAX_LINE + 1;
        if (!(r->buf = util_calloc(r->cap, 1))) {
            r->failed = r->stopped = 1;
            return 0;
        }
    }
    while ((c = getc(r->f)) != EOF) {
        any = 1;
        if (++r->total > PARAMS_MAX_BYTES) {
            params_error(r->p, r->file, r->line + 1, NULL, NULL,
                         "the file is larger than %ld MiB, which no configuration is (reading stopped)",
                         PARAMS_MAX_BYTES >> 20);
            r->stopped = 1;
            return 0;
        }
        if (c == '\n')
            break;
        if (c == '\0') {
            params_error(r->p, r->file, r->line + 1, NULL, NULL,
                         "a NUL byte: this is not a text file (reading stopped)");
            r->stopped = 1;
            return 0;
        }
        if (len == PARAMS_MAX_LINE) {
            params_error(r->p, r->file, r->line + 1, NULL, NULL, "line longer than %d characters (reading stopped)",
                         PARAMS_MAX_LINE);
            r->stopped = 1;
            return 0;
        }
        r->buf[len++] = (char)c;
    }
    r->buf[len] = '\0';
    return any;
}

/* Where inih ends a name or a value: at one of chars, or at an inline
 * comment (';' after a space), as its ini_find_chars_or_comment does. */
static char *find_chars_or_comment(char *s, const char *chars)
{
    int was_space = 0;
    while (*s && (!chars || !strchr(chars, *s)) && !(was_space && *s == ';')) {
        was_space = isspace((unsigned char)*s);
        s++;
    }
    return s;
}

static char *rstrip(char *s, char *end)
{
    while (end > s && isspace((unsigned char)end[-1]))
        *--end = '\0';
    return s;
}

/* Hand inih one line at a time, count it, and check the line's shape so that
 * every syntax error is reported with its line, not only the first. The
 * lines are read here (next_line); a key line is also split here as inih
 * splits it, and the handler takes the value from here, so that a value
 * may be longer than the line inih holds. inih gets the line itself when
 * it fits, else "key=" (and still tracks the sections). */
/* A section header is a section even when no key follows it: an empty
 * [growth] or [material.NAME] is checked for its required keys like any
 * other, and an unknown one is reported (inih calls the handler only for
 * keys). */
static void note_header(struct reader *r, int len, const char *text)
{
    char name[64], sub[2][256], hint[512], shown[96];
    int kind;
    snprintf(name, sizeof name, "%.*s", len, text);
    if (r->failed || find_section(r->p, name))
        return;
    if ((kind = classify_section(name, sub)) < 0) {
        if (!already_reported(r, name)) {
            suggest_section(name, hint, sizeof hint);
            params_error(r->p, r->file, r->line, params_quote(shown, sizeof shown, name), NULL, "unknown section%s",
                         hint);
        }
        return;
    }
    if (!add_section(r->p, (enum section_kind)kind, name, sub, r->file, r->line))
        r->failed = 1;
}

static char *read_line(char *str, int num, void *stream)
{
    struct reader *r = stream;
    char *t, *end, *v, *u;
    size_t len;

    r->value = NULL;
    r->whole = 0;
    if (!next_line(r))
        return NULL;
    r->line++;
    len = strlen(r->buf);
    for (u = r->buf; *u; u++)
        if (((unsigned char)*u < 0x20 && *u != '\t' && !(*u == '\r' && u[1] == '\0')) || *u == 0x7f) {
            params_error(r->p, r->file, r->line, NULL, NULL,
                         "the control character 0x%02x (character %d): a configuration is text",
                         (unsigned char)*u, (int)(u - r->buf) + 1);
            str[0] = '\0';
            return str;
        }
    t = r->buf;
    if (r->line == 1 && (unsigned char)t[0] == 0xEF && (unsigned char)t[1] == 0xBB && (unsigned char)t[2] == 0xBF)
        t += 3;
    if (*t == ' ' || *t == '\t') {
        for (; *t == ' ' || *t == '\t'; t++)
            ;
        if (*t != '\0' && *t != '\r' && *t != ';' && *t != '#' && *t != '[') {
            /* inih would take an indented line as the continuation of the
             * previous value; dem2d has no multi-line values. */
            params_error(r->p, r->file, r->line, NULL, NULL, "indented line: values cannot continue on a new line");
            str[0] = '\0';
            return str;
        }
    }
    if (*t == '\0' || *t == '\r' || *t == ';' || *t == '#') {
        str[0] = '\0';
        return str;
    }
    if (*t == '[') {
        r->header_line = r->line;
        r->skip_section = 1;
        end = find_chars_or_comment(t + 1, "]");
        if (*end != ']')
            params_error(r->p, r->file, r->line, NULL, NULL, "section header without ']'");
        else if (end - (t + 1) > 49) /* inih keeps 49 characters of a section name */
            params_error(r->p, r->file, r->line, NULL, NULL, "a section name of %d characters (at most 49)",
                         (int)(end - (t + 1)));
        else {
            r->skip_section = 0;
            snprintf(str, (size_t)num, "[%.*s]\n", (int)(end - (t + 1)), t + 1);
            note_header(r, (int)(end - (t + 1)), t + 1);
            return str;
        }
        /* inih goes on in a section of this name, whose keys are not reported */
        snprintf(str, (size_t)num, "[!]\n");
        return str;
    }
    end = find_chars_or_comment(t, "=:");
    if (*end != '=') {
        params_error(r->p, r->file, r->line, NULL, NULL,
                     *end == ':' ? "expected 'key = value' (':' is not a separator)"
                                 : "expected 'key = value' or '[section]'");
        str[0] = '\0';
        return str;
    }
    v = end + 1;
    u = find_chars_or_comment(v, NULL);
    *u = '\0';
    while (isspace((unsigned char)*v))
        v++;
    rstrip(v, u);
    r->value = v;
    if (len + 2 <= (size_t)num) {
        /* the line as it was read (next_line cut the '\n'; the value's
         * comment and spaces were cut in place) */
        snprintf(str, (size_t)num, "%.*s=%s\n", (int)(end - r->buf), r->buf, v);
        r->whole = 1;
    } else {
        *end = '\0';
        rstrip(t, end);
        if (strlen(t) + 3 > (size_t)num) {
            char shown[96];
            params_error(r->p, r->file, r->line, NULL, NULL, "unknown key '%s' (no key is that long)",
                         params_quote(shown, sizeof shown, t));
            str[0] = '\0';
            r->value = NULL;
            return str;
        }
        snprintf(str, (size_t)num, "%s=\n", t);
    }
    return str;
}

/* "SECTION.KEY" of an override (its first n characters) into section and
 * key, the key being the part after the last '.'; 0 with an error when it
 * is not that shape. */
static int split_key(struct reader *r, const char *arg, size_t n, char section[512], char key[512])
{
    const char *dot;
    char shown[96];
    const char *form = r->unsetting ? "SECTION.KEY" : "SECTION.KEY=VALUE";
    while (n > 0 && arg[n - 1] == ' ')
        n--;
    if (n >= 512) {
        params_error(r->p, r->file, r->line, NULL, NULL, "'%s' is too long", params_quote(shown, sizeof shown, arg));
        return 0;
    }
    memcpy(section, arg, n);
    section[n] = '\0';
    dot = strrchr(section, '.');
    if (!dot || dot == section || dot[1] == '\0') {
        params_error(r->p, r->file, r->line, NULL, NULL, "'%s' is not %s", params_quote(shown, sizeof shown, arg),
                     form);
        return 0;
    }
    strcpy(key, dot + 1);
    section[dot - section] = '\0';
    return 1;
}

static void apply_set(struct reader *r, const char *arg)
{
    const char *eq = strchr(arg, '=');
    char section[512], key[512], shown[96];
    if (!eq) {
        params_error(r->p, r->file, r->line, NULL, NULL, "'%s' is not SECTION.KEY=VALUE",
                     params_quote(shown, sizeof shown, arg));
        return;
    }
    if (!split_key(r, arg, (size_t)(eq - arg), section, key))
        return;
    eq++;
    while (*eq == ' ')
        eq++;
    handle(r, section, key, eq);
}

/* --unset SECTION.KEY: the key back to its default, or not set where it has
 * none; the section must be one the file has (or a singleton), the key one
 * it takes and not a required one. */
static void apply_unset(struct reader *r, const char *arg)
{
    struct params *p = r->p;
    struct param_section *s;
    const struct param_key *k;
    char section[512], key[512], hint[512], shown[2][96];
    size_t ki;
    int kind;
    char sub[2][256];
    if (strchr(arg, '=')) {
        params_error(p, r->file, r->line, NULL, NULL, "'%s': --unset takes SECTION.KEY, without a value",
                     params_quote(shown[0], sizeof shown[0], arg));
        return;
    }
    if (!split_key(r, arg, strlen(arg), section, key))
        return;
    if (!(s = find_section(p, section))) {
        kind = classify_section(section, sub);
        if (kind < 0)
            suggest_section(section, hint, sizeof hint);
        else
            suggest_existing(p, (enum section_kind)kind, section, hint, sizeof hint);
        params_error(p, r->file, r->line, params_quote(shown[0], sizeof shown[0], section), NULL,
                     "unknown section: %s has no [%s]%s", params_quote(shown[1], sizeof shown[1], p->path),
                     section, hint);
        return;
    }
    if (!(k = find_key(&sections[s->kind], key, &ki))) {
        suggest_key(&sections[s->kind], key, hint, sizeof hint);
        params_error(p, r->file, r->line, section, params_quote(shown[0], sizeof shown[0], key), "unknown key%s",
                     hint);
        return;
    }
    if (k->flags & PARAM_REQUIRED) {
        params_error(p, r->file, r->line, section, key, "a required key cannot be unset (%s)", k->help);
        return;
    }
    if (k->type == PARAM_STRING) {
        free(*(char **)((char *)s->data + k->offset));
        *(char **)((char *)s->data + k->offset) = NULL;
    } else if (k->type == PARAM_REAL)
        *(double *)((char *)s->data + k->offset) = 0.0;
    else if (k->type == PARAM_INT)
        *(long long *)((char *)s->data + k->offset) = 0;
    else
        *(int *)((char *)s->data + k->offset) = 0;
    if (k->def && set_value(p, s, k, k->def, "(default)", 0) != DEM2D_OK) {
        r->failed = 1;
        return;
    }
    s->origin[ki].set = 0;
    s->origin[ki].file = r->file;
    s->origin[ki].line = r->line;
}

static void check_required(struct params *p)
{
    size_t i, k;
    for (i = 0; i < p->n_sections; i++) {
        struct param_section *s = &p->sections[i];
        const struct section_desc *d = &sections[s->kind];
        for (k = 0; k < d->n_keys; k++)
            if ((d->keys[k].flags & PARAM_REQUIRED) && !s->origin[k].set)
                params_error(p, p->path, s->line, s->name, d->keys[k].key, "required key is missing (%s)",
                             d->keys[k].help);
    }
}

/* which keys each generator takes */
static const char *const hex_keys[] = {"material", "xmin", "xmax", "ymin", "ymax", "radius", "spacing",
                                       "kinetic_energy", "motion", "vx", "vy", "group", NULL};
static const char *const random_keys[] = {"material", "xmin", "xmax", "ymin", "ymax", "radius_min",
                                          "radius_max", "count", "max_attempts", "kinetic_energy",
                                          "motion", "vx", "vy", "group", NULL};
static const char *const file_keys[] = {"file", NULL};
static const char *const expand_keys[] = {"material", "xmin", "xmax", "ymin", "ymax", "radius_min",
                                          "radius_max", "count", "area_fraction", "overlap_tolerance",
                                          "max_iterations", "max_seconds", "kinetic_energy", "motion", "vx", "vy",
                                          "group", NULL};
static const char *const shells_keys[] = {"material", "radius", "spacing", "shells", "probe_x", "probe_y",
                                          "probe_group", "motion", "group", NULL};
static const char *const hex_req[] = {"material", "radius", NULL};
static const char *const random_req[] = {"material", "radius_min", "radius_max", "count", NULL};
static const char *const file_req[] = {"file", NULL};
static const char *const expand_req[] = {"material", "radius_min", "radius_max", "area_fraction", NULL};
static const char *const shells_req[] = {"material", "radius", "shells", "probe_x", "probe_y", NULL};
static const char *const *const generator_keys[] = {hex_keys, random_keys, file_keys, expand_keys, shells_keys};
static const char *const *const generator_required[] = {hex_req, random_req, file_req, expand_req, shells_req};
static const char *const generator_names[] = {"hex", "random", "file", "expand", "shells"};

/* Does the block's generator take this key? ("generator" itself always.) */
static int block_uses(int generator, const char *key)
{
    const char *const *a;
    if (strcmp(key, "generator") == 0)
        return 1;
    for (a = generator_keys[generator]; *a; a++)
        if (strcmp(*a, key) == 0)
            return 1;
    return 0;
}

/* The motion a wall's or group's key belongs to when the section's motion
 * is another (the key is then an error when given, and left out of the
 * resolved configuration); NULL when the key is used. */
static const char *motion_needed(const struct param_section *s, const char *key)
{
    if (s->kind == SECTION_WALL) {
        int m = ((const struct wall_params *)s->data)->motion;
        if (!strcmp(key, "target_stress") || !strcmp(key, "gain") || !strcmp(key, "max_speed") ||
            !strcmp(key, "relaxation"))
            return m == WALL_SERVO ? NULL : "servo";
        if (!strcmp(key, "vx") || !strcmp(key, "vy"))
            return m == WALL_VELOCITY ? NULL : "velocity";
    } else if (s->kind == SECTION_THERMOSTAT) {
        if (!strcmp(key, "damping"))
            return ((const struct thermostat_params *)s->data)->method == THERMOSTAT_LANGEVIN ? NULL : "langevin";
    } else if (s->kind == SECTION_GROWTH) {
        int r = ((const struct growth_params *)s->data)->rule;
        if (!strcmp(key, "area_rate") || !strcmp(key, "crystallisation_pressure") || !strcmp(key, "face_window") ||
            !strcmp(key, "nucleus"))
            return r == GROWTH_CAPILLARY ? NULL : "capillary";
        if (!strcmp(key, "max_pressure"))
            return r == GROWTH_PAPER ? NULL : "paper";
    } else if (s->kind == SECTION_GROUP) {
        int m = ((const struct group_params *)s->data)->motion;
        if (!strcmp(key, "vx") || !strcmp(key, "vy") || !strcmp(key, "start_step") || !strcmp(key, "stop_step") ||
            !strcmp(key, "layers"))
            return m == GROUP_PRESCRIBED ? NULL : "prescribed";
    }
    return NULL;
}

/* Keys given that the section's motion does not use. */
static void check_motion_keys(struct params *p, struct param_section *s)
{
    const struct section_desc *d = &sections[s->kind];
    size_t k;
    for (k = 0; k < d->n_keys; k++) {
        const char *need = motion_needed(s, d->keys[k].key);
        if (need && params_is_set(s, d->keys[k].key)) {
            const struct param_origin *o = params_origin(s, d->keys[k].key);
            params_error(p, o->file, o->line, s->name, d->keys[k].key, "only used by %s = %s",
                         s->kind == SECTION_THERMOSTAT ? "method" : s->kind == SECTION_GROWTH ? "rule" : "motion", need);
        }
    }
}

/* [growth] and [decay]: their materials, steps, and that decay does not
 * shrink what growth still grows. */
static void validate_growth(struct params *p)
{
    struct param_section *gs = params_count(p, SECTION_GROWTH) ? params_nth(p, SECTION_GROWTH, 0) : NULL;
    struct param_section *ds = params_count(p, SECTION_DECAY) ? params_nth(p, SECTION_DECAY, 0) : NULL;
    const struct growth_params *g = gs ? gs->data : NULL;
    const struct decay_params *d = ds ? ds->data : NULL;
    const struct param_origin *o;
    if (g && params_is_set(gs, "material") && !params_find(p, SECTION_MATERIAL, g->material)) {
        o = params_origin(gs, "material");
        params_error(p, o->file, o->line, "growth", "material", "'%s' is not a [material.NAME]", g->material);
    }
    if (g) {
        check_motion_keys(p, gs);
        if (g->rule == GROWTH_CAPILLARY && !params_is_set(gs, "area_rate"))
            params_error(p, p->path, gs->line, "growth", "area_rate", "required by rule = capillary");
        if (g->rule == GROWTH_CAPILLARY && params_is_set(gs, "face_window") &&
            !params_is_set(gs, "crystallisation_pressure"))
            params_key_error(p, gs, "face_window", "only used with crystallisation_pressure");
    }
    if (g && params_is_set(gs, "stop_step") && g->stop_step <= g->start_step) {
        o = params_origin(gs, "stop_step");
        params_error(p, o->file, o->line, "growth", "stop_step", "must be larger than start_step");
    }
    if (d && params_is_set(ds, "material") && !params_find(p, SECTION_MATERIAL, d->material)) {
        o = params_origin(ds, "material");
        params_error(p, o->file, o->line, "decay", "material", "'%s' is not a [material.NAME]", d->material);
    }
    if (g && d && g->material && d->material && strcmp(g->material, d->material) == 0 &&
        (!params_is_set(gs, "stop_step") || d->start_step < g->stop_step)) {
        params_key_error(p, ds, "start_step",
                     "[growth] grows material '%s' %s: decay of the same material must start at or after it "
                     "stops (set [growth] stop_step)",
                     d->material, params_is_set(gs, "stop_step") ? "until its stop_step" : "with no stop_step");
    }
}

/* A pair's own kn and ks act only in a contact law (docs/model.md §4), and a
 * repulsive pair has a shear force only with friction. */
static void check_pair_stiffness(struct params *p, const struct param_section *s)
{
    static const char *const law_names[] = {"mie", "repulsive", "contact", "none"};
    const struct pair_params *pp = s->data;
    const struct param_section *ma = params_find(p, SECTION_MATERIAL, s->sub[0]);
    const struct param_section *mb = params_find(p, SECTION_MATERIAL, s->sub[1]);
    const struct material_params *a, *b;
    const struct param_origin *o;
    int kind;
    double friction;
    if (!ma || !mb)
        return; /* an unknown material, reported above */
    a = ma->data;
    b = mb->data;
    kind = params_is_set(s, "law")              ? pp->kind
           : a->attraction && b->attraction     ? PAIR_MIE
           : a->attraction || b->attraction     ? PAIR_REPULSIVE
                                                : PAIR_CONTACT;
    friction = params_is_set(s, "friction") ? pp->friction : a->friction < b->friction ? a->friction : b->friction;
    if (kind != PAIR_CONTACT && kind != PAIR_REPULSIVE) {
        static const char *const keys[] = {"kn", "ks"};
        int k;
        for (k = 0; k < 2; k++) {
            if (!params_is_set(s, keys[k]))
                continue;
            o = params_origin(s, keys[k]);
            params_error(p, o->file, o->line, s->name, keys[k],
                         "only used by law = contact or repulsive (this pair's law is %s%s)", law_names[kind],
                         params_is_set(s, "law") ? "" : ": both materials attract");
        }
    } else if (kind == PAIR_REPULSIVE && params_is_set(s, "ks") && !(friction > 0)) {
        o = params_origin(s, "ks");
        params_error(p, o->file, o->line, s->name, "ks",
                     "has no effect: a repulsive pair has a shear force only with friction, and this pair's is 0 "
                     "(set friction here, or in both materials)");
    }
    if (params_is_set(s, "adhesion") && (kind != PAIR_REPULSIVE || a->attraction == b->attraction)) {
        o = params_origin(s, "adhesion");
        params_error(p, o->file, o->line, s->name, "adhesion",
                     "only used by law = repulsive between an attracting material and one that does not (this "
                     "pair's law is %s%s)",
                     law_names[kind],
                     kind == PAIR_REPULSIVE ? (a->attraction ? ", and both materials attract" : ", and neither material attracts")
                     : params_is_set(s, "law") ? "" : " by the materials' attraction");
    } else if (params_is_set(s, "adhesion") && pp->adhesion > 0 && !params_is_set(s, "adhesion_range")) {
        o = params_origin(s, "adhesion");
        params_error(p, o->file, o->line, s->name, "adhesion_range",
                     "required with adhesion: the reach of the attraction beyond contact, as a fraction of the "
                     "contact distance (e.g. 0.05)");
    } else if (params_is_set(s, "adhesion_range") && !params_is_set(s, "adhesion")) {
        /* adhesion = 0 given with it is a control of the same pair (a sweep's end) */
        o = params_origin(s, "adhesion_range");
        params_error(p, o->file, o->line, s->name, "adhesion_range", "has no effect without adhesion");
    }
}

/* Cross-field rules, each reported with the line of the key it concerns. */
static void validate(struct params *p)
{
    struct param_section *dom = params_nth(p, SECTION_DOMAIN, 0);
    const struct domain_params *d = dom->data;
    size_t i, j, n_mat = params_count(p, SECTION_MATERIAL);
    const struct param_origin *o;

    {
        const struct param_section *out = params_nth(p, SECTION_OUTPUT, 0);
        if (!(((const struct output_params *)out->data)->format & OUTPUT_HDF5))
            params_key_error(p, out, "format",
                             "leaves out hdf5, which every run writes: its snapshots are what --resume, --from "
                             "and dem2d-analysis read (write format = hdf5, ...)");
    }
    if (params_is_set(dom, "xmin") && params_is_set(dom, "xmax") && !(d->xmax > d->xmin)) {
        o = params_origin(dom, "xmax");
        params_error(p, o->file, o->line, "domain", "xmax", "must be larger than xmin");
    }
    if (params_is_set(dom, "ymin") && params_is_set(dom, "ymax") && !(d->ymax > d->ymin)) {
        o = params_origin(dom, "ymax");
        params_error(p, o->file, o->line, "domain", "ymax", "must be larger than ymin");
    }
    if ((!d->periodic_x || !d->periodic_y) && !params_is_set(dom, "wall_stiffness"))
        params_error(p, p->path, dom->line, "domain", "wall_stiffness",
                     "required when an edge is a wall (periodic_x or periodic_y is false)");
    if (d->periodic_x && d->periodic_y && params_is_set(dom, "wall_stiffness")) {
        o = params_origin(dom, "wall_stiffness");
        params_error(p, o->file, o->line, "domain", "wall_stiffness", "has no effect: every edge is periodic");
    }
    if (n_mat == 0)
        params_error(p, p->path, 0, NULL, NULL, "no [material.NAME] section: at least one material is needed");

    for (i = 0; i < params_count(p, SECTION_PAIR); i++) {
        struct param_section *s = params_nth(p, SECTION_PAIR, i);
        for (j = 0; j < 2; j++) {
            char name[300];
            snprintf(name, sizeof name, "material.%s", s->sub[j]);
            if (!find_section(p, name))
                params_error(p, s->file, s->line, s->name, NULL, "unknown material '%s'", s->sub[j]);
        }
        for (j = 0; j < i; j++) {
            struct param_section *t = params_nth(p, SECTION_PAIR, j);
            if ((strcmp(t->sub[0], s->sub[0]) == 0 && strcmp(t->sub[1], s->sub[1]) == 0) ||
                (strcmp(t->sub[0], s->sub[1]) == 0 && strcmp(t->sub[1], s->sub[0]) == 0))
                params_error(p, s->file, s->line, s->name, NULL, "the same pair as [%s] on line %d", t->name,
                             t->line);
        }
        check_pair_stiffness(p, s);
    }

    {
        struct param_section *ps = params_nth(p, SECTION_PARTICLES, 0);
        if (!params_is_set(ps, "file") && !params_is_set(ps, "from") && params_count(p, SECTION_BLOCK) == 0)
            params_error(p, p->path, 0, NULL, NULL,
                         "no particles: give [particles] from or file, or a [particles.NAME] block");
    }

    for (i = 0; i < n_mat; i++) {
        struct param_section *s = params_nth(p, SECTION_MATERIAL, i);
        const struct material_params *m = s->data;
        if (m->attraction && !params_is_set(s, "gamma"))
            params_error(p, p->path, s->line, s->name, "gamma", "required when attraction = true");
        if (!m->attraction && !params_is_set(s, "kn"))
            params_error(p, p->path, s->line, s->name, "kn",
                         "required when attraction = false (a grain needs its contact stiffness)");
    }
    for (i = 0; i < params_count(p, SECTION_WALL); i++) {
        struct param_section *s = params_nth(p, SECTION_WALL, i);
        const struct wall_params *w = s->data;
        if (w->x1 == w->x2 && w->y1 == w->y2)
            params_error(p, p->path, s->line, s->name, NULL, "the two ends are the same point");
        if (w->motion == WALL_SERVO && !params_is_set(s, "target_stress"))
            params_error(p, p->path, s->line, s->name, "target_stress", "required by motion = servo");
        check_motion_keys(p, s);
    }
    for (i = 0; i < params_count(p, SECTION_THERMOSTAT); i++) {
        struct param_section *s = params_nth(p, SECTION_THERMOSTAT, i);
        const struct thermostat_params *t = s->data;
        check_motion_keys(p, s);
        if (t->method == THERMOSTAT_LANGEVIN && !params_is_set(s, "damping"))
            params_error(p, p->path, s->line, s->name, "damping", "required by method = langevin");
        if (params_is_set(s, "kinetic_energy") && params_is_set(s, "reduced_temperature"))
            params_key_error(p, s, "reduced_temperature", "give kinetic_energy or reduced_temperature, not both");
        else if (!params_is_set(s, "kinetic_energy") && !params_is_set(s, "reduced_temperature"))
            params_error(p, p->path, s->line, s->name, "kinetic_energy",
                         "required (or reduced_temperature): the target kinetic energy per disk");
        else if (params_is_set(s, "reduced_temperature") && !params_is_set(s, "material"))
            params_key_error(p, s, "reduced_temperature",
                             "needs material: its like pair's g sets the energy scale g sigma");
        if (params_is_set(s, "material") && params_is_set(s, "group"))
            params_error(p, p->path, s->line, s->name, "group", "give material or group, not both");
        else if (params_is_set(s, "material") && !params_find(p, SECTION_MATERIAL, t->material))
            params_error(p, params_origin(s, "material")->file, params_origin(s, "material")->line, s->name,
                         "material", "'%s' is not a [material.NAME]", t->material);
        else if (params_is_set(s, "group") && !params_find(p, SECTION_GROUP, t->group))
            params_error(p, params_origin(s, "group")->file, params_origin(s, "group")->line, s->name, "group",
                         "'%s' is not a [group.NAME]", t->group);
        else if (params_is_set(s, "group") &&
                 ((const struct group_params *)params_find(p, SECTION_GROUP, t->group)->data)->motion != GROUP_FREE)
            params_error(p, params_origin(s, "group")->file, params_origin(s, "group")->line, s->name, "group",
                         "[group.%s] does not move freely: a thermostat acts on free disks only", t->group);
        if (params_is_set(s, "stop_step") && t->stop_step <= t->start_step) {
            o = params_origin(s, "stop_step");
            params_error(p, o->file, o->line, s->name, "stop_step", "must be larger than start_step");
        }
    }
    validate_growth(p);
    for (i = 0; i < params_count(p, SECTION_GROUP); i++) {
        struct param_section *s = params_nth(p, SECTION_GROUP, i);
        const struct group_params *g = s->data;
        check_motion_keys(p, s);
        if (params_is_set(s, "stop_step") && g->stop_step <= g->start_step) {
            o = params_origin(s, "stop_step");
            params_error(p, o->file, o->line, s->name, "stop_step", "must be larger than start_step");
        }
    }

    for (i = 0; i < params_count(p, SECTION_BLOCK); i++) {
        struct param_section *s = params_nth(p, SECTION_BLOCK, i);
        struct block_params *b = s->data;
        const struct section_desc *sd = &sections[SECTION_BLOCK];
        size_t k;
        if (!params_is_set(s, "generator"))
            continue;
        for (k = 0; k < sd->n_keys; k++)
            if (s->origin[k].set && !block_uses(b->generator, sd->keys[k].key))
                params_error(p, s->origin[k].file, s->origin[k].line, s->name, sd->keys[k].key,
                             "not used by generator %s", generator_names[b->generator]);
        for (k = 0; generator_required[b->generator][k]; k++)
            if (!params_is_set(s, generator_required[b->generator][k]))
                params_error(p, p->path, s->line, s->name, generator_required[b->generator][k],
                             "required by generator %s", generator_names[b->generator]);
        if (params_is_set(s, "material")) {
            char name[300];
            snprintf(name, sizeof name, "material.%s", b->material);
            if (!find_section(p, name)) {
                o = params_origin(s, "material");
                params_error(p, o->file, o->line, s->name, "material", "unknown material '%s'", b->material);
            }
        }
        if (params_is_set(s, "group")) {
            char name[300];
            const struct param_section *gs;
            snprintf(name, sizeof name, "group.%s", b->group);
            if (!(gs = find_section(p, name))) {
                o = params_origin(s, "group");
                params_error(p, o->file, o->line, s->name, "group", "unknown group '%s' (no [group.%s] section)",
                             b->group, b->group);
            } else if (params_is_set(s, "motion") &&
                       b->motion != ((const struct group_params *)gs->data)->motion) {
                /* enum motion_kind and enum group_motion agree on free, fixed, prescribed */
                static const char *const names[] = {"free", "fixed", "prescribed"};
                o = params_origin(s, "motion");
                params_error(p, o->file, o->line, s->name, "motion", "%s contradicts [%s] motion = %s",
                             names[b->motion], gs->name, names[((const struct group_params *)gs->data)->motion]);
            }
        }
        if ((b->generator == GENERATOR_RANDOM || b->generator == GENERATOR_EXPAND) && params_is_set(s, "radius_min") &&
            params_is_set(s, "radius_max") &&
            b->radius_max < b->radius_min) {
            o = params_origin(s, "radius_max");
            params_error(p, o->file, o->line, s->name, "radius_max", "smaller than radius_min");
        }
        if (b->generator != GENERATOR_FILE) {
            /* the region defaults to the domain and must lie inside it */
            static const char *const edge[4] = {"xmin", "xmax", "ymin", "ymax"};
            double *v[4];
            const double dv[4] = {d->xmin, d->xmax, d->ymin, d->ymax};
            v[0] = &b->xmin;
            v[1] = &b->xmax;
            v[2] = &b->ymin;
            v[3] = &b->ymax;
            for (k = 0; k < 4; k++) {
                if (!params_is_set(s, edge[k]))
                    *v[k] = dv[k];
                else if ((k % 2 == 0 && *v[k] < dv[k]) || (k % 2 == 1 && *v[k] > dv[k])) {
                    o = params_origin(s, edge[k]);
                    params_error(p, o->file, o->line, s->name, edge[k], "region reaches outside the domain");
                }
            }
            if (!(b->xmax > b->xmin) || !(b->ymax > b->ymin))
                params_error(p, p->path, s->line, s->name, NULL, "empty region (need xmin < xmax, ymin < ymax)");
        }
        if ((b->generator == GENERATOR_HEX || b->generator == GENERATOR_SHELLS) && params_is_set(s, "radius") &&
            !params_is_set(s, "spacing"))
            b->spacing = 2 * b->radius;
        if (b->generator == GENERATOR_SHELLS && params_is_set(s, "probe_group") &&
            !params_find(p, SECTION_GROUP, b->probe_group)) {
            o = params_origin(s, "probe_group");
            params_error(p, o->file, o->line, s->name, "probe_group", "unknown group '%s' (no [group.%s] section)",
                         b->probe_group, b->probe_group);
        }
    }
}

/* The absolute form of a path key's value v: the realpath of the file it
 * names (relative to the config file's folder) when there is one, else that
 * path made absolute from the working directory as it stands. The same
 * value resolves the same way again, which --resume relies on (its
 * configuration is compared with the checkpoint's as text). NULL on memory
 * failure. */
static char *absolute_path(const char *base_dir, const char *v)
{
    struct textbuf t = {0};
    char *real, *cwd = NULL;
    size_t size = 256;
    textbuf_printf(&t, "%s%s", v[0] == '/' ? "" : base_dir, v);
    if (t.failed)
        return NULL;
    if ((real = realpath(t.s, NULL)) != NULL) {
        char *copy = util_strdup(real);
        free(real);
        textbuf_free(&t);
        return copy;
    }
    if (t.s[0] == '/')
        return t.s;
    for (;;) {
        char *q = util_realloc(cwd, size, 1);
        if (!q) {
            free(cwd);
            textbuf_free(&t);
            return NULL;
        }
        cwd = q;
        if (getcwd(cwd, size))
            break;
        if (errno != ERANGE) {
            /* no working directory to name: the path stays as it is */
            free(cwd);
            return t.s;
        }
        size *= 2;
    }
    {
        struct textbuf a = {0};
        textbuf_printf(&a, "%s%s%s", cwd, cwd[strlen(cwd) - 1] == '/' ? "" : "/", t.s);
        free(cwd);
        textbuf_free(&t);
        return a.failed ? NULL : a.s;
    }
}

/* Each path key given gets its absolute form, which the resolved
 * configuration writes; one it could not read back is an error. */
static int resolve_paths(struct params *p)
{
    size_t i, k;
    for (i = 0; i < p->n_sections; i++) {
        struct param_section *s = &p->sections[i];
        const struct section_desc *d = &sections[s->kind];
        for (k = 0; k < d->n_keys; k++) {
            const char *v;
            char why[160], shown[96];
            if (!(d->keys[k].flags & PARAM_PATH) || !s->origin[k].set ||
                !(v = *(char *const *)((const char *)s->data + d->keys[k].offset)))
                continue;
            if (!s->resolved && !(s->resolved = util_calloc(d->n_keys, sizeof *s->resolved)))
                return DEM2D_ERUN;
            free(s->resolved[k]);
            if (!(s->resolved[k] = absolute_path(p->base_dir, v)))
                return DEM2D_ERUN;
            if (params_text_problem(s->resolved[k], why, sizeof why))
                params_error(p, s->origin[k].file, s->origin[k].line, s->name, d->keys[k].key,
                             "its absolute path '%s' %s; rename or move it",
                             params_quote(shown, sizeof shown, s->resolved[k]), why);
        }
    }
    return DEM2D_OK;
}

/* An absolute path as the system would resolve it, where its end does not
 * exist yet (an output directory a run will make): the realpath of the
 * longest part that exists, then the rest with its "." and ".." taken as
 * make_dirs will meet them (the rest holds no link). A new string, or
 * path itself where no part resolves or memory runs out. */
static char *clean_path(char *path)
{
    size_t n = strlen(path), cut = n;
    char *real = NULL;
    while (cut > 1) {
        char keep = path[cut];
        path[cut] = '\0';
        real = realpath(path, NULL);
        path[cut] = keep;
        if (real)
            break;
        while (cut > 1 && path[--cut] != '/')
            ;
    }
    if (!real)
        return path;
    {
        struct textbuf t = {0};
        const char *rest = path + cut;
        textbuf_printf(&t, "%s", strcmp(real, "/") == 0 ? "" : real);
        free(real);
        while (*rest) {
            const char *end;
            size_t len;
            while (*rest == '/')
                rest++;
            end = strchr(rest, '/');
            len = end ? (size_t)(end - rest) : strlen(rest);
            if (len == 0)
                break;
            if (len == 2 && rest[0] == '.' && rest[1] == '.') {
                char *slash = t.s ? strrchr(t.s, '/') : NULL;
                if (slash) {
                    *slash = '\0';
                    t.len = (size_t)(slash - t.s);
                }
            } else if (!(len == 1 && rest[0] == '.'))
                textbuf_printf(&t, "/%.*s", (int)len, rest);
            rest += len;
        }
        if (!t.failed && (!t.s || !t.len))
            textbuf_printf(&t, "/");
        if (t.failed || !t.s) {
            textbuf_free(&t);
            return path;
        }
        free(path);
        return t.s;
    }
}

int params_write_paths(const struct params *p, const char *prefix, struct textbuf *out)
{
    size_t i, k;
    char *dir;
    if (!(dir = absolute_path("", p->path)))
        return DEM2D_ERUN;
    textbuf_printf(out, "%sconfiguration = %s\n", prefix, dir);
    free(dir);
    for (i = 0; i < p->n_sections; i++) {
        const struct param_section *s = &p->sections[i];
        const struct section_desc *d = &sections[s->kind];
        for (k = 0; k < d->n_keys; k++)
            if ((d->keys[k].flags & PARAM_PATH) && s->resolved && s->resolved[k])
                textbuf_printf(out, "%sinput [%s] %s = %s\n", prefix, s->name, d->keys[k].key, s->resolved[k]);
    }
    /* the output directory is relative to the working directory, not to the file */
    if (!(dir = absolute_path("", params_output(p)->dir)))
        return DEM2D_ERUN;
    dir = clean_path(dir);
    textbuf_printf(out, "%soutput = %s\n", prefix, dir);
    free(dir);
    return out->failed ? DEM2D_ERUN : DEM2D_OK;
}

void params_free(struct params *p)
{
    size_t i;
    for (i = 0; i < p->n_sections; i++)
        section_free(&p->sections[i]);
    free(p->sections);
    free(p->path);
    free(p->base_dir);
    textbuf_free(&p->errors);
    memset(p, 0, sizeof *p);
}

int params_load(struct params *p, const char *path, const struct param_override *overrides, size_t n_overrides)
{
    struct reader r;
    struct stat st;
    char sub[2][256];
    static const enum section_kind singletons[] = {SECTION_RUN, SECTION_DOMAIN, SECTION_OUTPUT,
                                                   SECTION_PARTICLES};
    size_t i;
    int rc;
    const char *slash;

    memset(p, 0, sizeof *p);
    memset(&r, 0, sizeof r);
    p->path = util_strdup(path);
    slash = strrchr(path, '/');
    p->base_dir = slash ? util_calloc((size_t)(slash - path) + 2, 1) : util_strdup("");
    if (!p->path || !p->base_dir)
        return DEM2D_ERUN;
    if (slash)
        memcpy(p->base_dir, path, (size_t)(slash - path) + 1);
    for (i = 0; i < N_OF(singletons); i++)
        if (!add_section(p, singletons[i], sections[singletons[i]].prefix, sub, p->path, 0))
            return DEM2D_ERUN;

    r.p = p;
    r.file = p->path;
    r.f = fopen(path, "r");
    if (!r.f) {
        params_error(p, path, 0, NULL, NULL, "cannot open: %s", strerror(errno));
        return DEM2D_EINPUT;
    }
    /* any file that reads as text will do (a pipe: dem2d <(generate)), but
     * a directory is not one */
    if (fstat(fileno(r.f), &st) == 0 && S_ISDIR(st.st_mode)) {
        params_error(p, path, 0, NULL, NULL, "is a directory, not a configuration file");
        fclose(r.f);
        return DEM2D_EINPUT;
    }
    errno = 0;
    rc = ini_parse_stream(read_line, &r, handle, &r);
    if (ferror(r.f)) {
        params_error(p, path, 0, NULL, NULL, "read error: %s", strerror(errno));
        r.stopped = 1;
    }
    fclose(r.f);
    free(r.buf);
    if (rc > 0 && p->n_errors == 0)
        params_error(p, path, rc, NULL, NULL, "syntax error");
    r.from_set = 1;
    {
        int n_set = 0, n_unset = 0; /* the "line" of an override: its place among those of its option */
        for (i = 0; i < n_overrides && !r.failed; i++) {
            r.unsetting = overrides[i].unset;
            r.file = r.unsetting ? "--unset" : "--set";
            r.line = r.unsetting ? ++n_unset : ++n_set;
            if (r.unsetting)
                apply_unset(&r, overrides[i].text);
            else
                apply_set(&r, overrides[i].text);
        }
    }
    for (i = 0; i < r.n_bad; i++)
        free(r.bad_sections[i]);
    free(r.bad_sections);
    if (r.failed || p->errors.failed)
        return DEM2D_ERUN;
    if (r.stopped)
        return DEM2D_EINPUT; /* not a configuration: what it lacks says nothing */
    check_required(p);
    /* cross-field rules only on values that parsed, to avoid follow-on errors */
    if (p->n_errors == 0)
        validate(p);
    if (p->n_errors == 0 && resolve_paths(p) != DEM2D_OK)
        return DEM2D_ERUN;
    if (p->errors.failed)
        return DEM2D_ERUN;
    return p->n_errors ? DEM2D_EINPUT : DEM2D_OK;
}

int params_set_output_dir(struct params *p, const char *dir)
{
    struct param_section *s = params_nth(p, SECTION_OUTPUT, 0);
    struct output_params *o = s->data;
    char why[160], shown[96];
    char *copy;
    size_t k;
    if (dir[0] == '\0') {
        params_error(p, "-o", 0, NULL, NULL, "an empty output directory (give a path, e.g. -o results)");
        return DEM2D_EINPUT;
    }
    if (params_text_problem(dir, why, sizeof why)) {
        params_error(p, "-o", 0, NULL, NULL, "the output directory '%s' %s", params_quote(shown, sizeof shown, dir),
                     why);
        return DEM2D_EINPUT;
    }
    if (!(copy = util_strdup(dir)))
        return DEM2D_ERUN;
    free(o->dir);
    o->dir = copy;
    find_key(&sections[SECTION_OUTPUT], "dir", &k);
    s->origin[k].set = 1;
    s->origin[k].file = "-o";
    s->origin[k].line = 0;
    return DEM2D_OK;
}

/* ----------------------------------------------------------------- echo */

static void format_value(const struct param_section *s, const struct param_key *k, char *out, size_t size)
{
    const void *field = (const char *)s->data + k->offset;
    switch (k->type) {
    case PARAM_INT:
        snprintf(out, size, "%lld", *(const long long *)field);
        break;
    case PARAM_REAL:
        if ((k->flags & PARAM_AUTO) && *(const double *)field == 0.0)
            snprintf(out, size, "auto");
        else
            util_format_double(out, size, *(const double *)field);
        break;
    case PARAM_BOOL:
        snprintf(out, size, "%s", *(const int *)field ? "true" : "false");
        break;
    case PARAM_CHOICE:
        choice_name(k->choices, *(const int *)field, out, size);
        break;
    case PARAM_SET: {
        int bits = *(const int *)field, c;
        size_t n = 0;
        out[0] = '\0';
        for (c = 0; bits >> c && n + 1 < size; c++)
            if (bits & (1 << c)) {
                if (n)
                    n += (size_t)snprintf(out + n, size - n, ", ");
                if (n < size)
                    choice_name(k->choices, c, out + n, size - n);
                n += strlen(out + n);
            }
        break;
    }
    case PARAM_STRING: {
        const char *v = *(char *const *)field;
        snprintf(out, size, "%s", v ? v : "");
        break;
    }
    }
}

/* The help of a key as comment lines of at most about 100 characters
 * (the reader takes lines of up to 198). */
static void key_comment(struct textbuf *out, const struct param_key *k)
{
    char allowed[256];
    struct textbuf text = {0};
    const char *s;
    allowed_text(k, allowed, sizeof allowed);
    textbuf_printf(&text, "%s (allowed: %s)", k->help, allowed);
    if (!text.s) {
        out->failed = 1;
        return;
    }
    for (s = text.s; *s;) {
        size_t len = strlen(s), cut = len;
        if (len > 96) {
            for (cut = 96; cut > 0 && s[cut] != ' '; cut--)
                ;
            if (cut == 0)
                for (cut = 96; s[cut] && s[cut] != ' '; cut++)
                    ;
        }
        textbuf_printf(out, "; %.*s\n", (int)cut, s);
        s += cut;
        while (*s == ' ')
            s++;
    }
    textbuf_free(&text);
    /* readers of config.ini (the layout check) learn from it which keys a
     * resumed run's snapshots may differ in */
    if (k->flags & PARAM_RESUME_SAFE)
        textbuf_printf(out, "%s\n", PARAMS_RESUME_SAFE_NOTE);
}

static const int section_order[SECTION_N] = {SECTION_RUN,      SECTION_DOMAIN, SECTION_OUTPUT,
                                             SECTION_PARTICLES, SECTION_MATERIAL, SECTION_PAIR,
                                             SECTION_WALL,     SECTION_GROUP,  SECTION_THERMOSTAT,
                                             SECTION_GROWTH,   SECTION_DECAY,  SECTION_BLOCK};

int params_write_ini(const struct params *p, struct textbuf *out)
{
    int o;
    size_t i, k;
    textbuf_printf(out, "; dem2d resolved configuration: every key, defaults included\n");
    for (o = 0; o < SECTION_N; o++)
        for (i = 0; i < p->n_sections; i++) {
            const struct param_section *s = &p->sections[i];
            const struct section_desc *d = &sections[s->kind];
            if ((int)s->kind != section_order[o])
                continue;
            textbuf_printf(out, "\n[%s]\n", s->name);
            for (k = 0; k < d->n_keys; k++) {
                char v[256];
                const struct param_key *key = &d->keys[k];
                if ((s->kind == SECTION_BLOCK &&
                     !block_uses(((const struct block_params *)s->data)->generator, key->key)) ||
                    motion_needed(s, key->key) ||
                    /* the face's window without a face bound (validate_growth refuses it given) */
                    (s->kind == SECTION_GROWTH && !strcmp(key->key, "face_window") &&
                     !params_is_set(s, "crystallisation_pressure")))
                    continue;
                if (s->kind == SECTION_BLOCK && strcmp(key->key, "motion") == 0 && params_is_set(s, "group")) {
                    /* the group says how its disks move (a motion given must agree) */
                    textbuf_printf(out, "; motion: that of [group.%s]\n", ((const struct block_params *)s->data)->group);
                    continue;
                }
                /* after validation every number a generator takes has a value (the region, spacing) */
                if (!s->origin[k].set && !key->def && !(s->kind == SECTION_BLOCK && key->type == PARAM_REAL)) {
                    key_comment(out, key);
                    textbuf_printf(out, "; %s is not set\n", key->key);
                    continue;
                }
                key_comment(out, key);
                if (key->type == PARAM_STRING) {
                    /* text values in full (a path is up to PARAMS_MAX_TEXT long) */
                    const char *text = s->resolved && s->resolved[k] ? s->resolved[k]
                                                                     : *(char *const *)((const char *)s->data + key->offset);
                    textbuf_printf(out, "%s = %s\n", key->key, text ? text : "");
                    continue;
                }
                format_value(s, key, v, sizeof v);
                textbuf_printf(out, "%s = %s\n", key->key, v);
            }
        }
    return out->failed ? DEM2D_ERUN : DEM2D_OK;
}

void params_write_reference(FILE *f)
{
    int o;
    size_t k;
    struct textbuf b = {0};
    fprintf(f, "; dem2d reference configuration: every section and key with its default.\n"
               "; Generated by `dem2d --reference`; docs/config.md is the same as a table.\n"
               "; Keys marked 'required' have no default; NAME parts are yours to choose.\n");
    for (o = 0; o < SECTION_N; o++) {
        const struct section_desc *d = &sections[section_order[o]];
        fprintf(f, "\n; %s\n[%s]\n", d->help, d->pattern);
        for (k = 0; k < d->n_keys; k++) {
            const struct param_key *key = &d->keys[k];
            b.len = 0;
            key_comment(&b, key);
            fputs(b.s ? b.s : "", f);
            if (key->def)
                fprintf(f, "; %s = %s\n", key->key, key->def);
            else
                fprintf(f, "; %s = (%s)\n", key->key, key->flags & PARAM_REQUIRED ? "required" : "optional");
        }
    }
    textbuf_free(&b);
}

/* The name of each enum param_type in the docs. */
static const char *const type_names[] = {"integer", "number", "boolean", "text", "choice", "list"};

void params_write_markdown(FILE *f)
{
    int o;
    size_t k;
    fprintf(f, "# dem2d configuration keys\n\n"
               "Generated by `dem2d --doc-config` from the descriptor table in `src/io/params.c`;\n"
               "a test keeps this page, `configs/reference.ini` and the program in step.\n"
               "Every value is checked: unknown sections and keys, duplicates, wrong types,\n"
               "out-of-range values, NaN and infinities are errors naming the file and line.\n");
    for (o = 0; o < SECTION_N; o++) {
        const struct section_desc *d = &sections[section_order[o]];
        fprintf(f, "\n## `[%s]`\n\n%s.\n\n| key | type | unit | default | allowed | meaning |\n"
                   "|---|---|---|---|---|---|\n", d->pattern, d->help);
        for (k = 0; k < d->n_keys; k++) {
            const struct param_key *key = &d->keys[k];
            char allowed[256];
            allowed_text(key, allowed, sizeof allowed);
            fprintf(f, "| `%s` | %s | %s | %s | %s | %s |\n", key->key, type_names[key->type],
                    key->unit && *key->unit ? key->unit : "-",
                    key->def ? key->def : (key->flags & PARAM_REQUIRED ? "required" : "optional"), allowed,
                    key->help);
        }
    }
}

void params_write_man(FILE *f)
{
    int o;
    size_t k;
    for (o = 0; o < SECTION_N; o++) {
        const struct section_desc *d = &sections[section_order[o]];
        fprintf(f, ".SS [");
        util_roff(f, d->pattern);
        fprintf(f, "]\n");
        util_roff(f, d->help);
        fprintf(f, ".\n");
        for (k = 0; k < d->n_keys; k++) {
            const struct param_key *key = &d->keys[k];
            char allowed[256];
            allowed_text(key, allowed, sizeof allowed);
            fprintf(f, ".TP\n.B ");
            util_roff(f, key->key);
            fprintf(f, "\n");
            util_roff(f, key->help);
            fprintf(f, ".\n.br\n%s", type_names[key->type]);
            if (key->unit && *key->unit && strcmp(key->unit, "1") != 0) {
                fprintf(f, " [");
                util_roff(f, key->unit);
                fprintf(f, "]");
            }
            fprintf(f, "; %s", key->def ? "default " : "");
            util_roff(f, key->def ? key->def : (key->flags & PARAM_REQUIRED ? "required" : "optional"));
            fprintf(f, "; ");
            util_roff(f, allowed);
            fprintf(f, "\n");
        }
    }
}

/* ------------------------------------------------------------- resume */

struct ini_entry {
    char *section, *key, *value;
};

/* A copy of the n bytes at s; NULL on memory failure. */
static char *copy_n(const char *s, size_t n)
{
    char *d = util_calloc(n + 1, 1);
    if (d)
        memcpy(d, s, n);
    return d;
}

/* The (section, key, value) lines of a params_write_ini text, lines of any length. */
static int ini_entries(const char *text, struct ini_entry **out, size_t *n)
{
    const char *s = text, *section = "";
    size_t section_len = 0, cap = 0;
    *out = NULL;
    *n = 0;
    while (*s) {
        const char *e = strchr(s, '\n'), *eq;
        size_t len = e ? (size_t)(e - s) : strlen(s);
        if (s[0] == '[' && len > 2 && s[len - 1] == ']') {
            section = s + 1;
            section_len = len - 2;
        } else if (s[0] != ';' && s[0] != '#' && (eq = strstr(s, " = ")) && eq < s + len) {
            struct ini_entry *q;
            if (*n == cap) {
                q = util_realloc(*out, cap ? 2 * cap : 64, sizeof *q);
                if (!q)
                    return DEM2D_ERUN;
                *out = q;
                cap = cap ? 2 * cap : 64;
            }
            q = &(*out)[(*n)++];
            q->section = copy_n(section, section_len);
            q->key = copy_n(s, (size_t)(eq - s));
            q->value = copy_n(eq + 3, len - (size_t)(eq + 3 - s));
            if (!q->section || !q->key || !q->value)
                return DEM2D_ERUN;
        }
        s += len + (e ? 1 : 0);
    }
    return DEM2D_OK;
}

static void ini_free(struct ini_entry *e, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        free(e[i].section);
        free(e[i].key);
        free(e[i].value);
    }
    free(e);
}

static int resume_safe(const char *section, const char *key)
{
    char sub[2][256];
    int kind = classify_section(section, sub);
    const struct param_key *k = kind >= 0 ? find_key(&sections[kind], key, NULL) : NULL;
    return k && (k->flags & PARAM_RESUME_SAFE);
}

static const char *ini_find(const struct ini_entry *e, size_t n, const char *section, const char *key)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (strcmp(e[i].section, section) == 0 && strcmp(e[i].key, key) == 0)
            return e[i].value;
    return NULL;
}

int params_resume_diff(const char *old_ini, const char *new_ini, struct textbuf *safe, struct textbuf *unsafe)
{
    struct ini_entry *a = NULL, *b = NULL;
    size_t na = 0, nb = 0, i;
    int rc = DEM2D_ERUN;
    if (ini_entries(old_ini, &a, &na) != DEM2D_OK || ini_entries(new_ini, &b, &nb) != DEM2D_OK)
        goto done;
    for (i = 0; i < na; i++) {
        const char *v = ini_find(b, nb, a[i].section, a[i].key);
        if (v && strcmp(v, a[i].value) == 0)
            continue;
        textbuf_printf(resume_safe(a[i].section, a[i].key) ? safe : unsafe, "  %s.%s (%s -> %s)\n", a[i].section,
                       a[i].key, a[i].value, v ? v : "not set");
    }
    for (i = 0; i < nb; i++)
        if (!ini_find(a, na, b[i].section, b[i].key))
            textbuf_printf(resume_safe(b[i].section, b[i].key) ? safe : unsafe, "  %s.%s (not set -> %s)\n",
                           b[i].section, b[i].key, b[i].value);
    rc = safe->failed || unsafe->failed ? DEM2D_ERUN : DEM2D_OK;
done:
    ini_free(a, na);
    ini_free(b, nb);
    return rc;
}
