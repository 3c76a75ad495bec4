"""Controllers' ``from:`` and disturbances' ``scale:``: the same resolved scenario as the copied-out file,
late binding over the extends chain, and located problems."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest
from support.cli import Cli

from spacectl.scenario.load import load_scenario, resolved_document

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "scenarios" / "paper"

TDE = "type: tde_smc, h_bar: [10.0, 10.0, 20.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0], lambda: 5.0, boundary_layer: 0.05, \
switching: sat, gain: [0.5, 0.5, 0.5, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]"


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text).replace("CASE_C", str(PAPER / "case_c.yaml")), encoding="utf-8")
    return path


def problems(cli: Cli, path: Path) -> list[str]:
    result = cli("validate", path)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    return [line.removeprefix(f"{path}:") for line in result.stderr.splitlines()]


def test_from_and_scale_give_the_copied_out_scenario(cli: Cli, tmp_path: Path) -> None:
    reused = write(
        tmp_path / "reused.yaml",
        """\
        name: study
        extends: CASE_C
        disturbances: {scale: 2.0}
        controllers:
          ctc: null
          tde_smc_2ms: {from: tde_smc, period: 0.002}
          smc_soft: {from: ctc_smc, boundary_layer: 0.1, gain: 0.4}
        """,
    )
    copied = write(
        tmp_path / "copied.yaml",
        f"""\
        name: study
        extends: CASE_C
        disturbances:
          - dofs: [base_x, base_y, base_yaw]
            frame: base
            sines:
              - {{amplitude: 0.4, omega: 1.5707963267948966}}
              - {{amplitude: 0.4, omega: 6.283185307179586}}
          - dofs: [arm1_j1, arm1_j2, arm1_j3, arm2_j1, arm2_j2, arm2_j3]
            sines:
              - {{amplitude: 0.1, omega: 7.853981633974483}}
              - {{amplitude: 0.1, omega: 1.2566370614359172}}
        controllers:
          ctc: null
          tde_smc_2ms: {{{TDE}, period: 0.002}}
          smc_soft:
            type: ctc_smc
            period: 0.001
            lambda: 5.0
            gain: 0.4
            boundary_layer: 0.1
            switching: sat
        """,
    )
    a, b = resolved_document(reused), resolved_document(copied)
    assert a == b
    assert "from" not in str(a) and "scale" not in str(a)
    sa, sb = load_scenario(reused), load_scenario(copied)
    assert sa.spec == sb.spec
    assert (sa.disturbance[0] == sb.disturbance[0]).all()
    assert list(sa.controllers) == ["ctc_smc", "tde_smc", "tde_smc_2ms", "smc_soft"]
    show = cli("show", reused)
    assert show.exit_code == 0 and "from:" not in show.stdout and "scale:" not in show.stdout


def test_from_binds_late_chains_and_reaches_removed_controllers(tmp_path: Path) -> None:
    """A source overridden further down the chain is seen with the override; a removed one with its
    settings before the removal (Case D, scenarios/paper/case_d.yaml)."""
    parent = write(
        tmp_path / "parent.yaml",
        """\
        name: parent
        extends: CASE_C
        controllers: {slow: {from: tde_smc, period: 0.004}, slower: {from: slow, period: 0.008}}
        """,
    )
    child = write(
        tmp_path / "child.yaml", f"name: child\nextends: {parent}\ncontrollers: {{tde_smc: {{lambda: 6.0}}}}\n"
    )
    doc = resolved_document(child)["controllers"]
    assert doc["slow"]["lambda"] == doc["slower"]["lambda"] == 6.0
    assert (doc["slow"]["period"], doc["slower"]["period"]) == (0.004, 0.008)
    copied = Path(__file__).parent / "data" / "case_d_copied.yaml"  # Case D before from: existed
    assert resolved_document(PAPER / "case_d.yaml") == resolved_document(copied)
    assert load_scenario(PAPER / "case_d.yaml").spec == load_scenario(copied).spec


def test_entry_scale_and_inherited_scale_multiply(tmp_path: Path) -> None:
    parent = write(
        tmp_path / "parent.yaml",
        """\
        name: parent
        extends: CASE_C
        disturbances:
          - {dofs: [arm1_j1], scale: 2.0, constant: 0.5, sines: [{amplitude: 1.0, omega: 1.0}],
             steps: [{amplitude: -1.0, time: 1.0}], noise: {std: 0.25, dt: 0.01}}
        """,
    )
    entry = resolved_document(parent)["disturbances"][0]
    assert "scale" not in entry
    assert (entry["constant"], entry["sines"][0]["amplitude"], entry["steps"][0]["amplitude"]) == (1.0, 2.0, -2.0)
    assert entry["noise"] == {"std": 0.5, "dt": 0.01}
    child = write(tmp_path / "child.yaml", f"name: child\nextends: {parent}\ndisturbances: {{scale: 3.0}}\n")
    entry = resolved_document(child)["disturbances"][0]
    assert (entry["constant"], entry["sines"][0]["amplitude"], entry["noise"]["std"]) == (3.0, 6.0, 1.5)


def test_from_problems_are_located(cli: Cli, tmp_path: Path) -> None:
    path = write(
        tmp_path / "bad.yaml",
        """\
        name: bad
        extends: CASE_C
        controllers:
          a: {from: b, period: 0.002}
          b: {from: a}
          c: {from: nowhere}
          d: {from: d}
          e: {from: 3}
        """,
    )
    assert problems(cli, path) == [
        "5:13: controllers.b.from: circular from: a -> b -> a",
        "6:13: controllers.c.from: unknown controller 'nowhere' (controllers: a, b, ctc, ctc_smc, d, e, tde_smc)",
        "7:13: controllers.d.from: circular from: d -> d",
        "8:13: controllers.e.from: must be the name of a controller",
    ]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        pytest.param(
            "name: entry\nextends: CASE_C\ndisturbances:\n  - {dofs: [arm1_j1], constant: 1.0, scale: -2.0}\n",
            ["4:45: disturbances.0.scale: must be >= 0"],
            id="negative scale of an entry",
        ),
        pytest.param(
            "name: m\nextends: CASE_C\ndisturbances: {scale: .inf, by: 2}\n",
            [
                "3:23: disturbances.scale: must be a finite number",
                "3:29: disturbances.by: unknown field (this form takes scale only)",
            ],
            id="non-finite scale and an unknown field",
        ),
    ],
)
def test_scale_problems_are_located(cli: Cli, tmp_path: Path, text: str, expected: list[str]) -> None:
    assert problems(cli, write(tmp_path / "bad.yaml", text)) == expected


def test_scaling_without_inherited_disturbances_is_a_problem(cli: Cli, tmp_path: Path) -> None:
    root = write(tmp_path / "root.yaml", (PAPER / "case_a.yaml").read_text().replace(
        "../robots", str(REPO / "scenarios" / "robots")) + "disturbances: {scale: 2.0}\n")  # fmt: skip
    assert [p.split(": ", 1)[1] for p in problems(cli, root)] == [
        "disturbances.scale: no inherited disturbances to scale"
    ]


def test_the_documented_example_validates(tmp_path: Path) -> None:
    page = (REPO / "docs" / "scenarios.md").read_text()
    example = page.split("## Reuse", 1)[1].split("```yaml\n", 1)[1].split("```", 1)[0]
    path = write(tmp_path / "example.yaml", "name: example\n" + example.replace("../paper/case_c.yaml", "CASE_C"))
    s = load_scenario(path)
    assert s.controllers["tde_smc_2ms"].period == 0.002
    assert s.plant.model.mass[3] == 16.0 and s.robot.model.mass[3] == 13.0
    assert s.spec.disturbances[0].sines[0].amplitude == 0.4


def test_a_resolved_document_has_no_anchors_or_aliases() -> None:
    """Settings shared by from: are one object in memory; written out, each controller has its own copy."""
    from spacectl.scenario.load import dump_yaml, resolved_document

    text = dump_yaml(resolved_document(Path(__file__).parents[1] / "scenarios" / "paper" / "case_d.yaml"))
    assert "&" not in text and "*" not in text


# -- overrides and from: ---------------------------------------------------------------------------------


def test_an_override_reaches_the_copies_that_do_not_set_its_field(tmp_path: Path) -> None:
    """--set acts as if the file said it: before from: is followed, so a copy takes the overridden field
    unless it sets that field itself; the same as the edit written in the file."""
    study = write(
        tmp_path / "study.yaml",
        """\
        name: study
        extends: CASE_C
        controllers:
          fast: {from: tde_smc, period: 0.0005}
          faster: {from: fast, lambda: 6.0}
        """,
    )
    overrides = {
        "controllers.tde_smc.lambda": 7.0,
        "controllers.tde_smc.period": 0.004,
        "controllers.tde_smc.gain.0": 0.9,
        "controllers.fast.h_bar.2": 30.0,  # a list fast only copies: written out in fast, one item changed
    }
    controllers = resolved_document(study, overrides)["controllers"]
    assert [controllers[c]["lambda"] for c in ("tde_smc", "fast", "faster")] == [7.0, 7.0, 6.0]
    assert [controllers[c]["period"] for c in ("tde_smc", "fast", "faster")] == [0.004, 0.0005, 0.0005]
    assert [controllers[c]["gain"][0] for c in ("tde_smc", "fast", "faster")] == [0.9, 0.9, 0.9]
    assert [controllers[c]["h_bar"][2] for c in ("tde_smc", "fast", "faster")] == [20.0, 30.0, 30.0]
    edited = write(
        tmp_path / "edited.yaml",
        """\
        name: study
        extends: CASE_C
        controllers:
          tde_smc: {lambda: 7.0, period: 0.004, gain: [0.9, 0.5, 0.5, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]}
          fast: {from: tde_smc, period: 0.0005, h_bar: [10.0, 10.0, 30.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]}
          faster: {from: fast, lambda: 6.0}
        """,
    )
    assert resolved_document(edited)["controllers"] == controllers
    removed = resolved_document(study, {"controllers.fast.boundary_layer": None, "controllers.fast.switching": "sgn"})
    assert "boundary_layer" not in removed["controllers"]["fast"]  # null removes a copied field, as in a file
    assert "boundary_layer" in removed["controllers"]["tde_smc"]


def test_a_bad_override_is_named_where_a_copy_takes_it(cli: Cli, tmp_path: Path) -> None:
    study = write(tmp_path / "study.yaml", "name: s\nextends: CASE_C\ncontrollers:\n  fast: {from: tde_smc}\n")
    result = cli("show", study, "--set", "controllers.tde_smc.lambda=abc")
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        f"--set controllers.tde_smc.lambda=abc: controllers.{c}.lambda: must be a number or a list, not text "
        "(got 'abc')"
        for c in ("tde_smc", "fast")
    ]


def test_a_controller_removed_by_an_override_is_still_a_source(tmp_path: Path) -> None:
    study = write(tmp_path / "study.yaml", "name: s\nextends: CASE_C\ncontrollers:\n  fast: {from: tde_smc}\n")
    scenario = load_scenario(study, {"controllers.tde_smc.lambda": 8.0, "controllers.tde_smc": None})
    assert list(scenario.document["controllers"]) == ["ctc", "ctc_smc", "fast"]
    assert scenario.document["controllers"]["fast"]["lambda"] == 8.0  # as it stood when it was removed


def test_a_long_from_chain_resolves_and_its_cycle_is_named(cli: Cli, tmp_path: Path) -> None:
    """1000 controllers chained by from:, in the order that made the recursive expansion the deepest."""
    n = 1000
    chain = "".join(f"  c{i}: {{from: c{i + 1}}}\n" for i in range(n)) + f"  c{n}: {{from: tde_smc, lambda: 9.0}}\n"
    long = write(tmp_path / "long.yaml", f"name: long\nextends: CASE_C\ncontrollers:\n{chain}")
    controllers = resolved_document(long)["controllers"]
    assert all(controllers[f"c{i}"]["lambda"] == 9.0 for i in range(n + 1))
    assert controllers["c0"]["period"] == controllers["tde_smc"]["period"]
    looped = write(tmp_path / "looped.yaml", long.read_text().replace("{from: tde_smc, lambda: 9.0}", "{from: c0}"))
    found = problems(cli, looped)
    assert len(found) == 1
    assert found[0].startswith(f"{n + 4}:")
    assert f": controllers.c{n}.from: circular from: c0 -> c1 -> c2 -> " in found[0]
    assert found[0].endswith(f" -> c{n} -> c0")
