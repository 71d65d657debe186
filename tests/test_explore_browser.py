"""``reorient explore`` in a real browser: headless Chromium (Debian's ``chromium``, installed
by tools/install_browser.sh) driven by Playwright opens the app served by the command, a
control is moved, the predicted time on the page is compared with the library's closed form
for the new value, a bad value shows the reader's error and keeps the time, the manoeuvre is
simulated, the design is saved and ``reorient run`` runs the saved file to the same numbers;
Ctrl-C stops the server. A screenshot is kept under the test's tmp dir. The control-change to
page-update latency and the app's start time are printed (measured, not asserted).

Oracle for the time: :func:`reorient.scenarios.planar.template_plan` on the scenario file read
with the new value by :func:`reorient.scenarios.files.loads` (the motor template report,
eqs. (12)-(16)). Skips, saying why, only when no browser starts.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from reorient.cli import main
from reorient.explore.app import free_port
from reorient.explore.session import DEFAULT_FILE
from reorient.scenarios.files import loads
from reorient.scenarios.planar import stroke_end, template_plan

ROOT = Path(__file__).resolve().parents[1]
#: in the page: has the text of the first element matching a selector (searched through every
#: shadow root: Panel renders each pane in its own) changed from the given text?
CHANGED = """([sel, old]) => {
  const find = (root) => {
    const hit = root.querySelector(sel);
    if (hit) return hit;
    for (const el of root.querySelectorAll("*")) {
      if (el.shadowRoot) { const f = find(el.shadowRoot); if (f) return f; }
    }
    return null;
  };
  const e = find(document);
  return e !== null && e.textContent.trim() !== old;
}"""
#: in the page: the trace names of the Plotly figure (in any shadow root), null while empty
PLOT_NAMES = """() => {
  const find = (root) => {
    const hit = root.querySelector(".js-plotly-plot");
    if (hit) return hit;
    for (const el of root.querySelectorAll("*")) {
      if (el.shadowRoot) { const f = find(el.shadowRoot); if (f) return f; }
    }
    return null;
  };
  const p = find(document);
  return p && p.data && p.data.length ? p.data.map(t => t.name) : null;
}"""
CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


@pytest.fixture
def browser_path() -> str:
    """The system Chromium (a skip, saying why, when there is none or no Playwright)."""
    pytest.importorskip("playwright.sync_api", reason="the test extra installs playwright")
    for name in CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    pytest.skip("no Chromium found (tools/install_browser.sh installs Debian's chromium as root)")


def closed_form_time(settings: dict[str, str]) -> float:
    text = (ROOT / "src" / "reorient" / "explore" / DEFAULT_FILE).read_text()
    o = loads(text, settings=settings).options
    return template_plan(o.model, o.motor, o.q0, stroke_end(o.model, o.q0, o.rotation), o.rotation).t_halt


@pytest.fixture
def server(tmp_path):
    port = free_port()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "reorient", "explore", "--no-browser", "--port",
                             str(port), "--dir", str(tmp_path)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    url = f"http://127.0.0.1:{port}/"
    try:
        while True:
            try:
                with urllib.request.urlopen(url, timeout=2) as r:
                    assert r.status == 200
                    break
            except OSError:
                if proc.poll() is not None or time.perf_counter() - start > 30:
                    raise AssertionError(f"the app did not start: {proc.stderr.read()}") from None
                time.sleep(0.05)
        print(f"app start (process start to first page served): {time.perf_counter() - start:.2f} s")
        yield url, proc
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _text(page, selector: str) -> str:
    return page.locator(selector).inner_text().strip()


def test_explore_in_chromium(browser_path, server, tmp_path, capsys):
    from playwright import sync_api

    url, proc = server
    with sync_api.sync_playwright() as pw:
        try:
            browser = pw.chromium.launch(executable_path=browser_path, headless=True,
                                         args=["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"])
        except Exception as exc:
            pytest.skip(f"Chromium could not start: {str(exc)[:300]}")
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 1000})
            page.goto(url)
            page.locator(".reorient-time").wait_for(timeout=20_000)
            assert float(_text(page, ".reorient-time")) == pytest.approx(closed_form_time({}), rel=1e-5)

            # move a control: the tail mass typed into its editable slider
            box = page.locator(".reorient-control-robot-tail-mass input").first
            before = _text(page, ".reorient-time")
            latencies = []
            for value in ("0.3", "0.35", "0.4"):
                box.fill(value)
                start = time.perf_counter()
                box.press("Enter")
                page.wait_for_function(CHANGED, arg=[".reorient-time", before], timeout=10_000,
                                       polling="raf")
                latencies.append(time.perf_counter() - start)
                before = _text(page, ".reorient-time")
                expected = closed_form_time({"robot.tail.mass": value})
                assert float(before) == pytest.approx(expected, rel=1e-5), value
            measured = ["control change -> page update latency (ms): "
                        + ", ".join(f"{1e3 * t:.0f}" for t in latencies)]

            # a bad value: the reader's error beside the control, the last valid time kept
            box.fill("-1.5")
            box.press("Enter")
            error = page.locator(".reorient-error-robot-tail-mass")
            sync_api.expect(error).to_contain_text("robot.tail.mass: must be > 0, got -1.5", timeout=10_000)
            assert _text(page, ".reorient-time") == before
            box.fill("0.4")
            box.press("Enter")
            sync_api.expect(error).to_have_text("", timeout=10_000)

            # the simulated manoeuvre on request
            start = time.perf_counter()
            page.get_by_role("button", name="Simulate the manoeuvre").click()
            sync_api.expect(page.locator(".reorient-simulated")).to_contain_text("planar quintic",
                                                                                timeout=20_000)
            measured.append(f"simulation request -> page: {time.perf_counter() - start:.2f} s")
            simulated = _text(page, ".reorient-simulated")
            page.get_by_role("button", name="3-D replay of the manoeuvre").click()
            page.wait_for_function(PLOT_NAMES, timeout=20_000)
            traces = page.evaluate(PLOT_NAMES)
            assert traces is not None and {"body", "appendage"} <= set(traces)

            # save, then run the saved file
            name = page.get_by_label("file name", exact=False)
            name.fill("saved.toml")
            name.press("Enter")
            page.get_by_role("button", name="Save as scenario file").click()
            sync_api.expect(page.locator(".reorient-saved")).to_contain_text("saved.toml", timeout=10_000)
            shot = tmp_path / "explore.png"
            page.screenshot(path=str(shot), full_page=True)
            measured.append(f"screenshot: {shot}")
        finally:
            browser.close()
    saved = tmp_path / "saved.toml"
    assert saved.is_file() and sorted(p.name for p in tmp_path.iterdir()) == ["explore.png", "saved.toml"]
    capsys.readouterr()
    assert main(["run", str(saved), "--json", "--out", str(tmp_path / "run")]) == 0
    ran = json.loads(capsys.readouterr().out)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())["summary"]
    # the same manoeuvre, to the printed digits (the page shows the summary's lines as one)
    assert " ".join(summary.split("; MuJoCo")[0].split()) == " ".join(simulated.split())
    assert ran["final_attitude_error"][0] == pytest.approx(
        loads(saved.read_text()).run().final_error, rel=1e-12)
    assert float(before) == pytest.approx(closed_form_time({"robot.tail.mass": "0.4"}), rel=1e-5)

    # Ctrl-C stops the server cleanly
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0 and "stopped" in out, err
    with capsys.disabled():  # the measurements (not asserted), shown with pytest -s
        print("\n" + "\n".join(measured))
