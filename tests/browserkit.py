"""What every browser test shares: Debian's chromium (never a downloaded one), one app server
per module, and ``Tab``: one browser context (one user) with its server-side session.

The fixtures ``app``, ``browser`` and ``tab`` live in conftest.py.
"""

import os
import shutil
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = next(
    (
        p
        for p in (shutil.which("chromium"), shutil.which("chromium-browser"), "/usr/bin/chromium")
        if p and Path(p).exists()
    ),
    None,
)
ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--headless=new",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--disable-sync",
]
PROJECT = """([name, dx, dy, dz]) => {
  const m = window.__viserMutable;
  const ref = m.nodeRefFromName[name];
  const obj = ref.current ?? ref;
  const v = new obj.position.constructor();
  obj.getWorldPosition(v); v.x += dx; v.y += dy; v.z += dz;
  v.project(m.camera.current ?? m.camera);
  const r = (m.canvas.current ?? m.canvas).getBoundingClientRect();
  return [r.left + (v.x + 1) / 2 * r.width, r.top + (1 - v.y) / 2 * r.height];
}"""


# Every message batch the page gets from the server, as viser's websocket worker hands it to the
# page: [time, [[type, uuid or node name, updated props], ...]] (the newest 400 batches).
RECORD_BATCHES = """(() => {
  const Base = window.Worker;
  window.__webvizBatches = [];
  window.Worker = function (...args) {
    const worker = new Base(...args);
    worker.addEventListener("message", (e) => {
      const d = e.data;
      if (!d || d.type !== "message_batch") return;
      const b = window.__webvizBatches;
      b.push([performance.now(), d.messages.map(
        m => [m.type, m.uuid ?? m.name ?? null, m.updates ? Object.keys(m.updates) : []])]);
      if (b.length > 400) b.splice(0, b.length - 400);
    });
    return worker;
  };
})();"""


def require_browser():
    if CHROMIUM is None:
        if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
            pytest.fail("CI=true but no chromium binary: .ci/run installs Debian's chromium")
        pytest.skip("no chromium found (apt-get install chromium); browser tests skipped")
    return pytest.importorskip("playwright.sync_api")


class Tab:
    """One browser context (one user) on the app, with its server-side session."""

    def __init__(self, browser, app):
        self.app = app
        known = set(app.sessions)
        self.external, self.console = [], []
        self.context = browser.new_context(
            viewport={"width": 1400, "height": 900}, accept_downloads=True
        )
        self.context.route("**/*", self._route)
        self.context.add_init_script(RECORD_BATCHES)
        self.page = self.context.new_page()
        self.received = []  # the size of every websocket frame the page received
        self.page.on(
            "websocket",
            lambda ws: ws.on("framereceived", lambda payload: self.received.append(len(payload))),
        )
        self.page.on("console", lambda m: m.type == "error" and self.console.append(m.text))
        self.page.on("pageerror", lambda e: self.console.append(str(e)))
        t0 = time.perf_counter()
        self.page.goto(app.url)
        self.page.wait_for_selector("text=Method", timeout=30_000)
        self.ready = time.perf_counter() - t0
        deadline = time.monotonic() + 15
        while not (set(app.sessions) - known) and time.monotonic() < deadline:
            time.sleep(0.05)
        (cid,) = set(app.sessions) - known
        self.session = app.sessions[cid]
        assert self.session.wait_idle(20)

    def _route(self, route):
        url = route.request.url
        host = url.split("//", 1)[-1].split("/", 1)[0].split(":")[0]
        if host in ("127.0.0.1", "localhost"):
            route.continue_()
        else:
            self.external.append(url)
            route.abort()

    def tab(self, name):
        self.page.get_by_role("tab", name=name).click()

    def chart_data(self, quantity):
        uuid = self.session.plots.plots[quantity]._impl.uuid
        return self.page.evaluate(
            "(u) => { const c = window.__viserTestpoints.uplots[u];"
            " return c ? c.chart.data.map(a => Array.from(a)) : null }",
            uuid,
        )

    def wait_for(self, predicate, timeout=20.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            time.sleep(0.1)
        return False

    def close(self):
        self.context.close()
