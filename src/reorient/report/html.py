"""``report.html``: one self-contained page per run (no file or network it depends on).

Figures are embedded as base64 PNG data URIs, animations (when given) as GIF ones; tables
carry their units in the headers; the page shows the scenario file as given, the resolved
parameters, the version, the exact command and the date, and a flagged run
(:attr:`RunRecord.flagged`) in a banner at the top, under the task's verdict
(:attr:`RunRecord.verdict`: green when met, red when missed, grey with no task to verify).
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from reorient._validate import instance, integer, mapping, sequence_items, sequence_of
from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.report.record import RunRecord, header

#: the 3-D replay's file in the report folder (:func:`reorient.explore.replay.write_replay`)
REPLAY = "replay.html"

if TYPE_CHECKING:
    import pandas as pd

_STYLE = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
h1{font-size:1.6em}h2{font-size:1.2em;margin-top:1.8em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:.5em 0;font-size:.9em}
td,th{border:1px solid #ccc;padding:.25em .6em;text-align:right}
th{background:#f3f3f3}td.k,th.k{text-align:left}
pre{background:#f7f7f7;border:1px solid #ddd;padding:.8em;overflow:auto;font-size:.85em}
img{max-width:100%;border:1px solid #eee}
.flag{background:#fde2e1;border:2px solid #c62828;padding:.8em;font-weight:bold}
.ok{background:#e6f4ea;border:1px solid #2e7d32;padding:.6em}
.note{background:#f3f3f3;border:1px solid #999;padding:.6em}
.meta td{text-align:left}
"""


def _cell(value: object) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.6g}"
    return html.escape(str(value))


#: the image types a report embeds
MIME_TYPES = ("image/png", "image/gif", "image/jpeg", "image/svg+xml")


def table(rows: Sequence[Sequence[object]], headers: Sequence[str], key_columns: int = 1,
          element_id: str = "") -> str:
    """An HTML table of ``rows`` under ``headers`` (the first ``key_columns`` left-aligned)."""
    headers = sequence_items("headers", headers)
    if not headers:
        raise InvalidParameterError("headers", headers, "at least one column header")
    for i, h in enumerate(headers):
        if not isinstance(h, str):
            raise InvalidTypeError(f"headers[{i}]", h, f"a column header (str), not {type(h).__name__}")
    rows = [sequence_items(f"rows[{i}]", row) for i, row in enumerate(sequence_items("rows", rows))]
    key_columns = integer("key_columns", key_columns)
    if key_columns < 0:
        raise InvalidParameterError("key_columns", key_columns, ">= 0")
    if not isinstance(element_id, str):
        raise InvalidTypeError("element_id", element_id, "an element id (str)")
    ident = f' id="{html.escape(element_id)}"' if element_id else ""
    head = "".join(f'<th class="{"k" if i < key_columns else ""}">{html.escape(h)}</th>'
                   for i, h in enumerate(headers))
    body = "".join("<tr>" + "".join(f'<td class="{"k" if i < key_columns else ""}">{_cell(v)}</td>'
                                    for i, v in enumerate(row)) + "</tr>" for row in rows)
    return f"<table{ident}><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def frame(df: pd.DataFrame, element_id: str = "") -> str:
    """A DataFrame as :func:`table`, its index as the first column."""
    rows = [(str(idx), *row) for idx, row in zip(df.index, df.itertuples(index=False), strict=True)]
    return table(rows, ["", *[str(c) for c in df.columns]], element_id=element_id)


def image(png: bytes, alt: str, mime: str = "image/png") -> str:
    """``png`` (an image of type ``mime``) as an ``<img>`` with a data URI."""
    if not isinstance(png, bytes | bytearray):
        raise InvalidTypeError("png", png, f"the image's bytes, not {type(png).__name__}")
    if not isinstance(alt, str):
        raise InvalidTypeError("alt", alt, f"the image's text (str), not {type(alt).__name__}")
    if not (isinstance(mime, str) and mime in MIME_TYPES):
        raise InvalidParameterError("mime", mime, f"one of {MIME_TYPES}")
    data = base64.b64encode(png).decode("ascii")
    return f'<figure><img alt="{html.escape(alt)}" src="data:{mime};base64,{data}"></figure>'


def render(record: RunRecord, figures: Mapping[str, bytes], files: Sequence[str],
           animations: Mapping[str, bytes] | None = None) -> str:
    """The report page of ``record`` with ``figures`` (title -> PNG bytes), ``animations``
    (title -> GIF bytes, under "Animation") and the names of the other ``files`` of its
    folder."""
    instance("record", record, RunRecord)
    mapping("figures", figures)
    sequence_of("files", files, str)
    if animations is not None:
        mapping("animations", animations)
    s = record.summary()
    name = html.escape(record.name)
    parts = [f"<h1>reorient report: {name}</h1>"]
    verdict = record.verdict
    kind = {True: "ok", False: "flag", None: "note"}[verdict.met]
    parts.append(f'<div class="{kind}" id="verdict">{html.escape(verdict.line())}</div>')
    if record.flagged:
        items = "".join(f"<li>{html.escape(k)}: {html.escape(v)}</li>" for k, v in record.flagged.items())
        parts.append(f'<div class="flag" id="status">FLAGGED: a run is not to be trusted as it '
                     f"stands<ul>{items}</ul></div>")
    else:  # green only when the task was not missed
        kind = "note" if verdict.met is False else "ok"
        parts.append(f'<div class="{kind}" id="status">every run completed within its momentum '
                     "tolerance</div>")
    if record.scenario.description:
        parts.append(f"<p>{html.escape(record.scenario.description)}</p>")
    if REPLAY in files:
        parts.append(f'<p id="replay"><a href="{REPLAY}">3-D replay of the run</a> (every link of '
                     "the robot, in the browser)</p>")
    error = record.final_attitude_error()
    axes = ("yaw", "pitch", "roll") if len(error) == 3 else ("theta",) * len(error)
    rows: list[tuple[object, ...]] = []
    if verdict.met is not None:
        rows += [("task met", str(verdict.met), ""), ("task error", verdict.error, verdict.error_deg),
                 ("task tolerance", verdict.tolerance, math.degrees(verdict.tolerance))]
    rows += [(f"final attitude error, {a}", v, math.degrees(v)) for a, v in zip(axes, error, strict=True)]
    rows += [(f"MuJoCo difference, {k}", v, math.degrees(v)) for k, v in record.mujoco_difference().items()]
    rows += [(f"status, {k}", v.name, "") for k, v in record.statuses().items()]
    parts += ["<h2>Summary</h2>", table(rows, ["quantity", "value (rad)", "value (deg)"],
                                         element_id="summary"),
              f"<pre>{html.escape(record.result.summary())}</pre>"]
    motors = record.motor_uses()
    if motors:
        parts.append('<h2 id="motor">Motor</h2>')
        for joint, use in motors.items():
            if use.electrical is None:
                parts.append(f"<p>{html.escape(joint)}: mechanical work {use.mechanical_work:.4g} J; "
                             "the motor has no supply voltage, so its current, voltage, power drawn "
                             "and copper loss are unknown (give its datasheet values or "
                             "<code>voltage</code>).</p>")
                continue
            rows_m = [(f"{joint}: {label}", value, unit) for label, value, unit in (
                ("electrical energy drawn", use.energy, "J"),
                ("copper loss energy", use.copper_energy, "J"),
                ("mechanical work", use.mechanical_work, "J"),
                ("peak current", use.peak_current, "A"),
                ("current limit", use.current_bound, "A"),
                ("peak terminal voltage", use.peak_voltage, "V"),
                ("supply voltage", use.supply_voltage, "V"))]
            parts.append(table(rows_m, ["quantity", "value", "unit"], element_id=f"motor-{joint}"))
    results = record.results_table()
    if results is not None:
        parts += ["<h2>Results</h2>", f'<div style="overflow-x:auto">{frame(results, "results")}</div>']
    parts.append("<h2>Figures</h2>")
    parts += [image(png, title) for title, png in figures.items()]
    if animations:
        parts.append('<h2 id="animation">Animation</h2>')
        parts += [image(gif, f"animation of {title}", "image/gif") for title, gif in animations.items()]
    parts += ["<h2>Scenario as given</h2>",
              f"<p>{html.escape(str(s['source'] or 'command line'))}</p>",
              f'<pre id="scenario">{html.escape(record.scenario.text)}</pre>',
              "<h2>Resolved parameters</h2>",
              table(record.parameters(), ["key", "value", "unit"], element_id="parameters"),
              "<h2>Run</h2>",
              '<table class="meta">' + "".join(
                  f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>" for k, v in (
                      ("reorient version", record.version), ("command", record.command),
                      ("date (UTC)", record.date), ("wall time", f"{record.elapsed:.3g} s"),
                      ("files", ", ".join(files)))) + "</table>"]
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>reorient: {name}</title><style>{_STYLE}</style></head><body>\n"
            + "\n".join(parts) + "\n</body></html>\n")


__all__ = ["frame", "header", "image", "render", "table"]
