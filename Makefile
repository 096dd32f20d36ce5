# fawkes-py — two set-up commands: `make run` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test bench bench-scaling lint typecheck clean chromium

$(BIN)/python:
	$(PY) -m venv $(VENV)

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install -q -e '.[dev,net,web,sim,record,reload,ros2]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/fawkes run -p demo

lint: $(STAMP)
	$(BIN)/ruff check src tests bench
	$(BIN)/mypy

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
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python bench/run.py

# How cost grows with readers, listeners, data size and interface count (bench/scaling.py).
bench-scaling: $(STAMP)
	$(BIN)/python bench/run.py --scaling --scaling-md .bench/scaling.md

clean:
	rm -rf $(VENV) .bench .pytest_cache .mypy_cache
