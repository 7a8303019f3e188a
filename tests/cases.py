"""Configurations more than one test file runs (each adds its own [output])."""

#: 800 non-interacting disks (law = none) in a periodic box under a Langevin
#: bath of kT = 0.01 J: an ideal gas whose velocities are Maxwellian.
GHOST_GAS = """[run]
steps = 3000
dt = 0.05
seed = 3
[domain]
xmin = 0
xmax = 200
ymin = 0
ymax = 200
periodic_x = true
periodic_y = true
[material.ghost]
density = 1000
attraction = false
kn = 1
[pair.ghost.ghost]
law = none
[particles.gas]
generator = random
material = ghost
radius_min = 0.4
radius_max = 0.6
count = 800
[thermostat.bath]
method = langevin
kinetic_energy = 0.01
damping = 0.5
remove_drift = false
"""


def small_fluid(steps="{steps}", dt="0.1", particles="{particles}"):
    """25 disks of fluid (d = 1 m, gamma 0.039) in a 20 m periodic box, its
    [particles] section given by ``particles`` (a file: SMALL_FLUID_ROWS);
    the defaults leave ``{steps}`` and ``{particles}`` for str.format. The
    caller adds its [output]."""
    return f"""[run]
steps = {steps}
dt = {dt}
seed = 1
[domain]
xmin = 0
xmax = 20
ymin = 0
ymax = 20
periodic_x = true
periodic_y = true
[material.fluid]
density = 1000
gamma = 0.039
[particles]
{particles}
"""


#: small_fluid's disks as a particle file: a 5 x 5 grid 4 m apart, out of each other's reach
SMALL_FLUID_ROWS = "x,y,radius,material\n" + "".join(f"{2 + 4 * i},{2 + 4 * j},0.5,fluid\n"
                                                      for i in range(5) for j in range(5))
