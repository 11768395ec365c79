"""The lab in a real browser (Debian's chromium, offline, 1400 x 900): the four plots beside the
3D view with the controls, the time cursor during playback, what the page's script does
(lab.js: arrow keys, the cursor, the upload notice), numbers typed at the edge, stale marks."""

import json
import time

import numpy as np
import pytest

from browserkit import ROOT

pytestmark = pytest.mark.browser


def uuid(handle) -> str:
    return handle._impl.uuid


def box(tab, handle):
    """The bounding box of a GUI element (by its handle's uuid; a chart by its uPlot root), or
    None when it is not drawn."""
    if type(handle).__name__ == "GuiUplotHandle":
        return tab.page.evaluate(
            """(u) => { const c = window.__viserTestpoints.uplots[u];
                if (!c) return null; const r = c.chart.root.getBoundingClientRect();
                return {x: r.x, y: r.y, width: r.width, height: r.height}; }""",
            uuid(handle),
        )
    element = tab.page.locator(f'[id="{uuid(handle)}"]')
    return element.first.bounding_box() if element.count() else None


def field(tab, handle):
    """The text field of a text, number or slider widget: the visible input in the row whose
    label points at the handle's uuid."""
    row = f'.mantine-Flex-root:has(> div label[for="{uuid(handle)}"])'
    return tab.page.locator(f'{row} input:not([type="hidden"])').first


def type_into(tab, handle, text):
    f = field(tab, handle)
    f.fill(text)
    f.press("Enter")


def settle(tab):
    assert tab.session.wait_idle(30)


def test_four_plots_and_the_method_controls_share_the_screen(tab):
    s = tab.session
    assert tab.wait_for(lambda: all(box(tab, h) for h in s.plots.plots.values()))
    W, H = 1400, 900
    canvas = tab.page.locator("canvas").first.bounding_box()
    for q, handle in s.plots.plots.items():
        b = box(tab, handle)
        assert b["x"] >= 0 and b["x"] + b["width"] <= W and b["y"] + b["height"] <= H, (q, b)
        assert b["x"] >= canvas["x"] + 0.5 * canvas["width"]  # beside the 3D view, not over it
    controls = (
        tab.page.get_by_label("Method"),
        tab.page.get_by_label("Space"),
        field(tab, s.trajectory.vel),
        field(tab, s.trajectory.samples),
        tab.page.get_by_role("button", name="Play"),
    )
    for control in controls:
        b = control.bounding_box()
        assert b is not None and b["y"] + b["height"] <= H and b["x"] + b["width"] <= W
        assert b["x"] + b["width"] <= canvas["x"] + 0.5 * canvas["width"]  # left of the 3D view
    ys = {round(t.bounding_box()["y"]) for t in tab.page.get_by_role("tab").all()[:4]}
    assert len(ys) == 1  # the main panel's tabs fit one row
    # every chart's series are drawn in the browser, coloured, with their legend labels
    labels = tab.page.evaluate(
        "(u) => window.__viserTestpoints.uplots[u].chart.series.map(s => s.label)",
        uuid(s.plots.plots["vel"]),
    )
    assert labels[1:6] == list(s.state.outcome.traj.axis_names)
    shot = ROOT / "static" / "screenshot.png"
    if not shot.exists() or tab.page.evaluate("() => window.__webvizWriteShot === true"):
        tab.page.screenshot(path=str(shot))


def test_the_time_cursor_follows_playback_with_little_traffic(tab):
    s = tab.session
    vel = uuid(s.plots.plots["vel"])
    assert tab.wait_for(
        lambda: tab.page.evaluate("(u) => !!window.__viserTestpoints.uplots[u]", vel)
    )
    time.sleep(1.0)
    before_bytes, frames0 = sum(tab.received), s.frames
    tab.page.get_by_role("button", name="Play").click()
    seen = tab.page.evaluate(
        """(u) => new Promise(done => {
            const t0 = performance.now(), n0 = window.__webvizCursorUpdates || 0, out = [];
            const id = setInterval(() => {
              const c = window.__viserTestpoints.uplots[u].chart;
              const t = window.__webvizCursorTime;
              out.push([t, c.cursor.left, c.valToPos(t, "x")]);
              if (performance.now() - t0 > 2000) {
                clearInterval(id);
                done({updates: (window.__webvizCursorUpdates || 0) - n0, samples: out});
              }
            }, 50);
        })""",
        uuid(s.plots.plots["vel"]),
    )
    tab.page.get_by_role("button", name="Pause").click()
    frames = s.frames - frames0
    traffic = sum(tab.received) - before_bytes
    print(
        f"\ncursor: {seen['updates'] / 2:.0f} updates/s in the browser; server frames "
        f"{frames / 2:.0f}/s; {traffic / max(frames, 1):.0f} bytes per frame"
    )
    assert frames >= 40  # the server sends >= 20 times a second (worker.FPS = 25)
    # The page applies them at its own frame rate: about 15 a second here, in software WebGL
    # (a GPU draws far faster); the cursor must still move with the arm.
    assert seen["updates"] >= 20
    times = [t for t, _, _ in seen["samples"] if t is not None]
    assert len(set(times)) >= 10 and max(times) > min(times)
    for _, left, want in seen["samples"][-5:]:
        assert abs(left - want) < 1.5  # every chart's cursor sits at the playback time
    assert traffic / max(frames, 1) < 3000  # the arm's joints and one number, not the plots
    # scrubbing moves it too
    s.seek(0.25 * s.state.outcome.traj.duration)
    i = s.state.sample_at(0.25 * s.state.outcome.traj.duration)
    assert tab.wait_for(
        lambda: (
            abs(tab.page.evaluate("() => window.__webvizCursorTime") - s.state.outcome.traj.t[i])
            < 1e-3
        )
    )


def test_a_new_plans_plots_come_in_a_batch_without_scene_messages(tab):
    """The page applies a batch holding a scene message only at its next 3D frame, after
    rendering; a GUI-only batch at once. So the plan's plots must not ride with its path."""
    plots = {uuid(h) for h in tab.session.plots.plots.values()}
    before = tab.chart_data("pos")
    tab.page.evaluate("window.__webvizBatches.length = 0")
    tab.page.get_by_label("Method").click()
    other = "trapezoid" if tab.session.trajectory.method.value != "trapezoid" else "quintic"
    tab.page.get_by_role("option", name=other, exact=True).click()
    assert tab.wait_for(lambda: tab.chart_data("pos") != before)
    assert tab.session.wait_idle(20)
    time.sleep(0.5)
    batches = [b for _, b in tab.page.evaluate("window.__webvizBatches")]
    carrying = [b for b in batches if any(u in plots and "data" in keys for _, u, keys in b)]
    assert carrying, "no batch carried the new plot data"
    for batch in carrying:
        scene = [(t, u) for t, u, _ in batch if not t.startswith(("Gui", "Notification"))]
        assert not scene, f"the plots came with scene messages: {scene[:5]}"
    # and the path did follow, in a later batch
    path = tab.session.scene.path._impl.name
    assert any(u == path for b in batches for _, u, _ in b if b not in carrying)


def test_a_new_tab_gets_its_robot_panels_and_first_plan_in_one_burst(tab):
    """What a new tab shows (robot meshes, the four charts, the first plan's plot data and
    path) arrives as one burst of consecutive batches (viser splits it in windows of 128
    messages): the page draws it in the same frames, none of it waiting behind the others'
    first layout."""
    plots = {uuid(h) for h in tab.session.plots.plots.values()}
    batches = [b for _, b in tab.page.evaluate("window.__webvizBatches")]

    def where(found) -> set:
        return {i for i, b in enumerate(batches) for m in b if found(*m)}

    robot = where(lambda t, name, _: t == "MeshMessage" and str(name).startswith("/robot/"))
    charts = where(lambda t, u, _: t == "GuiUplotMessage" and u in plots)
    data = where(lambda t, u, keys: t == "GuiUpdateMessage" and u in plots and "data" in keys)
    path = where(lambda t, name, _: t == "LineSegmentsMessage" and name == "/path")
    burst = robot | charts | data | path  # viser's windows hold at most 128 messages each
    assert robot and charts and data and path, (robot, charts, data, path)
    assert burst == set(range(min(burst), max(burst) + 1)) and len(burst) <= 4, burst
    # every link of webviz's arm is one colour: sent as a plain mesh, none as a GLB
    assert not where(lambda t, name, _: t == "GlbMessage" and str(name).startswith("/robot/"))


def test_arrow_keys_on_a_slider_move_the_slider_not_the_camera(tab):
    s = tab.session
    tab.tab("Arm")
    camera = (
        "() => { const m = window.__viserMutable; const c = m.camera.current ?? m.camera;"
        " return [c.position.x, c.position.y, c.position.z]; }"
    )
    row = f'.mantine-Flex-root:has(> div label[for="{uuid(s.arm_panel.joints[0])}"])'
    thumb = tab.page.locator(f'{row} [role="slider"]').first
    thumb.focus()
    before, value = tab.page.evaluate(camera), s.arm_panel.joints[0].value
    for _ in range(5):
        thumb.press("ArrowRight")
    time.sleep(1.0)
    assert np.allclose(tab.page.evaluate(camera), before, atol=1e-9)
    assert tab.wait_for(lambda: s.arm_panel.joints[0].value > value)


def test_scientific_notation_in_a_limit_box_plans_at_that_value(tab):
    s = tab.session
    type_into(tab, s.trajectory.vel, "2e2")
    assert tab.wait_for(
        lambda: s.state.outcome.traj.limits.vel[0] == pytest.approx(np.radians(200.0))
    )
    type_into(tab, s.trajectory.vel, "abc")
    assert tab.wait_for(lambda: tab.page.get_by_text("is not a number").count() > 0)
    assert tab.wait_for(lambda: s.trajectory.vel.value == "200")
    assert s.state.outcome.traj.limits.vel[0] == pytest.approx(np.radians(200.0))


def test_a_value_typed_past_a_sliders_range_is_refused(tab):
    s = tab.session
    type_into(tab, s.trajectory.samples, "1000000")
    assert tab.wait_for(lambda: tab.page.get_by_text("Samples = ").count() > 0)
    settle(tab)
    assert s.state.outcome.traj.samples <= 5000
    tab.tab("Arm")
    type_into(tab, s.arm_panel.joints[0], "400")
    assert tab.wait_for(lambda: s.arm_panel.joints[0].value == 180.0)
    assert tab.wait_for(lambda: tab.page.get_by_text("Out of range").count() > 0)


def test_play_then_a_joint_slider_turns_the_button_back_to_play(tab):
    s = tab.session
    tab.page.get_by_role("button", name="Play").click()
    assert tab.wait_for(lambda: s.state.playing)
    tab.tab("Arm")
    type_into(tab, s.arm_panel.joints[1], "10")
    assert tab.wait_for(lambda: not s.state.playing)
    tab.tab("Trajectory")
    assert tab.page.get_by_role("button", name="Play").is_visible()


def test_space_plays_and_pauses(tab):
    s = tab.session
    tab.page.evaluate("() => document.activeElement && document.activeElement.blur()")
    tab.page.keyboard.press("Space")
    assert tab.wait_for(lambda: s.state.playing)
    tab.page.keyboard.press("Space")
    assert tab.wait_for(lambda: not s.state.playing)


def test_negative_ticks_keep_their_minus_sign_and_fit(tab):
    s = tab.session
    jerk = uuid(s.plots.plots["jerk"])
    assert tab.wait_for(
        lambda: tab.page.evaluate("(u) => !!window.__viserTestpoints.uplots[u]", jerk)
    )
    values, fits = tab.page.evaluate(
        """(u) => { const c = window.__viserTestpoints.uplots[u].chart; const a = c.axes[1];
            const ctx = document.createElement("canvas").getContext("2d");
            ctx.font = a.font[0] ? a.font[0] : a.font;
            const widest = Math.max(...a._values.map(v => ctx.measureText(v).width));
            return [a._values, widest + (a.ticks.size || 10) + a.gap <= a._size]; }""",
        jerk,
    )
    assert any(v.startswith(("-", "\u2212")) for v in values), values
    assert fits  # the widest label fits its axis: nothing clipped


def test_a_refused_plan_is_marked_on_screen_until_one_succeeds(tab):
    s = tab.session
    s.trajectory.method.value = "trapezoid"  # it keeps its limits: a short duration is refused
    s.trajectory.fastest.value = False
    settle(tab)
    type_into(tab, s.trajectory.duration, "0.01")
    assert tab.wait_for(lambda: "Not planned" in s.status.content)
    assert tab.page.get_by_text("Not planned").first.is_visible()
    assert tab.page.get_by_text("Not the current settings").first.is_visible()
    time.sleep(9)  # longer than a notification stays: the mark stays
    assert tab.page.get_by_text("Not planned").first.is_visible()
    type_into(tab, s.trajectory.duration, "3")
    assert tab.wait_for(lambda: "Not planned" not in s.status.content)
    assert tab.wait_for(lambda: tab.page.get_by_text("Not planned").count() == 0)


def test_a_refused_upload_shows_no_success(tab, tmp_path):
    s = tab.session
    tab.tab("Waypoints")
    bad = tmp_path / "bad.yml"
    bad.write_text("points: [[0.1, 0.2]]\n")
    tab.page.set_input_files(f'[id="file_upload_{uuid(s.waypoints.upload)}"]', str(bad))
    assert tab.wait_for(lambda: tab.page.get_by_text("Upload refused").count() > 0)
    time.sleep(0.5)
    assert not tab.page.get_by_text("File uploaded successfully").is_visible()
    assert json.dumps(tab.console) == "[]"
