# spacectl: make report (install + run the paper's scenarios + write reports/paper.html and .md, and the
# servicer study on imported URDF arms: reports/servicer_capture.html and .md, and the noise study:
# reports/case_c_noise.html and .md), make test,
# make test-fast, make bench, make check (the paper's scenarios against baselines/paper.json), make baseline.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
RUNTIME := $(VENV)/.installed-runtime
STAMP := $(VENV)/.installed

.PHONY: install install-runtime test test-fast lint format bench bench-study report check baseline clean

# What running and reporting need (make report): the package and its dependencies only.
$(RUNTIME): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e .
	touch $(RUNTIME)

# What the tests, the linter and the benchmarks need as well: the test extra (pytest, Pinocchio, MuJoCo, ...).
$(STAMP): $(RUNTIME)
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install-runtime: $(RUNTIME)

install: $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest -q

# the suite without the tests marked slow (end-to-end runs of the CLI, full-length paper cases, report
# rendering, real signals): seconds, for the edit-test loop; make test runs everything
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check spacectl tests bench
	$(BIN)/ruff format --check spacectl tests bench

format: $(STAMP)
	$(BIN)/ruff format spacectl tests bench
	$(BIN)/ruff check --fix spacectl tests bench

bench: $(STAMP)
	$(BIN)/python bench/bench_dynamics.py
	$(BIN)/python bench/bench_batch_kernels.py  # --rounds N --sizes K ...: batched H, C, forward dynamics per sample
	$(BIN)/python bench/bench_closed_loop.py
	$(BIN)/python bench/bench_law.py  # --rounds N: spacectl bench-law on Case C and the servicer capture (3)
	$(BIN)/python bench/bench_ik.py  # --targets N: reachable goals per arm and spread (default 50)
	$(BIN)/python bench/bench_batch_loop.py  # --rounds N --sizes K,.. --samples N: batched vs single loop, payload_mc batched vs not
	$(BIN)/python bench/bench_sweep.py   # --samples N: payload_mc's first N draws (default 20 of 200)
	$(BIN)/python bench/bench_sweep_validate.py  # --samples N ...: payload_mc's validation at N draws
	$(BIN)/python bench/bench_batch_mc.py  # --samples N ...: payload_mc beside the MuJoCo batch script (300)
	$(BIN)/python bench/bench_report.py
	$(BIN)/python bench/bench_sweep_store.py  # --runs N ...: a sweep store of N rows written, resumed, compared, reported
	$(BIN)/python bench/bench_baseline.py  # --runs N: a baseline of N runs made, written, read, checked (100,000)
	$(BIN)/python bench/bench_startup.py  # --repeats N fresh processes per figure (default 5)
	$(BIN)/python bench/bench_cold_start.py

# a study made for real at scale (issue 20): 100,000 TDE-SMC runs of Case C, killed, resumed, compared and
# reported (about an hour on 2 cores); --samples N for a smaller one
bench-study: $(STAMP)
	$(BIN)/python bench/bench_study.py

# The scenarios the paper report is made from; a run of each goes to runs/paper. Scenarios that must
# diverge (spacectl run exits 1 for them, anything else is an error) are listed apart.
PAPER_SCENARIOS := scenarios/paper/case_a.yaml scenarios/paper/case_b.yaml scenarios/paper/case_c.yaml \
  scenarios/paper/case_d.yaml
PAPER_DIVERGING := scenarios/paper/case_a_ctc_1ms.yaml
# the reference-latency diagnostics, when the checkout has them (the report explains the gap with them)
DIAGNOSTIC_SCENARIOS := $(sort $(wildcard scenarios/diagnostics/latency_case_*.yaml))
REPORT_SCENARIOS := $(PAPER_SCENARIOS) $(DIAGNOSTIC_SCENARIOS)
# beyond the paper: a UR5 and a Panda read from their vendored URDF files on a servicer (issue 18)
STUDY_SCENARIOS := scenarios/studies/servicer_capture.yaml
# the noise study (issue 19): Case C through realistic sensors, the noise scaled until every law diverges
NOISE_STUDY := scenarios/studies/case_c_noise.yaml

report: $(RUNTIME)
	$(BIN)/spacectl run $(REPORT_SCENARIOS) --out runs/paper --force --jobs 2
	@# the paper's CTC at 1 ms must diverge: spacectl run exits 1 for it, anything else is an error
	$(BIN)/spacectl run $(PAPER_DIVERGING) --out runs/paper --force; test $$? -eq 1
	$(BIN)/spacectl compare runs/paper --metric rms_error --format markdown > reports/rms_error.md
	$(BIN)/spacectl compare runs/paper --metric rms_input --format markdown > reports/rms_input.md
	$(BIN)/spacectl report runs/paper -o reports/paper.html --title "spacectl: the paper's cases"
	$(BIN)/spacectl report runs/paper -o reports/paper.md --title "spacectl: the paper's cases"
	$(BIN)/spacectl run $(STUDY_SCENARIOS) --out runs/servicer --force --jobs 2
	$(BIN)/spacectl report runs/servicer -o reports/servicer_capture.html --title "spacectl: a UR5 and a Panda on a servicer"
	$(BIN)/spacectl report runs/servicer -o reports/servicer_capture.md --title "spacectl: a UR5 and a Panda on a servicer"
	rm -rf sweeps/case_c_noise
	@# runs diverge at the largest noise levels, by design: spacectl sweep exits 1 for them, anything else is an error
	$(BIN)/spacectl sweep $(NOISE_STUDY) -o sweeps --workers 2 -q; test $$? -eq 1
	$(BIN)/spacectl report sweeps/case_c_noise -o reports/case_c_noise.html
	$(BIN)/spacectl report sweeps/case_c_noise -o reports/case_c_noise.md

# The paper's scenarios for the regression check; the 1 ms CTC case must diverge (its status is in the baseline).
CHECK_OK := $(PAPER_SCENARIOS)
CHECK_DIVERGES := $(PAPER_DIVERGING)
CHECK_STORE := runs/check

check: $(RUNTIME)
	rm -rf $(CHECK_STORE)
	@# a run that diverges or fails exits 1: the check below says which and how (2, bad input, stops here)
	$(BIN)/spacectl run $(CHECK_OK) $(CHECK_DIVERGES) --out $(CHECK_STORE) --quiet; test $$? -le 1
	$(BIN)/spacectl check $(CHECK_STORE) --baseline baselines/paper.json

# baselines/paper.json, the one golden set of the paper's metrics: make check holds runs to its tolerances,
# the physics tests to 1e-9 (tests/support/golden.py). Regenerate it only for a change of the numbers meant.
baseline: $(RUNTIME)
	rm -rf $(CHECK_STORE)
	$(BIN)/spacectl run $(CHECK_OK) --out $(CHECK_STORE) --quiet
	$(BIN)/spacectl run $(CHECK_DIVERGES) --out $(CHECK_STORE) --quiet; test $$? -eq 1
	$(BIN)/spacectl baseline $(CHECK_STORE) --tolerances baselines/paper.tolerances.yaml -o baselines/paper.json
	$(BIN)/spacectl check $(CHECK_STORE) --baseline baselines/paper.json

# The wheel test (tests/test_wheel.py): build a wheel, install it into a fresh venv outside the checkout (pip
# fetches its dependencies, from its cache when it can), run a shipped paper case there and report it.
.PHONY: wheel-test
wheel-test: $(STAMP)
	SPACECTL_WHEEL_TEST=1 $(BIN)/python -m pytest -q tests/test_wheel.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache
	find . -name __pycache__ -prune -exec rm -rf {} +
