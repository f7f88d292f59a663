# Two entry points, both self-contained on a fresh machine with Python 3.11+ and make:
#   make demo  - create .venv, install fuzzydwa, run the paper's comparison on bundled scenarios
#   make test  - create .venv, install fuzzydwa with dev extras, run ruff, mypy and pytest
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-dev

.PHONY: demo test lint typecheck bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/fuzzydwa compare paper-one-way --seeds 5 --out out/paper-one-way
	$(BIN)/fuzzydwa compare paper-round-trip --seeds 5 --out out/paper-round-trip
	@echo "Reports: out/paper-one-way/report.html and out/paper-round-trip/report.html"

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

typecheck: $(STAMP)
	$(BIN)/mypy

test: lint typecheck
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(VENV) out build *.egg-info
