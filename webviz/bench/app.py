"""The app's section: server-side replan latency, playback frame rate, page-ready time in a
real browser. (The only section that imports the UI, and viser through it.)"""

from __future__ import annotations

import time

import numpy as np

from ..arm import load_arm
from .timing import time_interleaved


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
        session.state.waypoints = [
            np.array(p)
            for p in (
                (0.15, 0.15, 0.35),
                (0.16, -0.05, 0.25),
                (0.16, 0.05, 0.25),
                (0.05, -0.2, 0.35),
            )
        ]
        session.trajectory.samples.value = 1000
        session.wait_idle()
        cases = {}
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
    out = {"cases": cases, "notes": notes, "playback_fps": fps}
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
        except ImportError:
            out["notes"].append("playwright is not installed: no page-ready time")
    return out


def _page_ready(chromium: str, loads: int) -> list[float]:
    """Seconds from navigation to the GUI's first widget, in fresh browser contexts."""
    from playwright.sync_api import sync_playwright

    from ..ui.app import start

    app = start(port=0)
    times = []
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(
                executable_path=chromium,
                args=[
                    "--no-sandbox",
                    "--disable-gpu",
                    "--headless=new",
                    "--enable-unsafe-swiftshader",
                    "--disable-background-networking",
                ],
            )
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
