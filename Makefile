# electrograsp: every target installs what it needs first, so a fresh machine needs only python3.11 and make.
PYTHON ?= python3.11
VENV   ?= .venv
PY      = $(VENV)/bin/python
STAMP   = $(VENV)/.installed
# Numba compiles kernels once and keeps them here, so repeated runs start fast.
export NUMBA_CACHE_DIR ?= $(CURDIR)/.cache/numba
# Charge solves and bakes are cached per checkout, so a fresh clone starts cold (like CI).
export ELECTROGRASP_CACHE ?= $(CURDIR)/.cache/electrograsp
export MPLBACKEND = Agg
# The same numbers on every x86-64 host with AVX2: numpy's AVX-512 loops and OpenBLAS's per-CPU kernels round
# differently from the AVX2 ones, and the report's chaotic grasp simulations amplify a last bit (an AVX-512 host
# and one without gave bundled rates 1-3 trials of 10 apart). Pinning changes nothing on a host without AVX-512.
ifeq ($(shell grep -qw avx2 /proc/cpuinfo 2>/dev/null && echo yes),yes)
export NPY_DISABLE_CPU_FEATURES ?= AVX512F AVX512CD AVX512_KNL AVX512_KNM AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR
export OPENBLAS_CORETYPE ?= Haswell
endif

.PHONY: help install test demo bench benchquick lint data lock clean

help:  ## list the targets
	@grep -E '^[a-z]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  %-8s %s\n", $$1, $$2}'

# constraints.txt pins every dependency to the versions the measured numbers were taken with (make lock).
$(STAMP): setup.cfg pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e '.[test]'
	touch $(STAMP)

install: $(STAMP)  ## create .venv and install the package (editable) with its test extras

test: $(STAMP)  ## run the test suite
	$(PY) -m pytest -q

demo: $(STAMP)  ## run the main job on bundled data, headless; results in out/
	$(VENV)/bin/electrograsp demo -o out

bench: $(STAMP)  ## run the benchmarks (with bempp-cl and pinocchio as peers); JSON results in out/bench/
	$(PY) -m pip install --quiet -c constraints.txt 'bempp-cl==0.4.2' 'pin==4.0.0' 'crocoddyl==3.2.1' || echo "a peer is unavailable: its comparison is skipped"
	$(PY) bench/run.py -o out/bench

benchquick: $(STAMP)  ## benchmark smoke run (about 30 s, no peers); JSON results in out/bench-quick/
	$(PY) bench/run.py --quick -o out/bench-quick

data: $(STAMP)  ## regenerate the bundled sample captures and sessions in eg/data/
	$(PY) eg/data/regenerate.py

lint: $(STAMP)  ## ruff over the whole tree
	$(VENV)/bin/ruff check .

lock: $(STAMP)  ## re-pin constraints.txt to the venv's versions (after upgrading them on purpose; re-measure)
	{ sed -n '/^#/p' constraints.txt; $(PY) -m pip freeze --exclude-editable; } > constraints.txt.tmp
	mv constraints.txt.tmp constraints.txt

clean:  ## remove caches and outputs (keeps .venv)
	rm -rf out .cache .pytest_cache .hypothesis
