"""Analysis of dem2d runs: reading outputs, the pair law, layout checks, summaries.

Modules:
    io       -- read energy.csv, snapshots and the resolved config; write configs and particle CSVs
    mie      -- the Mie 6/7 attraction and contact spring of MODEL.md 2-3, vectorised
    layout   -- check a run directory against the output contract
    summary  -- a few numbers that describe a run (drift, momentum, kinetic energy)

Each module with a command line is run as ``python -m dem2d_analysis.<module> DIR``.
"""

__all__ = ["io", "mie", "layout", "summary"]
