# Two commands for a newcomer: `make repro` (the whole pipeline) and `make test` (the whole suite).
SHELL := /bin/bash
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# Use the offline mirror beside the project when there is one and the user named none.
MIRROR_DEFAULT := $(abspath ../shared/datasets)
export PREEMPT_DATA_MIRROR ?= $(if $(wildcard $(MIRROR_DEFAULT)),$(MIRROR_DEFAULT),)
export MUJOCO_GL ?= egl
# Stages call `preempt`, `dvc` and friends from the project's environment.
export PATH := $(abspath $(BIN)):$(PATH)

.PHONY: install repro repro-paper paper-stages remote test check lint format bench clean-venv

install: $(STAMP)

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

repro: $(STAMP)
	$(BIN)/dvc repro

# The paper's path without the ablation, zoo and simulator branches (DVC has no stage
# groups: `dvc repro -s` runs exactly these stages, in this order, each only if changed).
# report reads those branches' committed metrics. Figures of the branches are left out.
# `make repro-paper REPRO_FLAGS=--dry`; in an experiment: dvc exp run -s $$(make -s paper-stages)
PAPER_STAGES := fetch preprocess experiment_stats train detect makespan report \
	fig1_sequence fig2a_mdp_reactive fig2b_mdp_preemptive fig2c_timeline fig2d_timing_confusion \
	fig3a_mjp_reactive fig3b_mjp_preemptive fig4a_setup fig4b_network fig4c_behavior_tree \
	fig5a_unclassified fig5b_true_negative fig5c_false_positive fig5abc_detector_traces \
	fig5d_makespan_histogram fig6_sweep fig_training_curves fig_model_vs_experiment \
	fig_adoption_decision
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

# everything: what CI runs
test: lint
	$(BIN)/pytest

# the fast lane while working: lint + every test not marked slow
check: lint
	$(BIN)/pytest -m "not slow" -q

bench: $(STAMP)
	$(BIN)/python -m benchmarks

clean-venv:
	rm -rf $(VENV)
