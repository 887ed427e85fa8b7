# Set-up lives here so the README's two commands work on a fresh machine:
# each target creates .venv and installs the project (CPU torch pinned by constraints.txt).
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -c constraints.txt -e '.[dev,distributed]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/ivos-bench demo

test: $(STAMP)
	$(BIN)/python -m pytest -q
	$(BIN)/ruff check ivos_bench baselines tests benchmarks
	$(BIN)/mypy

lint: $(STAMP)
	$(BIN)/ruff check ivos_bench baselines tests benchmarks
	$(BIN)/mypy

clean:
	rm -rf $(VENV)
