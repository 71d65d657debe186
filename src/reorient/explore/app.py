"""The page of ``reorient explore``: Panel widgets and Bokeh figures over a
:class:`~reorient.explore.session.Session` (Panel 1.9 on a Bokeh server; pinned in
constraints.txt).

One page per browser tab, each with its own session. A control (an editable slider: drag it
or type a value) sets its key; the page then shows the template's prediction at once (time to
the rotation, the optimal gear ratio and its time, the stroke, what binds) and the motor's
torque-speed band. A bad value shows the reader's one-line error beside the control and
keeps the last valid design. "Simulate" runs the manoeuvre (body and tail angle against time,
and the torque and speed it demands drawn over the band), "3-D replay" then shows it in 3-D
(:mod:`reorient.explore.replay`); "Save as scenario file" writes the
design as ``NAME.toml`` into the folder the app was started with, and only there.

The page's elements carry CSS classes the browser test reads: ``reorient-time`` (the
predicted time to the rotation, s), ``reorient-gear`` (the optimal gear ratio),
``reorient-error-KEY`` (a control's error, ``KEY`` with dots as dashes), ``reorient-saved``.
"""

from __future__ import annotations

import html
import math
import socket
from pathlib import Path
from typing import Any

import panel as pn
from bokeh.models import ColumnDataSource
from bokeh.plotting import figure

from reorient._validate import integer
from reorient.errors import InvalidParameterError, InvalidTypeError, ReorientError
from reorient.explore.session import Session, motor_band

#: slider range around a control's first value (the typed value may leave it)
SPAN = (0.0, 3.0)


def css(key: str) -> str:
    """The CSS class of a control's error element."""
    return "reorient-error-" + key.replace(".", "-")


def _result_html(session: Session) -> str:
    p = session.prediction
    rows = [
        ("time to the rotation", f'<b class="reorient-time">{p.time_to_rotation:.6g}</b> s'
         f" (task: {p.duration:g} s)"),
        ("optimal gear ratio", f'<b class="reorient-gear">{p.optimal_gear_ratio:.6g}</b> '
         f"(now {p.gear_ratio:.6g}); least time {p.optimal_time:.4g} s"),
        ("tail stroke", f"0 &rarr; {math.degrees(p.q_end):.4g} deg; switch at body "
         f"{math.degrees(p.theta_switch):.4g} deg"),
        ("template", f"I<sub>d</sub> = {p.effective_inertia:.4g} kg m&sup2;, &xi; = {p.xi:.4g}"),
    ]
    table = "".join(f"<tr><td>{a}</td><td>{b}</td></tr>" for a, b in rows)
    warn = "".join(f'<li class="reorient-warning">{w}</li>' for w in p.warnings())
    return (f'<table class="reorient-prediction">{table}</table>'
            + (f"<ul>{warn}</ul>" if warn else ""))


class Page:
    """The widgets and figures of one tab (module docstring)."""

    def __init__(self, session: Session) -> None:
        self.session = session
        self.result = pn.pane.HTML(_result_html(session), sizing_mode="stretch_width")
        self.errors: dict[str, pn.pane.HTML] = {}
        self.widgets: dict[str, pn.widgets.EditableFloatSlider] = {}
        groups: dict[str, list[Any]] = {}
        for c in session.controls:
            value = session.value(c.key)
            if value is None:
                continue
            lo, hi = SPAN
            w = pn.widgets.EditableFloatSlider(
                name=f"{c.label} ({c.unit})" if c.unit else c.label, value=value,
                start=lo * value if value > 0 else -1.0, end=hi * value if value > 0 else 1.0,
                step=_step(value), css_classes=["reorient-control-" + c.key.replace(".", "-")],
                sizing_mode="stretch_width")
            w.param.watch(lambda event, key=c.key: self.on_change(key, event.new), "value")
            self.widgets[c.key] = w
            self.errors[c.key] = pn.pane.HTML(_span(css(c.key), ""), styles={"color": "#b00"},
                                              sizing_mode="stretch_width")
            groups.setdefault(c.group, []).extend([w, self.errors[c.key]])
        self.band = ColumnDataSource(motor_band(session.scenario.options.motor))
        self.demand = ColumnDataSource({"speed": [], "torque": []})
        self.motion = ColumnDataSource({"t": [], "theta": [], "q": []})
        self.simulate_button = pn.widgets.Button(name="Simulate the manoeuvre", button_type="primary")
        self.simulate_button.on_click(lambda event: self.on_simulate())
        self.mujoco = pn.widgets.Checkbox(name="with the MuJoCo check", value=False)
        self.sim_text = pn.pane.HTML(_span("reorient-simulated", ""))
        self.replay_button = pn.widgets.Button(name="3-D replay of the manoeuvre", disabled=True)
        self.replay_button.on_click(lambda event: self.on_replay())
        self.replay = pn.pane.Plotly(None, height=500, sizing_mode="stretch_width")
        self.last_run: Any = None
        self.filename = pn.widgets.TextInput(name=f"file name (in {session.folder})",
                                             value=f"{session.name}.toml")
        self.save_button = pn.widgets.Button(name="Save as scenario file", button_type="success")
        self.save_button.on_click(lambda event: self.on_save())
        self.saved = pn.pane.HTML(_span("reorient-saved", ""))
        self.layout = pn.Row(
            pn.Column(*[item for g, ws in groups.items() for item in (pn.pane.Markdown(f"#### {g}"), *ws)],
                      width=360),
            pn.Column(pn.pane.Markdown(f"## {session.name}\n{session.data.get('description', '')}"),
                      self.result, pn.pane.Bokeh(self._band_figure()),
                      pn.Row(self.simulate_button, self.mujoco),
                      self.sim_text, pn.pane.Bokeh(self._motion_figure()), self.replay_button,
                      self.replay, self.filename,
                      self.save_button, self.saved, sizing_mode="stretch_width"))

    def _band_figure(self) -> Any:
        f = figure(title="motor band at the joint", x_axis_label="joint speed (rad/s)",
                   y_axis_label="joint torque (N m)", height=300, sizing_mode="stretch_width")
        f.line("speed", "high", source=self.band, color="#1f77b4", legend_label="highest torque")
        f.line("speed", "low", source=self.band, color="#ff7f0e", legend_label="lowest torque")
        f.scatter("speed", "torque", source=self.demand, size=3, color="black",
                  legend_label="simulated demand")
        return f

    def _motion_figure(self) -> Any:
        f = figure(title="simulated manoeuvre", x_axis_label="time (s)", y_axis_label="angle (deg)",
                   height=260, sizing_mode="stretch_width")
        f.line("t", "theta", source=self.motion, color="#1f77b4", legend_label="body")
        f.line("t", "q", source=self.motion, color="#2ca02c", legend_label="tail")
        return f

    def on_change(self, key: str, value: float) -> None:
        error = self.session.try_set(key, float(value))
        self.errors[key].object = _span(css(key), "" if error is None else
                                        f"error: {error} (last valid design kept)")
        if error is None:
            self.result.object = _result_html(self.session)
            if key.startswith("motors."):  # the band is the motor's alone
                self.band.data = motor_band(self.session.scenario.options.motor)
            if len(self.demand.data["speed"]):  # a simulated demand is of the old design
                self.demand.data = {"speed": [], "torque": []}

    def on_simulate(self) -> None:
        try:
            run = self.session.simulate(self.mujoco.value)
        except ReorientError as exc:
            self.sim_text.object = _span("reorient-simulated", f"error: {exc}", error=True)
            return
        traj = run.trajectory
        self.motion.data = {"t": traj.t, "theta": [math.degrees(v) for v in traj.x[:, 0]],
                            "q": [math.degrees(v) for v in traj.x[:, 1]]}
        self.demand.data = {"speed": traj.x[:, 3], "torque": traj.u[:, 0]}  # u: one row per sample
        self.sim_text.object = _span("reorient-simulated", run.summary())
        self.last_run = run
        self.replay_button.disabled = False

    def on_replay(self) -> None:
        """The last simulated manoeuvre in 3-D (:func:`reorient.explore.replay.replay_figure`)."""
        from reorient.explore.replay import replay_figure, result_run

        if self.last_run is not None:
            spec, traj, height, title = result_run(self.last_run)
            self.replay.object = replay_figure(spec, traj, height, frames=40, title=title)

    def on_save(self) -> None:
        try:
            path = self.session.save(self.filename.value)
        except (ReorientError, OSError) as exc:
            self.saved.object = _span("reorient-saved", f"error: {exc}", error=True)
            return
        self.saved.object = _span("reorient-saved", f"saved {path}; run it: reorient run {path}")


def _span(cls: str, text: str, error: bool = False) -> str:
    """``text`` (escaped) in a span of class ``cls``, red for an error."""
    style = ' style="color:#b00"' if error else ""
    return f'<span class="{cls}"{style}>{html.escape(text)}</span>'


def _step(value: float) -> float:
    """A slider step of about a hundredth of the value."""
    if value <= 0:
        return 0.001
    return 10.0 ** math.floor(math.log10(value / 100.0))


#: the ports a TCP socket can bind
PORTS = (0, 65535)


def _bind(host: object, port: int) -> socket.socket:
    """A socket bound to ``(host, port)``; a host that is no address is a typed error naming
    ``--host``, a port taken one naming ``--port``."""
    if not isinstance(host, str) or not host:
        raise InvalidTypeError("--host", host, "a host name or address (a string)")
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        s.bind((host, port))
    except socket.gaierror as exc:
        s.close()
        raise InvalidParameterError("--host", host, f"a host name or address ({exc.strerror})") from None
    except OSError as exc:
        s.close()
        raise InvalidParameterError("--port", port, f"a free port on {host} ({exc.strerror})") from None
    return s


def free_port(host: str = "127.0.0.1") -> int:
    """A port free on ``host`` now (the system's choice)."""
    with _bind(host, 0) as s:
        return int(s.getsockname()[1])


def check_port(port: int, host: str = "127.0.0.1") -> int:
    """``port`` (an integer in :data:`PORTS`) if it can be bound on ``host``, else a typed
    error naming ``--port``."""
    port = integer("--port", port)
    if not PORTS[0] <= port <= PORTS[1]:
        raise InvalidParameterError("--port", port, f"in [{PORTS[0]}, {PORTS[1]}]")
    with _bind(host, port):
        pass
    return port


def serve(name_or_path: str | None, folder: Path, port: int | None = None, open_browser: bool = True,
          host: str = "127.0.0.1", ready: Any = None) -> None:
    """Serve the page on ``host:port`` (a free port if None) until interrupted. The file is
    read first, so a bad one is an error before the server starts; ``ready(url)`` is called
    once the server listens."""
    Session.open(name_or_path, folder)  # fails here, before any server, on a bad file
    port = free_port(host) if port is None else check_port(port, host)

    def page() -> Any:
        return Page(Session.open(name_or_path, folder)).layout

    server = pn.serve({"/": page}, port=port, address=host, show=False, start=False,
                      title="reorient explore", websocket_origin=[f"{host}:{port}", f"localhost:{port}"],
                      verbose=False)
    url = f"http://{host}:{port}/"
    if ready is not None:
        ready(url)
    if open_browser:
        import webbrowser

        server.io_loop.add_callback(lambda: webbrowser.open(url))
    try:
        server.start()
        server.io_loop.start()
    finally:
        server.stop()


__all__ = ["Page", "check_port", "css", "free_port", "serve"]
