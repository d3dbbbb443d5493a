# Two commands for a newcomer: `make repro` (the whole pipeline) and `make test` (the whole suite).
SHELL := /bin/bash
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
PLOTS_PAGE := $(VENV)/share/preempt/dvc_plots.html
# Use the offline mirror beside the project when there is one and the user named none.
MIRROR_DEFAULT := $(abspath ../shared/datasets)
export PREEMPT_DATA_MIRROR ?= $(if $(wildcard $(MIRROR_DEFAULT)),$(MIRROR_DEFAULT),)
export MUJOCO_GL ?= egl
# Stages call `preempt`, `dvc` and friends from the project's environment.
export PATH := $(abspath $(BIN)):$(PATH)

.PHONY: install repro repro-paper paper-stages remote test check lint format bench golden golden-machine clean-venv

install: $(STAMP) $(PLOTS_PAGE)

$(STAMP): pyproject.toml constraints.txt
	@command -v dot >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing graphviz from Debian's packages"; \
	    (apt-get install -y -q graphviz >/dev/null 2>&1 || \
	     (apt-get update -q >/dev/null && apt-get install -y -q graphviz >/dev/null)) || \
	     echo "warning: could not install graphviz; figures that need 'dot' will fail"; \
	  else echo "warning: graphviz 'dot' missing; install it (apt-get install graphviz)"; fi; }
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	# torch first and exactly: the CPU build on disk; constraints pin everything else.
	$(BIN)/pip install -q -c constraints.txt torch==2.13.0
	$(BIN)/pip install -q -c constraints.txt -e '.[dev]'
	touch $(STAMP)

# `dvc plots show`'s page with Vega, Vega-Lite and Vega-Embed inlined, so it draws offline
# (.dvc/config plots.html_template): pinned npm tarballs, fetched with npm (Debian's
# package where missing) and checked by preempt.offline_plots.
$(PLOTS_PAGE): src/preempt/offline_plots.py src/preempt/offline_plots.html | $(STAMP)
	@command -v npm >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing npm from Debian's packages"; \
	    (apt-get install -y -q npm >/dev/null 2>&1 || \
	     (apt-get update -q >/dev/null && apt-get install -y -q npm >/dev/null)) || \
	     echo "warning: could not install npm"; \
	  else echo "warning: npm missing; install it (apt-get install npm)"; fi; }
	$(BIN)/python -m preempt.offline_plots --out $@ --tarballs $(VENV)/share/preempt/npm

repro: $(STAMP)
	$(BIN)/dvc repro

# The paper's path without the ablation, zoo and simulator branches: fetch ... detect,
# makespan, report (reading those branches' committed metrics) and the figures that need no
# branch, computed from dvc.yaml's graph by preempt.paper_path. DVC has no stage groups:
# `dvc repro -s` runs exactly these stages, in this order, each only if changed.
# `make repro-paper REPRO_FLAGS=--dry`; as an experiment: dvc exp run -s $$(make -s paper-stages)
PAPER_STAGES = $(shell $(BIN)/python -m preempt.paper_path)
REPRO_FLAGS ?=

repro-paper: $(STAMP)
	$(BIN)/dvc repro $(REPRO_FLAGS) -s $(PAPER_STAGES)

paper-stages:
	@echo $(PAPER_STAGES)

# Point this clone at the team's DVC remote (docs/remote.md): the URL goes to the git-ignored
# .dvc/config.local; endpoint and credentials stay in the AWS_* environment variables.
remote:
	@test -n "$(PREEMPT_DVC_URL)" || { echo "usage: make remote PREEMPT_DVC_URL=s3://BUCKET/PREFIX (or ssh://HOST/PATH, or /a/directory)"; exit 2; }
	$(BIN)/dvc remote modify --local storage url "$(PREEMPT_DVC_URL)"
	$(BIN)/dvc remote list

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

# everything: what CI runs. Two pytest-xdist workers, whole modules each (tests/conftest.py
# starts the longest first; xdist keeps that order), one torch/BLAS thread per worker so
# the two never oversubscribe the cores; `make test TEST_WORKERS=0` runs in one process.
TEST_WORKERS ?= 2
TEST_THREADS := OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
XDIST = $(if $(filter 0,$(TEST_WORKERS)),,-n $(TEST_WORKERS) --dist loadfile --no-loadscope-reorder)
test: lint $(PLOTS_PAGE)
	$(TEST_THREADS) $(BIN)/pytest $(XDIST)

# the fast lane while working: lint + every test not marked slow
check: lint
	$(TEST_THREADS) $(BIN)/pytest -m "not slow" -q $(XDIST)

# Rewrite tests/golden_ci_outputs.json from a CI-sized `dvc repro` in a throw-away copy: the
# output hashes that `make test` compares byte for byte. Commit it with the change of results.
golden: $(STAMP)
	PREEMPT_UPDATE_GOLDEN=1 $(TEST_THREADS) $(BIN)/pytest -q -p no:xdist tests/test_pipeline_real.py -k golden

# The same results on another CPU (its float kernels round differently, decision 0043): add
# this machine's set of hashes to the golden file, keeping the main set.
golden-machine: $(STAMP)
	PREEMPT_UPDATE_GOLDEN=machine $(TEST_THREADS) $(BIN)/pytest -q -p no:xdist tests/test_pipeline_real.py -k golden

bench: $(STAMP)
	$(BIN)/python -m benchmarks

# The notebooks in JupyterLab, on the project's venv kernel; it prints the URL to open
# (`make notebook NOTEBOOK_FLAGS=--no-browser` where there is no browser). Jupyter refuses
# root without --allow-root; containers often run as root.
.PHONY: notebook
NOTEBOOK_FLAGS ?=
notebook: $(STAMP)
	$(BIN)/jupyter lab $(if $(filter 0,$(shell id -u)),--allow-root) $(NOTEBOOK_FLAGS) notebooks/

clean-venv:
	rm -rf $(VENV)
