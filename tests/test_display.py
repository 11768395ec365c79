"""webviz.display: the display units (deg / mm / m) and the limits table the app and the replay
share, each in its own styling."""

import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import webviz
from webviz import display, replay
from webviz.ui import model

DATA = Path(__file__).parent / "data"
SCARA = DATA / "scara4_prismatic.urdf"  # j1, j2 revolute, quill prismatic, roll revolute


@pytest.fixture(scope="module")
def seed():
    return webviz.load_arm()


@pytest.fixture(scope="module")
def scara():
    return webviz.load_arm(SCARA)


def outcome(arm, space="joint", method="scurve", **settings):
    q0 = model.start_pose(arm)
    if space == "task":
        settings = {"vel": 0.5, "acc": 2.0, "jerk": 20.0, **settings}
    s = model.Settings(method=method, space=space, **settings)
    return model.compute(arm, model.default_waypoints(arm, q0), s, q_start=q0)


def body_rows(table_html: str) -> list[list[str]]:
    """The first table's data rows: per row, its cells' HTML (the name cell first)."""
    first = table_html.split("</table>")[0]
    rows = re.findall(r"<tr>(.*?)</tr>", first)[1:]
    return [re.findall(r"<td[^>]*>.*?</td>", r) for r in rows]


# ----------------------------------------------------------------------------- units


def test_units_per_space_and_kind_of_joint(seed, scara):
    assert display.joint_units(scara) == ("deg", "deg", "mm", "deg")
    assert display.joint_units(seed) == ("deg",) * seed.dof
    assert display.units("joint", "pos", seed) == "deg"
    assert display.units("joint", "vel", seed) == "deg/s"
    assert display.units("joint", "jerk", scara) == "deg/s³ | mm/s³"
    assert display.units("joint", "acc") == "deg/s²"  # no arm: revolute
    for arm in (seed, scara, None):
        assert [display.units("task", q, arm) for q in ("pos", "vel", "acc", "jerk")] == [
            "m",
            "m/s",
            "m/s²",
            "m/s³",
        ]


def test_scales_are_exact(scara):
    np.testing.assert_array_equal(
        display.joint_scales(scara), [180 / math.pi, 180 / math.pi, 1000.0, 180 / math.pi]
    )
    assert display.DEG == math.degrees(1.0)
    joint, task = outcome(scara).traj, outcome(scara, "task").traj
    np.testing.assert_array_equal(display.axis_scales(joint), display.joint_scales(scara))
    np.testing.assert_array_equal(display.axis_scales(task), np.ones(3))
    assert display.axis_scales(task).shape == (task.dim,)


def test_the_app_and_the_replay_use_the_same_units():
    for name in ("units", "axis_scales", "joint_scales", "SUFFIX", "DEG"):
        assert getattr(model, name) is getattr(display, name)
    assert replay.units is display.units and replay.axis_scales is display.axis_scales


# ----------------------------------------------------------------------------- the table


def test_an_axis_over_its_limit_is_red_and_only_then(seed):
    o = outcome(seed, method="quintic", fastest=False, duration=0.2)  # far too fast
    m, traj = o.metrics, o.traj
    assert any((m.percent[q] > 101).any() for q in display.RATES)
    rows = body_rows(model.limits_table(o))
    assert [re.sub("<.*?>", "", r[0]) for r in rows] == list(traj.axis_names)
    for i, row in enumerate(rows):
        for q, cell in zip(display.RATES, row[1:]):
            over = bool(m.impulsive[q][i]) or m.percent[q][i] > 100 + 1e-7
            assert (model.RED in cell) == over, (traj.axis_names[i], q, cell)
            if not m.impulsive[q][i]:
                peak = m.peak[q][i] * display.axis_scales(traj)[i]
                assert f"{m.percent[q][i]:.0f} % ({peak:.3g})" in cell or abs(peak) < 1e-9
    # within the limits: no red at all
    assert model.RED not in model.limits_table(outcome(seed))


def test_a_non_finite_percent_is_a_dash_with_the_peak(seed):
    o = outcome(seed)
    m = o.metrics
    percent = {**m.percent, "acc": m.percent["acc"].copy()}
    percent["acc"][1] = math.nan  # no limit on that axis (a file without limits)
    percent["jerk"] = np.full_like(m.percent["jerk"], math.inf)
    m2 = replace(m, percent=percent)
    for html in (
        display.limits_table(o.traj, m2),
        display.limits_table(o.traj, m2, table=replay.TABLE),
    ):
        rows = body_rows(html)
        peak = m.peak["acc"][1] * display.DEG
        assert rows[1][2] == f"<td>– ({peak:.3g})</td>"
        assert all(r[3].startswith("<td>– (") for r in rows)
        assert "nan" not in html and "inf" not in html


def test_names_are_escaped(tmp_path):
    urdf = tmp_path / "scara.urdf"
    urdf.write_text(SCARA.read_text().replace('name="j1"', 'name="j&lt;1&amp;"'))
    arm = webviz.load_arm(urdf)
    assert arm.joint_names[0] == "j<1&"
    for o in (outcome(arm), outcome(arm, "task")):
        html = model.limits_table(o)
        assert "<td>j&lt;1&amp;</td>" in html and "j<1" not in html
    page_table = display.limits_table(o.traj, o.metrics, table=replay.TABLE)
    assert "<td>j&lt;1&amp;</td>" in page_table


def test_the_joint_table_appears_in_task_space_only(scara):
    joint, task = outcome(scara), outcome(scara, "task")
    assert joint.metrics.joint_percent  # the joints have limits in joint space too
    html = model.limits_table(joint)
    assert html.count("<table") == 1 and "<th>joint</th>" not in html
    html = model.limits_table(task)
    assert html.count("<table") == 2 and "The robot's joints" in html
    assert html.index("<th>axis</th>") < html.index(model.NOTE) < html.index("<th>joint</th>")
    joints = body_rows(html.split(model.NOTE)[1])
    assert [re.sub("<.*?>", "", r[0]) for r in joints] == list(scara.joint_names)
    assert "<th>vel (deg/s | mm/s)</th>" in html  # the joints' units, the arm's kinds
    assert "<th>vel (m/s)</th>" in html  # the axes': the tool's


def test_each_caller_keeps_its_styling(scara):
    o = outcome(scara, "task", "quintic", fastest=False, duration=0.2)
    app = model.limits_table(o)
    page = display.limits_table(o.traj, o.metrics, table=replay.TABLE, note=replay.NOTE)
    assert app.startswith(model.TABLE) and app.count(model.TABLE) == 2 and model.RED in app
    assert page.startswith('<table class="wv-table">') and page.count(replay.TABLE) == 2
    assert display.RED in page and "<p class='wv-note'>" in page
    # the same content: only the tags differ
    plain = display.limits_table(o.traj, o.metrics)
    swap = {model.TABLE: "<table>", model.RED: display.RED, model.NOTE: "<p>"}
    for a, b in swap.items():
        app = app.replace(a, b)
    assert app == plain
