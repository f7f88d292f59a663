# Two entry points, both self-contained on a fresh machine with Python 3.11+ and make:
#   make demo  - create .venv, install fuzzydwa, run the paper's comparison on bundled scenarios
#   make test  - create .venv, install fuzzydwa with dev extras, run ruff, mypy and pytest
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-dev
RUN_STAMP := $(VENV)/.installed
WEIGHTS_T2 := --weights dwa=0.05,0.2,0.1 --weights astar-dwa=0.05,0.2,0.1

.PHONY: demo test lint typecheck bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP) $(RUN_STAMP)

$(RUN_STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e .
	touch $(RUN_STAMP)

# The paper's comparison twice: baselines with Fox et al.'s weights (0.8, 0.1, 0.1, as the
# paper's analysis states them), then with the MATLAB evaluation weights of its Table 2.
demo: $(RUN_STAMP)
	$(BIN)/fuzzydwa compare paper-one-way --seeds 5 --out out/paper-one-way
	$(BIN)/fuzzydwa compare paper-round-trip --seeds 5 --out out/paper-round-trip
	$(BIN)/fuzzydwa compare paper-one-way --seeds 5 $(WEIGHTS_T2) --out out/paper-one-way-table2
	$(BIN)/fuzzydwa compare paper-round-trip --seeds 5 $(WEIGHTS_T2) --out out/paper-round-trip-table2
	@echo "Reports: out/paper-one-way{,-table2}/report.html and out/paper-round-trip{,-table2}/report.html"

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
