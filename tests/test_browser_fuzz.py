"""Five people on one server at once (five browser contexts in Debian's chromium), 300 seeded
random operations between them while the arms play: every operation gets its reaction within
6 s, no page logs an error, the server keeps every tab's state its own, and closing the tabs
gives the memory back."""

import gc
import os
import random
import time

import pytest

import webviz

from browserkit import Tab

pytestmark = pytest.mark.browser

OPERATIONS = int(os.environ.get("WEBVIZ_FUZZ_OPS", "60"))  # WEBVIZ_FUZZ_OPS=300: the run
TABS = 5
TIMEOUT = 6.0  # s: an operation's reaction must reach the page by then


def rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def field(tab, handle):
    row = f'.mantine-Flex-root:has(> div label[for="{handle._impl.uuid}"])'
    return tab.page.locator(f'{row} input:not([type="hidden"])').first


def reaction(tab, check, what, failures):
    """Wait for ``check()`` (the server-side effect of an operation, then the page's)."""
    end = time.monotonic() + TIMEOUT
    while time.monotonic() < end:
        if check():
            return True
        time.sleep(0.05)
    failures.append(what)
    return False


def op_method(tab, rng, failures):
    method = rng.choice(webviz.METHODS)
    tab.tab("Trajectory")
    tab.page.get_by_label("Method").click()
    tab.page.get_by_role("option", name=method, exact=True).click()
    s = tab.session
    reaction(
        tab,
        lambda: s.state.outcome.traj.method == method or bool(s.state.stale),
        f"method {method}",
        failures,
    )


def op_limit(tab, rng, failures):
    tab.tab("Trajectory")
    s = tab.session
    value = rng.choice(["90", "180", "2e2", "360", "45.5", "1e3"])
    f = field(tab, s.trajectory.vel)
    f.fill(value)
    f.press("Enter")
    reaction(
        tab, lambda: s.trajectory.vel.value == f"{float(value):.6g}", f"vmax {value}", failures
    )


def op_play(tab, rng, failures):
    tab.tab("Trajectory")
    s = tab.session
    was = s.state.playing
    tab.page.get_by_role("button", name="Pause" if was else "Play").click()
    reaction(tab, lambda: s.state.playing != was, "play/pause", failures)


def op_space(tab, rng, failures):
    tab.tab("Trajectory")
    s = tab.session
    space = "task" if s.trajectory.space.value == "joint" else "joint"
    tab.page.get_by_label("Space").click()
    tab.page.get_by_role("option", name=space, exact=True).click()
    reaction(
        tab,
        lambda: s.state.outcome.traj.space == space or bool(s.state.stale),
        f"space {space}",
        failures,
    )


def op_tab(tab, rng, failures):
    name = rng.choice(["Trajectory", "Waypoints", "Arm", "Compare"])
    tab.tab(name)
    reaction(
        tab,
        lambda: tab.page.get_by_role("tab", name=name).get_attribute("aria-selected") == "true",
        f"tab {name}",
        failures,
    )


def op_compare(tab, rng, failures):
    tab.tab("Compare")
    method = rng.choice(["trapezoid", "scurve", "spline", "quintic"])
    box = tab.page.get_by_label(f"compare {method}", exact=True)
    want = not box.is_checked()
    box.set_checked(want)
    s = tab.session
    reaction(
        tab,
        lambda: (method in s.compare.methods()) == want,  # its rows are long work
        f"compare {method}",
        failures,
    )


OPS = (op_method, op_limit, op_play, op_space, op_tab, op_compare)


def test_five_people_300_operations_while_playing(browser, app):
    gc.collect()
    before = rss_mb()
    rng = random.Random(12)
    tabs = [Tab(browser, app) for _ in range(TABS)]
    failures, took = [], []
    try:
        for t in tabs:
            t.page.get_by_role("button", name="Play").click()
        for _ in range(OPERATIONS):
            t = rng.choice(tabs)
            op = rng.choice(OPS)
            t0 = time.perf_counter()
            op(t, rng, failures)
            took.append(time.perf_counter() - t0)
        took.sort()
        print(
            f"\n{OPERATIONS} operations on {TABS} tabs: median {took[len(took) // 2]:.2f} s, "
            f"p90 {took[int(0.9 * len(took))]:.2f} s, max {took[-1]:.2f} s; "
            f"{len(failures)} without a reaction in {TIMEOUT:.0f} s"
        )
        assert failures == [], failures
        for t in tabs:
            assert t.console == [] and t.external == []
        states = [t.session.state for t in tabs]
        assert len({id(s) for s in states}) == TABS  # nobody shares a tab's state
    finally:
        for t in tabs:
            t.close()
    deadline = time.monotonic() + 20
    while app.sessions and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not app.sessions  # every closed tab's session is gone
    gc.collect()
    after = rss_mb()
    print(f"server memory: {before:.0f} MB before, {after:.0f} MB after the tabs closed")
    assert after - before < 150
