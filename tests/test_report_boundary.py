"""The report folder is a boundary (issue 26): a scenario's ``name`` becomes a file stem that
cannot leave the folder, and a name no file system holds is refused naming ``name``.

Oracle: the files on disk after the run (every file under the temporary root is listed, so a
file written anywhere else is seen), not what the command prints.
"""

from __future__ import annotations

import html
import json
import os
from pathlib import Path

import pytest

from reorient.cli import main
from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.files import MAX_STEM, file_stem
from reorient.scenarios.files import BUILTIN_DIR

QUADRUPED = (BUILTIN_DIR / "quadruped-tail.toml").read_text().replace("mujoco = true", "mujoco = false")


def _named(tmp_path: Path, name: str) -> Path:
    text = QUADRUPED.replace('name = "quadruped-tail"', f"name = {json.dumps(name)}")
    assert f"name = {json.dumps(name)}" in text
    path = tmp_path / "in.toml"
    path.write_text(text)
    return path


def _files(root: Path) -> set[Path]:
    return {p for p in root.rglob("*") if p.is_file()}


@pytest.mark.parametrize("name, stem", [("../escaped", "escaped"), ("</script>", "script"),
                                        ("a/b\\c", "a-b-c"), ("..", None), ("", None),
                                        ("tail 2 -- fast", "tail-2-fast"), ("x" * MAX_STEM, "x" * MAX_STEM),
                                        ("é" * 150, None), ("x" * 300, None)])
def test_file_stem_is_a_safe_slug_or_refused_naming_name(name, stem):
    if stem is None:
        with pytest.raises(InvalidParameterError, match=r"^name = "):
            file_stem(name)
    else:
        assert file_stem(name) == stem
        assert "/" not in stem and not stem.startswith(".") and len(stem.encode()) <= MAX_STEM
    with pytest.raises(InvalidTypeError, match=r"^name = "):
        file_stem(None)


@pytest.mark.parametrize("name, stem", [("../escaped", "escaped"), ("</script>", "script")])
def test_a_hostile_name_writes_only_inside_the_report_folder(tmp_path, capsys, monkeypatch, name, stem):
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    source = _named(tmp_path, name)
    monkeypatch.chdir(work)
    before = _files(tmp_path)
    assert main(["run", str(source)]) == 0  # the default folder: out/STEM
    out = work / "out" / stem
    written = _files(tmp_path) - before
    assert written and all(p.parent == out for p in written), sorted(map(str, written))
    assert {p.name for p in written} >= {f"{stem}.png", f"{stem}.csv", f"{stem}.json", "report.html"}
    page = (out / "report.html").read_text()
    assert html.escape(name) in page and "</script>" not in page  # shown, escaped
    assert f"table: {Path('out') / stem / (stem + '.csv')}" in capsys.readouterr().out
    # and with --out: still nothing beside the folder
    before = _files(tmp_path)
    assert main(["run", str(source), "--out", "r"]) == 0
    assert {p.parent for p in _files(tmp_path) - before} == {work / "r"}
    assert not [p for p in os.listdir(work) if p.startswith(".")]  # no stage left behind


def test_a_name_no_file_system_holds_is_refused_before_work(tmp_path, capsys, monkeypatch):
    source = _named(tmp_path, "x" * 300)
    monkeypatch.chdir(tmp_path)
    before = _files(tmp_path)
    assert main(["run", str(source)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and ": name: must be at most" in err
    assert _files(tmp_path) == before and not (tmp_path / "out").exists()
