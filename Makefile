# ampsphere: two commands set everything up on a fresh machine and do the work.
#   make demo   set up what is missing, then reproduce the paper's experiments: out/report.html
#   make test   set up what is missing, then run lint and the whole test suite
# Setup is idempotent: with nothing changed it is a no-op that takes well under a second.

SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
.DEFAULT_GOAL := help
.DELETE_ON_ERROR:

VENV       := .venv
DEPS_STAMP := $(VENV)/.ampsphere-deps
# Every process the project starts runs in this environment (venv, workspace, LOCALHOST DDS).
IN_ENV     := source tools/env.sh &&

.PHONY: help setup demo test lint bench clean distclean constraints

help:
	@echo "make demo    set up what is missing, then reproduce the paper's experiments (out/report.html)"
	@echo 'make test    set up what is missing, then run lint and the whole test suite'
	@echo 'make bench   set up what is missing, then run the benchmarks (out/bench.json)'
	@echo 'make setup   only set up: venv, pinned wheels, wheel fixes, colcon build'
	@echo 'make lint    ROS Python style checks (ruff, configured like ament_flake8/pep257)'
	@echo 'make clean   remove the colcon build, install and log trees'
	@echo 'make distclean   also remove the venv'

$(DEPS_STAMP): requirements.txt constraints.txt tools/setup_venv.sh tools/fix_wheel_cmake.py
	tools/setup_venv.sh
	touch $@

setup: $(DEPS_STAMP)
	@tools/build_ws.sh

demo: setup
	@$(IN_ENV) ./ampsphere demo

test: setup
	@$(IN_ENV) tools/run_tests.sh

lint: setup
	@$(IN_ENV) ruff check .

bench: setup
	@$(IN_ENV) ./ampsphere bench
	@# the property-based tests (marker fuzz) at length: hypothesis profile 'bench'
	@$(IN_ENV) python3 -m pytest -q -m fuzz --hypothesis-profile=bench -o timeout=1800

# Re-resolve the pins after editing requirements.txt (on a machine with the registries).
constraints:
	rm -rf /tmp/ampsphere-constraints-venv
	python3 -m venv /tmp/ampsphere-constraints-venv
	_ROS_WHEELS_BOOTSTRAP_COMPLETE=1 /tmp/ampsphere-constraints-venv/bin/pip install -q -r requirements.txt
	{ echo '# Every package of the project venv at the exact version CI tested (pip freeze of a venv'; \
	  echo '# built from requirements.txt). Regenerate with: make constraints'; \
	  _ROS_WHEELS_BOOTSTRAP_COMPLETE=1 /tmp/ampsphere-constraints-venv/bin/pip freeze --all; } > constraints.txt
	rm -rf /tmp/ampsphere-constraints-venv

clean:
	rm -rf ros2_ws/build ros2_ws/install ros2_ws/log

distclean: clean
	rm -rf $(VENV)
