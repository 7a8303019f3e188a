# Campaigns of the paper's experiments: one dem2d run per point, each in its
# own output directory, driven by --set on a shipped configuration.
#
#   make -C configs/campaigns shells          # 3.1, figure 7: 1-10 shells x 4 step counts
#   make -C configs/campaigns -j4 shells      # the same, four runs at a time
#   make -C configs/campaigns blocks cutoff probe   # 3.2, figures 9 and 10
#   make -C configs/campaigns clean
#
# A run's target is its directory's .done stamp, written only after dem2d
# exits 0: a run that failed or was killed is taken up again on the next
# make (from its newest checkpoint when it has one: dem2d-run), and one that
# is done is run again (from the start) only when its configuration or the
# dem2d binary is newer than it. Runs never share a
# directory, so any -j is safe (and dem2d's lock refuses a second writer).
# OUT (default runs/, under this folder) and DEM2D may be given on the
# command line: make -C configs/campaigns OUT=/scratch/me/runs shells
# A relative OUT is relative to the directory make was started in, not to
# this folder: `make -C configs/campaigns OUT=runs/x shells` from the
# checkout writes into the checkout's runs/x (the shell's $PWD, when make
# was given -C), `make OUT=runs/x shells` here into this folder's runs/x;
# the top-level Makefile passes its OUT on made absolute.

MAKEFLAGS += --no-builtin-rules
.SUFFIXES:
HERE   := $(patsubst %/,%,$(dir $(abspath $(lastword $(MAKEFILE_LIST)))))
ROOT   := $(abspath $(HERE)/../..)
# the checkout's build, or (for the copy meson install puts in
# share/dem2d/configs/campaigns) the dem2d on the PATH
DEM2D  ?= $(if $(wildcard $(ROOT)/build/dem2d),$(ROOT)/build/dem2d,$(shell command -v dem2d))
OUT    ?= $(HERE)/runs
# make splits target names at spaces: a path with one would run other rules in other folders
# (tried: OUT='/tmp/sp ace' made ./sp and ace/... inside the checkout). Refused, naming it.
ifneq ($(words $(OUT)),1)
$(error OUT='$(OUT)' holds a space, which make cannot put in a target's name: give a path without one, or run the campaign with the Snakefile, which takes any path (docs/campaigns.md))
endif
# a relative OUT: from where make was started, the shell's $PWD (make -C
# changes CURDIR, not PWD), where it names a folder; else this folder. A
# program that changes directory without setting PWD should give an absolute OUT.
ifneq ($(filter-out /%,$(OUT)),)
STARTED := $(if $(and $(filter /%,$(PWD)),$(wildcard $(PWD)/.)),$(PWD),$(CURDIR))
override OUT := $(abspath $(STARTED)/$(OUT))
endif
ifneq ($(words $(HERE)),1)
$(error this folder's path '$(HERE)' holds a space, which make cannot put in a target's name: move the checkout, or run the campaign with the Snakefile (docs/campaigns.md))
endif
ifneq ($(filter-out 0 1,$(words $(DEM2D))),)
$(error DEM2D='$(DEM2D)' holds a space, which make cannot put in a prerequisite's name: give a path without one, or use the Snakefile (docs/campaigns.md))
endif
PAPER  := $(ROOT)/configs/paper
# one run: its directory, its configuration, then dem2d's --set arguments;
# a run a kill or a signal stopped goes on from its checkpoint (dem2d-run)
RUN     = $(HERE)/dem2d-run $(DEM2D)
include $(HERE)/grids.mk

.PHONY: all shells clean
all: shells

# ------------------------------------------------------------------ 3.1
# The probe is pulled to 10 d = 5 m in S steps of 1 ms: vx = 5 / (S 1e-3).
shells_dir = $(OUT)/shells/k$(1)_s$(2)

define shells_run
$(call shells_dir,$(1),$(2))/.done: $(PAPER)/shells.ini $(DEM2D)
	@mkdir -p $(OUT)/shells
	$(RUN) $(call shells_dir,$(1),$(2)) $(PAPER)/shells.ini \
	    --set particles.block.shells=$(1) --set run.steps=$(2) \
	    --set group.probe.vx=$$$$(awk 'BEGIN { printf "%.10g", 5.0 / ($(2) * 1e-3) }') \
	    --set output.log_every=$$$$(awk 'BEGIN { n = int($(2) / 100); print n < 1 ? 1 : n }') \
	    --set output.snapshot_every=0
	@touch $$@
SHELLS_DONE += $(call shells_dir,$(1),$(2))/.done
endef
$(foreach k,$(SHELLS_K),$(foreach s,$(SHELLS_S),$(eval $(call shells_run,$(k),$(s)))))

shells: $(SHELLS_DONE)

clean:
	rm -rf $(OUT)

# ------------------------------------------------------------------ 3.2
# A probe moved out of a fixed random block (generator = expand, radii 1 to
# 1.3 mm, area fraction BLOCK_PHI) of side L mm, at 20 mm/s in steps of 0.1 ms
# for L/2 + 16 mm (past the cutoff): steps = (L/2 + 16) / 0.002.
block_dir = $(OUT)/$(1)

# $(1) directory name, $(2) L [mm], $(3) seed, $(4) extra --set arguments
define block_run
$(OUT)/$(1)/.done: $(PAPER)/random_block.ini $(wildcard $(PAPER)/random_probe*.csv) $(DEM2D)
	@mkdir -p $(OUT)
	$(RUN) $(OUT)/$(1) $(PAPER)/random_block.ini --set run.seed=$(3) \
	    --set particles.block.xmin=-$$$$(awk 'BEGIN { printf "%.10g", $(2) / 2000 }') \
	    --set particles.block.xmax=$$$$(awk 'BEGIN { printf "%.10g", $(2) / 2000 }') \
	    --set particles.block.ymin=-$$$$(awk 'BEGIN { printf "%.10g", $(2) / 2000 }') \
	    --set particles.block.ymax=$$$$(awk 'BEGIN { printf "%.10g", $(2) / 2000 }') \
	    --set run.steps=$$$$(awk 'BEGIN { printf "%d", ($(2) / 2 + 16) / 0.002 + 0.5 }') $(4)
	@touch $$@
endef

# each side with its area fraction (grids.mk: BLOCK_L and BLOCK_PHI, one for one)
block_side = $(word 1,$(subst :, ,$(1)))
block_phi = $(word 2,$(subst :, ,$(1)))
$(if $(filter-out $(words $(BLOCK_L)),$(words $(BLOCK_PHI))),$(error grids: BLOCK_L has $(words $(BLOCK_L)) sides and BLOCK_PHI $(words $(BLOCK_PHI)) area fractions; give one for each side))
BLOCK_SIZES := $(join $(BLOCK_L),$(addprefix :,$(BLOCK_PHI)))
$(foreach b,$(BLOCK_SIZES),$(foreach s,$(BLOCK_SEEDS),$(eval $(call block_run,blocks/L$(call block_side,$(b))_seed$(s),$(call block_side,$(b)),$(s),--set particles.block.area_fraction=$(call block_phi,$(b))))))
BLOCKS_DONE := $(foreach l,$(BLOCK_L),$(foreach s,$(BLOCK_SEEDS),$(OUT)/blocks/L$(l)_seed$(s)/.done))
$(foreach c,$(CUTOFFS),$(eval $(call block_run,cutoff/c$(c),24,1,--set material.disk.cutoff_factor=$(c))))
CUTOFF_DONE := $(foreach c,$(CUTOFFS),$(OUT)/cutoff/c$(c)/.done)
$(foreach p,$(PROBES),$(foreach s,$(BLOCK_SEEDS),$(eval $(call block_run,probe/$(p)_seed$(s),24,$(s),--set particles.probe.file=$(PAPER)/random_probe_$(p).csv))))
PROBE_DONE := $(foreach p,$(PROBES),$(foreach s,$(BLOCK_SEEDS),$(OUT)/probe/$(p)_seed$(s)/.done))

.PHONY: blocks cutoff probe
blocks: $(BLOCKS_DONE)
cutoff: $(CUTOFF_DONE)
probe: $(PROBE_DONE)
all: blocks cutoff probe

# ------------------------------------------------------------------ 3.4
# The texture map: hydrate grown to a pore saturation of 0.8 in packings of
# grain size d (the sand packing of pore_packing.ini scaled by TEX_SCALE:
# 91.7, 30.2 and 9.17 um mean diameter) under an effective stress held by the
# servo lid (TEX_STRESS Pa; 0: unconfined, the paper's case), for TEX_SEEDS
# packings each (the packing's seed and the growth's). A packing is made once
# per seed; its sample (the seed in the widest middle pore, and the
# configuration hydrate_sand.ini scaled to it) once per seed and size. Each
# run has its no-growth control (..._control: [growth] control = true), and
# texture-map reads each opening relative to its control's at the growth
# run's end time: the control keeps the seed's small dt = auto, so it runs
# TEX_CONTROL_STEPS (6 x TEX_STEPS) with a snapshot every TEX_CONTROL_EVERY.
#   make -C configs/campaigns -j2 texture
#   make -C configs/campaigns -j2 texture TEX_PMAX=1e6     # with a crystallisation pressure
#   dem2d-analysis texture-map configs/campaigns/runs/texture --png map.png
# TEX_PMAX=P adds [growth] max_pressure = P (Pa) to every run, into runs/texture_pP
TEX_PMAX   :=
ANALYSIS   ?= $(ROOT)/.venv/bin/dem2d-analysis
TEX        := $(OUT)/texture$(if $(TEX_PMAX),_p$(TEX_PMAX))
TEX_CONTROL_STEPS := $(shell expr 6 \* $(TEX_STEPS))
TEX_CONTROL_EVERY := 1000

define tex_packing
$(TEX)/pack_s$(1)/.done: $(PAPER)/pore_packing.ini $(DEM2D)
	@mkdir -p $(TEX)
	$(RUN) $(TEX)/pack_s$(1) $(PAPER)/pore_packing.ini --set run.seed=$(1)
	@touch $$@
endef
define tex_sample
$(TEX)/sample_d$(2)_s$(1)/sample.ini: $(TEX)/pack_s$(1)/.done $(PAPER)/hydrate_sand.ini
	@mkdir -p $(TEX)/sample_d$(2)_s$(1)
	$(ANALYSIS) pore-sample $(TEX)/pack_s$(1) --scale $(2) -o $(TEX)/sample_d$(2)_s$(1)/sample.csv \
	    --config-from $(PAPER)/hydrate_sand.ini --config $$@.tmp --json > $(TEX)/sample_d$(2)_s$(1)/sample.json
	@mv $$@.tmp $$@
endef
define tex_run
$(TEX)/d$(2)_p$(3)_s$(1)/.done: $(TEX)/sample_d$(2)_s$(1)/sample.ini $(DEM2D)
	$(RUN) $(TEX)/d$(2)_p$(3)_s$(1) $(TEX)/sample_d$(2)_s$(1)/sample.ini \
	    --set run.seed=$(1) --set wall.lid.target_stress=$(3) --set run.steps=$(TEX_STEPS) \
	    --set output.snapshot_every=10000 $(if $(TEX_PMAX),--set growth.max_pressure=$(TEX_PMAX))
	@touch $$@
TEX_DONE += $(TEX)/d$(2)_p$(3)_s$(1)/.done
$(TEX)/d$(2)_p$(3)_s$(1)_control/.done: $(TEX)/sample_d$(2)_s$(1)/sample.ini $(DEM2D)
	$(RUN) $(TEX)/d$(2)_p$(3)_s$(1)_control $(TEX)/sample_d$(2)_s$(1)/sample.ini \
	    --set run.seed=$(1) --set wall.lid.target_stress=$(3) --set run.steps=$(TEX_CONTROL_STEPS) \
	    --set output.snapshot_every=$(TEX_CONTROL_EVERY) $(if $(TEX_PMAX),--set growth.max_pressure=$(TEX_PMAX)) \
	    --set growth.control=true
	@touch $$@
TEX_DONE += $(TEX)/d$(2)_p$(3)_s$(1)_control/.done
endef
$(foreach s,$(TEX_SEEDS),$(eval $(call tex_packing,$(s))))
$(foreach s,$(TEX_SEEDS),$(foreach d,$(TEX_SCALE),$(eval $(call tex_sample,$(s),$(d)))))
$(foreach s,$(TEX_SEEDS),$(foreach d,$(TEX_SCALE),$(foreach p,$(TEX_STRESS),$(eval $(call tex_run,$(s),$(d),$(p))))))

.PHONY: texture
texture: $(TEX_DONE)
all: texture

# ------------------------------------------------------------------ 3.3
# The Du Nouy probe (du_nouy.ini): DN_SEEDS seeds with the thermostat, and the
# paper's brittle case without it (no thermostat, no initial velocities, and a
# viscous damping at the Langevin friction rate, 0.01 /s, which removes the
# heat the settling releases).
#   make -C configs/campaigns -j2 du_nouy
#   dem2d-analysis surface-energy configs/campaigns/runs/du_nouy/seed* --json
DN       := $(OUT)/du_nouy

define dn_run
$(DN)/$(1)/.done: $(PAPER)/du_nouy.ini $(DEM2D)
	@mkdir -p $(DN)
	$(RUN) $(DN)/$(1) $(PAPER)/du_nouy.ini $(2)
	@touch $$@
DN_DONE += $(DN)/$(1)/.done
endef
$(foreach s,$(DN_SEEDS),$(eval $(call dn_run,seed$(s),--set run.seed=$(s))))
$(eval $(call dn_run,cold,--set thermostat.heat.start_step=1000000000 --set material.fluid.viscous_damping=0.01 $(foreach b,left right below above,--set particles.$(b).kinetic_energy=0)))

.PHONY: du_nouy
du_nouy: $(DN_DONE)
all: du_nouy

# ------------------------------------------------------------------ the slab
# The free slab's Kirkwood-Buff tension (slab.ini) over a scan of kinetic
# energies at the fluid's gamma = 0.078 J/m^2 (kT / (g sigma) from 0.32 to
# 0.64), SLAB_SEEDS seeds each; the same at a 7 sigma cutoff (what the 6 sigma
# one costs); and at the Du Nouy probe's state (gamma 0.039, 0.015 J: the
# reduced temperature 0.48 of 0.03 J here).
#   make -C configs/campaigns -j2 slab
#   dem2d-analysis slab-tension configs/campaigns/runs/slab/kt0.03_s1 --json
SLAB       := $(OUT)/slab

define slab_run
$(SLAB)/$(1)/.done: $(PAPER)/slab.ini $(DEM2D)
	@mkdir -p $(SLAB)
	$(RUN) $(SLAB)/$(1) $(PAPER)/slab.ini --set run.seed=$(2) \
	    --set particles.slab.kinetic_energy=$(3) --set thermostat.heat.kinetic_energy=$(3) $(4)
	@touch $$@
SLAB_DONE += $(SLAB)/$(1)/.done
endef
$(foreach t,$(SLAB_KT),$(foreach s,$(SLAB_SEEDS),$(eval $(call slab_run,kt$(t)_s$(s),$(s),$(t),))))
$(foreach s,$(SLAB_SEEDS),$(eval $(call slab_run,cut7_kt0.03_s$(s),$(s),0.03,--set material.fluid.cutoff_factor=7)))
$(foreach s,$(SLAB_SEEDS),$(eval $(call slab_run,dunouy_s$(s),$(s),0.015,--set material.fluid.gamma=0.039)))

.PHONY: slab
slab: $(SLAB_DONE)
all: slab

# ------------------------------------------------------------------ the 3.3 fluid's slab
# The reference for the Du Nouy reading (slab_reference.ini: the polydisperse
# 3.3 fluid, g = 0.0312 J/m^2, 16 000 steps to settle and 90 000 of
# production) at each kT / (g sigma) of SLABREF_T, kinetic energy T g sigma
# per disk, SLABREF_SEEDS seeds; at the first T also at the cutoffs of
# SLABREF_CUT on the same seeds.
#   make -C configs/campaigns -j2 slab-reference
#   dem2d-analysis slab-tension configs/campaigns/runs/slab_reference/t0.35_c6_s1 --from-step 16000 --json
SLABREF := $(OUT)/slab_reference
slabref_ke = $$$$(awk 'BEGIN { printf "%.10g", $(1) * 0.0312 }')

define slabref_run
$(SLABREF)/$(1)/.done: $(PAPER)/slab_reference.ini $(DEM2D)
	@mkdir -p $(SLABREF)
	$(RUN) $(SLABREF)/$(1) $(PAPER)/slab_reference.ini --set run.seed=$(2) \
	    --set particles.slab.kinetic_energy=$(call slabref_ke,$(3)) \
	    --set thermostat.heat.kinetic_energy=$(call slabref_ke,$(3)) --set material.fluid.cutoff_factor=$(4)
	@touch $$@
SLABREF_DONE += $(SLABREF)/$(1)/.done
endef
$(foreach t,$(SLABREF_T),$(foreach s,$(SLABREF_SEEDS),$(eval $(call slabref_run,t$(t)_c6_s$(s),$(s),$(t),6))))
$(if $(and $(SLABREF_CUT),$(if $(SLABREF_T),,x)),$(error grids: SLABREF_CUT needs a temperature in SLABREF_T to run at))
$(foreach c,$(filter-out 6,$(SLABREF_CUT)),$(foreach s,$(SLABREF_SEEDS),$(eval $(call slabref_run,t$(firstword $(SLABREF_T))_c$(c)_s$(s),$(s),$(firstword $(SLABREF_T)),$(c)))))

.PHONY: slab-reference
slab-reference: $(SLABREF_DONE)
all: slab-reference

# ------------------------------------------------------------------ figure 16
# The shipped pore runs, sand and silt at 100 kPa, and their no-growth
# controls (six times the configurations' 30 000 steps: they are read at the
# growth run's end time).
HYD_CONTROL_STEPS := 180000
define hyd_run
$(OUT)/hydrate/$(1)/.done: $(PAPER)/hydrate_$(1).ini $(PAPER)/hydrate_$(1).csv $(DEM2D)
	@mkdir -p $(OUT)/hydrate
	$(RUN) $(OUT)/hydrate/$(1) $(PAPER)/hydrate_$(1).ini
	@touch $$@
$(OUT)/hydrate/$(1)_control/.done: $(PAPER)/hydrate_$(1).ini $(PAPER)/hydrate_$(1).csv $(DEM2D)
	@mkdir -p $(OUT)/hydrate
	$(RUN) $(OUT)/hydrate/$(1)_control $(PAPER)/hydrate_$(1).ini --set growth.control=true \
	    --set run.steps=$(HYD_CONTROL_STEPS) --set output.snapshot_every=1000
	@touch $$@
HYD_DONE += $(OUT)/hydrate/$(1)/.done $(OUT)/hydrate/$(1)_control/.done
endef
$(foreach n,sand silt,$(eval $(call hyd_run,$(n))))

.PHONY: hydrate
hydrate: $(HYD_DONE)
all: hydrate

# ------------------------------------------------------------------ capillary waves
# The slab at 0.03 J in boxes 42 m and 84 m long: the interfaces' mean square
# width grows as kT L / (12 gamma) in 2D, the second route to the tension
# (dem2d-analysis capillary-waves DIR ...). The longest modes must reach their
# thermal amplitude: under slab.ini's Langevin friction of 0.01 /s they take
# about 1e6 s, so these runs have a friction of 0.001 /s and last 200 000
# steps (8e4 s), snapshots every 5000.
CAP       := $(OUT)/capillary

define cap_run
$(CAP)/L$(1)_s$(2)/.done: $(PAPER)/slab.ini $(DEM2D)
	@mkdir -p $(CAP)
	$(RUN) $(CAP)/L$(1)_s$(2) $(PAPER)/slab.ini --set run.seed=$(2) \
	    --set domain.xmax=$(1) --set run.steps=200000 --set thermostat.heat.damping=0.001 \
	    --set output.snapshot_every=5000 --set output.log_every=100
	@touch $$@
CAP_DONE += $(CAP)/L$(1)_s$(2)/.done
endef
$(foreach l,$(CAP_L),$(foreach s,$(CAP_SEEDS),$(eval $(call cap_run,$(l),$(s)))))

.PHONY: capillary
capillary: $(CAP_DONE)
all: capillary

# ------------------------------------------------------------------ a sweep of one's own
# An example to copy, not part of all: hydrate_sand.ini over the hydrate's
# gamma (GAMMAS, J/m^2) and seeds (GAMMA_SEEDS), GAMMA_STEPS steps each, into
# OUT/gamma/g<gamma>_s<seed>. A new sweep variable is a list (here or in
# grids.mk), a $(foreach) over it, and its value in the directory's name and
# in a --set (docs/campaigns.md, "A sweep of one's own").
#   make -C configs/campaigns -j2 gamma OUT=runs/mine GAMMAS="0.039 0.078" GAMMA_STEPS=20000
#   .venv/bin/dem2d-analysis campaign runs/mine/gamma --derive texture
GAMMAS      ?= 0.02 0.039 0.078 0.156
GAMMA_SEEDS ?= 1
GAMMA_STEPS ?= 30000
GAMMA_DIR   := $(OUT)/gamma

define gamma_run
$(GAMMA_DIR)/g$(1)_s$(2)/.done: $(PAPER)/hydrate_sand.ini $(PAPER)/hydrate_sand.csv $(DEM2D)
	@mkdir -p $(GAMMA_DIR)
	$(RUN) $(GAMMA_DIR)/g$(1)_s$(2) $(PAPER)/hydrate_sand.ini --set material.hydrate.gamma=$(1) \
	    --set run.seed=$(2) --set run.steps=$(GAMMA_STEPS)
	@touch $$@
GAMMA_DONE += $(GAMMA_DIR)/g$(1)_s$(2)/.done
endef
$(foreach g,$(GAMMAS),$(foreach s,$(GAMMA_SEEDS),$(eval $(call gamma_run,$(g),$(s)))))

.PHONY: gamma
gamma: $(GAMMA_DONE)
