# fawkes-py — two set-up commands: `make run` and `make test`.
# `make run` installs only what the demo needs (network, web view, simulation, hot reload for
# the README's plugin example); `make test` adds the test and lint tools and every other extra.
# pip runs without -q: its progress is what a first `make run` shows while it installs.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
RUN_EXTRAS := net,web,sim,reload
TEST_EXTRAS := dev,net,web,sim,record,reload,ros2,foxglove
RUN_STAMP := $(VENV)/.installed-run
STAMP := $(VENV)/.installed

.PHONY: run test test-quick bench bench-scaling lint typecheck clean chromium

$(BIN)/python:
	$(PY) -m venv $(VENV)

$(RUN_STAMP): $(BIN)/python pyproject.toml
	@echo "make run: installing fawkes-py with the demo's extras [$(RUN_EXTRAS)] into $(VENV)"
	$(BIN)/pip install --progress-bar on -e '.[$(RUN_EXTRAS)]'
	touch $(RUN_STAMP)

$(STAMP): $(RUN_STAMP) pyproject.toml
	@echo "make: installing the test and lint tools and all extras [$(TEST_EXTRAS)] into $(VENV)"
	$(BIN)/pip install --progress-bar on -e '.[$(TEST_EXTRAS)]'
	touch $(STAMP)

run: $(RUN_STAMP)
	$(BIN)/fawkes run -p demo

lint: $(STAMP)
	$(BIN)/ruff check src tests bench
	$(BIN)/mypy
	$(BIN)/lint-imports

# The browser tests drive Debian's Chromium (never a downloaded browser): installed here when
# missing, if we are root or may sudo without a password.
CHROMIUM := /usr/bin/chromium

chromium:
	@if [ ! -x $(CHROMIUM) ]; then \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; \
	  elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then SUDO=sudo; \
	  else echo "make test: $(CHROMIUM) is missing and we cannot apt-get install chromium (not root, no sudo); the browser tests will fail"; exit 0; fi; \
	  echo "make test: installing Debian's chromium for the browser tests"; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq chromium >/dev/null; \
	fi

test: $(STAMP) chromium
	$(BIN)/ruff check src tests bench
	$(BIN)/mypy
	$(BIN)/lint-imports
	$(BIN)/python -m pytest -q

# The inner loop: everything but the slow kinds (soak, browser, multiprocess, bench: each
# implies the `slow` marker, see tests/_markers.py); `make test` runs them all.
test-quick: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"

bench: $(STAMP)
	$(BIN)/python bench/run.py

# How cost grows with readers, listeners, data size and interface count (bench/scaling.py).
bench-scaling: $(STAMP)
	$(BIN)/python bench/run.py --scaling --scaling-md .bench/scaling.md --scaling-plots docs/images

clean:
	rm -rf $(VENV) .bench .pytest_cache .mypy_cache
