"""spacectl run's compile notice: what numba compiles, as it compiles it (its compile events), with a clock from
the first second, in the terminal's width; a line redrawn on a terminal, plain lines elsewhere."""

from __future__ import annotations

import os
import pty
import re
import select
import subprocess
import time
from pathlib import Path

import pytest
from numba import njit
from support.cli import SPACECTL

from spacectl.cli.progress import CompileNotice, fit

REPO = Path(__file__).resolve().parents[1]
CASE_A = REPO / "scenarios" / "paper" / "case_a.yaml"
CLOCK = re.compile(r" \.\.\. (\d+) s$")


@pytest.mark.parametrize("width", [60, 200])
def test_fit_keeps_the_clock_and_the_width(width: int) -> None:
    long = "spacectl: compiling the TDE-SMC loop: rk4_step_into (first run only, then loaded from the cache)"
    candidates = [long, "spacectl: compiling the TDE-SMC loop (first run only)", "compiling the TDE-SMC loop"]
    text = fit(candidates, width, " ... 12 s")
    assert len(text) <= width and text.endswith(" ... 12 s")
    assert text == (long if width == 200 else "compiling the TDE-SMC loop") + " ... 12 s"
    cut = fit(["x" * 100], 20, " ... 3 s")
    assert cut == "x" * 9 + "... ... 3 s" and len(cut) == 20


def _compile_something_new() -> None:
    """A real compile: a function numba has not seen in this process (a new closure each call)."""
    offset = time.monotonic()

    def notice_me(x: float) -> float:
        return x + offset

    njit(notice_me)(1.0)


def test_a_plain_stream_gets_a_line_when_a_compile_starts_and_one_when_it_is_done(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("COLUMNS", "200")
    with (tmp_path / "stderr").open("w+") as stream:
        with CompileNotice(show=True, stream=stream):
            _compile_something_new()
        stream.seek(0)
        lines = stream.read().splitlines()
    assert lines[0].startswith("spacectl: compiling the kernels: notice_me"), lines
    assert CLOCK.search(lines[0]), lines
    assert re.fullmatch(r"spacectl: compiled the kernels \(\d+ functions?.*\) in \d+ s", lines[-1]), lines
    assert len(lines) == 2 and all(len(line) <= 200 for line in lines), lines


def test_a_terminal_gets_the_line_redrawn_in_place_within_its_width(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "60")
    master, slave = pty.openpty()
    with os.fdopen(slave, "w") as stream:
        with CompileNotice(show=True, stream=stream):
            _compile_something_new()
        text = _read_all(master).replace("\r\n", "\n")  # the terminal's own \n -> \r\n
    os.close(master)
    drawn = text.removesuffix("\n").split("\r")[1:]
    assert drawn and all(part.endswith("\x1b[K") for part in drawn), repr(text)
    assert all(len(part.removesuffix("\x1b[K")) <= 59 for part in drawn), repr(text)
    assert "compiled the kernels" in drawn[-1], repr(text)


def test_quiet_shows_nothing(tmp_path: Path) -> None:
    with (tmp_path / "stderr").open("w+") as stream:
        with CompileNotice(show=False, stream=stream):
            _compile_something_new()
        assert stream.tell() == 0


def _read_all(fd: int, timeout: float = 0.5) -> str:
    chunks = []
    while select.select([fd], [], [], timeout)[0]:
        try:
            data = os.read(fd, 65536)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    return b"".join(chunks).decode()


def _spacectl_run(tmp_path: Path, name: str) -> list[str]:
    short = tmp_path / f"{name}.yaml"
    short.write_text(f"extends: {CASE_A}\nsimulation: {{duration: 0.05}}\ntrajectory: {{duration: 0.05}}\n")
    return [str(SPACECTL), "run", str(short), "-c", "tde_smc", "-o", str(tmp_path / name)]


@pytest.mark.slow
def test_a_cold_first_run_says_what_it_compiles_with_a_clock_piped_and_on_a_terminal(tmp_path: Path) -> None:
    """Two first runs in empty numba caches at once: piped at 60 columns, every line fits, the first says it
    compiles and the clock only grows, the TDE-SMC loop is named and the compile said done before the run's
    line; on a 200-column terminal, the line is redrawn in place as its clock goes up."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache-piped"), "COLUMNS": "60"}
    piped = subprocess.Popen(
        _spacectl_run(tmp_path, "piped"), stderr=subprocess.PIPE, stdout=subprocess.PIPE, env=env, text=True
    )
    master, slave = pty.openpty()
    tty_env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache-tty"), "COLUMNS": "200"}
    on_tty = subprocess.Popen(_spacectl_run(tmp_path, "tty"), stderr=slave, stdout=subprocess.PIPE, env=tty_env)
    os.close(slave)
    chunks = []
    while on_tty.poll() is None or select.select([master], [], [], 0)[0]:
        if select.select([master], [], [], 0.5)[0]:
            try:
                chunks.append(os.read(master, 65536))
            except OSError:
                break
    os.close(master)
    _, err = piped.communicate(timeout=600)
    assert (piped.returncode, on_tty.wait()) == (0, 0), err

    lines = err.splitlines()
    assert all(len(line) <= 60 for line in lines), lines
    assert lines[0].startswith("spacectl: compiling ") and CLOCK.search(lines[0]), lines
    clocks: list[int] = []
    for line in lines:  # within a burst of compiles (ended by its "compiled" line) the clock only grows
        if (m := CLOCK.search(line)) is not None:
            assert not clocks or int(m.group(1)) >= clocks[-1], lines
            clocks.append(int(m.group(1)))
        elif line.startswith("spacectl: compiled "):
            clocks = []
    assert any("TDE-SMC loop" in line for line in lines), lines
    done = next(i for i, line in enumerate(lines) if line.startswith("spacectl: compiled "))
    assert done < next(i for i, line in enumerate(lines) if line.startswith("case_a/tde_smc: ok in ")), lines

    text = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", b"".join(chunks).decode(errors="replace"))
    bursts = text.split("spacectl: compiled ")[:-1]  # each ends with its line: compiled ... in N s
    assert bursts, text[:2000]
    for burst in bursts:  # a burst's clock starts at 0 and only grows
        seconds = [int(s) for s in re.findall(r"spacectl: compiling [^\r\n]*? \.\.\. (\d+) s", burst)]
        assert seconds and seconds[0] == 0 and seconds == sorted(seconds), burst[:2000]
    assert "compiling the TDE-SMC loop" in text and re.search(r"spacectl: compiled [^\r\n]*TDE-SMC loop", text)
    assert text.count("\r") > len(bursts) * 2, "not redrawn in place"
