# Two entry points for a fresh clone (see README):
#   make run    - the main job
#   make test   - the whole test suite
# Both create the project venv (.venv) with the pinned versions first.  For contributors:
#   make test-fast - no ROS, no slow tests (CONTRIBUTING.md); make test-ros - the node tests
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test test-fast test-ros venv bench lock clean

# Two test processes (pytest-xdist, docs/decisions/033-two-test-workers.md): much of a node test is waiting
# on wall-clock pacing and DDS, so two of them share 2 cores well.  TEST_WORKERS=0 runs in one process.
TEST_WORKERS ?= 2
PYTEST := ROS_PYTHON_CHECK_FIELDS=1 $(BIN)/python -m pytest -n $(TEST_WORKERS) --dist worksteal

$(STAMP): requirements/lock.txt setup.py setup.cfg
	$(PYTHON) -m venv $(VENV)
	@# --no-compile: Python byte-compiles a module when it is first imported, so the install skips the
	@# thousands of dependency modules nothing imports (20 s of a fresh install; decision 033)
	$(BIN)/python -m pip install --quiet --no-compile --disable-pip-version-check -r requirements/top.txt -c requirements/lock.txt
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	@# the numba kernels, compiled now rather than silently on the first run (about a minute cold)
	$(BIN)/python -m bearingless_ros compile
	touch $(STAMP)

venv: $(STAMP)

# The rotor node on the BO-105/BMR model with its default inputs (spin-up to the nominal
# 425 RPM in 6 s, the model's 100 N tip load): 8 simulated seconds, as fast as the machine allows,
# recorded to runs/bo105_bmr.mcap; prints a summary at the end.
run: $(STAMP)
	@mkdir -p runs
	ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST $(BIN)/python -m bearingless_ros.ros.node --ros-args \
	    --params-file config/rotor_node.yaml -p duration:=8.0 -p pacing:=0.0 \
	    -p record_path:=runs/bo105_bmr.mcap

test: $(STAMP)
	$(PYTEST) $(PYTEST_ARGS)

# The markers are declared in pytest.ini; test/project/test_test_habits.py checks that node tests carry `ros`.
test-fast: $(STAMP)
	$(PYTEST) -m "not ros and not slow" $(PYTEST_ARGS)

test-ros: $(STAMP)
	$(PYTEST) -m ros $(PYTEST_ARGS)

bench: $(STAMP)
	$(BIN)/python bench/run.py

lock:
	rm -rf /tmp/bearingless_lock && $(PYTHON) -m venv /tmp/bearingless_lock
	/tmp/bearingless_lock/bin/pip install -r requirements/top.txt
	{ echo "# Constraints for the project venv: exact versions of its whole closure (used with -c;"; \
	  echo "# some names are distributions bundled inside the ROS wheels). Regenerate: make lock"; \
	  /tmp/bearingless_lock/bin/pip freeze --all; } > requirements/lock.txt

clean:
	rm -rf $(VENV) build install log
