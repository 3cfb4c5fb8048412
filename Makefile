# grasp_planner_ros: two commands on a fresh machine (see README).
#   make run   set up .venv when needed, start the node with config/default.yaml, print the
#              sorted grasp list a demo client gets back, stop the node
#   make test  set up when needed (and, once, the real ROS 2 CLI, launch and moveit_msgs
#              from ../shared/ros_sources for the tests), then run every test
PYTHON ?= python3
VENV := .venv
AVENV := $(abspath $(VENV))
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
ROS_SOURCES ?= ../shared/ros_sources
TOOLS := $(VENV)/.ros_tools
OUT := out
INTERFACES := $(wildcard msg_defs/msg/*.msg msg_defs/srv/*.srv msg_defs/action/*.action)
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: setup tools run test bench lint clean

$(STAMP): requirements.txt requirements-core.txt requirements-build.txt setup.py setup.cfg \
          grasp_planner_ros/core/search/contact_search/placer.cpp \
          grasp_planner_ros/core/search/contact_search/candidates.cpp \
          grasp_planner_ros/core/search/models/inside.cpp \
          grasp_planner_ros/core/selection/point_tests.cpp \
          msg_defs/CMakeLists.txt \
          msg_defs/package.xml $(INTERFACES)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt -r requirements-build.txt
	AMENT_PREFIX_PATH=$(AVENV) CMAKE_PREFIX_PATH=$(AVENV) PATH=$(AVENV)/bin:$$PATH \
	  $(VENV)/bin/colcon --log-base log build --base-paths msg_defs --merge-install \
	  --install-base $(AVENV) --build-base build \
	  --cmake-args -DPython3_EXECUTABLE=$(AVENV)/bin/python -DBUILD_TESTING=OFF
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	$(PY) tools/register_ament.py $(VENV)
	touch $@

setup: $(STAMP)

# The real ROS 2 tools the tests drive the node with (several minutes, once).
$(TOOLS): $(STAMP) requirements-tools.txt tools/install_ros_tools.sh
	@test -d $(ROS_SOURCES) || { echo "make: $(ROS_SOURCES): not found (the upstream ROS 2" \
	  "sources the tests install; set ROS_SOURCES=...)" >&2; exit 2; }
	tools/install_ros_tools.sh $(ROS_SOURCES) $(VENV)
	touch $@

tools: $(TOOLS)

run: setup
	mkdir -p $(OUT)
	$(VENV)/bin/grasp_planner_node --ros-args --params-file config/default.yaml \
	    -p cache_dir:=$(OUT)/cache -p record_path:=$(OUT)/run.mcap > $(OUT)/node.log 2>&1 & \
	node=$$!; \
	$(VENV)/bin/grasp_planner_demo --object mug --count 10 --timeout 300; rc=$$?; \
	kill -INT $$node; wait $$node; \
	echo "node log: $(OUT)/node.log, recording: $(OUT)/run.mcap"; exit $$rc

test: setup $(TOOLS)
	$(PY) -m pytest -q --durations=25

bench: setup
	$(PY) benchmarks/bench_horse.py
	$(PY) benchmarks/bench_planner.py
	$(PY) benchmarks/bench_node.py
	$(PY) benchmarks/bench_cold_start.py
	$(PY) benchmarks/bench_selection.py
	$(PY) benchmarks/bench_load.py
	$(PY) benchmarks/bench_physics.py
	$(PY) benchmarks/bench_pick.py
	$(PY) benchmarks/bench_pick.py --hands sah_right allegro_right --supports 4 --squeeze-force 10
	$(PY) benchmarks/bench_pick.py --hands sah_right allegro_right --supports 8 \
		--squeeze-force 7.5 --pick-checks 2 --table-press 0.01 --shapes tuning test shipped
	$(PY) benchmarks/bench_pick.py --hands sah_right allegro_right --clutter 60 --supports 8 \
		--squeeze-force 7.5 --pick-checks 2 --table-press 0.01 --frames-scale 2 \
		--check-answers 20
	$(PY) benchmarks/bench_cloud.py --shapes shipped test --table-press 0.01 \
		--hand-frames allegro_right=120x120 --first-frames allegro_right=40x40
	$(PY) benchmarks/bench_batch.py

lint: setup
	$(PY) -m pytest -q test/test_lint.py

clean:
	rm -rf $(OUT) build log
