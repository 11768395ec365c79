"""webviz.check and python -m webviz check: a seeded fault set is always found, webviz's own
files always pass, and the command line speaks in exit codes and one line per finding."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import webviz

QA = np.radians([44.99, -0.9, 38.32, -41.09, 0.44])
QB = np.radians([-78.69, -24.54, 22.83, -10.93, 0.34])
ARM = webviz.load_arm()
NAMES = ARM.joint_names


def columns(t, q, vel=None, acc=None):
    out = {"t": np.asarray(t, float)}
    for j, name in enumerate(NAMES):
        out[name] = np.asarray(q[:, j], float)
        if vel is not None:
            out[f"{name}_vel"] = np.asarray(vel[:, j], float)
        if acc is not None:
            out[f"{name}_acc"] = np.asarray(acc[:, j], float)
    return out


def base_motion(rng, samples):
    """A clean joint-space motion well inside every limit, with its derivative columns."""
    W = np.array([QA, QB, 0.5 * (QA + QB)]) * rng.uniform(0.3, 0.7)
    traj = webviz.plan("septic", W, samples=samples, duration=float(rng.uniform(3, 6)))
    return traj


FAULTS = (
    "speed spike",
    "range excursion",
    "acceleration step",
    "ground dip",
    "backward time stamp",
    "repeated time stamp",
)


def inject(fault, traj, rng):
    """Columns of ``traj`` with one seeded fault, and what check() must report for it."""
    t, q = np.array(traj.t), np.array(traj.q)
    vel, acc = np.array(traj.vel), np.array(traj.acc)
    n = len(t)
    i = int(rng.integers(n // 5, 4 * n // 5))
    j = int(rng.integers(0, 5))
    with_vel = rng.random() < 0.5  # the file may or may not carry derivative columns
    if fault == "speed spike":  # one sample jumps: the file's own velocity may not show it
        dt = t[1] - t[0]
        q[i, j] += float(rng.uniform(3.0, 10.0)) * ARM.vel_limits[j] * dt
        return columns(t, q, vel if with_vel else None), ("vel", NAMES[j]), {}
    if fault == "range excursion":
        hi = ARM.limits[j, 1]
        q[i : i + 3, j] = hi + float(rng.uniform(1e-4, 0.2))
        return columns(t, q), ("position", NAMES[j]), {}
    if fault == "acceleration step":  # a pulse: +a, then -a, each over w samples
        dt = t[1] - t[0]
        a, w = float(rng.uniform(5.0, 10.0)), int(rng.integers(3, 8))
        step = w * dt
        tau1 = np.clip(t - t[i], 0.0, step)
        tau2 = np.clip(t - t[i] - step, 0.0, step)
        q[:, j] += 0.5 * a * tau1**2 + a * step * tau2 - 0.5 * a * tau2**2
        vel[:, j] += a * (tau1 - tau2)
        acc[:, j] += np.where((t >= t[i]) & (t < t[i] + step), a, 0.0) - np.where(
            (t >= t[i] + step) & (t < t[i] + 2 * step), a, 0.0
        )
        cols = columns(t, q, vel, acc) if with_vel else columns(t, q)
        # a jump of a in acceleration between samples is a jerk of about a / dt there
        return cols, ("jerk", NAMES[j]), {"jerk": a / (20 * dt)}
    if fault == "ground dip":  # the arm bows down to a pose with the tool 10 cm under z = 0
        down = np.array([0.3, 2.5, 0.3, 0.2, 0.0])
        w = np.exp(-(((t - t[i]) / (0.05 * t[-1])) ** 2))[:, None]
        q = (1 - w) * q + w * down  # inside the joint box: a blend of two poses within it
        return columns(t, q), ("ground", None), {"vel": 1e3}
    if fault == "backward time stamp":
        t[i] = t[i - 1] - float(rng.uniform(1e-6, 1e-3))
        return columns(t, q), ("time", "t"), {}
    t[i] = t[i - 1]
    return columns(t, q), ("time", "t"), {}


@pytest.mark.parametrize("fault", FAULTS)
def test_a_seeded_fault_set_is_found_every_time(fault):
    rng = np.random.default_rng(FAULTS.index(fault))
    for _ in range(50):
        traj = base_motion(rng, int(rng.integers(200, 2000)))
        assert webviz.check(traj).ok  # clean before the fault
        cols, (quantity, axis), limits = inject(fault, traj, rng)
        report = webviz.check(cols, limits=webviz.Limits(**limits))
        hits = [
            v
            for v in report.violations
            if v.quantity == quantity and (axis is None or v.axis == axis)
        ]
        assert hits, (fault, [v.describe() for v in report.violations])


def test_webviz_files_pass_with_no_false_alarm(tmp_path):
    """1,000 trajectories webviz planned (on_violation='raise', so the verdict holds) and wrote:
    the audit agrees, from the files alone, with and without derivative columns, including
    task-space files (joint angles only) that run the joints at 100 % of their speed."""
    rng = np.random.default_rng(1000)
    written = 0
    T3 = np.array([[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25], [0.05, -0.2, 0.35]])
    while written < 1000:
        method = webviz.METHODS[written % len(webviz.METHODS)]
        space = ("joint", "task")[(written // len(webviz.METHODS)) % 2]
        if space == "joint":
            W = np.array([QA, QB, 0.5 * (QA + QB)])[: int(rng.integers(2, 4))]
            W = W * rng.uniform(0.2, 1.0) + rng.normal(0, 0.05, W.shape)
        else:
            W = T3[: int(rng.integers(2, 5))] + rng.normal(0, 0.01, (1, 3))
        lim = webviz.Limits(acc=float(rng.uniform(2, 20)), jerk=float(rng.uniform(20, 400)))
        try:
            traj = webviz.plan(
                method,
                W,
                space=space,
                samples=int(rng.integers(2, 3000)),
                joint_limits=lim if rng.random() < 0.3 else None,
            )
        except webviz.WebvizError:
            continue
        path = tmp_path / f"t{written % 10}.csv"
        webviz.write_csv(traj, path)
        report = webviz.check(path)
        assert report.ok, (method, space, [v.describe() for v in report.violations])
        written += 1


def test_what_a_report_checks_and_says():
    traj = webviz.plan("quintic", [QA, QB], samples=300)
    report = webviz.check(traj)
    assert report.ok and report.samples == 300 and report.joint_names == NAMES
    assert report.checked == ("time stamps", "range", "speed", "ground")
    assert report.summary().startswith("checked 300 samples over ")
    assert report.summary().endswith("(time stamps, range, speed, ground): no violation")
    with_limits = webviz.check(traj, limits=webviz.Limits(acc=1.0, jerk=5.0))
    assert with_limits.checked[-3:] == ("acceleration", "jerk", "ground")
    assert any(v.quantity == "acc" for v in with_limits.violations)


@pytest.mark.parametrize(
    "source, message",
    [
        ({"t": [0.0, 1.0]}, "no column for joint 'base_yaw': give one column per joint"),
        ({"base_yaw": [0.0]}, "no 't' column"),
        ({"t": [0.0], **{n: [0.0] for n in NAMES}}, "need at least 2 samples"),
        (
            {"t": [0.0, 1.0], **{n: [0.0, 0.1] for n in NAMES[:-1]}, NAMES[-1]: [0.0, np.nan]},
            r"wrist_roll\[1\] = nan must be finite",
        ),
        (3, "check\\(\\) takes a CSV path, a Trajectory or a mapping"),
    ],
)
def test_bad_sources_are_named(source, message):
    with pytest.raises(webviz.InvalidInputError, match=message):
        webviz.check(source)


# ----------------------------------------------------------------------------- the CLI


def run(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "webviz", *args], capture_output=True, text=True, cwd=cwd
    )


def test_cli_exit_codes_and_lines(tmp_path):
    traj = webviz.plan("quintic", [QA, QB], samples=200)
    webviz.write_csv(traj, tmp_path / "good.csv")
    ok = run("check", "good.csv", cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr
    assert ok.stdout.strip().splitlines() == [webviz.check(tmp_path / "good.csv").summary()]

    cols, _, _ = inject("range excursion", traj, np.random.default_rng(3))
    header = list(cols)
    rows = np.stack([cols[h] for h in header], axis=1)
    text = ",".join(header) + "\n" + "\n".join(",".join(map(repr, r)) for r in rows.tolist())
    (tmp_path / "moveit.csv").write_text(text + "\n")
    bad = run("check", "moveit.csv", "--vmax", "1e6", cwd=tmp_path)  # the range alone
    assert bad.returncode == 1
    lines = bad.stdout.strip().splitlines()
    assert "position" in lines[0] and "above its upper limit" in lines[0]
    assert lines[-1].endswith("1 violation") and len(lines) == 2

    for args, message in (
        (["missing.csv"], "missing.csv does not exist"),
        (["good.json"], "no 't' column"),
        (["good.csv", "--vmax", "-1"], r"joint vmax\[0\] = -1.0 must be > 0"),
        (["good.csv", "--urdf", "nope.urdf"], "nope.urdf' does not exist"),
    ):
        out = run("check", *args, cwd=tmp_path)
        assert out.returncode == 2, (args, out.stdout)
        assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1
        import re

        assert re.search(message, out.stderr), out.stderr


def test_cli_plan_refuses_a_broken_plan_unless_allowed(tmp_path):
    (tmp_path / "w.yml").write_text(
        "joints: [[0, 0, -2.8, 0, 0], [0, 0, 2.35, 0, 0], [0, 0, 2.28, 0, 0]]\n"
    )
    refused = run(
        "plan", "--method", "spline", "--waypoints", "w.yml", "--out", "t.csv", cwd=tmp_path
    )
    assert refused.returncode == 2 and not (tmp_path / "t.csv").exists()
    assert "elbow position 2.854 rad is above its upper limit" in refused.stderr
    assert len(refused.stderr.strip().splitlines()) == 1
    allowed = run(
        "plan",
        "--method",
        "spline",
        "--waypoints",
        "w.yml",
        "--out",
        "t.csv",
        "--allow-violations",
        cwd=tmp_path,
    )
    assert allowed.returncode == 0 and (tmp_path / "t.csv").exists()
    assert allowed.stderr.strip().splitlines() == [
        "webviz: violation: " + v.describe()
        for v in webviz.plan(
            "spline",
            [[0, 0, -2.8, 0, 0], [0, 0, 2.35, 0, 0], [0, 0, 2.28, 0, 0]],
            on_violation="report",
        ).verdict.violations
    ]
    audit = run("check", "t.csv", cwd=tmp_path)  # the audit finds it too, from the file
    assert audit.returncode == 1 and "elbow position" in audit.stdout


def test_cli_robot_limits_and_law_options(tmp_path):
    (tmp_path / "w.yml").write_text(
        "joints: [[0.1, 0.2, 0.3, 0.1, 0], [0.9, 0.5, 0.9, 0.4, 0.2]]\n"
    )
    out = run(
        "plan",
        "--method",
        "trapezoid",
        "--waypoints",
        "w.yml",
        "--out",
        "a.csv",
        "--joint-jmax",
        "50",
        cwd=tmp_path,
    )
    assert out.returncode == 2 and "jerk is impulsive at t = 0 s" in out.stderr
    out = run(
        "plan",
        "--method",
        "optimal",
        "--waypoints",
        "w.yml",
        "--out",
        "b.csv",
        "--grid",
        "200",
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    out = run(
        "plan",
        "--method",
        "quintic",
        "--waypoints",
        "w.yml",
        "--out",
        "c.csv",
        "--grid",
        "200",
        cwd=tmp_path,
    )
    assert out.returncode == 2 and "grid is not an option of quintic" in out.stderr
    assert not (Path(tmp_path) / "c.csv").exists()
