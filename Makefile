# One-command set-up: `make demo` and `make test` each create .venv and install what they need.
VENV ?= .venv
PYTHON ?= python3
PY := $(VENV)/bin/python
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: setup setup-llm setup-test-extras demo test test-slow bench clean

setup: $(VENV)/.installed

# The local LLM server (llama-cpp-python, a ~5 min source build, and the SmolLM2-135M GGUF)
# that tests/test_decomposition_llm.py starts. The default native build segfaults on the
# first completion on our machines; these flags build one that runs.
LLM_CMAKE_ARGS ?= -DGGML_NATIVE=OFF -DGGML_AVX512=OFF -DGGML_AMX_INT8=OFF
setup-llm: $(VENV)/.installed-llm

$(VENV)/.installed-llm: $(VENV)/.installed
	CMAKE_ARGS="$(LLM_CMAKE_ARGS)" $(PY) -m pip install -q -c constraints.txt -e '.[test,llm]'
	touch $@

# What only the tests need: Ray for the Ray-executor sweep test, and Debian's chromium that
# tests/test_report_browser.py opens reports in (through playwright, no browser download).
setup-test-extras: $(VENV)/.installed-test-extras

$(VENV)/.installed-test-extras: $(VENV)/.installed
	@command -v chromium >/dev/null || \
		($(SUDO) apt-get update -qq && $(SUDO) apt-get install -y -qq chromium)
	$(PY) -m pip install -q -c constraints.txt -e '.[test,ray]'
	touch $@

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

test: setup setup-llm setup-test-extras
	$(PY) -m pytest -q

test-slow: setup
	$(PY) -m pytest -q -m slow

bench: setup
	$(PY) benchmarks/realtime.py

clean:
	rm -rf runs .pytest_cache
