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
	$(BIN)/python bench/bench_closed_loop.py
	$(BIN)/python bench/bench_sweep.py   # --samples N: payload_mc's first N draws (default 20 of 200)

report: $(STAMP)
	$(BIN)/spacectl run scenarios/paper/case_a.yaml scenarios/paper/case_b.yaml scenarios/paper/case_c.yaml \
	  scenarios/paper/case_d.yaml --out runs/paper --force --jobs 2
	@# the paper's CTC at 1 ms must diverge: spacectl run exits 1 for it, anything else is an error
	$(BIN)/spacectl run scenarios/paper/case_a_ctc_1ms.yaml --out runs/paper --force; test $$? -eq 1
	$(BIN)/spacectl compare runs/paper --metric rms_error --format markdown > reports/rms_error.md
	$(BIN)/spacectl compare runs/paper --metric rms_input --format markdown > reports/rms_input.md
	$(BIN)/spacectl report runs/paper -o reports/paper.md

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache
	find . -name __pycache__ -prune -exec rm -rf {} +
