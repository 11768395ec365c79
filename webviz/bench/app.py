"""The app's section: "edit -> new plots computed" (``webviz.ui.model.compute``) per method,
joint and task space, with the garbage collector's share; server-side replan latency,
playback frame rate, page-ready time in a real browser. (The only section that imports the
UI, and viser through it.)

The compute latency runs in the process as the app has it (a viser server and a session alive),
every (method, space) interleaved round by round, enough calls that the collector's full
(generation 2) collections show in the tail: each call records which generations collected
during it. Then the same again after ``gc.collect(); gc.freeze()`` (what the app does after
start-up), and the time one full collection takes in this heap.
"""

from __future__ import annotations

import time

import numpy as np

from ..arm import load_arm
from .timing import time_interleaved

APP_WAYPOINTS = ((0.15, 0.15, 0.35), (0.16, -0.05, 0.25), (0.16, 0.05, 0.25), (0.05, -0.2, 0.35))


def bench_app(quick: bool = False) -> dict:
    """Server-side replan latency, playback frame rate and (with chromium) page-ready time."""
    import contextlib
    import sys

    with contextlib.redirect_stdout(sys.stderr):  # viser's banners: keep --json output clean
        return _bench_app(quick)


def _bench_app(quick: bool) -> dict:
    import shutil

    try:
        import viser

        from ..ui.session import Session
    except ImportError:
        return {"cases": {}, "notes": ["viser is not installed: no app benchmark"]}
    from ..laws import LAWS, METHODS
    from ..ui.worker import FPS

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    notes = []
    try:
        session = Session(
            server, load_arm(), notify=lambda *a: notes.append(a[1]), download=lambda *a: None
        )
        session.wait_idle()
        session.state.waypoints = [np.array(p) for p in APP_WAYPOINTS]
        session.trajectory.samples.value = 1000
        session.wait_idle()
        latency = _compute_latency(session, quick)

        def replan():
            """The planner's job, and the scene's part that follows it on its own thread once
            the GUI's batch has left (see Session._gui_first; no tab is connected here)."""
            session.replan_now()
            session._scene_thread.join()

        cases = {f"compute {k}": v for k, v in latency["compute"].items()}
        cases.update({f"compute {k} (gc frozen)": v for k, v in latency["compute_frozen"].items()})
        for method in METHODS:
            with session.silently():
                session.trajectory.method.value = method
                session.trajectory.via.value = LAWS[method].vias[0]
            cases.update(
                time_interleaved(
                    {f"replan + send, 4 waypoints, 1000 samples: {method}": replan},
                    3 if quick else 15,
                    warmup=1,
                )
            )
        frames = session.frames
        session.state.playing = True
        time.sleep(1.0 if quick else 3.0)
        session.state.playing = False
        fps = (session.frames - frames) / (1.0 if quick else 3.0)
        session.close()
    finally:
        server.stop()
    out = {"cases": cases, "notes": notes + latency.pop("latency_notes"), "playback_fps": fps}
    out.update(latency)
    out["notes"].append(f"playback: {fps:.1f} frames per second (the player runs at {FPS:.0f})")
    chromium = shutil.which("chromium")
    if chromium:
        try:
            ready = _page_ready(chromium, 1 if quick else 5, watch=2.0 if quick else 8.0)
            out["page_ready"] = ready
            out["notes"].append(
                "page ready in headless chromium, a fresh server per load, medians of "
                f"{ready['loads']}: webviz {ready['webviz_s']:.2f} s (robot, panels and the "
                f"four plots drawn) against bare viser {ready['bare_s']:.2f} s (the same URDF's "
                f"robot drawn): {ready['ratio']:.2f}x (goal <= 1.5x); longest freeze in the "
                f"{ready['watch_s']:.0f} s after: webviz {ready['webviz_freeze_s']:.2f} s, "
                f"bare viser {ready['bare_freeze_s']:.2f} s"
            )
            out["edit_to_plots"], out["cursor_per_s"] = _edit_to_plots(
                chromium, 1 if quick else 4, methods=3 if quick else None
            )
            out["notes"].append(
                "the plots' time cursor in the browser during playback: "
                + ", ".join(f"{v:.1f} moves/s ({k} space)" for k, v in out["cursor_per_s"].items())
                + f" (the server sends {FPS:.0f}/s; goal >= 20)"
            )
            for mode, st in out["edit_to_plots"].items():
                out["notes"].append(
                    f"edit -> plots in the browser, {mode}: p50 {st['p50'] * 1e3:.0f} ms, "
                    f"p90 {st['p90'] * 1e3:.0f} ms, max {st['max'] * 1e3:.0f} ms "
                    f"({st['n']} edits; goal p90 <= 250 ms)"
                )
        except ImportError:
            out["notes"].append("playwright is not installed: no browser timings")
    return out


def _launch(p, chromium: str):
    return p.chromium.launch(
        executable_path=chromium,
        args=[
            "--no-sandbox",
            "--disable-gpu",
            "--headless=new",
            "--enable-unsafe-swiftshader",
            "--disable-background-networking",
        ],
    )


# In the page, from navigation on: when the robot is drawn (every geometry node of the URDF
# holds its mesh), when the panels are (the Method box) and the four plots hold data; and every
# long task (the page frozen for > 50 ms).
_MILESTONES = """(() => {
  const w = window; w.__webvizReady = {}; w.__webvizLong = [];
  try {
    new PerformanceObserver(l => l.getEntries().forEach(
      e => w.__webvizLong.push([e.startTime, e.duration]))
    ).observe({type: "longtask", buffered: true});
  } catch (e) {}
  const hasMesh = (o) => {
    let found = false;
    o.traverse(c => { if (c.isMesh) found = true; });
    return found;
  };
  const poll = setInterval(() => {
    const m = w.__webvizReady, now = performance.now(), mut = w.__viserMutable;
    if (!m.robot && mut && mut.nodeRefFromName) {
      const geo = Object.entries(mut.nodeRefFromName).filter(
        ([n]) => n.startsWith("/robot/") && /geometry_\\d+$/.test(n));
      const drawn = ([, r]) => { const o = r.current ?? r; return o && o.traverse && hasMesh(o); };
      if (geo.length && geo.every(drawn)) m.robot = now;
    }
    const labels = [...document.querySelectorAll("label")];
    if (!m.panels && labels.some(l => l.textContent.trim() === "Method")) m.panels = now;
    const up = w.__viserTestpoints && w.__viserTestpoints.uplots;
    if (!m.plots && up && Object.keys(up).length >= 4
        && Object.values(up).every(c => c.chart.data[0].length > 2)) m.plots = now;
    if (now > 60000) clearInterval(poll);
  }, 10);
})();"""


def _bare_viser(arm):
    """A bare viser server showing ``arm``'s URDF, as webviz draws it: (url, stop)."""
    import viser
    from viser.extras import ViserUrdf

    from ..meshes import display_model

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    ViserUrdf(server, display_model(arm)[0], root_node_name="/robot")
    return f"http://127.0.0.1:{server.get_port()}", server.stop


def _page_ready(chromium: str, loads: int, watch: float = 8.0) -> dict:
    """Page ready, webviz against bare viser with the same URDF, loads alternating, each on a
    fresh server (a user's first tab) in a fresh browser context at 1400x900: seconds from
    navigation to bare viser's robot drawn, and to webviz's robot, panels and four plots (with
    the first plan's data) drawn; and each page's longest freeze (long task) in the ``watch``
    seconds after."""
    from playwright.sync_api import sync_playwright

    from ..ui.app import start
    from .timing import progress

    arm = load_arm()
    times = {"bare": [], "webviz": []}
    freeze = {"bare": [], "webviz": []}
    steps = {"bare": [], "webviz": []}  # each milestone's time, per load
    with sync_playwright() as p:
        browser = _launch(p, chromium)
        for k in range(loads):
            progress(f"page ready: load {k + 1} of {loads}")
            for kind in ("bare", "webviz"):
                if kind == "bare":
                    url, stop = _bare_viser(arm)
                else:
                    app = start(port=0, robot=arm)
                    url, stop = app.url, app.stop
                context = browser.new_context(viewport={"width": 1400, "height": 900})
                try:
                    page = context.new_page()
                    page.add_init_script(_MILESTONES)
                    page.goto(url)
                    done = "m.robot" if kind == "bare" else "m.robot && m.panels && m.plots"
                    page.wait_for_function(
                        f"() => {{ const m = window.__webvizReady; return {done}; }}",
                        timeout=60_000,
                    )
                    m = page.evaluate("window.__webvizReady")
                    ready = max(m["robot"], m.get("panels", 0), m.get("plots", 0))
                    time.sleep(watch)
                    tasks = page.evaluate("window.__webvizLong")
                    times[kind].append(ready / 1e3)
                    steps[kind].append({k: v / 1e3 for k, v in m.items()})
                    freeze[kind].append(max([d for _, d in tasks] or [0.0]) / 1e3)
                finally:
                    context.close()
                    stop()
        browser.close()
    bare, ours = float(np.median(times["bare"])), float(np.median(times["webviz"]))
    return {
        "loads": loads,
        "watch_s": watch,
        "bare_s": bare,
        "webviz_s": ours,
        "ratio": ours / bare,
        "bare_all_s": times["bare"],
        "webviz_all_s": times["webviz"],
        "milestones_s": steps,
        "bare_freeze_s": float(np.median(freeze["bare"])),
        "webviz_freeze_s": float(np.median(freeze["webviz"])),
    }


# In the page: snapshot every chart's data, then note the last input event (a click's pointerup,
# a key) and the moment every chart holds new data; window.__webvizEdit gets the difference (ms).
_ARM_EDIT = """() => {
  const w = window;
  if (w.__webvizDisarm) w.__webvizDisarm();  // an edit that timed out: its watch ends here
  const charts = () => Object.values(w.__viserTestpoints.uplots).map(c => c.chart);
  const before = charts().map(u => u.data);
  w.__webvizEdit = null;
  w.__webvizInput = null;
  const mark = () => { w.__webvizInput = performance.now(); };
  document.addEventListener("pointerup", mark, true);
  document.addEventListener("keydown", mark, true);
  const poll = setInterval(() => {
    const now = charts().map(u => u.data);
    if (w.__webvizInput !== null && now.length === before.length
        && now.every((d, i) => d !== before[i])) {
      w.__webvizEdit = performance.now() - w.__webvizInput;
      w.__webvizDisarm();
    }
  }, 2);
  w.__webvizDisarm = () => {
    clearInterval(poll);
    document.removeEventListener("pointerup", mark, true);
    document.removeEventListener("keydown", mark, true);
    w.__webvizDisarm = null;
  };
}"""


def _edit_to_plots(chromium: str, rounds: int, methods: int | None = None) -> tuple:
    """Browser-observed edit -> updated plots: from the input event that picks another method
    (the option's pointerup) to the moment all four charts of the plots panel hold the new
    plan's data, in the page's own clock. Every method (or the first ``methods``) in turn,
    paused and while playing, in joint and task space; one tab at 1400x900. Edits whose plan
    is refused (no new data) are left out and counted. Also the plots' cursor moves per second
    while playing. Returns ({mode: p50/p90/max/n/refused}, {space: cursor moves per s})."""
    from playwright.sync_api import sync_playwright

    from ..laws import METHODS
    from ..ui.app import start
    from .timing import _stats, progress

    app = start(port=0)
    seconds: dict[str, list[float]] = {}
    refused: dict[str, int] = {}
    cursor: dict[str, float] = {}
    try:
        with sync_playwright() as p:
            browser = _launch(p, chromium)
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            page.goto(app.url)
            page.wait_for_selector("text=Method", timeout=30_000)
            page.wait_for_function(
                "() => window.__viserTestpoints && window.__viserTestpoints.uplots"
                " && Object.keys(window.__viserTestpoints.uplots).length >= 4",
                timeout=30_000,
            )
            (session,) = app.sessions.values()
            session.wait_idle(20)

            def pick(label: str, option: str) -> None:
                page.get_by_label(label).click()
                page.get_by_role("option", name=option, exact=True).click()

            for space in ("joint", "task"):
                if session.trajectory.space.value != space:
                    pick("Space", space)
                    session.wait_idle(20)
                for playing in (False, True):
                    if session.state.playing != playing:
                        page.get_by_role("button", name="Pause" if not playing else "Play").click()
                    mode = f"{space} space, {'playing' if playing else 'paused'}"
                    if playing:  # the plots' time cursor in the page, moves per second
                        time.sleep(0.5)
                        moves = "window.__webvizCursorUpdates || 0"
                        before = page.evaluate(moves)
                        time.sleep(3.0)
                        cursor[space] = (page.evaluate(moves) - before) / 3.0
                    progress(f"edit -> plots in the browser: {mode}")
                    times, refused[mode] = seconds.setdefault(mode, []), 0
                    for _ in range(rounds):
                        for method in METHODS[:methods]:
                            if method == session.trajectory.method.value:
                                continue
                            page.evaluate(_ARM_EDIT)
                            pick("Method", method)
                            try:
                                page.wait_for_function(
                                    "() => window.__webvizEdit !== null", timeout=10_000
                                )
                                times.append(page.evaluate("window.__webvizEdit") / 1e3)
                            except Exception:  # noqa: BLE001 (playwright's TimeoutError)
                                session.wait_idle(20)
                                if not session.state.stale:
                                    times.append(10.0)  # counted: as slow as the timeout
                                else:
                                    refused[mode] += 1
                            session.wait_idle(20)
            browser.close()
    finally:
        app.stop()
    out = {}
    for mode, sec in seconds.items():
        st = _stats(sec) if sec else {"median": float("nan"), "p90": float("nan"), "worst": 0}
        out[mode] = {
            "p50": st["median"],
            "p90": st["p90"],
            "max": st["worst"],
            "n": len(sec),
            "refused": refused[mode],
        }
    return out, cursor


def _compute_latency(session, quick: bool) -> dict:
    """p50 / p90 / max of ``model.compute`` per (method, space) on the app's four waypoints,
    the app's default settings otherwise; see the module docstring."""
    import gc

    from ..laws import LAWS, METHODS
    from ..ui import model
    from .timing import _stats, progress

    arm = load_arm()
    W = np.array(APP_WAYPOINTS)
    settings = {}
    for space in ("joint", "task"):
        lim = model.default_limits(arm, space)
        for method in METHODS:
            via = "stop" if "stop" in LAWS[method].vias else LAWS[method].vias[0]
            settings[(method, space)] = model.Settings(
                method=method,
                space=space,
                via=via,
                vel=lim["vel"],
                acc=lim["acc"],
                jerk=lim["jerk"],
            )
    counts = [0, 0, 0]

    def count(phase, info):
        if phase == "start":
            counts[info["generation"]] += 1

    def measure(rounds: int) -> dict:
        for s in settings.values():  # warm-up
            model.compute(arm, W, s)
        seconds = {k: [] for k in settings}
        collected = {k: [0, 0, 0] for k in settings}
        with_full = {k: [] for k in settings}
        gc.callbacks.append(count)
        try:
            for r in range(rounds):
                if r % max(1, rounds // 4) == 0:
                    progress(f"compute latency: round {r + 1} of {rounds}")
                for key, s in settings.items():
                    before = list(counts)
                    t0 = time.perf_counter()
                    model.compute(arm, W, s)
                    seconds[key].append(time.perf_counter() - t0)
                    for g in range(3):
                        collected[key][g] += counts[g] - before[g]
                    with_full[key].append(counts[2] > before[2])
        finally:
            gc.callbacks.remove(count)
        out = {}
        for (method, space), sec in seconds.items():
            st = _stats(sec)
            st["p50"] = st["median"]
            st["max"] = st["worst"]
            st["gc_per_call"] = [c / len(sec) for c in collected[(method, space)]]
            full = [x for x, f in zip(sec, with_full[(method, space)]) if f]
            st["calls_with_full_collection"] = len(full)
            st["worst_with_full_collection"] = max(full) if full else None
            out[f"{method:<12} {space:<5}"] = st
        return out

    rounds = 8 if quick else 40
    progress(f"compute latency, {len(settings)} settings x {rounds} rounds")
    gc.collect()
    plain = measure(rounds)
    t0 = time.perf_counter()
    gc.collect()
    full_collection = time.perf_counter() - t0
    tracked = len(gc.get_objects())
    gc.freeze()
    try:
        frozen = measure(max(4, rounds // 2))
    finally:
        gc.unfreeze()
    notes = [
        f"compute latency: the app's 4 waypoints, {model.Settings().samples} samples; "
        f"goal p90 <= 50 ms; one full collection in this heap ({tracked} tracked objects) "
        f"takes {full_collection * 1e3:.1f} ms"
    ]
    return {
        "compute": plain,
        "compute_frozen": frozen,
        "full_collection_s": full_collection,
        "tracked_objects": tracked,
        "latency_notes": notes,
    }
