# Two entry points do all set-up on a fresh machine (see README "Quickstart"):
#   make demo   -- builds .venv, installs the project, reproduces two paper experiments (small)
#   make test   -- builds .venv, installs the project, runs the test suite
PYTHON ?= python3
VENV ?= .venv
TORCH_INDEX ?=
BIN := $(VENV)/bin

.PHONY: demo test test-dispatch bench install docs clean clean-cache

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	# torch first, pinned. Without an index this is the CPU wheel only where pip finds one locally
	# (as in CI); on a stock PyPI set-up pass TORCH_INDEX=https://download.pytorch.org/whl/cpu,
	# or an unpinned/plain torch pulls a multi-GB CUDA build (see README "Install")
	$(BIN)/python -m pip install --quiet torch==2.13.0 $(if $(TORCH_INDEX),--index-url $(TORCH_INDEX))
	$(BIN)/python -m pip install --quiet -e ".[rl,ray,torchrl,rllib,media,design,dev,docs,marl]"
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

# the documentation site, warnings as errors (docs/conf.py; pages generated from the code first)
docs: $(VENV)/.installed
	$(BIN)/python -m sphinx -E -W --keep-going -q -b html docs docs/_build/html

bench: $(VENV)/.installed
	$(BIN)/python benchmarks/bench_step.py
	$(BIN)/python benchmarks/bench_env.py

# numba's on-disk cache does not notice edits to functions inlined from other modules: after
# changing swarm_chem_env/physics, drop it (a fresh install never has one)
clean-cache:
	find swarm_chem_env -name '*.nbi' -delete -o -name '*.nbc' -delete

clean: clean-cache
	rm -rf $(VENV) runs docs/_build docs/_generated
