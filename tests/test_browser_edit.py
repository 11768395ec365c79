"""Precise waypoint editing in a real browser (Debian's chromium, offline): typed entry, undo and
redo by the buttons and by Ctrl+Z / Ctrl+Shift+Z, joint-angle uploads that keep their joints,
the message for a CSV header webviz does not read."""

from pathlib import Path

import numpy as np
import pytest

import webviz
from webviz.files import parse_waypoints
from webviz.ui.panels.waypoints import TITLE

pytestmark = pytest.mark.browser

SWEEP = Path(__file__).resolve().parents[1] / "static" / "joints_sweep.yml"


def by_id(tab, handle, prefix=""):
    return tab.page.locator(f'[id="{prefix}{handle._impl.uuid}"]')


def text_box(tab, handle):
    """The <input> of a viser text widget (its label points at the handle's uuid)."""
    label = tab.page.locator(f'label[for="{handle._impl.uuid}"]')
    return label.locator("xpath=ancestor::div[.//input][1]//input")


def type_entry(tab, values: dict):
    """Type into the selected waypoint's fields (label -> text) and press Set waypoint."""
    panel = tab.session.waypoints
    for f in panel.fields:
        if f.label in values:
            box = text_box(tab, f)
            box.fill(values[f.label])
    # the typed text has reached the server before the button is pressed
    assert tab.wait_for(lambda: all(f.value == values.get(f.label, f.value) for f in panel.fields))
    by_id(tab, panel.set).click()


def keys_to_the_page(tab):
    """Take the focus off any input, so the command palette's hotkeys see the keys."""
    tab.page.evaluate("() => document.activeElement && document.activeElement.blur()")
    tab.page.locator("body").focus()


def planned(s, k, p) -> bool:
    """Whether the current plan's waypoint k is at tool position p."""
    o = s.state.outcome
    return o is not None and np.allclose(webviz.fk(s.arm, o.traj.waypoints[k])[:3, 3], p, atol=1e-9)


def plan_length(s) -> int:
    o = s.state.outcome
    return -1 if o is None else len(o.traj.waypoints)


def notification(tab, text):
    """The page's notification that says ``text`` (waits for it; raises when none comes)."""
    note = tab.page.locator(".mantine-Notification-root", has_text=text).first
    note.wait_for(state="visible", timeout=15_000)
    return note


def test_typed_entry_moves_the_waypoint_and_the_plan(tab):
    s = tab.session
    tab.tab(TITLE)
    assert text_box(tab, s.waypoints.fields[0]).input_value() == "150"
    type_entry(tab, {"x (mm)": "2e2", "z (mm)": "3.2e2"})
    assert tab.wait_for(lambda: s.state.waypoints[0][0] == pytest.approx(0.2))
    np.testing.assert_allclose(s.state.waypoints[0], [0.2, 0.15, 0.32], atol=1e-12)
    assert tab.wait_for(lambda: planned(s, 0, [0.2, 0.15, 0.32]))  # the plan starts there
    assert tab.wait_for(lambda: text_box(tab, s.waypoints.fields[0]).input_value() == "200")
    assert tab.page.get_by_text("0.200", exact=True).first.is_visible()  # in the list
    # a value that is not a number: refused where the user sees it, the box shows the value
    type_entry(tab, {"y (mm)": "abc"})
    notification(tab, "waypoint 1: y = 'abc' is not a number")
    assert tab.wait_for(lambda: text_box(tab, s.waypoints.fields[1]).input_value() == "150")
    np.testing.assert_allclose(s.state.waypoints[0], [0.2, 0.15, 0.32], atol=1e-12)


def test_undo_and_redo_by_the_buttons_and_by_the_keys(tab):
    s = tab.session
    tab.tab(TITLE)
    first = [w.copy() for w in s.state.waypoints]
    undo, redo = by_id(tab, s.waypoints.undo), by_id(tab, s.waypoints.redo)
    assert undo.is_disabled() and redo.is_disabled()
    tab.page.get_by_role("button", name="Delete", exact=True).click()
    assert tab.wait_for(lambda: len(s.state.waypoints) == 2)
    assert tab.wait_for(lambda: undo.is_enabled())
    undo.click()
    assert tab.wait_for(lambda: len(s.state.waypoints) == 3)
    assert all(np.array_equal(a, b) for a, b in zip(first, s.state.waypoints))
    assert tab.wait_for(lambda: redo.is_enabled() and undo.is_disabled())
    redo.click()
    assert tab.wait_for(lambda: len(s.state.waypoints) == 2)
    assert tab.wait_for(lambda: plan_length(s) == 2)  # replanned
    # the same by the keyboard: Ctrl+Z, Ctrl+Shift+Z
    keys_to_the_page(tab)
    tab.page.keyboard.press("Control+z")
    assert tab.wait_for(lambda: len(s.state.waypoints) == 3)
    assert tab.wait_for(lambda: plan_length(s) == 3)
    tab.page.keyboard.press("Control+Shift+z")
    assert tab.wait_for(lambda: len(s.state.waypoints) == 2 and plan_length(s) == 2)
    tab.page.keyboard.press("Control+z")
    assert tab.wait_for(lambda: len(s.state.waypoints) == 3 and plan_length(s) == 3)
    assert all(np.array_equal(a, b) for a, b in zip(first, s.state.waypoints))
    tab.page.keyboard.press("Control+z")  # nothing left to undo: nothing happens
    assert s.wait_idle() and len(s.state.waypoints) == 3
    assert tab.console == []


def test_uploading_joint_angles_keeps_the_files_joints(tab):
    s = tab.session
    tab.tab(TITLE)
    W, kind = parse_waypoints(SWEEP.read_bytes(), SWEEP.name, s.arm)
    assert kind == "joint"
    tab.page.set_input_files(f'[id="file_upload_{s.waypoints.upload._impl.uuid}"]', str(SWEEP))
    assert tab.wait_for(lambda: s.state.kind == "joint")
    assert np.array_equal(np.array(s.state.waypoints), W)
    assert tab.wait_for(
        lambda: s.wait_idle(1) and np.array_equal(s.state.outcome.traj.waypoints, W)
    )
    assert np.array_equal(s.state.outcome.traj.q[0], W[0])  # not re-solved by IK
    np.testing.assert_allclose(
        np.degrees(s.state.outcome.traj.q[0]), [44.99, -0.9, 38.32, -41.09, 0.44], atol=5e-3
    )
    notification(tab, "3 joint waypoints from joints_sweep.yml")
    assert tab.page.get_by_text("base_yaw (deg)").first.is_visible()  # the list's column
    assert tab.wait_for(lambda: text_box(tab, s.waypoints.fields[0]).input_value() == "44.99")
    # the scene draws the joint waypoints at their tool positions
    P = webviz.fk(s.arm, W)[:, :3, 3]
    for h, p in zip(s.scene.handles, P):
        np.testing.assert_allclose(h.position, p, atol=1e-6)


def test_a_csv_header_webviz_does_not_read_lists_the_accepted_ones(tab, tmp_path):
    s = tab.session
    tab.tab(TITLE)
    bad = tmp_path / "ab.csv"
    bad.write_text("a,b\n1,2\n3,4\n")
    before = [w.copy() for w in s.state.waypoints]
    tab.page.set_input_files(f'[id="file_upload_{s.waypoints.upload._impl.uuid}"]', str(bad))
    text = notification(tab, "is not one webviz reads").inner_text()
    assert "x,y,z" in text and ",".join(s.arm.joint_names) in text
    assert all(np.array_equal(a, b) for a, b in zip(before, s.state.waypoints))
