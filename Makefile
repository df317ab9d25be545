# dynscale: every target creates the environment from nothing when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-slow bench lint docs clean bytecode

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,optimize,toppra,ros,sweep,docs]"
	touch $(STAMP)

# dynscale's own bytecode, as an installed wheel has it: the editable install leaves it to
# the first import, which a PYTHONDONTWRITEBYTECODE environment never lets write it, so every
# process (the CLI, the tests' subprocesses, Dask's workers) compiled its ~50 modules again
# (about 0.3 s of CPU each). Up to date, this takes about 0.1 s.
bytecode: $(STAMP)
	$(BIN)/python -m compileall -q src

demo: bytecode
	$(BIN)/dynscale paper --case all --plots out/paper
	@echo "figures written to out/paper/"

test: bytecode
	$(BIN)/ruff check src tests benchmarks docs
	$(BIN)/ruff format --check src tests benchmarks docs
	$(BIN)/mypy
	$(BIN)/python -m pytest -q -m "not slow" --doctest-modules src tests
	$(BIN)/python -m pytest -q -p no:cacheprovider --nbval-lax --doctest-glob="*.md" docs

# The slow tests, then the fast suite with another machine's arithmetic: numpy's dispatch
# without AVX-512 and OpenBLAS's Haswell kernels (a test must hold on any x86 machine).
test-slow: bytecode
	$(BIN)/python -m pytest -q -m slow tests
	NPY_DISABLE_CPU_FEATURES="X86_V4 AVX512_ICL AVX512_SPR" OPENBLAS_CORETYPE=Haswell \
		$(BIN)/python -m pytest -q -m "not slow" --doctest-modules src tests

bench: bytecode
	$(BIN)/python benchmarks/run.py

# The documentation site, from nothing, into site/; any warning fails the build.
# DOCS_EXECUTE=false skips running the tutorial notebooks.
docs: $(STAMP)
	rm -rf site
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks docs
	$(BIN)/ruff format --check src tests benchmarks docs
	$(BIN)/mypy

clean:
	rm -rf $(VENV) out site .pytest_cache .ruff_cache
