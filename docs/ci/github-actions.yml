# Example GitHub Actions workflow: run spacectl scenarios and check their metrics against a committed
# baseline (README, "Regression check"). Copy it to .github/workflows/spacectl-check.yml and set
# SCENARIOS and BASELINE to your own; make the baseline once, deliberately, with
#   spacectl run $SCENARIOS --out runs && spacectl baseline runs --tolerances my.tolerances.yaml -o $BASELINE
# The job publishes the JUnit XML (one test case per run), writes the markdown summary on the job page,
# keeps the run store and the summaries as an artifact, and fails when anything drifted.
name: spacectl check

on:
  push:
  pull_request:

permissions:
  contents: read
  checks: write  # the JUnit report action writes a check run

jobs:
  check:
    runs-on: ubuntu-latest
    env:
      SCENARIOS: >-
        scenarios/paper/case_a.yaml scenarios/paper/case_b.yaml scenarios/paper/case_c.yaml
        scenarios/paper/case_d.yaml scenarios/paper/case_a_ctc_1ms.yaml
      BASELINE: baselines/paper.json
    steps:
      - uses: actions/checkout@v4

      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
          cache: pip

      - name: Cache the compiled numba kernels
        uses: actions/cache@v4
        with:
          path: ~/.cache/spacectl
          key: spacectl-numba-${{ runner.os }}-${{ hashFiles('pyproject.toml', 'spacectl/**/*.py') }}
          restore-keys: spacectl-numba-${{ runner.os }}-

      - name: Install spacectl
        # this repository; a study of your own installs spacectl as its dependency instead
        run: pip install -e .

      - name: Run the scenarios into a fresh store
        # exit 1: a run diverged or failed; the check reports it against the baseline (2, bad input, stops)
        run: spacectl run $SCENARIOS --out runs --quiet || test $? -eq 1

      - name: Check against the baseline
        id: check
        run: |
          set +e
          spacectl check runs --baseline "$BASELINE" --format junit > spacectl-check.xml
          echo "status=$?" >> "$GITHUB_OUTPUT"
          spacectl check runs --baseline "$BASELINE" --format markdown > spacectl-check.md
          cat spacectl-check.md >> "$GITHUB_STEP_SUMMARY"

      - name: Publish the test results
        if: always()
        uses: mikepenz/action-junit-report@v4
        with:
          report_paths: spacectl-check.xml
          check_name: spacectl check

      - name: Keep the runs and the summaries
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: spacectl-check
          path: |
            runs/
            spacectl-check.xml
            spacectl-check.md

      - name: Fail on drift
        if: steps.check.outputs.status != '0'
        run: |
          echo "spacectl check exited ${{ steps.check.outputs.status }}: see the summary above"
          exit 1
