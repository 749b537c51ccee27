# Two commands do all the set-up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
WAMBAT := $(VENV)/bin/wambat
STAMP := $(VENV)/.installed

.PHONY: venv demo test lint bench browser clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

# a short closed-loop campaign per object (20 throws each; table, plots, JSON and episodes
# under out/demo; a miss is not an error); `wambat demo --single` is the one-throw walk-through
demo: $(STAMP)
	$(WAMBAT) demo

# The viewer's browser tests need Debian's Chromium (a system package: as root, apt installs it).
browser:
	@command -v chromium >/dev/null 2>&1 || { \
		echo "installing Debian's chromium for the viewer's browser tests"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }

test: $(STAMP) browser
	$(VENV)/bin/ruff check wambat tests
	$(PY) -m pytest -q

lint: $(STAMP)
	$(VENV)/bin/ruff check wambat tests
	$(VENV)/bin/mypy

bench: $(STAMP)
	$(WAMBAT) bench all --json

clean:
	rm -rf $(VENV) out .pytest_cache .hypothesis
