/** @file ledger.h
 * One ledger of the run's accounts and one table of the columns of
 * energy.csv.
 *
 * An account accumulates over the run (energy dissipated by each kind of
 * damping, work done by walls and probes, energy that left with removed
 * particles; later the thermostat's and growth's). Each is one line of
 * LEDGER_ACCOUNTS below, and that line is all it takes: the line makes the
 * member of struct ledger, its energy.csv column with unit and meaning, its
 * term of the balance (by its role), its array in checkpoints, its row in
 * docs/output.md (`dem2d --doc-columns`) and its line in the columns file
 * the layout check reads (DIR/energy_columns.csv).
 *
 * The other columns are the state at the logged step (LEDGER_STATE), then
 * the columns of each wall (LEDGER_WALL_COLUMNS, filled by walls_log) and
 * of each prescribed group (LEDGER_PROBE_COLUMNS, filled by probes_log).
 */
#ifndef DEM2D_LEDGER_H
#define DEM2D_LEDGER_H

#include <stddef.h>
#include <stdio.h>
#include "dem2d/state.h"

/** The role of an account in the balance: energy that left the system
 * (+1), energy put in (-1). */
#define LEDGER_OUT 1
#define LEDGER_IN (-1)

/* X(name, unit, role, meaning) */
#define LEDGER_ACCOUNTS(X)                                                                                          \
    X(dissipated_local, "J", LEDGER_OUT, "energy dissipated so far by local damping (docs/model.md §7)")                   \
    X(dissipated_viscous, "J", LEDGER_OUT, "energy dissipated so far by viscous damping -c m v")                    \
    X(dissipated_contact, "J", LEDGER_OUT, "energy dissipated so far by normal contact damping")                    \
    X(dissipated_slip, "J", LEDGER_OUT,                                                                             \
      "energy dissipated so far by friction slip, and the shear spring energy of contacts that opened")             \
    X(work_walls, "J", LEDGER_IN, "work done so far on the system by moving walls")                                 \
    X(work_probes, "J", LEDGER_IN, "work done so far on the system by prescribed groups")                           \
    X(work_thermostat, "J", LEDGER_IN,                                                                              \
      "kinetic energy added so far by thermostats (kicks, or the net work of Langevin friction and noise)")         \
    X(removed, "J", LEDGER_OUT,                                                                                      \
      "energy that left the system with removed particles: their kinetic energy and the shear spring energy of "    \
      "their contacts")                                                                                             \
    X(kinetic_growth, "J", LEDGER_IN,                                                                               \
      "kinetic energy brought so far by the changes of mass of growth, splits and decay (1/2 dm v^2 + 1/2 dI "       \
      "omega^2)")                                                                                                   \
    X(work_growth, "J", LEDGER_IN,                                                                                  \
      "potential energy put in so far by growth, splits and decay at fixed positions: U(new radii) - U(old radii) " \
      "of the pairs, walls and edges of the disks they changed, and gravity's -dm g.x (docs/model.md, Growth's "    \
      "energy)")

/* X(name, unit, meaning): the state at a logged step, in column order */
#define LEDGER_STATE(X)                                                                                             \
    X(step, "1", "time step number")                                                                                \
    X(time, "s", "simulated time, the sum of the steps' dt")                                                        \
    X(kinetic, "J", "translational plus rotational kinetic energy of the free particles")                           \
    X(potential, "J", "mie + spring + shear + gravity")                                                             \
    X(total, "J", "kinetic + potential")                                                                            \
    X(n_particles, "1", "number of particles")                                                                      \
    X(mie, "J",                                                                                                     \
      "Mie pair energy (docs/model.md §2), including the -g sigma baseline of overlapping pairs and the cutoff shift when " \
      "it is on")                                                                                                   \
    X(spring, "J",                                                                                                  \
      "normal spring energy: Mie overlap springs (docs/model.md §2), linear contacts, walls and domain edges; pairs of two " \
      "fixed disks are not computed")                                                                               \
    X(px, "kg m/s", "total momentum of the free particles, x")                                                      \
    X(py, "kg m/s", "total momentum of the free particles, y")                                                      \
    X(shear, "J", "shear spring energy of the frictional contacts, fs^2 / (2 ks)")                                  \
    X(gravity, "J", "-m g . x of the free particles")                                                               \
    X(balance, "J",                                                                                                 \
      "total + the energy that left (dissipated, removed) - the work put in (walls, probes): constant up to the "     \
      "integrator's error")                                                                                         \
    X(dt, "s", "the time step taken next (see dt = auto)")                                                          \
    X(neighbour_builds, "1", "neighbour-list builds so far")                                                        \
    X(unbalanced_force, "N", "mean magnitude of the force on a free particle (pairs, walls, gravity)")              \
    X(contact_force, "N",                                                                                           \
      "mean magnitude of the force of a contact (contact laws and walls; 0 without contacts); [run] stop_ratio "     \
      "compares unbalanced_force / contact_force with its value")                                                   \
    X(p_xx, "Pa",                                                                                                   \
      "pressure tensor, xx: (sum of m vx vx over the free particles + sum over pairs of rx Fx) / box area, "        \
      "positive in compression; walls and domain edges add nothing (docs/model.md, Pressure tensor)")               \
    X(p_yy, "Pa", "pressure tensor, yy: as p_xx with vy vy and ry Fy")                                              \
    X(p_xy, "Pa", "pressure tensor, xy: as p_xx with vx vy and rx Fy (r = x_i - x_j, F the force on i from j)")     \
    X(growth_area, "m^2", "total area of the growing material's disks ([growth]; 0 without)")                       \
    X(n_splits, "1", "splits so far ([growth])")                                                                    \
    X(n_deleted, "1", "disks deleted so far by [decay]")                                                            \
    X(mass_grown, "kg", "net mass created so far by expansion: less what the crystal face dissolved ([growth])")  \
    X(mass_split, "kg", "mass lost so far at splits, density pi (R^2 - 3 r_child^2) each ([growth])")

/* X(name, member, unit, meaning): the columns wall_NAME_<name> of each
 * [wall.NAME], the values of struct wall's members */
#define LEDGER_WALL_COLUMNS(X)                                                                                      \
    X(fx, fx, "N", "the force the disks exert on the wall, x")                                                      \
    X(fy, fy, "N", "the force the disks exert on the wall, y")                                                      \
    X(dx, dx, "m", "its displacement since the start, x")                                                           \
    X(dy, dy, "m", "its displacement since the start, y")                                                           \
    X(stress, stress, "Pa", "normal stress on it, positive when the disks push on it")

/* X(name, member, unit, meaning): the columns <name> of the prescribed
 * group, or <name>_NAME for each when there are several, the values of
 * struct group's members */
#define LEDGER_PROBE_COLUMNS(X)                                                                                     \
    X(probe_fx, fx, "N", "the force the rest of the system exerts on the group, x")                                 \
    X(probe_fy, fy, "N", "the force the rest of the system exerts on the group, y")                                 \
    X(probe_fx_attractive, fxa, "N", "its attractive (Mie branch) part, x")                                          \
    X(probe_fy_attractive, fya, "N", "its attractive (Mie branch) part, y")                                          \
    X(probe_work_attractive, work_attractive, "J", "the work done against the attractive part so far, eq. (18)")   \
    X(probe_work_total, work_total, "J", "the work done against the whole force so far")

/* X(name, unit, meaning): the columns of the crystal face, with [growth]
 * crystallisation_pressure (growth_face_log) */
#define LEDGER_FACE_COLUMNS(X)                                                                                      \
    X(face_force, "N",                                                                                              \
      "the growing material's normal force on the other disks, summed, averaged over [growth] face_window steps")  \
    X(face_arc, "m",                                                                                                \
      "the arc of their perimeters it wets (its disks within six of their radii of them), likewise averaged")      \
    X(face_pressure, "Pa", "face_force / face_arc: its pressure on them, which the face bound holds below the cap")

struct ledger {
#define DEM2D_LEDGER_MEMBER(name, unit, role, meaning) double name;
    LEDGER_ACCOUNTS(DEM2D_LEDGER_MEMBER)
#undef DEM2D_LEDGER_MEMBER
};

struct ledger_state {
#define DEM2D_LEDGER_MEMBER(name, unit, meaning) double name;
    LEDGER_STATE(DEM2D_LEDGER_MEMBER)
#undef DEM2D_LEDGER_MEMBER
};

/** The columns of one run's energy.csv: the state, the accounts, then the
 * named columns of each wall and prescribed group. */
struct ledger_columns {
    size_t n, cap;
    char **name;
    const char **unit, **meaning;
    const char **role;  /**< "state", "out" or "in" (accounts), "wall", "probe" */
};

/** The columns for these walls and prescribed groups (their NAMEs), and
 * with `face` those of the crystal face; the group columns get _NAME
 * appended when there is more than one. */
int ledger_columns_init(struct ledger_columns *c, const char *const *walls, size_t n_walls,
                        const char *const *probes, size_t n_probes, int face);
void ledger_columns_free(struct ledger_columns *c);
/** The number of columns before the walls': state and accounts. */
size_t ledger_n_base(void);

/** balance = total + sum of the accounts times their role. */
double ledger_balance(const struct ledger *l, double total);
/** The state and account values of a row, in column order (ledger_n_base of them). */
void ledger_values(const struct ledger_state *s, const struct ledger *l, double *v);

/** Every account as ledger/<name> (checkpoints). */
int ledger_state(struct ledger *l, struct state *st);

/** The columns as Markdown tables (docs/output.md). */
void ledger_write_markdown(FILE *f);

#endif
