# grasp_planner_ros: two commands on a fresh machine (see README).
#   make run   set up .venv when needed, then run the main job on the embedded default
#   make test  set up when needed, then run every test
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT := out

.PHONY: setup run test bench lint clean

$(STAMP): requirements.txt setup.py
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps -e .
	touch $@

setup: $(STAMP)

run: setup
	mkdir -p $(OUT)
	$(VENV)/bin/grasp-planner plan --hand sah_right \
	    --object grasp_planner_ros/resources/objects/mug.obj \
	    --positions 60 --orientations 60 --cache-dir $(OUT)/cache -o $(OUT)/mug_sah_right.json
	$(VENV)/bin/grasp-planner show $(OUT)/mug_sah_right.json --top 10

test: setup
	$(PY) -m pytest -q

bench: setup
	$(PY) benchmarks/bench_planner.py

lint: setup
	$(PY) -m pytest -q test/test_lint.py

clean:
	rm -rf $(OUT) build install log
