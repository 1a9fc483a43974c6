# landsight: `make demo` and `make test` each set up .venv from pyproject.toml and run.
VENV   ?= .venv
PYTHON ?= python3
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.landsight-installed

.PHONY: setup llvm chromium test lint demo bench clean

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	@touch $(STAMP)

# drjit's llvm variants need libLLVM >= 16 (Debian 12 ships 14/15, which abort the process).
llvm: $(STAMP)
	@if $(PY) -c "import sys; from renderers.backend import find_libllvm; sys.exit(find_libllvm() is None)"; then \
	  true; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  echo "landsight: installing libllvm19 for the fast llvm_ad_rgb variant"; \
	  (apt-get install -y -qq libllvm19 >/dev/null 2>&1 || (apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq libllvm19 >/dev/null 2>&1)) \
	    || echo "landsight: could not install libllvm19; rendering falls back to scalar_rgb"; \
	else \
	  echo "landsight: no libLLVM >= 16 found; for 2-9x faster renders run: sudo apt-get install libllvm19"; \
	fi

setup: $(STAMP) llvm

lint: setup
	$(PY) -m ruff check .

test: setup
	$(PY) -m ruff check .
	$(PY) -m pytest

demo: setup
	$(VENV)/bin/landsight demo

bench: setup
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis build *.egg-info
