"""Analysis of dem2d runs: reading outputs, the pair law, the paper's numbers and figures.

Modules:
    io             read energy.csv, snapshots and the resolved config; write configs and particle CSVs
    run            Run (one run directory, read lazily) and Campaign (a directory of runs)
    box            the domain as a Box, and as a 2D freud box
    mie            the Mie 6/7 attraction and contact spring of docs/model.md §2, vectorised
    mie_family     the Mie laws -A r^-a + B r^-b: stiffness and effective range (paper figure 1)
    shells         the close-packed lattice sums of the paper's 3.1 (figures 6, 7)
    extraction     a probe's final work and E / (6 d gamma) (paper 3.2)
    distributions  sizes, Maxwell-Boltzmann velocities, coordination, contact forces, g(r)
    splitting      n children in a parent disk (figure 5b)
    tension        a free liquid slab's surface tension from the pressure tensor (Kirkwood-Buff)
    stats          a correlated series: moving average, autocorrelation and its half-life,
                   the blocked error of the mean, a normal fit (paper figures 14, 15)
    figures        the paper's figures as PNG files
    layout         check a run directory against the output contract
    summary        a few numbers that describe a run (drift, momentum, kinetic energy)
    cli            the ``dem2d-analysis`` command

``dem2d-analysis COMMAND`` (or ``python -m dem2d_analysis COMMAND``) runs
them from the shell; ``python -m dem2d_analysis.<layout|summary> DIR`` too.
"""

__version__ = "0.5.0"

__all__ = ["io", "run", "box", "mie", "mie_family", "shells", "extraction", "distributions",
           "splitting", "stats", "tension", "figures", "layout", "summary", "cli"]
