# landsight: `make demo` and `make test` each set up .venv from pyproject.toml and run.
VENV   ?= .venv
PYTHON ?= python3
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.landsight-installed

.PHONY: setup llvm sysdeps test lint demo bench calibrate clean

DEMO_OUT ?= out/demo
# pytest worker processes of `make test` (CI has 2 cores); the tests that install into the
# venv run alone afterwards
TEST_WORKERS ?= 2

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	@touch $(STAMP)

# drjit's llvm variants need libLLVM >= 16 (Debian 12 ships 14/15, which abort the process).
llvm: $(STAMP)
	@if $(PY) -c "import sys; from landsight.renderers.backend import find_libllvm; sys.exit(find_libllvm() is None)"; then \
	  true; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  echo "landsight: installing libllvm19 for the fast llvm_ad_rgb variant"; \
	  (apt-get install -y -qq libllvm19 >/dev/null 2>&1 || (apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq libllvm19 >/dev/null 2>&1)) \
	    || echo "landsight: could not install libllvm19; rendering falls back to scalar_rgb"; \
	else \
	  echo "landsight: no libLLVM >= 16 found; for 2-9x faster renders run: sudo apt-get install libllvm19"; \
	fi

# Debian packages the tests use where present: chromium (the report's browser test) and
# EGL/Mesa (pyvista's off-screen 3-D view). Installed only where we are root with apt;
# elsewhere the tests that need them skip with the reason.
SYSDEPS := chromium libegl1 libegl-mesa0 libgl1-mesa-dri
sysdeps:
	@missing=""; for p in $(SYSDEPS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -z "$$missing" ]; then true; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  echo "landsight: installing$$missing"; \
	  (DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null 2>&1 || \
	   (apt-get update -qq >/dev/null 2>&1 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null 2>&1)) \
	    || echo "landsight: could not install$$missing; the tests that need them will skip"; \
	else \
	  echo "landsight: missing$$missing (sudo apt-get install$$missing); the tests that need them will skip"; \
	fi

setup: $(STAMP) llvm

lint: setup
	$(PY) -m ruff check .

test: setup sysdeps
	$(PY) -m ruff check .
	$(PY) -m pytest -n $(TEST_WORKERS) -m "not venv_install"
	$(PY) -m pytest -m venv_install

# Frames at three sun elevations, then a small study end to end and its report;
# the last line printed is the path of report.html. Reruns resume the study (and replace
# one left by an older version of its config).
demo: setup sysdeps
	$(VENV)/bin/landsight demo --out $(DEMO_OUT)/frames
	$(VENV)/bin/landsight run studies/configs/demo.toml --out $(DEMO_OUT)/study --replace
	$(VENV)/bin/landsight report $(DEMO_OUT)/study

# The shipped calibrations, in the order they depend on each other (each uses the files
# before it), with every real DEM of REAL held out; see docs/calibration.md.
REAL ?= ../shared/data/real
calibrate: setup
	@dems=$$(for f in $(REAL)/*/dem.tif; do [ -f "$$f" ] && printf -- '--held-out-dem %s ' "$$f"; done); \
	$(VENV)/bin/landsight calibrate --rules table1 --out hazard/rules/table1.toml $$dems && \
	$(VENV)/bin/landsight calibrate --rules radar --out hazard/rules/radar.toml $$dems && \
	$(VENV)/bin/landsight calibrate --rules camera --out hazard/rules/camera.toml && \
	$(VENV)/bin/landsight calibrate --rules fused --out fusion/decisions/fused.toml $$dems

# Every benchmark runs, whatever an earlier one says; the failures are listed at the end
# and the target exits non-zero when there is any.
bench: setup
	@failed=""; for b in benchmarks/bench_*.py; do echo "== $$b"; $(PY) $$b || failed="$$failed $$b"; done; \
	if [ -n "$$failed" ]; then echo "landsight bench: FAILED:$$failed"; exit 1; fi; \
	echo "landsight bench: all benchmarks met their targets"

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis build *.egg-info
