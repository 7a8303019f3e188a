# The campaigns' grids: which points each campaign runs. The Makefile
# (make -j on one machine) and the Snakefile (Snakemake on one machine or a
# cluster) both read this file, so that they run the same campaigns; a test
# (tests/test_snakemake.py) checks that their dem2d commands are the same.
SHELLS_K := 1 2 3 4 5 6 7 8 9 10
SHELLS_S := 20 50 200 2000 20000
# block sides [mm] and, one for one, the area fraction each packs to between
# walls for every seed (docs/model.md §19.1: a small walled block packs
# looser; 0.80 from 24 mm, 110 disks, on)
BLOCK_L := 8 10 12 16 24 32 48 64
BLOCK_PHI := 0.68 0.72 0.74 0.78 0.80 0.80 0.80 0.80
BLOCK_SEEDS := 1 2 3 4 5 6 7 8 9 10
CUTOFFS := 2 3 4 6 8
PROBES := small large
TEX_SCALE := 1 0.33 0.1
TEX_STRESS := 0 1e3 1e4 1e5 1e6
TEX_SEEDS := 1 2 3
TEX_STEPS := 30000
DN_SEEDS := 1 2 3 4 5 6 7 8 9 10
SLAB_KT := 0.02 0.025 0.03 0.035 0.04
SLAB_SEEDS := 1 2 3 4
# the 3.3 fluid's slab (slab_reference.ini): kT / (g sigma), seeds, and the
# cutoffs [sigma] run at the first temperature on the same seeds
SLABREF_T := 0.35 0.40 0.45
SLABREF_SEEDS := 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20
SLABREF_CUT := 8
CAP_L := 42 84
CAP_SEEDS := 1 2
