# exgrasp: all set-up happens here, on a fresh machine.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test

.PHONY: demo test test-long bench lint clean deps-browser

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install -q -e .
	touch $@

$(TEST_STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install -q -e '.[test,plot,dask,sim,fast]'
	touch $@ $(STAMP)

demo: $(STAMP)
	$(BIN)/exgrasp demo --out demo-output --force
	@echo "make: exgrasp is in $(VENV): run $(BIN)/exgrasp --help, or 'source $(BIN)/activate' then exgrasp --help"

# Debian's chromium for the viewer test (tests/pictures/test_viewer.py skips, saying why, without it).
deps-browser:
	@command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || \
	if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) >/dev/null \
	  || echo "make: could not install chromium: the viewer test will skip"; \
	else echo "make: chromium absent and cannot apt-get install it (not root or not Debian): the viewer test will skip"; fi

test: $(TEST_STAMP) deps-browser
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest -n 2 -q

test-long: $(TEST_STAMP) deps-browser
	EXGRASP_LONG=1 $(BIN)/python -m pytest -n 2 -q -m "slow or not slow"

bench: $(TEST_STAMP)
	$(BIN)/python benchmarks/run.py

lint: $(TEST_STAMP)
	$(BIN)/ruff check src tests benchmarks

clean:
	rm -rf $(VENV) demo-output build *.egg-info src/*.egg-info
