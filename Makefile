# armtrack — two commands: `make demo` and `make test` (each sets itself up).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench install clean browser

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

# setup.py builds two small C modules (planner/ik/_cstep.c, robots/_native.c):
# they need a C compiler and Python's headers, installed like Chromium where we
# can (root with apt-get, as on CI). Without them the install still works (the
# Python forms run, slower) and the two tests that check the build say why.
$(STAMP): pyproject.toml setup.py planner/ik/_cstep.c robots/_native.c | $(PY)
	@$(PY) -c "import os, shutil, sysconfig as s; cc = (s.get_config_var('CC') or 'cc').split()[0]; raise SystemExit(not (shutil.which(cc) and os.path.exists(os.path.join(s.get_paths()['include'], 'Python.h'))))" || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq gcc python3-dev >/dev/null; } || echo "could not install gcc/python3-dev" >&2; \
	  else \
	    echo "armtrack's C modules need a C compiler and Python headers; run: sudo apt-get install -y gcc python3-dev" >&2; \
	  fi; }
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	mkdir -p out
	ARMTRACK_HEADLESS=1 MPLBACKEND=Agg $(VENV)/bin/armtrack demo --out out

# The browser test needs Debian's Chromium: install it where we can (root with
# apt-get, as on CI), otherwise stop with the one command that does.
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	  else \
	    echo "make test needs Chromium for the browser test; run: sudo apt-get install -y chromium" >&2; \
	    exit 1; \
	  fi; }

test: $(STAMP) browser
	MPLBACKEND=Agg ARMTRACK_HEADLESS=1 $(PY) -m pytest -q -p no:cacheprovider -n auto
	$(VENV)/bin/ruff check robots planner controllers armtrack tests examples benchmarks

lint: $(STAMP)
	$(VENV)/bin/ruff check robots planner controllers armtrack tests examples benchmarks

bench: $(STAMP)
	$(PY) -m pip install --quiet -e '.[dev,bench]'
	$(PY) benchmarks/run_all.py

clean:
	rm -rf $(VENV) out build *.egg-info planner/ik/*.so robots/*.so
