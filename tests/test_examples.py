"""Every example of ``examples/`` runs and prints what its ``NAME.out`` says.

An ``.out`` file is the example's expected output: its first line is the command
(``$ reorient ...`` or ``$ python examples/NAME.py``; ``OUT`` stands for an output folder),
the rest what the command prints. ``...`` in a line stands for text that changes from run to
run (a time). Each number printed must be the one written, to the digits written (one unit
of the last digit) or 1e-3 relative, whichever is looser; the rest of the line must match as
written. The README's own robot (its "Your own robot" file) is ``examples/tailed_robot.toml``.
"""

from __future__ import annotations

import re
import runpy
import shlex
import sys
import tomllib
from pathlib import Path

import pytest

from reorient.cli import main

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
NUMBER = r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?"
_TOKEN = re.compile(rf"(\.\.\.|{NUMBER})")


def _pattern(line: str) -> tuple[re.Pattern[str], list[str]]:
    """A regular expression matching ``line`` with its numbers captured, ``...`` as any text;
    and the numbers as written."""
    parts, numbers = [], []
    for i, piece in enumerate(_TOKEN.split(line)):
        if i % 2 == 0:
            parts.append(re.escape(piece))
        elif piece == "...":
            parts.append(".*?")
        else:
            parts.append(f"({NUMBER})")
            numbers.append(piece)
    return re.compile("".join(parts) + r"\Z"), numbers


def _unit(written: str) -> float:
    """One unit of the last digit of a number as written (``0.905`` -> 0.001, ``1.5e-3`` -> 1e-4)."""
    mantissa, _, exponent = written.lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 10.0 ** (int(exponent or 0) - decimals)


def check_output(expected: list[str], actual: list[str]) -> None:
    """Assert ``actual`` lines match ``expected`` (module docstring)."""
    assert len(actual) == len(expected), "\n".join(actual)
    for want, got in zip(expected, actual, strict=True):
        pattern, numbers = _pattern(want)
        match = pattern.match(got)
        assert match, f"expected {want!r}\n     got {got!r}"
        for written, value in zip(numbers, match.groups(), strict=True):
            w, v = float(written), float(value)
            assert abs(v - w) <= max(_unit(written), 1e-3 * abs(w)), f"{value} != {written} in {got!r}"


def _outputs() -> list[Path]:
    return sorted(EXAMPLES.glob("*.out"))


@pytest.mark.parametrize("path", _outputs(), ids=lambda p: p.stem)
def test_example_prints_its_expected_output(path, tmp_path, capsys, monkeypatch):
    first, *expected = path.read_text(encoding="utf-8").rstrip("\n").split("\n")
    assert first.startswith("$ ")
    out = tmp_path / "out"
    argv = [str(out) if a == "OUT" else a for a in shlex.split(first[2:])]
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    capsys.readouterr()
    if argv[0] == "reorient":
        assert main(argv[1:]) == 0, capsys.readouterr().err
    else:
        assert argv[0] == "python" and len(argv) == 2, first
        monkeypatch.setattr(sys, "argv", argv[1:])
        runpy.run_path(str(ROOT / argv[1]), run_name="__main__")
    printed = capsys.readouterr().out.replace(str(out), "OUT").rstrip("\n").split("\n")
    check_output(expected, printed)


def test_every_example_has_an_expected_output():
    commands = " ".join(p.read_text().split("\n")[0] for p in _outputs())
    for example in [*EXAMPLES.glob("*.toml"), *EXAMPLES.glob("*.py")]:
        assert f"examples/{example.name}" in commands or example.name in _sweeps(), example.name


def _sweeps() -> set[str]:
    """Sweep specs and the files they name, run through their script."""
    names = set()
    for spec in EXAMPLES.glob("*.toml"):
        data = tomllib.loads(spec.read_text())
        if "parameters" in data:
            names.add(spec.name)
    return names


def test_the_readme_robot_is_the_tailed_robot_example():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = re.search(r"cat > my_robot.toml <<'EOF'\n(.*?)\nEOF\n", readme, re.S)
    assert block, "the README's robot file is gone"
    assert tomllib.loads(block.group(1)) == tomllib.loads((EXAMPLES / "tailed_robot.toml").read_text())


def test_the_output_check_can_fail():
    check_output(["peak 0.905 N m, took ... s"], ["peak 0.9054 N m, took 1.2 s"])
    for wrong in (["peak 0.907 N m, took 1 s"], ["peak 0.905 N s, took 1 s"], ["x", "y"]):
        with pytest.raises(AssertionError):
            check_output(["peak 0.905 N m, took ... s"], wrong)
