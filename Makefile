# Two entry points do all set-up on a fresh machine (see README "Quickstart"):
#   make demo   -- builds .venv, installs the project, reproduces two paper experiments (small)
#   make test   -- builds .venv, installs the project, runs the test suite
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin

.PHONY: demo test test-dispatch bench install clean clean-cache

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	# torch first, pinned: the CPU wheel; an unpinned torch would pull a multi-GB CUDA build
	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e ".[rl,ray,torchrl,rllib,media,design,dev]"
	touch $@

install: $(VENV)/.installed

demo: $(VENV)/.installed
	$(BIN)/swarm-chem reproduce water methane --runs 4 --steps 3000 --out runs/quickstart

test: $(VENV)/.installed
	$(BIN)/python -m pytest -q -n auto --dist worksteal

# the pinned trajectories under every CPU-dispatch switch (glibc hwcaps, numpy's dispatch,
# numba's generic target): the same bits on any x86-64 (see README "Deterministic")
test-dispatch: $(VENV)/.installed
	$(BIN)/python tests/dispatch_knobs.py

bench: $(VENV)/.installed
	$(BIN)/python benchmarks/bench_step.py
	$(BIN)/python benchmarks/bench_env.py

# numba's on-disk cache does not notice edits to functions inlined from other modules: after
# changing swarm_chem_env/physics, drop it (a fresh install never has one)
clean-cache:
	find swarm_chem_env -name '*.nbi' -delete -o -name '*.nbc' -delete

clean: clean-cache
	rm -rf $(VENV) runs
