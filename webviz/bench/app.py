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
        cases = {f"compute {k}": v for k, v in latency["compute"].items()}
        cases.update({f"compute {k} (gc frozen)": v for k, v in latency["compute_frozen"].items()})
        for method in METHODS:
            with session.silently():
                session.trajectory.method.value = method
                session.trajectory.via.value = LAWS[method].vias[0]
            cases.update(
                time_interleaved(
                    {f"replan + send, 4 waypoints, 1000 samples: {method}": session.replan_now},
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
    out["notes"].append(f"playback: {fps:.1f} frames per second (target >= 30)")
    chromium = shutil.which("chromium")
    if chromium:
        try:
            out["page_ready_s"] = _page_ready(chromium, 2 if quick else 5)
            out["notes"].append(
                f"page ready in headless chromium: median "
                f"{np.median(out['page_ready_s']):.2f} s over "
                f"{len(out['page_ready_s'])} loads"
            )
            out["edit_to_plots"] = _edit_to_plots(chromium, 2 if quick else 12)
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


def _page_ready(chromium: str, loads: int) -> list[float]:
    """Seconds from navigation to the GUI's first widget, in fresh browser contexts."""
    from playwright.sync_api import sync_playwright

    from ..ui.app import start

    app = start(port=0)
    times = []
    try:
        with sync_playwright() as p:
            browser = _launch(p, chromium)
            for _ in range(loads):
                context = browser.new_context()
                page = context.new_page()
                t0 = time.perf_counter()
                page.goto(app.url)
                page.wait_for_selector("text=Method", timeout=30_000)
                times.append(time.perf_counter() - t0)
                context.close()
            browser.close()
    finally:
        app.stop()
    return times


# In the page: snapshot every chart's data, then note the last input event (a click's pointerup,
# a key) and the moment every chart holds new data; window.__webvizEdit gets the difference (ms).
_ARM_EDIT = """() => {
  const charts = () => Object.values(window.__viserTestpoints.uplots).map(c => c.chart);
  const before = charts().map(u => u.data);
  const w = window;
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
      clearInterval(poll);
      document.removeEventListener("pointerup", mark, true);
      document.removeEventListener("keydown", mark, true);
    }
  }, 2);
}"""


def _edit_to_plots(chromium: str, rounds: int) -> dict:
    """Browser-observed edit -> updated plots: from the input event that picks another method
    (the option's pointerup) to the moment all four charts of the plots panel hold the new
    plan's data, in the page's own clock. Every method in turn, paused and while playing, in
    joint and task space; one tab at 1400x900. Edits whose plan is refused (no new data) are
    left out and counted."""
    from playwright.sync_api import sync_playwright

    from ..laws import METHODS
    from ..ui.app import start
    from .timing import _stats, progress

    app = start(port=0)
    seconds: dict[str, list[float]] = {}
    refused: dict[str, int] = {}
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
                    progress(f"edit -> plots in the browser: {mode}")
                    times, refused[mode] = seconds.setdefault(mode, []), 0
                    for _ in range(rounds):
                        for method in METHODS:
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
    return out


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
