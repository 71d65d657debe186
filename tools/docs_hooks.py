"""MkDocs hooks of the documentation site (``mkdocs.yml``, ``make docs``).

Pages generated at build time, so none of them can go stale:

* ``index.md``: the README, its links into ``docs/`` made site-relative;
* ``benchmarks.md``: BENCHMARKS.md;
* ``keys.md``: the TOML key reference, :func:`reorient.scenarios.reference.key_reference`;
* ``examples.md``: every example of ``examples/`` with its source and expected output;
* ``api/NAME.md``: one page per subpackage (and one for the top-level modules), each module's
  docstrings through mkdocstrings (``::: reorient.x.y``), added to the navigation.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
PACKAGE = "reorient"
sys.path.insert(0, str(SRC))  # the key reference is computed by the package being documented


def _modules() -> dict[str, list[str]]:
    """Public module names by API page: ``reorient.motor`` on ``core``, ``reorient.sim.loop``
    on ``sim`` (private modules and ``__main__`` left out)."""
    pages: dict[str, list[str]] = {}
    for path in sorted((SRC / PACKAGE).rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        if any(p.startswith("_") for p in parts):
            continue
        page = parts[1] if len(parts) > 2 or (SRC / PACKAGE / parts[-1]).is_dir() else "core"
        pages.setdefault(page if len(parts) > 1 else "core", []).append(".".join(parts))
    return dict(sorted(pages.items(), key=lambda kv: (kv[0] != "core", kv[0])))


def _readme() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    text = text.replace("](docs/", "](").replace("](BENCHMARKS.md)", "](benchmarks.md)")
    return re.sub(r"\]\(examples/?\)", "](examples.md)", text)


def _examples() -> str:
    folder = ROOT / "examples"
    out = ["# Examples", "",
           "Each example, its expected output and the command printing it (`OUT`: an output "
           "folder; `...`: a time or a round-off-sized number). The tests run every one "
           "(`tests/test_examples.py`). Run them from the repository's root.", ""]
    for expected in sorted(folder.glob("*.out")):
        command, _, printed = expected.read_text(encoding="utf-8").partition("\n")
        source = re.search(r"examples/(\S+\.(?:toml|py))", command)
        out += [f"## {expected.stem.replace('_', ' ')}", "", "```sh", command[2:], "```", ""]
        if source:
            path = folder / source.group(1)
            lang = "toml" if path.suffix == ".toml" else "python"
            out += [f"`examples/{path.name}`:", "", f"```{lang}", path.read_text(encoding="utf-8").rstrip(),
                    "```", ""]
            spec = path.with_suffix(".toml")
            if path.suffix == ".py" and spec.exists():
                out += [f"`examples/{spec.name}`:", "", "```toml", spec.read_text(encoding="utf-8").rstrip(),
                        "```", ""]
        out += ["Expected output:", "", "```text", printed.rstrip(), "```", ""]
    return "\n".join(out)


def _api(page: str, modules: list[str]) -> str:
    title = "Top-level modules" if page == "core" else f"reorient.{page}"
    out = [f"# {title}", ""]
    for name in modules:
        out += [f"::: {name}", ""]
    return "\n".join(out)


def on_config(config):
    api = [{("top-level modules" if p == "core" else f"reorient.{p}"): f"api/{p}.md"}
           for p in _modules()]
    config["nav"].append({"API reference": api})
    return config


def on_files(files, config):
    from reorient.scenarios.reference import key_reference

    pages = {"index.md": _readme(), "benchmarks.md": (ROOT / "BENCHMARKS.md").read_text(encoding="utf-8"),
             "keys.md": key_reference(), "examples.md": _examples()}
    pages.update({f"api/{p}.md": _api(p, m) for p, m in _modules().items()})
    for uri, content in pages.items():
        files.append(File.generated(config, uri, content=content))
    return files
