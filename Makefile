# Two commands set everything up on a fresh machine (README, Quick start):
#   make demo   - create .venv, install acw, run the Phase II demo on the bundled defaults
#   make test   - create .venv, install acw with its test tools, run the whole test suite
# `make lint` (ruff + mypy) runs in CI before the tests.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin

.PHONY: setup demo test test-slow lint bench clean

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,lint]'
	touch $@

demo: setup
	$(BIN)/acw demo

test: setup
	$(BIN)/python -m pytest -q

# ruff: lint and import order everywhere; mypy: strict on the pure core (pyproject.toml).
lint: setup
	$(BIN)/ruff check .
	$(BIN)/mypy

test-slow: setup
	$(BIN)/python -m pytest -q -m slow

bench: setup
	for b in bench_planner bench_long bench_link bench_gcs bench_stub; do $(BIN)/python -m benchmarks.$$b || exit 1; done

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis
