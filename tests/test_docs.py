"""The docs cannot go stale: the commands of README.md and docs/*.md run, page by page and in order, in a
copy of the scenarios and baselines; every file a page shows is the file shipped in the repository; every
command, module and test a page names exists; every relative link leads to a file and heading that exist.

Blocks: ``console`` (lines ``$ spacectl ...``, then the output lines the command must print; ``# exits N``
at the end of a command: the status it must exit with) and ``python`` are run; a block marked
``skip="why"`` is shown, not run; ``sh`` blocks (make targets) are never run. Commands that only read files
(:data:`READ_ONLY`) run in the fast tier, in this process; every block runs in the slow tier, as a user
would run it.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from spacectl.cli import app
from spacectl.run.exits import table

REPO = Path(__file__).resolve().parents[1]
PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
BIN = Path(sys.executable).parent
FENCE = re.compile(r"^```(\w+)((?: +\w+=\"[^\"]*\")*)\n(.*?)^```$", re.S | re.M)
ATTRIBUTE = re.compile(r"(\w+)=\"([^\"]*)\"")
EXIT = re.compile(r"\s+# exits (\d+)$")
LINK = re.compile(r"\]\(([^)\s]+)\)")
COMMENT = re.compile(r"<!--.*?-->", re.S)
READ_ONLY = frozenset({"validate", "show", "list", "schema", "urdf", "mjcf", "import"})
"""The commands that read input files and write at most a file: no simulation, no store."""
COPIED = ("scenarios", "baselines")
TIMEOUT = 600.0


def page_id(page: Path) -> str:
    return page.relative_to(REPO).as_posix()


def blocks(text: str) -> list[tuple[str, dict[str, str], str]]:
    """(language, attributes such as title and skip, body) of every fenced block, in order."""
    return [(m.group(1), dict(ATTRIBUTE.findall(m.group(2))), m.group(3)) for m in FENCE.finditer(text)]


def commands(body: str) -> list[tuple[str, int, list[str]]]:
    """(command, the status it must exit with, the output lines shown under it) of a console block."""
    out: list[tuple[str, int, list[str]]] = []
    for line in body.splitlines():
        if line.startswith("$ "):
            command = line[2:]
            expected = int(m.group(1)) if (m := EXIT.search(command)) else 0
            out.append((EXIT.sub("", command), expected, []))
        elif out and line.strip():
            out[-1][2].append(line)
    return out


def runnable(page: Path) -> list[tuple[str, str]]:
    """(language, body) of the page's blocks that run, in order."""
    return [(lang, body) for lang, attrs, body in blocks(page.read_text()) if lang in ("console", "python")
            and "skip" not in attrs]  # fmt: skip


def workdir(tmp_path: Path) -> Path:
    for name in COPIED:
        shutil.copytree(REPO / name, tmp_path / name)
    return tmp_path


def check_output(command: str, shown: list[str], printed: str) -> None:
    assert "Traceback" not in printed, f"{command}\n{printed}"
    for line in shown:  # the output the page shows is what the command prints
        assert line in printed, f"{command}: {line!r} not printed\n{printed}"


def test_every_page_runs_something_or_says_why_not() -> None:
    quiet = {"docs/architecture.md", "docs/development.md", "docs/paper.md"}  # prose and tables only
    assert {page_id(p) for p in PAGES if not runnable(p)} == quiet


@pytest.mark.parametrize("page", PAGES, ids=page_id)
def test_shown_files_are_the_shipped_files(page: Path) -> None:
    for _lang, attrs, body in blocks(page.read_text()):
        if (title := attrs.get("title")) is not None:
            assert (REPO / title).read_text() == body, f"{page_id(page)} shows {title} other than it is"


@pytest.mark.parametrize("page", PAGES, ids=page_id)
def test_named_commands_exist(page: Path) -> None:
    known = {c.name or c.callback.__name__ for c in app.registered_commands}
    text = COMMENT.sub("", page.read_text())  # a comment is a note to the editors, not a command
    code = [line.removeprefix("$ ") for _lang, _attrs, body in blocks(text) for line in body.splitlines()]
    code += re.findall(r"`([^`\n]+)`", FENCE.sub("", text))
    named = {m.group(1) for c in code if (m := re.match(r"spacectl ([a-z][a-z-]*)", c))}
    assert not named - known, f"{page_id(page)} names commands that do not exist: {sorted(named - known)}"


def _anchors(page: Path) -> set[str]:
    """GitHub's anchors of a page's headings: lower case, punctuation dropped, spaces as hyphens."""
    headings = re.findall(r"^#+ (.+)$", FENCE.sub("", page.read_text()), re.M)
    return {re.sub(r"[^\w\- ]", "", h.strip().lower()).replace(" ", "-") for h in headings}


@pytest.mark.parametrize("page", PAGES, ids=page_id)
def test_links_lead_somewhere(page: Path) -> None:
    for link in LINK.findall(FENCE.sub("", page.read_text())):
        if re.match(r"\w+://", link):
            continue
        path, _, anchor = link.partition("#")
        target = (page.parent / path).resolve() if path else page
        assert target.exists(), f"{page_id(page)}: {link} leads nowhere"
        if anchor:
            assert anchor in _anchors(target), f"{page_id(page)}: {link}: no such heading"


@pytest.mark.parametrize("page", PAGES, ids=page_id)
def test_named_sources_exist(page: Path) -> None:
    """Every module, test and benchmark a page names in code spans is where it says (a move goes stale here)."""
    named = re.findall(r"`((?:spacectl|tests|bench)/[\w./-]*)`", page.read_text())
    missing = [path for path in named if not (REPO / path).exists()]
    assert not missing, f"{page_id(page)} names files that do not exist: {missing}"


def test_the_maps_are_the_package() -> None:
    """The README's tree has a line per folder of spacectl/, and docs/architecture.md a line per module."""
    package = REPO / "spacectl"
    folders = {p.name for p in package.iterdir() if (p / "__init__.py").exists()}
    tree = (REPO / "README.md").read_text().split("```\nspacectl/\n", 1)[1].split("```", 1)[0]
    assert set(re.findall(r"^  (\w+)/ ", tree, re.M)) == folders
    entry = {"__init__.py", "cli/__init__.py"}  # the API and main; any other __init__ is a docstring only
    modules = {m for p in package.rglob("*.py") if (m := p.relative_to(package).as_posix()) in entry
               or p.name != "__init__.py"}  # fmt: skip
    mapped = set(re.findall(r"^\| `([\w/]+\.py)` \|", (REPO / "docs" / "architecture.md").read_text(), re.M))
    assert mapped == modules, f"unmapped: {sorted(modules - mapped)}, gone: {sorted(mapped - modules)}"


@pytest.mark.parametrize("page", [p for p in PAGES if runnable(p)], ids=page_id)
def test_read_only_commands(page: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The fast tier: the page's commands that only read files, in order, in this process."""
    monkeypatch.chdir(workdir(tmp_path))
    monkeypatch.setenv("COLUMNS", "100")
    for lang, body in runnable(page):
        for command, expected, shown in commands(body) if lang == "console" else []:
            argv = shlex.split(command)
            if argv[0] != "spacectl" or argv[1] not in READ_ONLY:
                continue
            done = CliRunner().invoke(app, argv[1:])
            assert done.exit_code == expected, f"{command}\n{done.output}\n{done.exception!r}"
            check_output(command, shown, done.output)


@pytest.mark.slow
@pytest.mark.parametrize("page", [p for p in PAGES if runnable(p)], ids=page_id)
def test_every_command_runs(page: Path, tmp_path: Path) -> None:
    """The slow tier: every console and python block of the page, in order, as separate processes."""
    cwd = workdir(tmp_path)
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}", "COLUMNS": "100"}
    for lang, body in runnable(page):
        if lang == "python":
            done = subprocess.run(
                [sys.executable, "-c", body], cwd=cwd, env=env, capture_output=True, text=True, timeout=TIMEOUT
            )
            assert done.returncode == 0, f"{body}\n{done.stdout}\n{done.stderr}"
            continue
        for command, expected, shown in commands(body):
            done = subprocess.run(
                shlex.split(command), cwd=cwd, env=env, capture_output=True, text=True, timeout=TIMEOUT
            )
            assert done.returncode == expected, f"{command}\n{done.stdout}\n{done.stderr}"
            check_output(command, shown, done.stdout + done.stderr)


def test_the_exit_table_is_the_code() -> None:
    """docs/cli.md's exit statuses are those of spacectl/run/exits.py, row by row."""
    section = (REPO / "docs" / "cli.md").read_text().split("## Exit status", 1)[1].split("\n## ", 1)[0]
    documented = re.findall(r"^\| ([\d, ]+) \|", section, re.M)
    codes = [code.replace(" (", ", ").rstrip(")") for code, _ in table()]
    assert documented == codes
