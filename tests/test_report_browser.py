"""report.html in a real browser: headless Chromium (Debian's ``chromium``, installed for
``make test`` by tools/install_browser.sh) renders the page, every image decodes, and the key
numbers are on it.

Oracles: the browser's own decoding of each embedded PNG (``naturalWidth`` read back through
the DOM) against the width written in the PNG's IHDR header, parsed here from the data URI;
the numbers on the rendered page against ``summary.json``. Skips, saying why, when no browser
can start.
"""

from __future__ import annotations

import base64
import html
import json
import math
import re
import shutil
import struct
import subprocess
from pathlib import Path

import pytest

from reorient.cli import main

CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage")
#: a probe appended to a copy of the page: what the browser decoded, written into the DOM
PROBE = """<script>
window.addEventListener("load", () => {
  const images = [...document.images].map(i => ({complete: i.complete, width: i.naturalWidth,
                                                  height: i.naturalHeight}));
  const out = document.createElement("pre");
  out.id = "probe";
  out.textContent = JSON.stringify(images);
  document.body.appendChild(out);
});
</script>"""


def _browser() -> str:
    for name in CANDIDATES:
        path = shutil.which(name) or (f"/usr/bin/{name}" if Path(f"/usr/bin/{name}").exists() else None)
        if path:
            return path
    pytest.skip("no Chromium found (tools/install_browser.sh installs Debian's chromium as root)")


def _chromium(browser: str, profile: Path, *args: str) -> subprocess.CompletedProcess[str]:
    try:
        done = subprocess.run([browser, *FLAGS, f"--user-data-dir={profile}", *args],
                              capture_output=True, text=True, timeout=90)
    except (OSError, subprocess.TimeoutExpired) as exc:
        pytest.skip(f"Chromium could not run: {exc}")
    if done.returncode != 0:
        pytest.skip(f"Chromium could not start (exit {done.returncode}): {done.stderr.strip()[-300:]}")
    return done


def _png_size(data: bytes) -> tuple[int, int]:
    """Width and height from a PNG's IHDR chunk (the 8-byte signature, then length + type)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_report_opens_in_chromium_with_every_image_and_the_key_numbers(tmp_path):
    browser = _browser()
    out = tmp_path / "report"
    assert main(["run", "hybrid-fall", "--out", str(out)]) == 0
    page = (out / "report.html").read_text(encoding="utf-8")
    summary = json.loads((out / "summary.json").read_text())
    uris = re.findall(r'src="data:image/png;base64,([^"]+)"', page)
    assert uris and page.count("<img") == len(uris)  # every image is embedded
    sizes = [_png_size(base64.b64decode(u)) for u in uris]

    shot = tmp_path / "report.png"
    _chromium(browser, tmp_path / "profile1", f"--screenshot={shot}", "--window-size=1200,2000",
              (out / "report.html").as_uri())
    assert shot.exists() and _png_size(shot.read_bytes()) == (1200, 2000)
    print(f"\nscreenshot of report.html: {shot}")

    probe = out / "probe.html"
    probe.write_text(page.replace("</body>", PROBE + "</body>"), encoding="utf-8")
    dom = _chromium(browser, tmp_path / "profile2", "--dump-dom", "--virtual-time-budget=10000",
                    probe.as_uri()).stdout
    found = re.search(r'<pre id="probe">(.*?)</pre>', dom, re.S)
    assert found, "the page's load event never ran"
    images = json.loads(html.unescape(found.group(1)))
    assert len(images) == len(uris)
    for image, (width, height) in zip(images, sizes, strict=True):
        assert image["complete"] and (image["width"], image["height"]) == (width, height)
        assert width > 0

    text = html.unescape(re.sub(r"<[^>]+>", " ", dom))
    assert "reorient report: hybrid-fall" in text
    for value in summary["final_attitude_error"]:  # the summary table, rad and deg, %.6g
        assert f"{value:.6g}" in text and f"{math.degrees(value):.6g}" in text
    assert summary["version"] in text and summary["command"] in text
    assert "every run completed within its momentum tolerance" in text
