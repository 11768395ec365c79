"""The self-contained replay page: the embedded data are the trajectory, the page is small,
the command line speaks in one line, and in a real browser (offline, from file://) the plots'
cursor follows viser's player: play, pause and scrub."""

import base64
import json
import re
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import webviz
from webviz.replay import embedded_data, load_trajectory, replay_html, write_replay

from browserkit import ARGS, CHROMIUM, require_browser

TASK = [[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25]]
QA = np.radians([44.99, -0.9, 38.32, -41.09, 0.44])
QB = np.radians([-78.69, -24.54, 22.83, -10.93, 0.34])
ARRAYS = ("t", "pos", "vel", "acc", "jerk", "q")
GOOD = "points: [[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25]]\n"


def run(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "webviz", *args], capture_output=True, text=True, cwd=cwd
    )


def page_arrays(page: str) -> dict:
    """The page's embedded JSON, decoded here (not with webviz's own helper)."""
    (text,) = re.findall(
        r'<script type="application/json" id="webviz-replay-data">(.*?)</script>', page, re.S
    )
    data = json.loads(text)
    for name in ARRAYS:
        raw = base64.b64decode(data[name]["b64"])
        data[name] = np.frombuffer(raw, dtype="<f8").reshape(data[name]["shape"])
    return data


@pytest.fixture(scope="module")
def seed10():
    """10 s on the seed's arm, task space, through three waypoints."""
    return webviz.plan("quintic", TASK, space="task", duration=10.0, samples=2000)


@pytest.fixture(scope="module")
def seed10_page(seed10):
    return replay_html(seed10)


def test_the_embedded_data_are_the_trajectory(seed10, seed10_page):
    data = page_arrays(seed10_page)
    for name in ARRAYS:
        assert np.array_equal(data[name], getattr(seed10, name)), name  # bit for bit
    assert data["axis_names"] == ["x", "y", "z"] and data["space"] == "task"
    assert data["joint_names"] == list(seed10.joint_names)
    for q in ("vel", "acc", "jerk"):
        assert data["limits"][q] == getattr(seed10.limits, q).tolist()
    assert data["duration"] == seed10.duration
    assert embedded_data(seed10_page)["units"]["vel"] == "m/s"
    # a joint-space plan, with a violation: the page lists it, in red, with its time span
    W = [[0, 0, -2.8, 0, 0], [0, 0, 2.35, 0, 0], [0, 0, 2.28, 0, 0]]
    bad = webviz.plan("spline", W, on_violation="report")
    page = replay_html(bad)
    data = page_arrays(page)
    for name in ARRAYS:
        assert np.array_equal(data[name], getattr(bad, name)), name
    assert data["units"]["pos"] == "deg" and data["scale"] == [np.degrees(1.0)] * 5
    texts = [v.describe() for v in bad.verdict.violations]
    assert [v["text"] for v in data["violations"]] == texts and texts
    import html

    for text in texts:
        assert f'<li style="color:#d62728">{html.escape(text)}</li>' in page
    assert "elbow" in texts[0] and "position" in texts[0]


def test_the_page_is_small_and_has_the_plots_the_player_and_the_table(seed10, seed10_page):
    size = len(seed10_page.encode())
    assert size <= 5_000_000, size  # 10 s, 2000 samples, on the seed's arm
    assert seed10_page.lower().startswith("<!doctype html>")
    assert "window.__VISER_EMBED_DATA__=" in seed10_page  # viser's player, the scene embedded
    for q in ("pos", "vel", "acc", "jerk"):
        assert f'<div class="wv-plot" data-q="{q}">' in seed10_page
    assert "<h2>Limits</h2>" in seed10_page and "<th>vel (m/s)</th>" in seed10_page
    m = webviz.metrics(seed10)
    assert f"{m.percent['vel'][1]:.0f} %" in seed10_page  # y's peak speed, as % of its limit
    assert "✓ within every limit" in seed10_page
    # nothing that would load from elsewhere: no src/href to a URL, no fetch of one
    assert not re.search(r"""(?:src|href)\s*=\s*["']?(?:https?:)?//""", seed10_page)


def test_a_robot_with_meshes_replays_and_every_call_is_independent(tmp_path):
    from webviz.robot_chain import home

    ur5 = webviz.load_arm("ur5")
    q0 = np.array(home(ur5))
    trajs = [
        webviz.plan("quintic", [q0, q0 + 0.3], arm=ur5, duration=2.0),
        webviz.plan("scurve", [QA, QB], duration=2.0),
    ]
    pages = [None, None]
    errors = []

    def make(i):
        try:
            pages[i] = replay_html(trajs[i])
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=make, args=(i,)) for i in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(120)
    assert not errors, errors
    for traj, page in zip(trajs, pages):
        data = page_arrays(page)
        assert data["robot"] == traj.arm.name
        assert all(np.array_equal(data[k], getattr(traj, k)) for k in ARRAYS)
    assert len(pages[0]) > len(pages[1]) + 500_000  # the UR5's meshes are in its page
    import rich

    assert rich.get_console().quiet is False  # viser's lines were muted only meanwhile


# ----------------------------------------------------------------------------- command line


@pytest.fixture()
def planned(tmp_path):
    (tmp_path / "w.yml").write_text(GOOD)
    out = run(
        "plan", "--method", "quintic", "--waypoints", "w.yml", "--space", "task",
        "--duration", "3", "--out", "traj.csv", cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    return tmp_path


@pytest.mark.parametrize("source", ["traj.json", "traj.csv", "traj.npz"])
def test_replay_writes_one_file_and_one_line(planned, source):
    if source == "traj.npz":  # the plan itself (with its robot), as an archive
        webviz.write_npz(load_trajectory(planned / "traj.json"), planned / "traj.npz")
    out = run("replay", source, "-o", "replay.html", cwd=planned)
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("\n") == 1 and "-> replay.html" in out.stdout, out.stdout
    assert "viser" not in out.stdout and "Server stopped" not in out.stdout + out.stderr
    page = (planned / "replay.html").read_text()
    data = page_arrays(page)
    traj = webviz.read_csv(planned / "traj.csv")
    for name in ARRAYS:
        assert np.array_equal(data[name], getattr(traj, name)), name
    assert data["method"] == "quintic" and data["robot"] == "webviz_arm5"
    assert load_trajectory(planned / source).verdict is not None  # the plan, redone exactly


def test_an_edited_csv_replays_its_own_samples_and_their_audit(planned):
    path = planned / "traj.csv"
    rows = path.read_text().splitlines()
    header = rows[0].split(",")
    k = header.index("elbow")
    cells = rows[100].split(",")
    cells[k] = "2.6"  # beyond the elbow's upper limit, 2.356 rad
    rows[100] = ",".join(cells)
    path.write_text("\n".join(rows) + "\n")
    traj = load_trajectory(path)
    assert traj.verdict is None and traj.arm is not None and traj.q[99, 2] == 2.6
    out = run("replay", "traj.csv", "-o", "edited.html", cwd=planned)
    assert out.returncode == 0, out.stderr
    data = page_arrays((planned / "edited.html").read_text())
    assert data["q"][99, 2] == 2.6
    assert any(v["quantity"] == "position" and v["axis"] == "elbow" for v in data["violations"]), (
        data["violations"]
    )


BAD = [
    (["missing.json"], "missing.json does not exist"),
    (["w.yml"], "a replay is made from a webviz trajectory"),
    (["points.json"], "points.json: not a webviz trajectory sidecar"),
    (["broken.json"], "broken.json: not valid JSON"),
    (["lonely.csv"], "lonely.csv has no sidecar lonely.json"),
    (["junk.npz"], "junk.npz: not a NumPy .npz archive"),
    (["traj.json", "-o", "nowhere/r.html"], "cannot write nowhere/r.html"),
    (["traj.json", "--robot", "ur5"], "unrecognized arguments"),
]


@pytest.mark.parametrize("argv, message", BAD, ids=[m for _, m in BAD])
def test_bad_input_is_one_line_status_2_and_writes_nothing(planned, argv, message):
    (planned / "points.json").write_text('{"points": [[0.1, 0, 0.3], [0.2, 0, 0.3]]}')
    (planned / "broken.json").write_text('{"plan_arguments": ')
    (planned / "lonely.csv").write_text("t,x\n0,1\n1,2\n")
    (planned / "junk.npz").write_text("not an archive")
    before = set(planned.rglob("*"))
    args = argv if "-o" in argv else [*argv, "-o", "replay.html"]
    out = run("replay", *args, cwd=planned)
    assert out.returncode == 2, out.stdout + out.stderr
    assert "Traceback" not in out.stderr and out.stdout == ""
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert message in out.stderr, out.stderr
    assert set(planned.rglob("*")) == before  # not even a temporary file


# ----------------------------------------------------------------------------- in a browser

STATE = """() => {  // the plots' cursor and viser's player, read in one go
  const r = window.__webvizReplay;
  const s = document.querySelector('.mantine-Slider-root [role="slider"]');
  return r && s ? {cursor: r.state.cursorTime, player: parseFloat(s.getAttribute('aria-valuenow')),
                   t0: r.t[0], draws: r.state.draws} : null;
}"""
CURSOR_COLUMN = """() => {  // the velocity plot's cursor: its x (CSS px) from the overlay's pixels
  const c = document.querySelector('.wv-plot[data-q="vel"] .wv-cursor');
  const g = c.getContext('2d'), dpr = c.width / c.clientWidth, y = Math.round(c.height / 2);
  const row = g.getImageData(0, y, c.width, 1).data;
  const dark = [];
  for (let x = 0; x < c.width; x++) if (row[4 * x + 3] > 128 && row[4 * x] < 60) dark.push(x);
  const m = window.__webvizReplay.state.margins;
  return {dark: dark.map((x) => (x + 0.5) / dpr), width: c.clientWidth, left: m.left,
          right: m.right};
}"""


@pytest.mark.browser
def test_the_replay_plays_offline_and_the_cursor_follows_the_player(tmp_path):
    pw = require_browser()
    duration = 20.0  # long enough that the player does not loop while the test watches
    traj = webviz.plan("quintic", TASK, space="task", duration=duration, samples=400)
    path, _ = write_replay(traj, tmp_path / "replay.html")
    outside, errors = [], []

    def route(r):
        url = r.request.url
        if url.startswith(("file:", "data:", "blob:")):
            r.continue_()
        else:
            outside.append(url)
            r.abort()

    with pw.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            page = browser.new_page(viewport={"width": 960, "height": 600})
            page.route("**/*", route)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(path.as_uri())
            page.wait_for_function(
                "() => window.__webvizReplay && window.__webvizReplay.state.ready", timeout=90_000
            )
            page.wait_for_function(  # the robot's meshes and the tool path are in the scene
                "() => { const tree = window.__viserSceneTree; if (!tree) return false;"
                " const n = Object.keys(tree.getState());"
                " return n.some(k => k.startsWith('/robot/')) && n.includes('/path'); }",
                timeout=90_000,
            )
            toggle = page.locator(".mantine-Slider-root").locator("xpath=..").locator("button")
            # viser's player starts playing; pause it, and the cursor stops where the player is
            toggle.first.click()
            page.wait_for_function(
                f"() => {{ const s = ({STATE})(); return s && s.cursor === s.t0 + s.player; }}",
                polling="raf",
                timeout=30_000,
            )
            a = page.evaluate(STATE)
            time.sleep(1.0)
            b = page.evaluate(STATE)
            assert b["player"] == a["player"] and b["cursor"] == a["cursor"]
            # play: the cursor advances, and in every animation frame it is at the player's
            # time (polled in animation frames, as the page draws it: between two, the
            # player's clock may have ticked)
            toggle.first.click()
            page.wait_for_function(
                f"() => {{ const s = ({STATE})(); return s && s.cursor === s.t0 + s.player"
                f" && s.player > {a['player'] + 0.5}; }}",
                polling="raf",
                timeout=60_000,
            )
            # scrub: a click on the time bar at 3/4 (which also pauses the player)
            bar = page.locator(".mantine-Slider-root")
            box = bar.bounding_box()
            bar.click(position={"x": 0.75 * box["width"], "y": box["height"] / 2})
            page.wait_for_function(
                f"() => {{ const s = ({STATE})(); return s && s.cursor === s.t0 + s.player"
                f" && Math.abs(s.player - {0.75 * duration}) < {0.05 * duration}; }}",
                polling="raf",
                timeout=30_000,
            )
            d = page.evaluate(STATE)
            time.sleep(0.5)
            assert page.evaluate(STATE)["cursor"] == d["cursor"]  # scrubbing paused it
            # the cursor is drawn at that time on the plot
            col = page.evaluate(CURSOR_COLUMN)
            x = col["left"] + (d["cursor"] - d["t0"]) / duration * (
                col["width"] - col["left"] - col["right"]
            )
            assert col["dark"] and min(abs(v - x) for v in col["dark"]) < 2.0, (x, col)
            # and back to 1/4
            bar.click(position={"x": 0.25 * box["width"], "y": box["height"] / 2})
            page.wait_for_function(
                f"() => {{ const s = ({STATE})(); return s && s.cursor === s.t0 + s.player"
                f" && Math.abs(s.player - {0.25 * duration}) < {0.05 * duration}; }}",
                polling="raf",
                timeout=30_000,
            )
            assert page.evaluate(STATE)["draws"] >= 4  # every plot drawn
        finally:
            browser.close()
    assert outside == [], outside  # zero network requests
    assert errors == [], errors
