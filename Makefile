# spacectl: make report (install + run the paper's scenarios + write the report), make test, make bench.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install test lint format bench report clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check spacectl tests bench
	$(BIN)/ruff format --check spacectl tests bench

format: $(STAMP)
	$(BIN)/ruff format spacectl tests bench
	$(BIN)/ruff check --fix spacectl tests bench

bench: $(STAMP)
	$(BIN)/python bench/bench_dynamics.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache
	find . -name __pycache__ -prune -exec rm -rf {} +
