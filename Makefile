# peglearn-repro. Bare `make` lists the targets. Every target builds .venv from
# environment.lock first (stamp file), so a fresh clone needs only python3.
SHELL := /bin/bash
.DEFAULT_GOAL := help

PYTHON3  ?= python3
VENV     := .venv
PY       := $(VENV)/bin/python
STAMP    := $(VENV)/.installed
NOTEBOOKS := $(sort $(wildcard notebooks/*.ipynb))
# `make reproduce NOTEBOOK=03` runs only notebooks whose name starts with 03.
NOTEBOOK ?=
PEG_BUDGET ?= full

# Print what runs and, at the end, how long it took.
define timed
	@echo ">>> $(1)"; start=$$(date +%s); set -o pipefail; $(2); rc=$$?; \
	echo ">>> $(1): $$([ $$rc = 0 ] && echo done || echo FAILED) in $$(( $$(date +%s) - start )) s"; exit $$rc
endef

.PHONY: help setup lint test test-unit test-notebooks reproduce bench lock clean

help: ## list the targets
	@echo "peglearn-repro targets:"
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/^([a-z-]+):.*## (.*)/  make \1\t\2/' | expand -t 24

setup: $(STAMP) ## build .venv from environment.lock (hash-checked) and install peg_utils

# INSTALLER=uv (default) installs environment.lock with uv, itself hash-pinned in bootstrap.lock: the same pins
# and hashes as pip, in about a third of the time. If uv cannot (say, an index folder it cannot read), pip does.
# Bytecode: tools/compile_bytecode.py compiles what the tests and notebooks import (about a third of the lock's
# files) after the install, with bytecode writing allowed even where PYTHONDONTWRITEBYTECODE is set. Compiling
# every file at install (uv's --compile-bytecode) took most of the setup; compiling lazily, on first import, made
# the test processes started together compile the same modules (and, with that variable set, in every run).
# INSTALLER=pip uses pip only.
INSTALLER ?= uv
PIP := $(PY) -m pip install --quiet --disable-pip-version-check
# pip's note on each index folder that lacks a package is noise here.
NO_FOLDER_NOTES := 2>&1 | { grep -v "is ignored: it is neither a file nor a directory" || true; }
PIP_LOCK := $(PIP) --require-hashes -r environment.lock $(NO_FOLDER_NOTES)
UV := $(VENV)/bin/uv pip install --quiet --python $(PY)
UV_LOCK := $(PIP) --require-hashes -r bootstrap.lock $(NO_FOLDER_NOTES) && \
  $(UV) --require-hashes --index-strategy unsafe-best-match -r environment.lock
INSTALL_LOCK := $(if $(filter uv,$(INSTALLER)),\
  { $(UV_LOCK) || { echo "uv could not install environment.lock: pip installs it"; $(PIP_LOCK); }; },$(PIP_LOCK))
# peg_utils itself, editable: uv took 2.3 s where pip took 7.3 (one run each, beside a training run).
EDITABLE := --no-deps --no-build-isolation -e .
INSTALL_EDITABLE := $(if $(filter uv,$(INSTALLER)),{ $(UV) $(EDITABLE) || $(PIP) $(EDITABLE); },$(PIP) $(EDITABLE))

$(STAMP): environment.lock bootstrap.lock pyproject.toml
	$(call timed,setup: $(VENV) from environment.lock ($(INSTALLER)), \
	  $(PYTHON3) -m venv $(VENV) && $(INSTALL_LOCK) && $(INSTALL_EDITABLE) && \
	  env -u PYTHONDONTWRITEBYTECODE $(PY) tools/compile_bytecode.py && \
	  touch $(STAMP))

lint: $(STAMP) ## ruff (pyproject.toml's rules) over peg_utils/, tests/, the data scripts, tools/ and conftest.py
	$(call timed,lint: ruff check, $(VENV)/bin/ruff check peg_utils tests data tools conftest.py)

test: lint $(STAMP) ## lint, then the unit/property tests and nbval on the notebooks at PEG_BUDGET=fast, in one session
	$(call timed,test: pytest tests and nbval at PEG_BUDGET=fast, \
	  PEG_BUDGET=fast PEG_JOBS=1 MPLBACKEND=Agg $(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadgroup \
	    --nbval-lax --nbval-current-env $(NOTEBOOKS) tests)

# pytest-xdist workers, one per core by default; TEST_WORKERS=0 runs everything in one process.
# `make test` runs the tests and the notebooks in one pytest session, so a worker done with its share of one
# goes on with the other: each notebook's cells are one xdist group (conftest.py), kept in order on one worker,
# and the notebooks are collected first, so the long ones start first and the unit tests fill in around them.
# The unit tests see neither PEG_BUDGET nor PEG_JOBS (tests/conftest.py).
TEST_WORKERS ?= auto

test-unit: $(STAMP) ## pytest tests/ only (TEST_WORKERS processes, default one per core)
	$(call timed,test-unit: pytest tests, $(PY) -m pytest -q -n $(TEST_WORKERS) tests)

# --dist loadscope keeps each notebook's cells, in order, in one worker (one kernel per notebook).
# PEG_JOBS=1: a notebook's own training jobs run in its kernel, as the workers already fill the cores
# (no joblib workers to start per notebook: 164 s against 177 s, median of 3 runs each, in turn, beside two MiR runs).
test-notebooks: $(STAMP) ## nbval over notebooks/*.ipynb at PEG_BUDGET=fast (one notebook per worker)
	$(call timed,test-notebooks: nbval at PEG_BUDGET=fast, \
	  if [ -z "$(NOTEBOOKS)" ]; then echo "no notebooks yet: nothing to check"; \
	  else PEG_BUDGET=fast PEG_JOBS=1 MPLBACKEND=Agg $(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadscope \
	         --nbval-lax --nbval-current-env $(NOTEBOOKS); fi)

reproduce: $(STAMP) ## run the notebooks at PEG_BUDGET (default full, in place; refuses uncommitted code); results/summary.md, claims.md, README table
	$(call timed,reproduce (PEG_BUDGET=$(PEG_BUDGET)), \
	  if [ -z "$(NOTEBOOKS)" ]; then echo "no notebooks yet: nothing to run"; \
	  else PEG_BUDGET=$(PEG_BUDGET) $(PY) -m peg_utils.repro run \
	         $(if $(NOTEBOOK),--only $(NOTEBOOK)) $(NOTEBOOKS) && \
	       PEG_BUDGET=$(PEG_BUDGET) $(PY) -m peg_utils.repro summary $(if $(filter full,$(PEG_BUDGET)),--readme); fi)

bench: $(STAMP) ## benchmark learn_graph (speed-up vs the literal loop, memory); writes results/bench.json
	$(call timed,bench, $(PY) -m peg_utils.bench)

LOCK_COMPILE := /tmp/peg-lock-venv/bin/pip-compile --quiet --generate-hashes --allow-unsafe --strip-extras --no-header

lock: ## recompile environment.lock from requirements.in and bootstrap.lock from bootstrap.in (needs the package index)
	$(call timed,lock, \
	  $(PYTHON3) -m venv /tmp/peg-lock-venv && /tmp/peg-lock-venv/bin/pip install --quiet pip-tools && \
	  $(LOCK_COMPILE) -o environment.lock requirements.in && $(LOCK_COMPILE) -o bootstrap.lock bootstrap.in)

clean: ## remove .venv and caches (never results/ or data/)
	$(call timed,clean, rm -rf $(VENV) .pytest_cache .hypothesis build *.egg-info; \
	  find . -name __pycache__ -type d -prune -exec rm -rf {} +)
