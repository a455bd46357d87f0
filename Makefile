# tref6_ros: every target installs what it needs, idempotently, on a fresh Debian 12 / Ubuntu 24.04.
#   make demo   the main job
#   make test   the whole test suite (make test-core: the library alone, no ROS graph, a few minutes)
#   make bench  the benchmarks (results under bench/results/)

SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.tref6-installed
REQS := requirements.txt requirements-ros.txt requirements-dev.txt requirements-grounded-sam.txt \
  requirements-build.txt
# The test-only control_msgs stand-in (test/interfaces/control_msgs), built into the venv once.
CONTROL_MSGS := $(VENV)/.tref6-control-msgs
CONTROL_MSGS_SRC := $(wildcard test/interfaces/control_msgs/*.* test/interfaces/control_msgs/*/*) \
  test/interfaces/build_control_msgs.py
export OPENCV_LOG_LEVEL ?= ERROR

.PHONY: all setup demo test test-core test-nodes test-system bench lint clean system-deps

all: test

setup: $(STAMP)

# System libraries: open3d needs libusb-1.0 at import time; MuJoCo's offscreen rendering
# without a GPU needs OSMesa.
system-deps:
	@if ! ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0'; then \
	  echo "installing libusb-1.0-0 (needed by open3d)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq libusb-1.0-0; \
	fi
	@if ! ldconfig -p 2>/dev/null | grep -q 'libOSMesa.so'; then \
	  echo "installing libosmesa6 (MuJoCo's CPU renderer, MUJOCO_GL=osmesa)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq libosmesa6; \
	fi

$(STAMP): $(REQS) setup.py | system-deps
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check --upgrade "pip<26" wheel "setuptools<80"
	$(PY) -m pip install -q --disable-pip-version-check -r requirements-ros.txt -r requirements.txt -r requirements-dev.txt
	$(PY) -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e .
	@touch $(STAMP)

$(CONTROL_MSGS): $(STAMP) requirements-build.txt $(CONTROL_MSGS_SRC)
	$(PY) -m pip install -q --disable-pip-version-check -r requirements-build.txt
	$(PY) test/interfaces/build_control_msgs.py
	@touch $(CONTROL_MSGS)

test: $(STAMP) $(CONTROL_MSGS)
	$(PY) -m pytest -q test

test-core test-nodes test-system: test-%: $(STAMP) $(CONTROL_MSGS)
	$(PY) -m pytest -q -m $* test

demo: $(STAMP)
	$(VENV)/bin/tref6-demo --out out

bench: $(STAMP)
	$(VENV)/bin/tref6-bench all

lint: $(STAMP)
	$(VENV)/bin/ruff check tref6_ros msg_adapters test launch

clean:
	rm -rf build install log out .pytest_cache
