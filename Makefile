# One-command set-up: `make demo` and `make test` each create .venv and install what they need.
VENV ?= .venv
PYTHON ?= python3
PY := $(VENV)/bin/python
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: setup demo test test-slow bench clean

setup: $(VENV)/.installed

# open3d needs the system library libusb-1.0 to import.
$(VENV)/.installed: pyproject.toml constraints.txt
	@ldconfig -p | grep -q 'libusb-1.0.so.0' || \
		($(SUDO) apt-get update -qq && $(SUDO) apt-get install -y -qq libusb-1.0-0)
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -c constraints.txt -e '.[test]'
	touch $@

demo: setup
	$(VENV)/bin/afx run scenarios/build_workspace.yaml --out runs/build_workspace

test: setup
	$(PY) -m pytest -q

test-slow: setup
	$(PY) -m pytest -q -m slow

bench: setup
	$(PY) benchmarks/realtime.py

clean:
	rm -rf runs .pytest_cache
