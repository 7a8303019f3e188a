# dem2d: the two commands a new user needs.
#   make run    install what is missing, build, run the headline example, print its result
#   make test   the same set-up, then every test (C unit tests, then pytest)
# A second call reinstalls and rebuilds nothing that is up to date.

BUILD  := build
# the same sources under AddressSanitizer and UndefinedBehaviorSanitizer, for the C tests
ASAN   := build-asan
VENV   := .venv
PY     := $(VENV)/bin/python
STAMPS := .make
# Debian 12 packages: compiler and build tools, the three C libraries, venv;
# valgrind for the memory check of tests/test_valgrind.py; groff for the man page's test
DEB_PACKAGES := gcc libc6-dev pkg-config meson ninja-build libgsl-dev libhdf5-dev libinih-dev python3-venv valgrind \
    groff-base
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
# the headline: hydrate growing in a silt pore under 100 kPa (the paper's 3.4)
HEADLINE := configs/paper/hydrate_silt.ini
# the tests of hostile inputs and failures, run a second time under ASan/UBSan/LSan
HOSTILE_TESTS := tests/test_nothing_lost.py tests/test_hostile_input.py tests/test_hostile_state.py \
    tests/test_checkpoint_integrity.py tests/test_robustness.py tests/test_config_errors.py \
    tests/test_growth.py tests/test_growth_energy.py tests/test_viewers.py tests/test_hostile_round3.py \
    tests/test_new_user_round3.py
HEADLINE_DIR := runs/hydrate_silt

.PHONY: all build build-asan run test bench deps tools docs paper clean

all: build

$(STAMPS)/deb: Makefile
	@mkdir -p $(STAMPS)
	@missing=$$(for p in $(DEB_PACKAGES); do \
	    dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	    echo "make: installing Debian packages:" $$missing; \
	    $(SUDO) apt-get update -qq && \
	    DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; \
	fi
	@touch $@

deps: $(STAMPS)/deb $(VENV)/.installed

# the pinned packages, then the analysis package itself, editable: the checkout's
# analysis/ is what the venv imports, and the dem2d-analysis command is in $(VENV)/bin
$(VENV)/.installed: requirements.txt analysis/pyproject.toml $(STAMPS)/deb
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install -q --disable-pip-version-check -r requirements.txt
	$(VENV)/bin/pip install -q --disable-pip-version-check -e ./analysis
	@touch $@

$(BUILD)/build.ninja: $(STAMPS)/deb
	@if [ -f $@ ]; then touch $@; else meson setup $(BUILD) -Dwerror=true; fi

# the viewers' readers and Snakemake (requirements-tools.txt), for the tests
$(VENV)/.tools-installed: requirements-tools.txt $(VENV)/.installed
	$(VENV)/bin/pip install -q --disable-pip-version-check -r requirements-tools.txt
	@touch $@

# `make tools`: the same, for a user who wants the readers or Snakemake without the tests
tools: $(VENV)/.tools-installed

build: $(BUILD)/build.ninja
	@meson compile -C $(BUILD) >/dev/null || meson compile -C $(BUILD)

$(ASAN)/build.ninja: $(STAMPS)/deb
	@if [ -f $@ ]; then touch $@; else meson setup $(ASAN) --buildtype=debug -Dwerror=true \
	    -Db_sanitize=address,undefined -Db_lundef=false -Dc_args=-fno-sanitize-recover=all; fi

build-asan: $(ASAN)/build.ninja
	@meson compile -C $(ASAN) >/dev/null || meson compile -C $(ASAN)

run: build $(VENV)/.installed
	./$(BUILD)/dem2d $(HEADLINE) -o $(HEADLINE_DIR) --force
	$(PY) -m dem2d_analysis hydrate-texture $(HEADLINE_DIR) --png $(HEADLINE_DIR)/final.png

test: build build-asan $(VENV)/.installed $(VENV)/.tools-installed
	meson test -C $(BUILD) --print-errorlogs
	meson test -C $(ASAN) --print-errorlogs
	$(PY) -m pytest
	@# the hostile-input and failure tests again on the sanitizer build (leaks included)
	DEM2D=$(ASAN)/dem2d DEM2D_SANITIZED=1 $(PY) -m pytest -q $(HOSTILE_TESTS)

bench: build $(VENV)/.installed
	$(PY) bench/bench.py

# every campaign of both parts of the paper (configs/campaigns/Makefile; in
# parallel under make -j), then every figure into docs/figures and the numbers
# into docs/paper_results.md (docs/reproduction.md says how long it takes).
# OUT=DIR puts the runs into DIR (default configs/campaigns/runs); a relative
# DIR is relative to where make was started (the shell's $PWD under make -C,
# else this checkout), made absolute here before make -C would read it from
# configs/campaigns. One with a space goes on as it was given, for
# configs/campaigns/Makefile to refuse, naming it.
CAMPAIGN_OUT := $(if $(filter 1,$(words $(OUT))),$(abspath $(if $(filter /%,$(OUT)),,$(if $(and \
    $(filter /%,$(PWD)),$(wildcard $(PWD)/.)),$(PWD),$(CURDIR))/)$(OUT)))
paper: build $(VENV)/.installed
	$(MAKE) -C configs/campaigns $(if $(CAMPAIGN_OUT),OUT=$(CAMPAIGN_OUT)) shells blocks cutoff probe du_nouy slab slab-reference capillary hydrate texture
	$(MAKE) -C configs/campaigns $(if $(CAMPAIGN_OUT),OUT=$(CAMPAIGN_OUT)) texture TEX_PMAX=1e6
	$(PY) -m dem2d_analysis.paper $(or $(CAMPAIGN_OUT),configs/campaigns/runs) docs

# the documents generated from the engine's tables: every configuration key,
# the man page docs/dem2d.1, and the columns of energy.csv in docs/output.md
# (a test keeps them in sync)
docs: build
	python3 docs/generate.py ./$(BUILD)/dem2d

clean:
	rm -rf $(BUILD) $(ASAN) $(STAMPS) runs
