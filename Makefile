# dynscale: every target creates the environment from nothing when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-slow bench lint clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,optimize,toppra,ros,sweep,docs]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/dynscale paper --case all --plots out/paper
	@echo "figures written to out/paper/"

test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks docs
	$(BIN)/python -m pytest -q -m "not slow" --doctest-modules src tests

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow tests

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks docs

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache
