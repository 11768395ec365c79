"""The Compare view in a real browser (Playwright + Debian chromium): the overlay charts hold
one series per ticked method with its name in the legend, the shorter motion's line stops at
its end, the y ticks keep their minus sign, and each compared path is named in the scene."""

import pytest

pytestmark = pytest.mark.browser

CHART = """(u) => {
  const tp = window.__viserTestpoints && window.__viserTestpoints.uplots;
  const c = tp && tp[u] && tp[u].chart;
  if (!c) return null;
  const y = c.axes[1];
  const ctx = document.createElement("canvas").getContext("2d");
  ctx.font = y.font[0];
  const widest = Math.max(0, ...(y._values || []).map(v => ctx.measureText(v).width));
  return {
    data: c.data.map(a => Array.from(a, v => (Number.isNaN(v) ? null : v))),
    labels: c.series.map(s => s.label),
    legend: Array.from(c.root.querySelectorAll(".u-legend .u-series")).map(e => e.innerText),
    markers: Array.from(c.root.querySelectorAll(".u-legend .u-marker"))
      .map(e => getComputedStyle(e).borderColor),
    ticks: y._values || [],
    room: y._size - (y.ticks.show ? y.ticks.size : 0) - y.gap,
    widest: widest,
    yrange: [c.scales.y.min, c.scales.y.max],
    xlabel: c.axes[0].label, ylabel: y.label,
    title: c.root.querySelector(".u-title") ? c.root.querySelector(".u-title").innerText : "",
  };
}"""


def rgb(hex_colour):
    r, g, b = (int(hex_colour[k : k + 2], 16) for k in (1, 3, 5))
    return f"rgb({r}, {g}, {b})"


def test_ticking_two_methods_overlays_their_profiles_with_a_legend(tab):
    from webviz.ui import model

    s = tab.session
    tab.tab("Compare")
    methods = ["quintic", "trapezoid"]
    for m in methods:
        tab.page.get_by_label(f"compare {m}", exact=True).check()
    assert tab.wait_for(lambda: [r.method for r in s.state.compared] == methods)
    assert s.wait_idle(20)
    durations = [r.outcome.traj.duration for r in s.state.compared]
    assert durations[0] != durations[1]
    charts = {q: s.compare.charts[q]._impl.uuid for q in ("vel", "acc")}
    got = {}
    for q, uuid in charts.items():
        assert tab.wait_for(
            lambda uuid=uuid: (
                (c := tab.page.evaluate(CHART, uuid)) is not None
                and c["labels"] == ["t (s)", *methods]
            )
        ), tab.page.evaluate(CHART, uuid)
        got[q] = tab.page.evaluate(CHART, uuid)
    for c in got.values():
        assert len(c["data"]) == 3 and len(c["data"][0]) <= 600
        assert c["legend"][-2:] == methods and not any("--" in x for x in c["legend"])
        assert c["markers"][-2:] == [rgb(model.COMPARE_COLORS[i]) for i in range(2)]
        assert c["xlabel"] == "t (s)" and c["ylabel"] in ("m/s", "m/s²")
        # the shorter motion's line stops at its end: NaN (a gap) after it, values before
        t = c["data"][0]
        short = min(range(2), key=lambda i: durations[i])
        after = [v for x, v in zip(t, c["data"][1 + short]) if x > durations[short] + 1e-12]
        before = [v for x, v in zip(t, c["data"][1 + short]) if x <= durations[short]]
        assert after and all(v is None for v in after)
        assert all(v is not None for v in before)
        assert all(v is not None for v in c["data"][2 - short])  # the longer one: throughout
        lo, hi = c["yrange"]
        assert lo == lo and hi == hi and lo < hi  # a finite y range (NaN ignored)
    # d|v|/dt goes negative when the tool slows down: its ticks keep the minus sign, unclipped
    acc = got["acc"]
    assert acc["yrange"][0] < 0
    assert any(v.startswith(("-", "−")) for v in acc["ticks"]), acc["ticks"]
    assert acc["widest"] <= acc["room"], acc
    assert "d|v|/dt" in acc["title"]
    # each compared path is named in the scene
    assert tab.wait_for(
        lambda: tab.page.evaluate(
            "(ns) => ns.every(n => window.__viserMutable.nodeRefFromName[n] !== undefined)",
            [f"/compare_labels/{m}" for m in methods],
        )
    )
    assert tab.page.get_by_text("In the scene:").is_visible()
    assert tab.console == [] and tab.external == []


def test_choosing_a_joint_redraws_the_charts_with_a_negative_velocity_axis(tab):
    s = tab.session
    tab.tab("Compare")
    for m in ("quintic", "optimal"):
        tab.page.get_by_label(f"compare {m}", exact=True).check()
    assert tab.wait_for(lambda: [r.method for r in s.state.compared] == ["quintic", "optimal"])
    assert s.wait_idle(20)
    requested = s.planner.requested
    uuid = s.compare.charts["vel"]._impl.uuid
    assert tab.wait_for(
        lambda: (tab.page.evaluate(CHART, uuid) or {}).get("labels", [])[-1:] == ["optimal"]
    )
    # pick "base_yaw" from the dropdown, the way a user does
    tab.page.get_by_label("Profile of").click()
    tab.page.get_by_role("option", name="base_yaw", exact=True).click()
    assert tab.wait_for(lambda: s.compare.profile.value == "base_yaw")
    assert tab.wait_for(lambda: (tab.page.evaluate(CHART, uuid) or {}).get("ylabel") == "deg/s")
    c = tab.page.evaluate(CHART, uuid)
    assert "base_yaw" in c["title"] and c["labels"] == ["t (s)", "quintic", "optimal"]
    assert s.planner.requested == requested  # redrawn from the stored rows: no plan
    values = [v for v in c["data"][1] + c["data"][2] if v is not None]
    if min(values) < 0:
        assert any(v.startswith(("-", "−")) for v in c["ticks"]), c["ticks"]
        assert c["widest"] <= c["room"], c
    assert tab.console == []
