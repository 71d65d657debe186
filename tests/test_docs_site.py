"""The documentation site builds clean (``make docs``: mkdocs, warnings are errors) with the
guide, the API reference of every public module, the examples and the generated TOML key
reference; and the key reference says what the scenario-file reader accepts.

Oracles for the reference: :func:`reorient.scenarios.files.loads` itself -- a file setting
every documented key of a table to its documented default reads to the same options as a
file leaving them out.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from reorient.scenarios import files
from reorient.scenarios.reference import key_reference

ROOT = Path(__file__).resolve().parents[1]


def _rows(text: str, heading: str) -> dict[str, str]:
    """``key -> default`` of the table under ``### heading`` of the reference."""
    section = text.split(f"### {heading}\n", 1)[1].split("\n#", 1)[0]
    return {m.group(1): m.group(2) for m in re.finditer(r"^\| `([^`]+)` \|[^|]+\|[^|]+\| (.+?) \|$",
                                                         section, re.M)}


def _file(extra: str, scenario: str, robot: str = "") -> str:
    return f'{robot}\n[task]\nscenario = "{scenario}"\n{extra}'


def _tables(rows: dict[str, str], skip: tuple[str, ...] = ()) -> str:
    """TOML setting every ``section.key = default`` of ``rows``."""
    by_table: dict[str, list[str]] = {}
    for key, value in rows.items():
        table, _, name = key.rpartition(".")
        if key not in skip and value != "none":
            by_table.setdefault(table, []).append(f"{name} = {value}")
    return "\n".join(f"[{t}]\n" + "\n".join(v) for t, v in by_table.items())


@pytest.mark.parametrize("scenario", ["planar", "fall", "biped-flight", "template-tail"])
def test_documented_defaults_are_the_readers_defaults(scenario):
    text = key_reference()
    rows = _rows(text, f'scenario = "{scenario}"')
    assert rows, scenario
    robot = '[robot]\nbuilder = "planar"\n' if scenario == "planar" else ""
    # one spelling of an angle: NAME_deg and NAME set the same option once
    skip = tuple(k[:-4] for k in rows if k.endswith("_deg") and k[:-4] in rows)
    task = _tables({k: v for k, v in rows.items() if k.startswith("task.")}, skip)
    rest = _tables({k: v for k, v in rows.items() if not k.startswith("task.")}, skip)
    given = files.loads(robot + task.replace("[task]", f'[task]\nscenario = "{scenario}"') + "\n" + rest)
    bare = files.loads(_file("", scenario, robot))
    assert given.options == bare.options or _same(given.options, bare.options)


def _same(a: object, b: object) -> bool:
    import dataclasses

    return all(np.allclose(getattr(a, f.name), getattr(b, f.name)) if isinstance(getattr(a, f.name), float
               | tuple | np.ndarray) else getattr(a, f.name) == getattr(b, f.name)
               for f in dataclasses.fields(a))


def test_documented_builder_defaults_are_the_builders():
    rows = _rows(key_reference(), 'builder = "planar"')
    parts = _tables(rows).replace("[robot.", "[robot.")
    given = files.loads('[robot]\nbuilder = "planar"\n' + parts + '\n[task]\nscenario = "planar"\n')
    bare = files.loads('[robot]\nbuilder = "planar"\n[task]\nscenario = "planar"\n')
    assert given.options.model == bare.options.model
    assert set(rows) == {f"robot.{p}.{k}" for p, keys in files.BUILDERS["planar"].items() for k in keys}


def test_the_site_builds_with_warnings_as_errors(tmp_path):
    pytest.importorskip("mkdocs", reason="the docs extra (pip install -e '.[docs]') builds the site")
    pytest.importorskip("mkdocstrings")
    site = tmp_path / "site"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1",
           "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-f",
                           str(ROOT / "mkdocs.yml"), "-d", str(site)], capture_output=True, text=True,
                          env=env, cwd=ROOT, timeout=300)
    print(f"docs build: {time.perf_counter() - start:.1f} s")
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    keys = (site / "keys" / "index.html").read_text()
    for builder, parts in files.BUILDERS.items():
        for part, table in parts.items():
            for key in table:
                assert f"robot.{part}.{key}" in keys, (builder, part, key)
    api = (site / "api" / "analysis" / "index.html").read_text()
    assert 'id="reorient.analysis.template.optimal_gearing"' in api
    examples = (site / "examples" / "index.html").read_text()
    for out in (ROOT / "examples").glob("*.out"):
        assert out.read_text().split("\n")[0][2:].split()[1] in examples
    assert (site / "guide" / "index.html").exists() and (site / "index.html").exists()
