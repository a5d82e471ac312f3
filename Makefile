# Two commands on a fresh machine: `make demo` and `make test`. Both bootstrap .venv.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip
STAMP  := $(VENV)/.installed
DEBS   := libusb-1.0-0 libgl1 libgomp1 libcgal-dev libboost-dev libgmp-dev libmpfr-dev libtbb-dev

.PHONY: demo test test-slow test-explore bench lint docs sysdeps venv clean

# Debian packages: libusb (open3d loads it), CGAL and friends (the compiled kernel).
sysdeps:
	@missing=""; for p in $(DEBS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing Debian packages:$$missing"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null; \
	  else \
	    echo "missing Debian packages:$$missing"; \
	    echo "run: sudo apt-get install$$missing   (then make again)"; \
	    echo "without them open3d may not import and the CGAL kernel is not built (scipy backend used)"; \
	  fi; \
	fi

KERNEL_SRC := $(wildcard src/kernel/*.cpp src/kernel/*.hpp)
CGAL_HEADER := /usr/include/CGAL/Delaunay_triangulation_3.h

$(STAMP): pyproject.toml CMakeLists.txt $(KERNEL_SRC) | sysdeps
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q scikit-build-core nanobind
	@# Without CGAL the build stops (CMakeLists.txt); here we opt out loudly instead, so that
	@# `make test` still runs (scipy backend only). `make clean` after installing CGAL.
	@if [ -e $(CGAL_HEADER) ]; then flag=""; else flag="-Ccmake.define.ASH3D_KERNEL=OFF"; \
	  echo "*** CGAL not found ($(CGAL_HEADER)): installing WITHOUT the compiled kernel"; \
	  echo "*** (scipy backend only). For it: sudo apt-get install libcgal-dev libgmp-dev libmpfr-dev libboost-dev, then make clean && make"; fi; \
	$(PIP) install -q --no-build-isolation $$flag -e ".[all,dev]"
	@touch $(STAMP)

venv: sysdeps $(STAMP)

demo: venv
	$(VENV)/bin/alphashape3d demo --out alphashape3d-demo

test: venv
	$(PY) -m pytest -q

test-slow: venv
	ASH3D_SLOW=1 $(PY) -m pytest -q

# Property tests with new examples each run (make test draws the same ones every time).
test-explore: venv
	ASH3D_EXPLORE=1 $(PY) -m pytest -q

# Every benchmarks/bench_*.py at small sizes (results in benchmarks/results/);
# `make bench BENCH=--full` for the scripts' own sizes, `BENCH="core --n 2e4"` for one.
bench: venv
	$(PY) benchmarks/run.py $(BENCH)

# The Sphinx site (API reference from the packages' __all__, the docs pages, the gallery),
# warnings as errors: build/docs/index.html.
docs: venv
	$(PY) -m sphinx -W --keep-going -q -b html docs build/docs
	@echo "docs: build/docs/contents.html"

lint: venv
	$(VENV)/bin/ruff check alphashape3d_plugins open3d_ext meshlab_filter tests benchmarks
	$(VENV)/bin/mypy alphashape3d_plugins meshlab_filter open3d_ext

clean:
	rm -rf build $(VENV) *.egg-info
