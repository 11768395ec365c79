"""End to end in a real browser: Debian's chromium driven by Playwright, fully offline.

Without a chromium these tests skip (with the reason) - except in CI (CI=true), where a
missing browser is a failure. Playwright never downloads a browser here: it is handed
Debian's binary.
"""

import os
import time

import numpy as np
import pytest

import webviz

from browserkit import PROJECT, ROOT, Tab, require_browser

pytestmark = pytest.mark.browser


def test_loads_offline_without_errors_and_lists_every_method(tab):
    assert tab.external == []  # nothing leaves 127.0.0.1
    assert tab.console == []
    print(f"\npage ready in {tab.ready:.2f} s")
    assert tab.ready < 20  # generous: software WebGL on a loaded machine
    tab.page.get_by_label("Method").click()
    for method in webviz.METHODS:
        assert tab.page.get_by_role("option", name=method, exact=True).is_visible()
    tab.page.keyboard.press("Escape")
    shot = (
        ROOT / "static" / "screenshot.png" if os.environ.get("WEBVIZ_UPDATE_SCREENSHOT") else None
    )
    if shot:
        close = tab.page.locator(".mantine-Notification-closeButton")
        for i in range(close.count()):
            close.nth(i).click()
        tab.session.seek(0.6)
        tab.tab("Plots")
        time.sleep(1.5)
        tab.page.screenshot(path=str(shot))


def test_switching_method_changes_the_plot_data_in_the_browser(tab):
    tab.tab("Plots")
    assert tab.wait_for(lambda: tab.chart_data("pos") is not None)
    before = tab.chart_data("pos")
    tab.tab("Trajectory")
    tab.page.get_by_label("Method").click()
    tab.page.get_by_role("option", name="trapezoid", exact=True).click()
    assert tab.wait_for(lambda: tab.session.state.outcome.traj.method == "trapezoid")
    tab.tab("Plots")
    assert tab.wait_for(lambda: (d := tab.chart_data("pos")) is not None and d != before)
    after = tab.chart_data("pos")
    np.testing.assert_allclose(after[0], tab.session.state.outcome.traj.t, rtol=1e-6)


def test_a_click_in_the_scene_adds_a_waypoint(tab):
    n = len(tab.session.state.waypoints)
    tab.page.mouse.click(420, 640)  # the ground in front of the camera, below the plane
    assert tab.wait_for(lambda: len(tab.session.state.waypoints) == n + 1)
    p = tab.session.state.waypoints[-1]
    assert p[2] == pytest.approx(tab.session.waypoints.plane.value)
    assert tab.session.wait_idle()


def test_a_click_on_a_waypoint_selects_it_and_its_gizmo_drags_it(tab):
    s = tab.session
    n = len(s.state.waypoints)
    s.select(str(n))  # the gizmo on the last waypoint: waypoint 2 has none
    assert s.wait_idle()
    assert tab.wait_for(lambda: tab.page.evaluate(GIZMOS) == [f"/waypoints/wp{n - 1}"])
    before, plans = s.state.waypoints[1].copy(), s.planner.planned
    x, y = tab.page.evaluate(PROJECT, ["/waypoints/wp1", 0.0, 0.0, 0.0])
    tab.page.mouse.click(x, y)  # on waypoint 2's ball: selected, not a new waypoint
    assert tab.wait_for(lambda: s.state.selected == 1 and s.waypoints.pick.value == "2")
    assert s.wait_idle() and len(s.state.waypoints) == n
    assert tab.wait_for(lambda: tab.page.evaluate(GIZMOS) == ["/waypoints/wp1"])
    # the gizmo's vertical arrow (three.js is y-up: viser's z is three's y)
    x, y = tab.page.evaluate(PROJECT, ["/waypoints/wp1", 0.0, 0.03, 0.0])
    tab.page.mouse.move(x, y)
    tab.page.mouse.down()
    for k in range(1, 12):
        tab.page.mouse.move(x, y - 4 * k)
        time.sleep(0.03)
    tab.page.mouse.up()
    assert tab.wait_for(lambda: s.state.waypoints[1][2] > before[2] + 0.01)
    assert s.wait_idle() and s.planner.planned > plans
    tool = webviz.fk(s.arm, s.state.outcome.traj.waypoints[1])[:3, 3]
    np.testing.assert_allclose(
        tool, s.state.waypoints[1], atol=1e-9
    )  # planned through the new spot
    assert tab.page.evaluate(GIZMOS) == ["/waypoints/wp1"]  # still one gizmo, on waypoint 2


# The page's scene nodes that are drag gizmos (viser's transform controls), the IK target's
# aside, from the page's own scene tree.
GIZMOS = """() => Object.entries(window.__viserSceneTree.getState())
  .filter(([n, v]) => v.message && v.message.type === "TransformControlsMessage"
          && n !== "/ik_target")
  .map(([n]) => n).sort()"""


def test_the_csv_download_is_a_valid_trajectory(tab, tmp_path):
    with tab.page.expect_download() as info:
        tab.page.get_by_role("button", name="Download", exact=True).click()
    download = info.value
    path = tmp_path / download.suggested_filename
    download.save_as(path)
    assert path.name == "trajectory.csv"
    text = path.read_text()
    assert text.encode() == webviz.files.csv_bytes(tab.session.state.outcome.traj)
    header, *rows = text.splitlines()
    assert header.startswith("t,base_yaw,") and len(rows) == tab.session.state.outcome.traj.samples
    data = np.array([[float(v) for v in r.split(",")] for r in rows])
    assert np.all(np.diff(data[:, 0]) > 0)


def test_two_browser_contexts_stay_isolated(browser, app):
    a, b = Tab(browser, app), Tab(browser, app)
    try:
        assert a.session is not b.session
        a.page.mouse.click(420, 640)
        assert a.wait_for(lambda: len(a.session.state.waypoints) == 4)
        b.page.get_by_label("Method").click()
        b.page.get_by_role("option", name="scurve", exact=True).click()
        assert b.wait_for(lambda: b.session.state.outcome.traj.method == "scurve")
        assert len(b.session.state.waypoints) == 3
        assert a.session.trajectory.method.value == "quintic" and a.session.wait_idle()
        assert a.session.state.outcome.traj.method == "quintic"
    finally:
        a.close()
        b.close()


def test_the_compare_view_overlays_paths_and_tabulates_metrics(tab):
    tab.tab("Compare")
    for method in ("scurve", "optimal"):
        tab.page.get_by_label(f"compare {method}", exact=True).check()
    assert tab.wait_for(
        lambda: [r.method for r in tab.session.state.compared] == ["scurve", "optimal"]
    )
    table = tab.page.locator("table", has_text="LDLJ")
    assert table.is_visible() and "scurve" in table.inner_text()
    assert tab.wait_for(
        lambda: tab.page.evaluate(
            "() => ['/compare/scurve', '/compare/optimal'].every("
            "n => window.__viserMutable.nodeRefFromName[n] !== undefined)"
        )
    )


@pytest.fixture(scope="module")
def ur5_app():
    require_browser()
    from webviz.ui.app import start

    a = start(host="127.0.0.1", port=0, robot="ur5")
    yield a
    a.stop()


def test_a_real_robot_loads_offline_with_its_meshes_plans_and_exports(browser, ur5_app, tmp_path):
    tab = Tab(browser, ur5_app)
    try:
        s = tab.session
        assert tab.external == [] and tab.console == []
        assert s.arm.name == "ur5" and s.state.outcome is not None
        tab.tab("Arm")
        for name in s.arm.joint_names:  # one slider per joint, named after it
            assert tab.page.get_by_text(f"{name} (deg)", exact=True).is_visible()
        assert len(s.arm_panel.joints) == 6
        # the meshes reached the browser: a node under every link of the chain
        nodes = tab.page.evaluate("() => Object.keys(window.__viserMutable.nodeRefFromName)")
        meshes = [n for n in nodes if n.startswith("/robot/") and "wrist_3_link" in n]
        assert meshes, nodes[:20]
        tab.tab("Trajectory")
        with tab.page.expect_download() as info:
            tab.page.get_by_role("button", name="Download", exact=True).click()
        path = tmp_path / info.value.suggested_filename
        info.value.save_as(path)
        header = path.read_text().splitlines()[0].split(",")
        assert header[:7] == ["t", *s.arm.joint_names]
    finally:
        tab.close()


def test_the_robot_picker_switches_the_scene_and_keeps_planning(tab):
    tab.tab("Arm")
    tab.page.get_by_role("combobox", name="Robot").click()
    tab.page.get_by_role("option", name="panda", exact=True).click()
    s = tab.session
    assert tab.wait_for(
        lambda: (
            s.arm.name == "panda"
            and s.wait_idle(1)
            and s.state.outcome is not None
            and s.state.outcome.traj.arm is s.arm
        )
    )
    assert tab.wait_for(lambda: tab.page.get_by_text("panda_joint7 (deg)", exact=True).is_visible())
    assert len(s.arm_panel.joints) == 7 and not tab.console
    tab.tab("Trajectory")
    tab.page.get_by_label("Method").click()
    tab.page.get_by_role("option", name="scurve", exact=True).click()
    assert tab.wait_for(lambda: s.state.outcome.traj.method == "scurve")
    assert s.state.outcome.traj.joint_names == s.arm.joint_names
