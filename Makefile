# armtrack — two commands: `make demo` and `make test` (each sets itself up).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench install clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	mkdir -p out
	ARMTRACK_HEADLESS=1 MPLBACKEND=Agg $(VENV)/bin/armtrack demo --out out

test: $(STAMP)
	MPLBACKEND=Agg ARMTRACK_HEADLESS=1 $(PY) -m pytest -q -p no:cacheprovider
	$(VENV)/bin/ruff check robots planner controllers armtrack tests examples benchmarks

lint: $(STAMP)
	$(VENV)/bin/ruff check robots planner controllers armtrack tests examples benchmarks

bench: $(STAMP)
	$(PY) -m pip install --quiet -e '.[dev,bench]'
	$(PY) benchmarks/run_all.py

clean:
	rm -rf $(VENV) out build *.egg-info
