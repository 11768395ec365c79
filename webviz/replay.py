"""A self-contained HTML replay of a trajectory: ``replay_html(traj)`` and ``python -m webviz
replay traj.json -o replay.html``.

One file, opened from disk (file://), that loads nothing from the network: the robot moving
through the trajectory in 3D with play/pause, a time slider and playback speeds; beside it the
position, velocity, acceleration and jerk plots (one line per axis, the limits dashed, a cursor
at the replay's time) and the limits table (each axis's peak as % of its limit, every
violation of the verdict with its joint, quantity and time span, in red).

How it is built. The 3D view is viser's own single-file client (``viser/client/build``, ~0.8
MB) with a recorded scene embedded: a temporary ViserServer on 127.0.0.1 (port 0, stopped
before this returns) draws the robot (``viser.extras.ViserUrdf``, its meshes found by
``webviz.meshes``), the ground grid and the tool path (red where a limit breaks), and the
scene serializer records the joints' poses at 30 frames per second of trajectory time (fewer
for motions longer than two minutes: at most ``MAX_FRAMES``); viser's player plays them back.
A recording holds the scene only, not GUI panels, so the plots and the table are this page's
own: HTML and a small canvas plotter (no library) appended to viser's page, the 3D view in the
left 60 %, the panel in the right 40 %. The cursor follows the player: every animation frame
the page reads the player's time from its slider (``aria-valuenow``), so play, pause, scrub,
speed and loop move the cursor with the arm.

The trajectory is embedded exactly: ``t``, ``pos``, ``vel``, ``acc``, ``jerk`` and ``q`` as
little-endian float64, base64, in a JSON script element (``embedded_data(html)`` reads them
back; they equal the trajectory's arrays bit for bit). The plotter draws every sample, or, with
more samples than pixels, each pixel column's minimum and maximum (so no peak is lost).

``replay_html`` is safe to call from several threads at once (each call has its own server,
scene and robot model); the only shared step is muting viser's "Server stopped" line while its
server stops (a lock serialises that).
"""

from __future__ import annotations

import base64
import html
import json
import math
import re
import threading
from pathlib import Path

import numpy as np

from .display import PALETTE, QUANTITIES, TITLES, axis_scales, limits_table, units
from .errors import InvalidInputError
from .trajectory import Trajectory

FPS = 30.0  # recorded frames per second of trajectory time
MAX_FRAMES = 3600  # at most (two minutes at 30 fps; longer motions get fewer per second)
RED = "#d62728"
GREEN = "#2ca02c"
TABLE, NOTE = '<table class="wv-table">', "<p class='wv-note'>"  # the limits table's tags
PATH_ORANGE, PATH_RED = (250, 140, 20), (214, 39, 40)
DATA_ID = "webviz-replay-data"
_MUTE = threading.Lock()


# ----------------------------------------------------------------------------- input


def load_trajectory(path: str | Path) -> Trajectory:
    """The trajectory a file describes, with its robot (``traj.arm``):

    - ``traj.json``, the sidecar ``webviz plan`` writes: the plan redone from its
      ``plan_arguments`` on the robot it names (with ``on_violation="report"``: a plan written
      with ``--allow-violations`` replays with its violations);
    - ``traj.csv`` (its sidecar beside it) or a webviz ``.npz``: the file's samples; when the
      sidecar's plan reproduces them exactly (a file as webviz wrote it) that plan, with its
      law and verdict, else the samples as they are (audited by ``webviz.check``).

    Raises InvalidInputError (one line) for a missing file, one that is not a webviz
    trajectory, or a robot that cannot be loaded here."""
    from .files import read_csv, read_npz, sidecar_path

    path = Path(path)
    if not path.exists():
        raise InvalidInputError(f"{path} does not exist")
    if not path.is_file():
        raise InvalidInputError(f"{path} is not a file")
    suffix = path.suffix.lower()
    if suffix == ".json":
        return _replan(_sidecar(path), path)
    if suffix == ".csv":
        side = sidecar_path(path)
        if not side.exists():
            raise InvalidInputError(
                f"{path} has no sidecar {side.name} beside it: the replay needs the robot it names"
            )
        meta = _sidecar(side)
        samples = read_csv(path)
    elif suffix == ".npz":
        samples = read_npz(path)
        from .files import load_npz

        meta = load_npz(path)[1]
    else:
        raise InvalidInputError(
            f"{path}: a replay is made from a webviz trajectory: its JSON sidecar (.json), "
            f"the CSV beside it (.csv) or a .npz, not {suffix or 'a file without extension'}"
        )
    traj = _replan(meta, path)
    if traj == samples:
        return traj
    from dataclasses import replace

    return replace(samples, arm=traj.arm)


def _sidecar(path: Path) -> dict:
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"cannot read {path}: {exc}") from None
    except ValueError as exc:
        raise InvalidInputError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise InvalidInputError(f"{path}: not a webviz trajectory sidecar (not a JSON object)")
    return meta


def _replan(meta: dict, path: Path) -> Trajectory:
    from .check import recorded_arm
    from .planning import plan

    arguments, robot = meta.get("plan_arguments"), meta.get("robot")
    if not isinstance(arguments, dict) or not isinstance(robot, dict):
        if path.suffix.lower() == ".json":
            raise InvalidInputError(
                f"{path}: not a webviz trajectory sidecar (no plan_arguments and robot; "
                "'webviz plan' writes one beside its CSV)"
            )
        raise InvalidInputError(
            f"{path}: its sidecar records no plan_arguments and robot (one written from a "
            "trajectory read back from a file has none): the replay needs the robot"
        )
    arm = recorded_arm(robot, path)
    try:
        return plan(**{**arguments, "arm": arm, "on_violation": "report"})
    except TypeError as exc:
        raise InvalidInputError(
            f"{path}: its plan_arguments do not fit webviz.plan ({exc})"
        ) from None


# ----------------------------------------------------------------------------- the page


def replay_html(traj: Trajectory) -> str:
    """The replay page of ``traj`` (see the module docstring), as one HTML string.

    ``traj`` needs its robot (``traj.arm``: every plan has it; a trajectory read from a file
    gets it from ``load_trajectory``). Its violations are the verdict's (a plan's), else what
    ``webviz.check`` finds at the samples and the planned limits at the samples' peaks."""
    if not isinstance(traj, Trajectory):
        raise InvalidInputError(f"replay_html takes a webviz.Trajectory, got {type(traj).__name__}")
    if traj.arm is None:
        raise InvalidInputError(
            "this trajectory has no robot (traj.arm is None): load it with "
            "webviz.replay.load_trajectory, which finds the robot its sidecar names"
        )
    t = np.asarray(traj.t, dtype=float)
    if len(t) < 2 or not np.all(np.isfinite(t)) or not t[-1] > t[0]:
        raise InvalidInputError("a replay needs at least 2 samples over a positive duration")
    from .metrics import metrics

    m = metrics(traj)
    if traj.verdict is not None:
        violations, audit = tuple(m.violations), "the verdict: every limit along the whole motion"
    else:
        from .check import check
        from .verdict import sort_violations

        violations = tuple(sort_violations([*m.violations, *check(traj).violations]))
        audit = "audited at the samples (webviz check; the file carries no law)"
    page = _scene_page(traj, violations)
    head = f"<style>{CSS}</style>"
    body = (
        _panel(traj, m, violations, audit)
        + f'<script type="application/json" id="{DATA_ID}">{_data_json(traj, violations)}'
        + f"</script><script>{SCRIPT}</script>"
    )
    title = f"<title>webviz replay: {html.escape(traj.method)} on {html.escape(traj.arm.name)}"
    page = re.sub(r"<title>[^<]*", lambda _: title, page, count=1)
    i = page.index("</head>")
    page = page[:i] + head + page[i:]
    j = page.rindex("</body>")
    return page[:j] + body + page[j:]


def write_replay(traj: Trajectory, path: str | Path) -> tuple[Path, int]:
    """Write ``replay_html(traj)`` to ``path`` (whole or not at all); (path, bytes)."""
    from .files import _write_files

    path = Path(path)
    data = replay_html(traj).encode()
    _write_files([(path, data)], path)
    return path, len(data)


def embedded_data(page: str) -> dict:
    """The data a replay page embeds: its JSON, with every array decoded to float64."""
    found = re.search(rf'<script type="application/json" id="{DATA_ID}">(.*?)</script>', page, re.S)
    if found is None:
        raise InvalidInputError("not a webviz replay page (no embedded trajectory data)")
    data = json.loads(found.group(1))
    for key, value in data.items():
        if isinstance(value, dict) and "b64" in value:
            raw = base64.b64decode(value["b64"])
            data[key] = np.frombuffer(raw, dtype="<f8").reshape(value["shape"])
    return data


def _array(a) -> dict:
    a = np.ascontiguousarray(a, dtype="<f8")
    return {"shape": list(a.shape), "b64": base64.b64encode(a.tobytes()).decode("ascii")}


def _finite_or_none(values) -> list:
    return [float(v) if math.isfinite(v) else None for v in np.asarray(values, dtype=float)]


def _data_json(traj: Trajectory, violations) -> str:
    data = {
        "format": "webviz-replay/1",
        "method": traj.method,
        "space": traj.space,
        "robot": traj.arm.name,
        "duration": float(traj.t[-1] - traj.t[0]),
        "axis_names": list(traj.axis_names),
        "joint_names": list(traj.joint_names),
        "scale": [float(k) for k in axis_scales(traj)],
        "units": {q: units(traj.space, q, traj.arm) for q in QUANTITIES},
        "titles": TITLES,
        "palette": list(PALETTE),
        "limits": {q: _finite_or_none(traj.limits[k]) for k, q in enumerate(QUANTITIES) if k},
        "violations": [
            {
                "quantity": v.quantity,
                "axis": v.axis,
                "t0": float(v.t0),
                "t1": float(v.t1),
                "time": float(v.time),
                "text": v.describe(),
            }
            for v in violations
        ],
        **{k: _array(getattr(traj, k)) for k in ("t", "pos", "vel", "acc", "jerk", "q")},
    }
    # inside <script>: no "</" may appear (it never does outside strings in JSON)
    return json.dumps(data, allow_nan=False, separators=(",", ":")).replace("<", "\\u003c")


def _panel(traj: Trajectory, m, violations, audit: str) -> str:
    from . import __version__

    if violations:
        items = "".join(
            f'<li style="color:{RED}">{html.escape(v.describe())}</li>' for v in violations[:100]
        )
        if len(violations) > 100:
            items += f"<li>… and {len(violations) - 100} more</li>"
        n = len(violations)
        verdict = (
            f'<p style="color:{RED};font-weight:bold">{n} violation{"s" * (n != 1)} '
            f'({html.escape(audit)})</p><ul class="wv-violations">{items}</ul>'
        )
    else:
        verdict = (
            f'<p style="color:{GREEN}">✓ within every limit ({html.escape(audit)})</p>'
            '<ul class="wv-violations"></ul>'
        )
    about = (
        f"{html.escape(traj.method)}, {traj.space} space"
        + (f", via {html.escape(traj.via)}" if traj.via else "")
        + f", {float(traj.t[-1] - traj.t[0]):.4g} s, {traj.samples:,} samples on "
        f"{html.escape(traj.arm.name)} ({traj.arm.dof} joints); webviz {__version__}"
    )
    plots = "".join(
        f'<div class="wv-plot" data-q="{q}"><canvas class="wv-static"></canvas>'
        '<canvas class="wv-cursor"></canvas></div>'
        for q in QUANTITIES
    )
    table = limits_table(traj, m, table=TABLE, note=NOTE)
    return (
        '<div id="webviz-panel"><h1>webviz replay</h1>'
        f'<p class="wv-about">{about}</p>'
        '<div id="wv-readout">t = <span id="wv-time">–</span> s '
        '<span class="wv-hint">(the player below the 3D view: play/pause, '
        "drag the time bar, speed)</span></div>"
        f'<div id="wv-legend"></div><div id="wv-plots">{plots}</div>'
        f'<h2>Limits</h2><div id="wv-limits">{table}</div>'
        f'<h2>Violations</h2><div id="wv-verdict">{verdict}</div></div>'
    )


# ----------------------------------------------------------------------------- the scene


def _scene_page(traj: Trajectory, violations) -> str:
    """viser's single-file client with the recorded scene embedded."""
    import rich
    import viser
    from viser.extras import ViserUrdf

    from .kinematics import fk
    from .meshes import display_model

    arm = traj.arm
    urdf, _ = display_model(arm)
    t = np.asarray(traj.t, dtype=float)
    q = np.asarray(traj.q, dtype=float)
    span = float(t[-1] - t[0])
    n = int(min(MAX_FRAMES, max(2, math.ceil(span * FPS) + 1)))
    times = np.linspace(t[0], t[-1], n)
    qs = np.stack([np.interp(times, t, q[:, j]) for j in range(q.shape[1])], axis=1)
    poses = fk(arm, qs)  # (n, 4, 4): the tool frame at every recorded frame
    console = rich.get_console()
    console.begin_capture()  # viser prints its address box even with verbose=False (this thread)
    try:
        server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    finally:
        console.end_capture()
    try:
        sc = server.scene
        sc.set_up_direction("+z")
        size = max(0.5, 2.0 * float(np.linalg.norm(poses[0, :3, 3])))
        server.initial_camera.position = (0.95 * size, -0.7 * size, 0.7 * size)
        server.initial_camera.look_at = (0.2 * size, 0.0, 0.35 * size)
        sc.add_frame("/robot", show_axes=False)
        robot = ViserUrdf(server, urdf, root_node_name="/robot")
        names = robot.get_actuated_joint_names()
        index = {name: i for i, name in enumerate(arm.joint_names)}
        slots = [index.get(name) for name in names]
        held = np.array([arm.held.get(name, 0.0) for name in names])
        span_m = max(1.2, round(2.0 * size, 1))
        sc.add_grid(
            "/ground", width=span_m, height=span_m, cell_size=0.05, section_size=0.25, plane="xy"
        )
        _add_path(sc, traj, violations)
        tool = sc.add_frame("/tool_frame", axes_length=0.05, axes_radius=0.003)
        now = sc.add_icosphere("/now", radius=0.008, color=(255, 200, 0))
        wxyz = [viser.transforms.SO3.from_matrix(T[:3, :3]).wxyz for T in poses]

        def show(k: int) -> None:
            cfg = held.copy()
            for i, slot in enumerate(slots):
                if slot is not None:
                    cfg[i] = qs[k, slot]
            with server.atomic():
                robot.update_cfg(cfg)
                tool.position = poses[k, :3, 3]
                tool.wxyz = wxyz[k]
                now.position = poses[k, :3, 3]

        show(0)  # the scene as it starts: recorded by the serializer's snapshot
        serializer = server.get_scene_serializer()
        step = span / (n - 1)
        for k in range(1, n):
            serializer.insert_sleep(float(step))
            show(k)
        page = serializer.as_html()
    finally:
        with _MUTE:  # its "Server stopped" comes from its own thread: mute rich meanwhile
            quiet, console.quiet = console.quiet, True
            try:
                server.stop()
            finally:
                console.quiet = quiet
    return page


def _add_path(sc, traj: Trajectory, violations) -> None:
    """The tool path, orange, and red where the motion breaks a limit."""
    try:
        tool = np.asarray(traj.tool, dtype=float)
    except ValueError:
        return
    t = np.asarray(traj.t)
    bad = np.zeros(len(t), dtype=bool)
    for v in violations:
        inside = (t >= v.t0) & (t <= v.t1)
        if not inside.any():
            inside[int(np.argmin(np.abs(t - v.time)))] = True
        bad |= inside
    pts = np.stack([tool[:-1], tool[1:]], axis=1).astype(np.float32)
    colors = np.where(
        (bad[:-1] | bad[1:])[:, None, None],
        np.array(PATH_RED, np.uint8),
        np.array(PATH_ORANGE, np.uint8),
    )
    colors = np.broadcast_to(colors, pts.shape).astype(np.uint8)
    sc.add_line_segments("/path", pts, colors=colors, thickness=3.0, thickness_units="screen")


# ----------------------------------------------------------------------------- browser side

CSS = """
html, body { margin: 0; height: 100%; overflow: hidden; }
#root { position: fixed !important; left: 0; top: 0; bottom: 0; width: 60% !important;
  height: 100% !important; }
#webviz-panel { position: fixed; right: 0; top: 0; bottom: 0; width: 40%; overflow-y: auto;
  box-sizing: border-box; padding: 10px 14px 24px; background: #fff; color: #222;
  border-left: 1px solid #ddd; font: 13px/1.35 system-ui, -apple-system, "Segoe UI", sans-serif;
  z-index: 2; }
#webviz-panel h1 { font-size: 16px; margin: 0 0 2px; }
#webviz-panel h2 { font-size: 14px; margin: 14px 0 4px; }
.wv-about, .wv-note { margin: 0 0 6px; color: #555; font-size: 12px; }
#wv-readout { font-variant-numeric: tabular-nums; margin: 4px 0; }
.wv-hint { color: #888; font-size: 11px; }
#wv-legend { display: flex; flex-wrap: wrap; gap: 2px 12px; font-size: 12px;
  font-variant-numeric: tabular-nums; margin-bottom: 4px; }
#wv-legend .sw { display: inline-block; width: 12px; height: 3px; margin-right: 4px;
  vertical-align: middle; }
.wv-plot { position: relative; width: 100%; height: 170px; margin-bottom: 6px; }
.wv-plot canvas { position: absolute; left: 0; top: 0; width: 100%; height: 100%; }
.wv-table { width: 100%; font-size: 12px; border-collapse: collapse; }
.wv-table th, .wv-table td { text-align: left; padding: 2px 6px 2px 0;
  border-bottom: 1px solid #eee; }
.wv-violations { font-size: 12px; padding-left: 1.2em; margin: 4px 0; }
"""

SCRIPT = r"""
(() => {
  "use strict";
  const DATA = JSON.parse(document.getElementById("webviz-replay-data").textContent);
  function decode(a) {
    const bin = atob(a.b64), bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    const view = new DataView(bytes.buffer), out = new Float64Array(bytes.length / 8);
    for (let i = 0; i < out.length; i++) out[i] = view.getFloat64(8 * i, true);
    return out;
  }
  const t = decode(DATA.t), N = t.length, D = DATA.axis_names.length, t0 = t[0];
  const Q = ["pos", "vel", "acc", "jerk"];
  const series = {};
  for (const q of Q) series[q] = decode(DATA[q]);  // (N, D) row-major, SI
  const scale = DATA.scale;
  const value = (q, i, j) => series[q][i * D + j] * scale[j];  // display units
  const state = { ready: false, playerTime: null, cursorTime: null, draws: 0 };
  window.__webvizReplay = { data: DATA, t: t, series: series, state: state };

  function niceStep(span, count) {
    const raw = span / Math.max(count, 1), mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const r = raw / mag;
    return (r < 1.5 ? 1 : r < 3.5 ? 2 : r < 7.5 ? 5 : 10) * mag;
  }
  function fmt(v, step) {
    const digits = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
    return Math.abs(v) < step * 1e-6 ? "0" : v.toFixed(Math.min(digits, 6));
  }
  function readout(v) {
    const a = Math.abs(v);
    return a === 0 ? "0" : a >= 1e4 || a < 1e-3 ? v.toExponential(2) : v.toPrecision(4);
  }
  const M = { left: 58, right: 10, top: 20, bottom: 30 };  // the plot frame in CSS px
  state.margins = M;
  const plots = [];
  for (const box of document.querySelectorAll(".wv-plot")) {
    const q = box.dataset.q;
    plots.push({ q, box, base: box.querySelector(".wv-static"),
                 over: box.querySelector(".wv-cursor"), lo: 0, hi: 1, w: 0, h: 0 });
  }
  function limitsOf(q) {
    if (q === "pos") return [];
    const lim = DATA.limits[q];
    const shown = lim.map((v, j) => (v === null ? null : v * scale[j]));
    const finite = shown.filter((v) => v !== null);
    if (!finite.length) return [];
    const shared = Math.max(...finite) - Math.min(...finite) <= 1e-9 * Math.max(...finite);
    if (shared && finite.length === D) return [{ v: finite[0], color: "#999999" }];
    return shown.map((v, j) => ({ v, color: DATA.palette[j % DATA.palette.length] }))
                .filter((l) => l.v !== null);
  }
  function draw(p) {
    const dpr = window.devicePixelRatio || 1;
    const w = p.box.clientWidth, h = p.box.clientHeight;
    if (w < 60 || h < 60) return;
    p.w = w; p.h = h;
    for (const c of [p.base, p.over]) {
      c.width = Math.round(w * dpr); c.height = Math.round(h * dpr);
    }
    const g = p.base.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    const lims = limitsOf(p.q);
    let lo = Infinity, hi = -Infinity;
    for (let i = 0; i < N; i++) for (let j = 0; j < D; j++) {
      const v = value(p.q, i, j);
      if (v < lo) lo = v;
      if (v > hi) hi = v;
    }
    for (const l of lims) { lo = Math.min(lo, -l.v); hi = Math.max(hi, l.v); }
    if (!(hi > lo)) { const c = isFinite(lo) ? lo : 0; lo = c - 1; hi = c + 1; }
    const pad = 0.05 * (hi - lo); lo -= pad; hi += pad;
    p.lo = lo; p.hi = hi;
    const X = (tt) => M.left + (tt - t0) / (t[N - 1] - t0) * (w - M.left - M.right);
    const Y = (v) => M.top + (hi - v) / (hi - lo) * (h - M.top - M.bottom);
    p.X = X; p.Y = Y;
    g.font = "11px system-ui, sans-serif"; g.fillStyle = "#444"; g.strokeStyle = "#e4e4e4";
    g.lineWidth = 1;
    const ys = niceStep(hi - lo, 4);
    g.textAlign = "right"; g.textBaseline = "middle";
    for (let v = Math.ceil(lo / ys) * ys; v <= hi; v += ys) {
      const y = Math.round(Y(v)) + 0.5;
      g.beginPath(); g.moveTo(M.left, y); g.lineTo(w - M.right, y); g.stroke();
      g.fillText(fmt(v, ys), M.left - 4, y);
    }
    const xs = niceStep(t[N - 1] - t0, 6);
    g.textAlign = "center"; g.textBaseline = "top";
    for (let v = Math.ceil(t0 / xs) * xs; v <= t[N - 1] + 1e-12; v += xs) {
      const x = Math.round(X(v)) + 0.5;
      g.beginPath(); g.moveTo(x, M.top); g.lineTo(x, h - M.bottom); g.stroke();
      g.fillText(fmt(v, xs), x, h - M.bottom + 3);
    }
    g.strokeStyle = "#888";
    g.strokeRect(M.left + 0.5, M.top + 0.5, w - M.left - M.right, h - M.top - M.bottom);
    g.fillStyle = "#222"; g.textAlign = "center"; g.textBaseline = "bottom";
    g.fillText("time (s)", (M.left + w - M.right) / 2, h - 1);
    g.font = "bold 12px system-ui, sans-serif"; g.textBaseline = "top";
    g.fillText(DATA.titles[p.q] + " (" + DATA.units[p.q] + ")", (M.left + w - M.right) / 2, 2);
    g.save();
    g.beginPath(); g.rect(M.left, M.top, w - M.left - M.right, h - M.top - M.bottom); g.clip();
    g.setLineDash([6, 4]); g.lineWidth = 1;
    for (const l of lims) for (const s of [1, -1]) {
      g.strokeStyle = l.color; g.beginPath();
      g.moveTo(M.left, Y(s * l.v)); g.lineTo(w - M.right, Y(s * l.v)); g.stroke();
    }
    g.setLineDash([]); g.lineWidth = 1.6;
    const cols = Math.max(1, Math.round(w - M.left - M.right));
    for (let j = 0; j < D; j++) {
      g.strokeStyle = DATA.palette[j % DATA.palette.length];
      g.beginPath();
      if (N <= 2 * cols) {
        for (let i = 0; i < N; i++) {
          const x = X(t[i]), y = Y(value(p.q, i, j));
          if (i) g.lineTo(x, y); else g.moveTo(x, y);
        }
      } else {  // more samples than pixels: each column's min and max, so no peak is lost
        let i = 0, first = true;
        for (let c = 0; c < cols && i < N; c++) {
          const edge = t0 + (c + 1) / cols * (t[N - 1] - t0);
          let mn = Infinity, mx = -Infinity, a = value(p.q, i, j), b = a;
          for (; i < N && (t[i] <= edge || c === cols - 1); i++) {
            const v = value(p.q, i, j);
            if (v < mn) mn = v;
            if (v > mx) mx = v;
            b = v;
          }
          if (mn === Infinity) continue;
          const x = M.left + c + 0.5;
          if (first) { g.moveTo(x, Y(a)); first = false; } else g.lineTo(x, Y(a));
          g.lineTo(x, Y(mn)); g.lineTo(x, Y(mx)); g.lineTo(x, Y(b));
        }
      }
      g.stroke();
    }
    g.restore();
    state.draws += 1;
  }
  function legend() {
    const el = document.getElementById("wv-legend");
    el.innerHTML = "";
    DATA.axis_names.forEach((name, j) => {
      const item = document.createElement("span");
      const sw = document.createElement("span");
      sw.className = "sw"; sw.style.background = DATA.palette[j % DATA.palette.length];
      const label = document.createElement("span");
      label.textContent = name + " ";
      const val = document.createElement("span");
      val.className = "wv-value"; val.dataset.axis = String(j);
      item.append(sw, label, val); el.append(item);
    });
  }
  function at(q, j, tt) {  // linear between samples (display units)
    let a = 0, b = N - 1;
    if (tt <= t[0]) return value(q, 0, j);
    if (tt >= t[b]) return value(q, b, j);
    while (b - a > 1) { const m = (a + b) >> 1; if (t[m] <= tt) a = m; else b = m; }
    const f = (tt - t[a]) / (t[b] - t[a]);
    return value(q, a, j) * (1 - f) + value(q, b, j) * f;
  }
  function cursor(tt) {
    for (const p of plots) {
      if (!p.X) continue;
      const dpr = window.devicePixelRatio || 1, g = p.over.getContext("2d");
      g.setTransform(dpr, 0, 0, dpr, 0, 0);
      g.clearRect(0, 0, p.w, p.h);
      const x = p.X(tt);
      g.strokeStyle = "#111"; g.lineWidth = 1;
      g.beginPath(); g.moveTo(x, M.top); g.lineTo(x, p.h - M.bottom); g.stroke();
      for (let j = 0; j < D; j++) {
        g.fillStyle = DATA.palette[j % DATA.palette.length];
        g.beginPath(); g.arc(x, p.Y(at(p.q, j, tt)), 2.5, 0, 2 * Math.PI); g.fill();
      }
    }
    document.getElementById("wv-time").textContent = tt.toFixed(3);
    for (const el of document.querySelectorAll(".wv-value")) {
      el.textContent = readout(at("pos", Number(el.dataset.axis), tt));
    }
  }
  function playerTime() {  // viser's player: its time slider carries the current time
    const s = document.querySelector('.mantine-Slider-root [role="slider"]');
    if (!s) return null;
    const v = parseFloat(s.getAttribute("aria-valuenow"));
    return Number.isFinite(v) ? v : null;
  }
  function redraw() { plots.forEach(draw); state.cursorTime = null; }
  legend();
  redraw();
  new ResizeObserver(redraw).observe(document.getElementById("wv-plots"));
  function frame() {
    const p = playerTime();
    if (p !== null) {
      state.ready = true;
      const tt = Math.min(Math.max(t0 + p, t0), t[N - 1]);
      if (tt !== state.cursorTime) { cursor(tt); state.cursorTime = tt; }
      state.playerTime = p;
    }
    requestAnimationFrame(frame);
  }
  requestAnimationFrame(frame);
})();
"""
