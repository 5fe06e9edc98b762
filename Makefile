# knotfix — designs knot-tying fixtures. `make help` lists the targets.
SHELL := bash
.SHELLFLAGS := -eu -o pipefail -c
.DELETE_ON_ERROR:
MAKEFLAGS += --warn-undefined-variables --no-builtin-rules
.DEFAULT_GOAL := help

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
KNOTS := $(sort $(basename $(notdir $(filter-out knots/defaults.yaml,$(wildcard knots/*.yaml)))))

# The venv is made on first use and re-made when the pins change.
$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check -c constraints.txt -e '.[test]'
	$(PY) -m compileall -q pipeline  # an editable install is not compiled; every build would compile it
	touch $@

.PHONY: help
help: ## list the targets
	@grep -E '^[a-zA-Z/%_.<>-]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/:.*## /\t/' | expand -t 18

.PHONY: venv
venv: $(STAMP) ## create .venv and install the project

# The pipeline's own cache decides what to recompute, so the target always runs.
build/%: $(STAMP) FORCE ## build/<knot>: design the fixtures of knots/<knot>.yaml
	$(PY) -m pipeline build $*

.PHONY: all
all: $(addprefix build/,$(KNOTS)) ## build every knot in knots/ (use -j2 for parallel)

# Print time and filament come from PrusaSlicer, after the build and outside it: the build
# never needs a slicer. `make slice` slices every knot already built (or KNOTS="a b").
.PHONY: slice
slice: $(STAMP) ## build/<knot>/slicer-report.json for every built knot (or KNOTS="a b"): prusa-slicer's time and filament
	$(PY) -m pipeline.slicer $(if $(filter command line,$(origin KNOTS)),$(KNOTS),--all-built)

slice/%: $(STAMP) FORCE ## slice/<knot>: build/<knot>/slicer-report.json of one built knot
	$(PY) -m pipeline.slicer $*

# Two workers (pytest-xdist), a test file per worker: module fixtures are built once.
TEST_JOBS ?= 2
.PHONY: lint
lint: $(STAMP) ## ruff (rules in pyproject.toml: pyflakes, syntax errors, mutable defaults)
	$(VENV)/bin/ruff check pipeline tests bench tools

.PHONY: test
test: lint ## run the linter, then the test suite (TEST_JOBS workers, default 2)
	$(PY) -m pytest -n $(TEST_JOBS) --dist loadgroup

# The edit loop: the loader, the diagram, the geometry and the cache rules (on the tiny test
# knot of tests/knots/), without the tests marked slow; no knot's printed pieces are built.
FAST_TESTS := tests/test_loader.py tests/test_diagram.py tests/geom tests/test_dag.py
.PHONY: test-fast
test-fast: $(STAMP) ## the fast tests (≤ 2 min): loader, diagram, geometry, cache rules on a tiny knot
	$(PY) -m pytest -n $(TEST_JOBS) --dist loadgroup -m "not slow" $(FAST_TESTS)

# The fuzzer runs in `make test` with a fixed budget and seed; this runs a larger budget from a
# random seed (printed, so a failure can be replayed: make fuzz FUZZ_SEED=<seed>).
FUZZ_EXAMPLES ?= 3000
.PHONY: fuzz
fuzz: $(STAMP) ## fuzz the loader, schema and diagram: FUZZ_EXAMPLES (3000) mutants from a random, printed FUZZ_SEED
	@seed="$${FUZZ_SEED:-$$($(PYTHON) -c 'import random; print(random.randrange(2**32))')}"; \
	echo "fuzz: $(FUZZ_EXAMPLES) examples, seed $$seed (replay: make fuzz FUZZ_SEED=$$seed)"; \
	KNOTFIX_FUZZ_SEED="$$seed" KNOTFIX_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) \
	  $(PY) -m pytest tests/test_fuzz.py -p no:cacheprovider --hypothesis-show-statistics -q

.PHONY: bench
bench: $(STAMP) ## run the benchmarks (speed targets live here, not in tests)
	$(PY) bench/run.py

.PHONY: golden
golden: $(STAMP) ## regenerate tests/golden/ (commit with a message saying what changed)
	$(PY) -m pipeline golden

.PHONY: clean
clean: ## remove build/ (outputs and cache)
	rm -rf build

.PHONY: distclean
distclean: clean ## remove build/ and .venv/
	rm -rf $(VENV)

.PHONY: FORCE
FORCE:
