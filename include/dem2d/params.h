/** @file params.h
 * The configuration: one descriptor table of every section and key (type,
 * unit, default, range, help) drives the INI parser, the validator, the
 * `--check` echo, the resolved config.ini written with every result, and
 * the generated reference (configs/reference.ini, docs/config.md).
 */
#ifndef DEM2D_PARAMS_H
#define DEM2D_PARAMS_H

#include <stddef.h>
#include "dem2d/util.h"

enum param_type { PARAM_INT, PARAM_REAL, PARAM_BOOL, PARAM_STRING, PARAM_CHOICE, PARAM_SET };

/** Key flags. */
#define PARAM_REQUIRED 1u   /**< must be given; no default */
#define PARAM_OPTIONAL 2u   /**< no default; unset means "not given" */
#define PARAM_MIN_OPEN 4u   /**< the minimum itself is not allowed */
#define PARAM_AUTO 8u       /**< the word "auto" is allowed and stored as 0 */
#define PARAM_RESUME_SAFE 16u /**< may differ when a run is resumed (run length, output intervals) */
#define PARAM_PATH 32u      /**< a path relative to the config file's folder; the resolved
                                 configuration holds it absolute (params_write_ini) */

struct param_key {
    const char *key;
    enum param_type type;
    size_t offset;        /**< into the section's struct */
    const char *def;      /**< default as text, NULL when required/optional */
    double min, max;      /**< numeric range */
    unsigned flags;
    const char *unit;     /**< SI unit, "1" for pure numbers, "" for text */
    const char *choices;  /**< "a|b|c" for PARAM_CHOICE (stored as index) and PARAM_SET (a
                             comma-separated list of them, stored as the bits 1 << index) */
    const char *help;
};

enum section_kind {
    SECTION_RUN, SECTION_DOMAIN, SECTION_OUTPUT, SECTION_PARTICLES,
    SECTION_MATERIAL, SECTION_PAIR, SECTION_BLOCK, SECTION_WALL, SECTION_GROUP, SECTION_THERMOSTAT,
    SECTION_GROWTH, SECTION_DECAY, SECTION_N
};

struct section_desc {
    const char *prefix;     /**< "material" */
    int n_names;            /**< 0: [run]; 1: [material.NAME]; 2: [pair.A.B] */
    const char *pattern;    /**< how the reference writes it: "material.NAME" */
    size_t size;            /**< sizeof the section's struct */
    const struct param_key *keys;
    size_t n_keys;
    const char *help;
};

struct run_params {
    long long steps;
    double dt;           /**< 0 means auto (docs/model.md §9) */
    double dt_safety;
    long long seed;
    double skin;         /**< 0 means auto */
    long long rebuild_every;
    long long threads;
    double max_overlap;  /**< overlap / smaller radius that stops the run as a blow-up; 0: no check */
    double stop_ratio;   /**< end the run when unbalanced / contact force is below it; 0: off */
    int simd;            /**< enum run_simd: the pair kernels' instruction set */
};

/** [run] simd: auto, or one instruction set in the order of enum kernel_isa (kernels.h). */
enum run_simd { RUN_SIMD_AUTO, RUN_SIMD_PORTABLE, RUN_SIMD_AVX2, RUN_SIMD_AVX512 };

struct domain_params {
    double xmin, xmax, ymin, ymax;
    int periodic_x, periodic_y;
    double wall_stiffness;
    double gravity_x, gravity_y;
};

/** The snapshot formats, bits of output_params.format (PARAM_SET): bit k
 * is the k-th name of OUTPUT_FORMAT_NAMES. */
enum output_format { OUTPUT_HDF5 = 1, OUTPUT_VTK = 2, OUTPUT_XYZ = 4 };
#define OUTPUT_FORMAT_NAMES "hdf5|vtk|xyz"

struct output_params {
    char *dir;
    long long snapshot_every, log_every, checkpoint_every;
    int format;             /**< the formats written: OUTPUT_* bits */
};

struct particles_params {
    char *from;             /**< an earlier run: its directory, a checkpoint or a snapshot */
    char *file;
    double edge_tolerance;  /**< fraction of a radius a read disk may reach past a wall edge */
};

/** The pair-law keys shared by [material.NAME] and [pair.A.B]. */
struct law_params {
    double gamma, correction, cutoff_factor, stiffness_factor;
    int energy_shift;
};

struct material_params {
    double density;
    int attraction;            /**< carries the Mie attraction */
    struct law_params law;
    double kn, ks, friction;   /**< linear contact (docs/model.md §4) */
    double normal_damping;     /**< fraction of critical normal damping */
    double local_damping;      /**< alpha of PFC's local damping (docs/model.md §7) */
    double viscous_damping;    /**< c of F = -c m v [1/s] */
    int rotation;              /**< disks rotate */
};

enum pair_kind { PAIR_MIE, PAIR_REPULSIVE, PAIR_CONTACT, PAIR_NONE };

struct pair_params {
    struct law_params law;
    int kind;                  /**< enum pair_kind */
    double friction;
    double kn, ks;             /**< the contact's own stiffnesses (contact and repulsive laws) [N/m] */
    double adhesion;           /**< repulsive law: work of adhesion W [J/m^2] (docs/model.md §5) */
    double adhesion_range;     /**< its reach beyond contact, a fraction of sigma */
};

enum wall_motion { WALL_FIXED, WALL_VELOCITY, WALL_SERVO };

struct wall_params {
    double x1, y1, x2, y2;
    double kn, ks, friction;
    int motion;
    double vx, vy;
    double target_stress, gain, max_speed, relaxation;  /**< gain 0: automatic */
};

enum group_motion { GROUP_FREE, GROUP_FIXED, GROUP_PRESCRIBED };

struct group_params {
    int motion;
    double vx, vy;
    long long start_step, stop_step;
    long long layers;
};

enum thermostat_method { THERMOSTAT_KICK, THERMOSTAT_LANGEVIN };

/** [thermostat.NAME] (docs/model.md §11): which disks, how, and to what. */
struct thermostat_params {
    int method;                /**< enum thermostat_method */
    char *material, *group;    /**< the disks it acts on (neither: every free disk) */
    double kinetic_energy;     /**< target mean translational kinetic energy per disk, k_B T in 2D [J] */
    double reduced_temperature; /**< or kT / (g sigma), sigma the set's mean diameter at each step; 0: not given */
    double damping;            /**< langevin: friction [1/s] */
    long long start_step, stop_step;
    int remove_drift;
};

/** How growing disks expand (docs/model.md §13): the paper's step rule, or
 * a slow rate bounded by the pressure on the crystal's face. */
enum growth_rule { GROWTH_PAPER, GROWTH_CAPILLARY };

/** [growth] (docs/model.md §13): the material whose disks grow and split. */
struct growth_params {
    char *material;
    int rule;                    /**< enum growth_rule */
    double area_rate;            /**< capillary: each disk's area grows at this rate relative to it [1/s] */
    double crystallisation_pressure;  /**< capillary: no growth where the face presses a grain harder [Pa]; 0: none */
    long long face_window;       /**< capillary: steps over which the face's force and arc are averaged */
    long long nucleus;           /**< capillary: the smallest cluster that grows and has a face [disks] */
    double fract;                /**< overlap energy of an expansion / |w(sigma)| */
    double max_radius_fraction;  /**< split at this fraction of the smallest grain radius near the disk */
    double grain_search;         /**< gap within which a grain counts as near [m]; 0: auto */
    double max_radius;           /**< absolute split radius [m]; 0: none */
    double target_area;          /**< growth stops when the material's area reaches it [m^2]; 0: none */
    double max_pressure;         /**< no disk grows while the material presses the grains harder [Pa]; 0: none */
    long long start_step, stop_step;
    int control;                 /**< 1: a no-growth control: everything as configured, nothing grows */
};

/** [decay]: the material whose disks shrink and are deleted. */
struct decay_params {
    char *material;
    double rate;        /**< radius lost per unit time [m/s] */
    double min_radius;  /**< a disk smaller than this is deleted [m] */
    long long start_step;
};

enum generator_kind { GENERATOR_HEX, GENERATOR_RANDOM, GENERATOR_FILE, GENERATOR_EXPAND, GENERATOR_SHELLS };
/** How a particle moves; MOTION_DEAD marks one removed by particles_kill until it is compacted away. */
enum motion_kind { MOTION_FREE, MOTION_FIXED, MOTION_PRESCRIBED, MOTION_DEAD };

struct block_params {
    int generator;
    char *material;
    char *file;
    double xmin, xmax, ymin, ymax;
    double radius, spacing, radius_min, radius_max;
    long long count, max_attempts;
    double area_fraction;      /**< expand: the disks' area over the region's */
    double overlap_tolerance;  /**< expand: the mean overlap to relax to, of the mean radius */
    long long max_iterations;  /**< expand: relaxation iterations before it gives up */
    double max_seconds;        /**< expand: wall-clock seconds before it gives up; 0: no bound */
    double kinetic_energy;
    int motion;
    double vx, vy;
    char *group;
    long long shells;            /**< shells: the half-lattice's shells around the probe's site */
    double probe_x, probe_y;     /**< shells: the probe's site */
    char *probe_group;           /**< shells: the group of the probe disk made there (NULL: none) */
};

/** Where a key's value came from. */
struct param_origin {
    const char *file;   /**< the config path or "--set" */
    int line;           /**< 0 when defaulted */
    int set;            /**< 0 default or unset, 1 given */
};

struct param_section {
    enum section_kind kind;
    char *name;         /**< as written: "material.fluid" */
    char *sub[2];       /**< the NAME parts */
    void *data;         /**< struct run_params, ... */
    struct param_origin *origin;  /**< one per key of the kind */
    char **resolved;    /**< one per key: the absolute path a path key names (what the resolved
                             configuration writes), NULL for the other keys and unset paths */
    const char *file;
    int line;           /**< line of the header, 0 if not in the file */
};

struct params {
    char *path;         /**< the config file as given */
    char *base_dir;     /**< its folder: relative paths start here */
    size_t n_sections;
    struct param_section *sections;
    struct textbuf errors;   /**< every problem found, one per line */
    size_t n_errors;         /**< problems reported in errors */
    size_t n_hidden;         /**< more problems found, counted but not shown */
};

/** Limits of what the reader takes: a configuration file of at most
 * PARAMS_MAX_BYTES, lines of at most PARAMS_MAX_LINE characters, text values
 * of at most PARAMS_MAX_TEXT characters (a path: PATH_MAX - 1). */
#define PARAMS_MAX_BYTES (16L << 20)
#define PARAMS_MAX_LINE 65536
#define PARAMS_MAX_TEXT 4095
/** Errors shown; more are counted in n_hidden. */
#define PARAMS_MAX_SHOWN 200

/** One command-line change to the file's keys, in the order given:
 * `--set SECTION.KEY=VALUE` (text "S.K=V", unset 0) or `--unset
 * SECTION.KEY` (text "S.K", unset 1: the key back to its default, or not
 * set where it has none). */
struct param_override {
    const char *text;
    int unset;
};

/** Read, apply the overrides, apply defaults, check every key and the
 * cross-field rules. DEM2D_EINPUT with every problem collected in
 * p->errors; DEM2D_ERUN on memory failure. */
int params_load(struct params *p, const char *path, const struct param_override *overrides, size_t n_overrides);
void params_free(struct params *p);

/** Record a problem "FILE:LINE: [section] key: message". Past
 * PARAMS_MAX_SHOWN problems, they are only counted (n_hidden). */
void params_error(struct params *p, const char *file, int line, const char *section,
                  const char *key, const char *fmt, ...);
/** Record a problem with a key of section s at the line that set it, or
 * at the section's header line when the key was left at its default. */
void params_key_error(struct params *p, const struct param_section *s, const char *key, const char *fmt, ...);
/** Count n more problems of one kind in file without showing them
 * (a line "FILE: ... and N more WHAT not shown"). */
void params_hidden(struct params *p, const char *file, size_t n, const char *what);

/** s as a message may show it: control bytes as \xNN, cut with "..." to fit
 * size bytes (at least 8); returns out. For every text taken from input. */
const char *params_quote(char *out, size_t size, const char *s);
/** What keeps s from being a text value that the resolved configuration
 * can hold and read back unchanged (a control character, a space at either
 * end, a ';' or '#' that would start a comment, bytes that are not UTF-8, a
 * length over PARAMS_MAX_TEXT), as a phrase; NULL when there is nothing. */
const char *params_text_problem(const char *s, char *buf, size_t size);

const struct section_desc *params_section_desc(enum section_kind kind);
size_t params_count(const struct params *p, enum section_kind kind);
struct param_section *params_nth(const struct params *p, enum section_kind kind, size_t i);
/** The singleton sections (always present after params_load). */
const struct run_params *params_run(const struct params *p);
const struct domain_params *params_domain(const struct params *p);
const struct output_params *params_output(const struct params *p);
int params_is_set(const struct param_section *s, const char *key);
const struct param_origin *params_origin(const struct param_section *s, const char *key);

/** Replace the output directory (the -o option); DEM2D_EINPUT with an
 * error in p when dir is empty or a text value cannot hold it. */
int params_set_output_dir(struct params *p, const char *dir);

/** The files a run reads and the directory it writes, as absolute paths,
 * one "PREFIXconfiguration|input [SECTION] KEY|output = PATH" line each:
 * path keys are relative to the configuration's folder, [output] dir to
 * the working directory. */
int params_write_paths(const struct params *p, const char *prefix, struct textbuf *out);

/** The fully resolved configuration as INI text with units and help as
 * comments: readable back by params_load. */
int params_write_ini(const struct params *p, struct textbuf *out);
/** The comment line before each key of params_write_ini's text that a
 * resumed run may change (the keys marked PARAM_RESUME_SAFE). */
#define PARAMS_RESUME_SAFE_NOTE "; --resume may change it"
/** Compare two resolved configurations (params_write_ini texts) for a
 * resume: the keys that differ go to `safe` or `unsafe` as
 * "section.key (old -> new)" lines, by their PARAM_RESUME_SAFE flag. */
int params_resume_diff(const char *old_ini, const char *new_ini, struct textbuf *safe, struct textbuf *unsafe);
/** Every section and key with defaults: configs/reference.ini. */
void params_write_reference(FILE *f);
/** The same as a Markdown table: docs/config.md. */
void params_write_markdown(FILE *f);
/** The same as the CONFIGURATION section of a man page (roff): docs/dem2d.1. */
void params_write_man(FILE *f);

#endif
