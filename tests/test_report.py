"""The report (spacectl/report/): tables equal to the metrics files, diverged runs, verdicts that follow the
numbers, escaping, no nan/inf, the paper section only for runs whose scenario hash is the shipped one, the
latency diagnostic, the Markdown's figure files, and errors through the CLI."""

from __future__ import annotations

import json
import re
from html import escape
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from markupsafe import escape as markup_escape
from support.cli import Cli
from support.report_store import REPO, ReportStore, copy_store, make_report_store, store_runs

from spacectl.files.shipped import paper_text
from spacectl.scenario.load import resolved_document
from spacectl.sim.metrics import sci
from spacectl.store.provenance import scenario_digest
from spacectl.store.runs import TIMESERIES_FILE, find_runs, iter_runs, load_run
from spacectl.views.paper import TABLE4_RMS_ERROR
from spacectl.views.report import collect, write_report
from spacectl.views.report.claims import claims
from spacectl.views.report.collect import SCENARIOS_DIR
from spacectl.views.report.figures import decimate
from spacectl.views.report.tables import beside_paper, indicator_tables

NOT_A_NUMBER = re.compile(r"\b(nan|inf|infinity)\b", re.IGNORECASE)


@pytest.fixture(scope="session")
def store(tmp_path_factory: pytest.TempPathFactory) -> ReportStore:
    return make_report_store(tmp_path_factory.mktemp("report"))


@pytest.fixture(scope="session")
def reports(store: ReportStore, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("out")
    paths = [store.paper, store.study, store.impostor]
    html, md = out / "all.html", out / "all.md"
    write_report(paths, html, title="Title <b>bold</b>", scenarios_dir=store.scenarios)
    write_report(paths, md, scenarios_dir=store.scenarios)
    return {"html": html, "md": md}


@pytest.mark.slow
def test_tables_hold_exactly_the_metrics_numbers(store: ReportStore, reports: dict[str, Path]) -> None:
    collection = collect([store.paper, store.study], store.scenarios)
    tables = {t.anchor: t for t in indicator_tables(collection)}
    runs = [r for g in collection.groups for r in g.runs]
    for metric in ("rms_error", "rms_input", "peak_error", "final_error"):
        table = tables[f"table-{metric}-0"]
        assert table.headers[0] == "base_x [N]" if metric == "rms_input" else table.headers[0] == "base_x [m]"
        assert len(table.rows) == len(runs)
        for row, run in zip(table.rows, runs, strict=True):
            values = run.metrics[metric]
            if values is None:
                assert row.cells == []
            else:
                assert [c.text for c in row.cells] == [sci(v) for v in values.values()]
    html = reports["html"].read_text()
    md = reports["md"].read_text()
    for run in iter_runs(store.paper):
        for value in (run.metrics["rms_error"] or {}).values():
            assert sci(value) in html and sci(value) in md


@pytest.mark.slow
def test_best_marked_only_within_a_scenario(store: ReportStore) -> None:
    collection = collect([store.paper, store.study], store.scenarios)
    table = next(t for t in indicator_tables(collection) if t.anchor == "table-rms_error-0")
    by_scenario: dict[str, list] = {}
    for row in table.rows:
        by_scenario.setdefault(row.labels[0], []).append(row)
    for rows in by_scenario.values():
        valued = [r for r in rows if r.cells]
        for k in range(len(table.headers)):
            marked = [r for r in valued if r.cells[k].best]
            if len(valued) < 2:
                assert not marked
            else:
                smallest = min(float(r.cells[k].text) for r in valued)
                assert marked and all(float(r.cells[k].text) == smallest for r in marked)


@pytest.mark.slow
def test_diverged_run_shows_its_time_and_no_numbers(store: ReportStore, reports: dict[str, Path]) -> None:
    (run,) = find_runs(store.paper / "case_a_ctc_1ms")
    assert run.status == "diverged"
    text = f"diverged at t = {run.metrics['diverged_at']:.4g} s"
    collection = collect([store.paper], store.scenarios)
    for table in indicator_tables(collection):
        (row,) = [r for r in table.rows if r.labels[0].startswith("case_a_ctc_1ms")]
        assert row.note == text and row.cells == []
    html = reports["html"].read_text()
    assert html.count(text) >= 4
    line = next(x for x in reports["md"].read_text().splitlines() if x.startswith("| case_a_ctc_1ms"))
    assert re.fullmatch(rf"\| case_a_ctc_1ms \(shipped\) \| ctc \| \*{re.escape(text)}\* \|[ |]*", line)


def _verdict(store_path: Path, scenarios: Path, number: int) -> list[bool]:
    claim = next(c for c in claims(collect([store_path], scenarios)) if c.number == number)
    return [holds for _, holds in claim.verdicts]


@pytest.mark.slow
def test_verdicts_follow_the_numbers(store: ReportStore, tmp_path: Path) -> None:
    copy = copy_store(store.paper, tmp_path / "runs")
    before = _verdict(copy, store.scenarios, 1)
    path = copy / "case_a" / "ctc" / "metrics.json"
    doc = json.loads(path.read_text())
    smc = max(json.loads((copy / "case_a" / f"{c}" / "metrics.json").read_text())["rms_error"]["arm1_j1"] for c in
              ("ctc_smc", "tde_smc"))  # fmt: skip
    scale = 1e3 if before == [False] else 1e-3
    # make the CTC 1000x worse (or better) than both SMCs: the verdict must flip
    target = smc * scale * 10 if scale > 1 else 0.0
    doc["rms_error"] = {k: max(v, target) if scale > 1 else v * 1e-9 for k, v in doc["rms_error"].items()}
    path.write_text(json.dumps(doc))
    assert _verdict(copy, store.scenarios, 1) == [not before[0]]


@pytest.mark.slow
def test_html_in_names_titles_and_descriptions_is_escaped(store: ReportStore, tmp_path: Path) -> None:
    copy = copy_store(store.study, tmp_path / "runs")
    scenario = (copy / "my_study").rename(copy / "<img src=x onerror=alert(1)>")  # a run's name is its place
    for run in list(scenario.iterdir()):
        run = run.rename(scenario / f"<i>{run.name}")
        doc = json.loads((run / "metrics.json").read_text())
        doc["scenario"], doc["controller"] = scenario.name, run.name  # which metrics.json must agree with
        (run / "metrics.json").write_text(json.dumps(doc))
        table = pq.read_table(run / TIMESERIES_FILE)  # and the time series' metadata
        meta = {**json.loads(table.schema.metadata[b"spacectl"]), "scenario": scenario.name, "controller": run.name}
        pq.write_table(table.replace_schema_metadata({b"spacectl": json.dumps(meta).encode()}), run / TIMESERIES_FILE)
    html, md = tmp_path / "r.html", tmp_path / "r.md"
    write_report([copy], html, title="<script>alert(2)</script>", scenarios_dir=store.scenarios)
    write_report([copy], md, title="<script>alert(2)</script>", scenarios_dir=store.scenarios)
    text = html.read_text()
    assert "<script" not in text and "<img" not in text and "<i>" not in text
    assert "&lt;img src=x onerror=alert(1)&gt;" in text and "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "&lt;i&gt;tde_smc" in text
    mdtext = md.read_text()
    assert "<script" not in mdtext and "<img" not in mdtext and "<i>" not in mdtext
    assert "&lt;img src=x onerror=alert(1)>" in mdtext


@pytest.mark.slow
def test_no_nan_or_inf_anywhere(reports: dict[str, Path]) -> None:
    texts = [reports["html"].read_text(), reports["md"].read_text()]
    texts += [p.read_text() for p in (reports["md"].parent / "all_figures").glob("*.svg")]
    for text in texts:
        assert not NOT_A_NUMBER.search(text), NOT_A_NUMBER.search(text)


@pytest.mark.slow
def test_non_paper_store_gives_a_full_report_without_paper_section(
    cli: Cli, store: ReportStore, tmp_path: Path
) -> None:
    out = tmp_path / "study.html"
    result = cli("report", store.study, "-o", out)
    assert result.exit_code == 0, result.output
    text = out.read_text().replace("<wbr>", "")  # a field path may break after its dots
    assert 'id="paper"' not in text and "Table 4" not in text
    run = next(iter_runs(store.study))
    assert sci(run.metrics["rms_error"]["arm1_j1"]) in text
    figures = re.findall(r'<figure id="fig-([^"]+)">(.*?)</figure>', text, flags=re.S)
    plain = [body for name, body in figures if "_signal_" not in name]
    written = {sig.name for r in iter_runs(store.study) for sig in load_run(r.path).signals}
    assert len(plain) == 4  # error, input, reference, snapshots
    assert len(figures) - len(plain) == len(written) > 0  # a figure per law signal the runs wrote
    assert sum(body.count("<svg") for body in plain) == 3 * 4 + 1  # a panel per DOF group each
    assert "controllers.tde_smc_fast.period" in text and "sampling period delta (s)" in text
    assert "link arm1.3: in the plant {mass: 16}; in the controllers&#39; model the robot file&#39;s." in text
    assert "payload of arm2 (at its end effector, folded into link arm2.3): in the plant 3 kg" in text
    assert "A heavier payload &lt;script&gt;" in text
    assert "How the scenarios differ" not in text  # one scenario


@pytest.mark.slow
def test_the_differences_between_scenarios_in_one_table(store: ReportStore, reports: dict[str, Path]) -> None:
    """One row per field whose value is not the same in every scenario, a column per scenario."""
    collection = collect([store.paper, store.study, store.impostor], store.scenarios)
    names = [g.anchor for g in collection.groups]
    md = reports["md"].read_text()
    section = md[md.index("## How the scenarios differ") : md.index("## Scenario ")]
    headers: list[str] = []
    rows: dict[str, list[str]] = {}
    for line in section.splitlines():  # the table, in as many parts as it takes to fit the page
        cells = [c.strip() for c in line.split("|")[1:-1]]
        if line.startswith("| field |"):
            headers += cells[1:]
        elif line.startswith("| ") and cells:
            rows.setdefault(cells[0], []).extend(cells[1:])
    assert headers == names and all(len(values) == len(names) for values in rows.values())
    column = {g.paper_case or g.name: i for i, g in enumerate(collection.groups) if g.warning is None}
    mass = rows["payload.arm1.plant.mass"]
    assert [mass[column[n]] for n in ("case_a", "case_b", "case_c", "my_study")] == ["—", "—", "3", "3"]
    assert rows["plant.links.arm1.3.mass"][column["my_study"]] == "16"
    assert "name" not in rows and "description" not in rows and "simulation.max_step" not in rows
    assert "How the scenarios differ" in reports["html"].read_text()


@pytest.mark.slow
def test_paper_named_run_with_another_hash_is_not_the_paper_case(store: ReportStore, reports: dict[str, Path]) -> None:
    collection = collect([store.impostor], store.scenarios)
    (group,) = collection.groups
    assert group.name == "case_c" and group.paper_case is None
    assert "differs from scenarios/paper/case_c.yaml" in (group.warning or "")
    text = reports["html"].read_text()
    assert "carry the name of a shipped paper scenario" in text
    paper = text[text.index('id="paper"') : text.index('id="indicators"')]
    for impostor in iter_runs(store.impostor):
        assert impostor.provenance["scenario_sha256"][:12] not in paper
    # Table 4's Case C rows hold the shipped case's numbers, not the impostor's
    both = collect([store.paper, store.impostor], store.scenarios)
    table = beside_paper(both, "rms_error")
    real = {r.controller: r.metrics["rms_error"] for r in find_runs(store.paper / "case_c")}
    rows = [r for r in table.rows if r.labels[0] == "C" and r.labels[2] == "ours"]
    assert {r.labels[1] for r in rows} == set(real)
    for row in rows:
        assert [c.text for c in row.cells] == [sci(v) for v in real[row.labels[1]].values()]
    alone = collect([store.impostor], store.scenarios)
    assert not [g for g in alone.groups if g.paper_case]


@pytest.mark.slow
def test_paper_cases_are_identified_by_the_shipped_files_hash(tmp_path: Path) -> None:
    case_a = SCENARIOS_DIR / "paper" / "case_a.yaml"
    store_runs(tmp_path / "runs", case_a, ("tde_smc",))
    (group,) = collect([tmp_path / "runs"]).groups
    expected = scenario_digest(resolved_document(case_a))
    assert group.digest == expected and group.paper_case == "case_a" and group.warning is None
    missing = collect([tmp_path / "runs"], tmp_path / "nowhere")
    assert missing.groups[0].paper_case is None and "not found" in (missing.paper.missing or "")


@pytest.mark.slow
def test_claims_find_the_paper_laws_by_type_whatever_the_controllers_are_called(
    store: ReportStore, tmp_path: Path
) -> None:
    shipped = tmp_path / "scenarios" / "paper"
    shipped.mkdir(parents=True)
    renamed = {"ctc": "computed_torque", "ctc_smc": "sliding_ctc", "tde_smc": "sliding_tde"}
    (shipped / "case_a.yaml").write_text(
        f"name: case_a\nextends: {store.scenarios / 'paper' / 'case_a.yaml'}\ncontrollers:\n"
        + "".join(f"  {old}: null\n  {new}: {{from: {old}}}\n" for old, new in renamed.items())
    )
    store_runs(tmp_path / "runs", shipped / "case_a.yaml")
    (claim,) = claims(collect([tmp_path / "runs"], tmp_path / "scenarios"))
    original = next(c for c in claims(collect([store.paper], store.scenarios)) if c.number == 1)
    assert (claim.number, claim.evidence, claim.verdicts) == (1, original.evidence, original.verdicts)


@pytest.mark.slow
def test_the_paper_section_carries_the_paper_as_spacectl_reads_it(reports: dict[str, Path]) -> None:
    headings = [line.lstrip("# ") for line in paper_text().splitlines() if line.startswith("#")]
    html, md = reports["html"].read_text(), reports["md"].read_text()
    paper = html[html.index('id="paper"') : html.index('id="indicators"')]
    assert len(headings) > 3 and all(escape(h) in paper for h in headings)
    assert all(f"#### {h}" in md for h in headings)


@pytest.mark.slow
def test_latency_diagnostic(store: ReportStore, reports: dict[str, Path], tmp_path: Path) -> None:
    text = reports["html"].read_text()
    assert "Hypothesis that fits, not the paper&#39;s stated set-up" in text
    assert "the paper&#39;s CTC rows are not explained by it" in text
    assert "of the paper on every arm joint:" in text  # the verdict computed from the ratios
    collection = collect([store.paper], store.scenarios)
    (group,) = collection.diagnostic_groups()
    run = next(r for r in group.runs if r.controller == "tde_smc")
    ratio = run.metrics["rms_error"]["arm1_j1"] / TABLE4_RMS_ERROR[("A", "tde_smc")][3]
    table = text[text.index('id="paper-latency"') :]
    assert f"{ratio:.3g}" in table[: table.index("</section>")]
    # without the runs, or without the shipped files, the report says the diagnostic was not run
    without_runs = tmp_path / "runs"
    copy_store(store.paper / "case_a_ctc_1ms", without_runs / "case_a_ctc_1ms")
    out = tmp_path / "r.md"
    write_report([without_runs], out, scenarios_dir=store.scenarios)
    assert "diagnostic was not run: no run in these stores" in out.read_text()
    write_report([without_runs], out, scenarios_dir=REPO / "tests" / "no-such-dir")
    assert "paper section" in out.read_text()  # shipped files missing: said so, no paper section


@pytest.mark.slow
def test_markdown_figures_are_sibling_files(reports: dict[str, Path]) -> None:
    md = reports["md"]
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md.read_text())
    assert links and all(link.startswith("all_figures/") for link in links)
    for link in links:
        svg = (md.parent / link).read_text()
        assert svg.startswith("<?xml") and "<svg" in svg and "Date" not in svg
        assert not re.search(r' d="[^"]*\d\.\d{3}', svg), f"{link}: coordinates beyond 1/100 pt"
    assert len(links) == len(list((md.parent / "all_figures").glob("*.svg")))


@pytest.mark.slow
def test_report_is_deterministic(store: ReportStore, tmp_path: Path) -> None:
    a, b = tmp_path / "a.html", tmp_path / "b.html"
    write_report([store.study], a, scenarios_dir=store.scenarios)
    write_report([store.study], b, scenarios_dir=store.scenarios)
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.slow
def test_markdown_changes_only_with_the_numbers(store: ReportStore, tmp_path: Path) -> None:
    """The same runs made again, at another time from another commit: the Markdown report and its figures
    are the same bytes (it can be committed), while the HTML page shows the new provenance."""
    runs = copy_store(store.study, tmp_path / "runs")
    write_report([runs], tmp_path / "before.md", scenarios_dir=store.scenarios)
    later = {"started_at": "2031-02-03T04:05:06.000000Z", "wall_time": 99.0, "git_commit": "f" * 40, "git_dirty": True}
    for path in runs.rglob("provenance.json"):
        path.write_text(json.dumps({**json.loads(path.read_text()), **later}))
    write_report([runs], tmp_path / "after.md", scenarios_dir=store.scenarios)
    write_report([runs], tmp_path / "after.html", scenarios_dir=store.scenarios)
    before, after = (tmp_path / "before.md").read_text(), (tmp_path / "after.md").read_text()
    assert after == before.replace("before_figures/", "after_figures/")
    figures = sorted((tmp_path / "before_figures").iterdir())
    assert figures and [f.read_bytes() for f in figures] == [
        (tmp_path / "after_figures" / f.name).read_bytes() for f in figures
    ]
    assert "2031-02-03T04:05:06" in (tmp_path / "after.html").read_text()


@pytest.mark.slow
def test_missing_timeseries_is_a_clear_error(cli: Cli, store: ReportStore, tmp_path: Path) -> None:
    copy = copy_store(store.study, tmp_path / "runs")
    victim = copy / "my_study" / "ctc" / TIMESERIES_FILE
    victim.unlink()
    out = tmp_path / "r.html"
    result = cli("report", copy, "-o", out)
    assert result.exit_code == 2 and "Traceback" not in result.output
    assert result.stderr.strip() == f"error: {victim}: missing (a report needs the time series)"
    assert not out.exists()
    damaged = copy_store(store.study, tmp_path / "runs2")
    (damaged / "my_study" / "ctc" / TIMESERIES_FILE).write_bytes(b"not parquet")
    result = cli("report", damaged, "-o", out)
    assert result.exit_code == 2 and f"{damaged / 'my_study' / 'ctc' / TIMESERIES_FILE}:" in result.stderr
    assert not out.exists()


@pytest.mark.slow
def test_cli_format_from_the_suffix(cli: Cli, store: ReportStore, tmp_path: Path) -> None:
    bad = cli("report", store.study, "-o", tmp_path / "r.pdf")
    assert bad.exit_code == 2 and "must end in .html or .md" in bad.stderr
    nothing = cli("report", tmp_path / "none", "-o", tmp_path / "r.md")
    assert nothing.exit_code == 2 and "no such run or store" in nothing.stderr
    run_dir = store.study / "my_study" / "ctc"
    ok = cli("report", run_dir, store.impostor, "-o", tmp_path / "r.md", "--title", "Mine")
    assert ok.exit_code == 0, ok.output
    text = (tmp_path / "r.md").read_text()
    assert text.startswith("# Mine\n") and (tmp_path / "r_figures").is_dir()


def test_decimate_keeps_the_extremes() -> None:
    import numpy as np

    t = np.linspace(0.0, 1.0, 40001)
    y = np.sin(40 * t)
    y[12345] = 7.0
    y[:5000] = np.nan  # the log plot's zeros: skipped, never drawn
    tt, yy = decimate(t, y, buckets=100)
    assert len(tt) <= 200 and yy.max() == 7.0 and yy.min() == np.nanmin(y) and np.all(np.diff(tt) > 0)
    assert np.isfinite(yy).all() and tt[0] >= t[5000]


CHROMIUM, CHROMEDRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")


@pytest.fixture(scope="module")
def browser(tmp_path_factory: pytest.TempPathFactory):
    if not (CHROMIUM.exists() and CHROMEDRIVER.exists()):
        pytest.skip(
            "Debian's chromium and chromium-driver are not installed (apt-get install chromium chromium-driver)"
        )
    webdriver = pytest.importorskip("selenium.webdriver")
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]
    flags += ["--disable-component-update", "--disable-sync", "--no-first-run", "--window-size=1280,900"]
    flags.append(f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}")
    for flag in flags:
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    yield driver
    driver.quit()


@pytest.mark.slow
def test_html_report_in_headless_chromium(browser, reports: dict[str, Path]) -> None:
    """The page loads offline with no console errors, every figure is drawn with a non-zero size, and at a
    phone's width the page itself does not scroll sideways (wide tables scroll in their own box)."""
    browser.get(reports["html"].as_uri())
    assert browser.title == "Title <b>bold</b>"
    errors = [e for e in browser.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
    assert errors == []
    sizes = browser.execute_script(
        "return [...document.querySelectorAll('figure svg')].map(s => {const r = s.getBoundingClientRect();"
        " return [r.width, r.height];});"
    )
    assert len(sizes) == reports["html"].read_text().count("<svg") and len(sizes) > 10
    assert all(w > 100 and h > 50 for w, h in sizes), sizes
    resources = browser.execute_script("return performance.getEntriesByType('resource').map(e => e.name);")
    assert resources == []  # nothing fetched
    browser.set_window_size(390, 844)
    overflow = browser.execute_script("return document.documentElement.scrollWidth - window.innerWidth;")
    assert overflow <= 0


PANELS = """return [...document.querySelectorAll('figure')].map(f => {
  const r = f.getBoundingClientRect();
  const panels = [...f.querySelectorAll('.panel svg')].map(s => {
    const b = s.getBoundingClientRect();
    return [Math.round(b.left), Math.round(b.top), b.width, s.viewBox.baseVal.width * 4 / 3];
  });
  return {id: f.id, right: r.right, left: r.left, width: window.innerWidth, panels: panels};
});"""  # each panel's place and size, and its size as drawn (pt -> px)


@pytest.mark.slow
def test_figures_fit_a_phone_and_fill_a_desktop(browser, reports: dict[str, Path]) -> None:
    """At 390 px no figure or panel reaches past the page and each panel is one to a row, shown at no less
    than 80 % of its drawn size (its 8.5 pt text at 9 px or more); at 1280 px a figure's panels share rows."""
    browser.get(reports["html"].as_uri())
    browser.set_window_size(390, 844)
    phone = browser.execute_script(PANELS)
    assert phone and all(f["left"] >= 0 and f["right"] <= f["width"] for f in phone), phone
    for f in phone:
        for left, _top, width, drawn in f["panels"]:
            assert left >= 0 and left + width <= f["width"] and width >= 0.8 * drawn, f
        assert len({top for _, top, _, _ in f["panels"]}) == len(f["panels"])  # one panel per row
    browser.set_window_size(1280, 900)
    desktop = browser.execute_script(PANELS)
    grids = [f for f in desktop if len(f["panels"]) >= 3]
    assert grids
    for f in grids:
        tops = [top for _, top, _, _ in f["panels"]]
        assert tops.count(tops[0]) >= 3, f  # three to a row
        assert all(0.9 * drawn <= width <= 1.1 * drawn for _, _, width, drawn in f["panels"]), f  # about its size


@pytest.fixture(scope="module")
def spatial(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The shipped spatial capture (23 DOFs), 0.05 s of it under its three controllers, with a payload on the
    left arm that the plant has at 5 kg and the controllers' model at 2 kg: its store and both reports."""
    tmp = tmp_path_factory.mktemp("spatial")
    source = REPO / "scenarios" / "spatial" / "three_arm_capture.yaml"
    text = source.read_text().replace("robot: ../robots/", f"robot: {REPO}/scenarios/robots/")
    payload = "payload:\n  left: {plant: {mass: 5.0, com: [0.0, 0.0, 0.05]}, model: {mass: 2.0}}\ninitial:\n"
    (tmp / "sp.yaml").write_text(text.replace("duration: 10.0", "duration: 0.05").replace("initial:\n", payload, 1))
    store_runs(tmp / "runs", tmp / "sp.yaml")
    html, md = tmp / "sp.html", tmp / "sp.md"
    write_report([tmp / "runs"], html)
    write_report([tmp / "runs"], md)
    return {"runs": tmp / "runs", "html": html, "md": md, "figures": tmp / "sp_figures"}


@pytest.mark.slow
def test_spatial_robot_snapshots_in_3d(spatial: dict[str, Path]) -> None:
    snapshot = (spatial["figures"] / "three_arm_capture_snapshots.svg").read_text()
    assert "z [m]" in snapshot and "grasp targets" in snapshot  # a 3-D projection, targets marked
    assert "base_rz \\[rad\\]" in spatial["md"].read_text()  # Markdown-escaped brackets


@pytest.mark.slow
def test_settings_name_the_payloads_of_plant_and_model_and_the_goals(spatial: dict[str, Path]) -> None:
    md, html = spatial["md"].read_text(), spatial["html"].read_text().replace("<wbr>", "")
    said = (
        "payload of left (at its end effector, folded into link left.7): in the plant 5 kg, CoM [0, 0, 0.05] m,"
        " a point mass; in the controllers' model 2 kg, CoM [0, 0, 0] m, a point mass."
    )
    assert str(markup_escape(said)) in html
    assert said.replace("[", "\\[").replace("]", "\\]") in md
    for text in (md, html):
        assert "No plant overrides" not in text and "link left.7: in the plant {mass: 1.95" in text
        assert "payload.left.model.mass" in text and "trajectory.goals.short.tip" in text
        assert "controllers.ctc.kp" in text and "N/m, N m/rad" in text and "sampling period delta (s)" in text
    assert "| payload.left.plant.mass | 5 | kg |" in md


@pytest.mark.slow
def test_no_table_overflows_at_1280_px_with_23_dofs(browser, spatial: dict[str, Path]) -> None:
    """At 1280 px every table fits its box (turned or split as compare's are), each best-value mark is on
    screen without scrolling, and the page itself does not scroll sideways."""
    browser.set_window_size(1280, 900)
    browser.get(spatial["html"].as_uri())
    boxes = browser.execute_script(
        "return [...document.querySelectorAll('.scroll')].map(s => [s.closest('section').id, s.scrollWidth,"
        " s.clientWidth]);"
    )
    assert len(boxes) >= 10 and [b for b in boxes if b[1] > b[2]] == []
    marks = browser.execute_script(
        "return [...document.querySelectorAll('td.best')].map(td => [td.getBoundingClientRect().right,"
        " td.closest('.scroll').getBoundingClientRect().right, window.innerWidth]);"
    )
    assert len(marks) >= 4 * 23 and all(right <= box <= width for right, box, width in marks), marks
    assert browser.execute_script("return document.documentElement.scrollWidth - window.innerWidth;") <= 0
