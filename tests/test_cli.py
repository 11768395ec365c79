"""python -m webviz plan: one line out, or one line of error and no files."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SEED = ROOT / "static" / "seed_waypoints.yml"  # the seed project's file, as it was
GOOD = "points: [[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25]]\n"


def webviz_run(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "webviz", *args], capture_output=True, text=True, cwd=cwd
    )


webviz = webviz_run


def test_plan_writes_csv_and_sidecar_and_prints_one_line(tmp_path):
    (tmp_path / "w.yml").write_text(GOOD)
    out = webviz(
        "plan",
        "--method",
        "quintic",
        "--waypoints",
        "w.yml",
        "--space",
        "task",
        "--samples",
        "50",
        "--out",
        "traj.csv",
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("\n") == 1
    assert "duration" in out.stdout and "x " in out.stdout and "%" in out.stdout
    assert (tmp_path / "traj.csv").exists() and (tmp_path / "traj.json").exists()
    assert len((tmp_path / "traj.csv").read_text().splitlines()) == 51


def test_limits_and_duration_flags(tmp_path):
    (tmp_path / "w.yml").write_text(GOOD)
    out = webviz(
        "plan",
        "--method",
        "trapezoid",
        "--waypoints",
        "w.yml",
        "--vmax",
        "1,2,3,4,5",
        "--amax",
        "4",
        "--duration",
        "5",
        "--out",
        "a.csv",
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    assert "duration 5 s" in out.stdout


def test_boundary_flags_reach_the_law_and_the_sidecar_reproduces_them(tmp_path):
    import json

    from webviz import plan

    (tmp_path / "w.yml").write_text("joints: [[0, 0, 0, 0, 0], [0.5, 0.2, 0.3, 0.1, 0]]\n")
    out = webviz_run(
        "plan", "--method", "scurve", "--waypoints", "w.yml", "--v0", "0.2", "--a1",
        "0,0,-1,0,0", "--samples", "20", "--out", "s.csv", cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    meta = json.loads((tmp_path / "s.json").read_text())
    assert meta["plan_arguments"]["v0"] == [0.2] * 5
    assert meta["plan_arguments"]["a1"] == [0, 0, -1, 0, 0]
    traj = plan(**meta["plan_arguments"])
    assert np.allclose(traj.vel[0], 0.2) and np.allclose(traj.acc[-1], [0, 0, -1, 0, 0])
    out = webviz_run(
        "plan", "--method", "trapezoid", "--waypoints", "w.yml", "--v0", "0.2", "--out",
        "t.csv", cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 2 and "v0 is not a boundary condition of trapezoid" in out.stderr


BAD = [
    (["--waypoints", "missing.yml"], "missing.yml does not exist"),
    (["--waypoints", "broken.yml"], "not valid YAML"),
    (["--waypoints", "four.yml"], "position waypoints need 3 columns, got 4"),
    (["--space", "cartesian"], "invalid choice: 'cartesian'"),
    (["--waypoints", "nan.yml"], "is nan, not a number"),
    (["--waypoints", "one.yml"], "need at least 2 waypoints"),
    (["--waypoints", "dup.yml"], r"waypoint 2 repeats waypoint 1"),
    (["--samples", "1"], "samples = 1 must be >= 2"),
    (["--samples", "999999999"], "too many"),
    (["--duration", "0"], "duration = 0.0 must be > 0"),
    (["--duration", "-2"], "duration = -2.0 must be > 0"),
    (["--vmax", "-1"], r"vmax\[0\] = -1.0 must be > 0"),
    (["--amax", "0,1,1,1,1"], r"amax\[0\] = 0.0 must be > 0"),
    (["--jmax", "abc"], "not a number"),
    (["--method", "octic"], "unknown method 'octic'"),
    (["--waypoints", "seed.yml"], r"waypoint 4 = \(0.05, -0.25, 0.45\) m is out of reach"),
    (["--method", "trapezoid", "--duration", "0.01"], "too short for trapezoid"),
    (["--out", "traj.txt"], r"traj.txt: unknown trajectory format '.txt'; use .csv"),
]


@pytest.mark.parametrize("extra, message", BAD, ids=[m for _, m in BAD])
def test_bad_input_is_one_line_nonzero_and_writes_nothing(tmp_path, extra, message):
    import re

    files = {
        "w.yml": GOOD,
        "broken.yml": "points: [[0, 0",
        "four.yml": "points: [[0, 0, 0, 0], [1, 1, 1, 1]]",
        "nan.yml": "points: [[0, 0, .nan], [1, 1, 1]]",
        "one.yml": "points: [[0.1, 0, 0.3]]",
        "dup.yml": "points: [[0.15, 0.15, 0.35], [0.15, 0.15, 0.35]]",
        "seed.yml": SEED.read_text(),
    }
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    before = set(tmp_path.iterdir())
    args = {"--method": "quintic", "--waypoints": "w.yml", "--out": "traj.csv"}
    flags = list(extra)
    for i in range(0, len(flags), 2):
        args[flags[i]] = flags[i + 1]
    argv = [x for kv in args.items() for x in kv]
    out = webviz("plan", *argv, cwd=tmp_path)
    assert out.returncode != 0
    assert "Traceback" not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert re.search(message, out.stderr), out.stderr
    assert set(tmp_path.iterdir()) == before  # no file written, not even a temporary one


def test_plan_and_check_on_a_robot_by_name_with_joint_named_waypoints(tmp_path):
    import webviz as wv

    ur5 = wv.load_arm("ur5")
    from webviz.robot_chain import home

    q0 = np.array(home(ur5))
    names = list(ur5.joint_names)
    rows = [q0, q0 + 0.2]
    (tmp_path / "w.csv").write_text(
        ",".join(names[::-1])
        + "\n"
        + "\n".join(",".join(repr(float(v)) for v in r[::-1]) for r in rows)
        + "\n"
    )
    out = webviz(
        "plan",
        "--robot",
        "ur5",
        "--method",
        "scurve",
        "--waypoints",
        "w.csv",
        "--out",
        "traj.csv",
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    header = (tmp_path / "traj.csv").read_text().splitlines()[0].split(",")
    assert header[:7] == ["t", *names]
    traj = wv.read_csv(tmp_path / "traj.csv")
    np.testing.assert_allclose(traj.q[0], q0, atol=1e-12)  # the columns found their joints
    out = webviz("check", "traj.csv", "--robot", "ur5", cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    out = webviz(
        "plan",
        "--urdf",
        str(ur5.urdf_path),
        "--tip",
        "wrist_3_link",
        "--method",
        "quintic",
        "--waypoints",
        "w.csv",
        "--space",
        "task",
        "--out",
        "t2.csv",
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    out = webviz(
        "plan",
        "--robot",
        "ur5",
        "--method",
        "quintic",
        "--waypoints",
        "w.csv",
        "--package-dir",
        "nonsense",
        "--out",
        "t3.csv",
        cwd=tmp_path,
    )
    assert out.returncode == 2 and out.stderr.count("\n") == 1
    assert "--package-dir 'nonsense' must be NAME=PATH" in out.stderr
    assert not (tmp_path / "t3.csv").exists()


def test_robots_lists_what_is_installed(tmp_path):
    out = webviz("robots", cwd=tmp_path)
    assert out.returncode == 0
    lines = out.stdout.splitlines()
    assert lines[0].startswith("arm5 ") and any(line.startswith("ur5 ") for line in lines)
    assert any(line.startswith("panda ") and "7 DOF" in line for line in lines)


def test_a_bad_robot_is_one_line_before_any_server_starts(tmp_path):
    out = webviz("--robot", "ur99", "--port", "0", cwd=tmp_path)
    assert out.returncode == 2 and out.stderr.count("\n") == 1
    assert "unknown robot 'ur99'" in out.stderr


def test_check_finds_the_robot_a_sidecar_names_without_robot_flags(tmp_path):
    import webviz as wv
    from webviz.robot_chain import home

    ur5 = wv.load_arm("ur5")
    q0 = np.array(home(ur5))
    traj = wv.plan("quintic", [q0, q0 + 0.2], arm=ur5, samples=40)
    wv.write_csv(traj, tmp_path / "ur5.csv")
    out = webviz("check", "ur5.csv", cwd=tmp_path)  # the sidecar says ur5; no --robot needed
    assert out.returncode == 0, out.stdout + out.stderr
    assert "of 6 joints" in out.stdout
    (tmp_path / "ur5.json").unlink()  # without it: the seed's arm, whose joints are not there
    out = webviz("check", "ur5.csv", cwd=tmp_path)
    assert out.returncode == 2 and "no column for joint 'base_yaw'" in out.stderr


def test_help_lists_replay_and_the_output_formats(tmp_path):
    out = webviz("--help", cwd=tmp_path)
    assert out.returncode == 0 and "replay" in out.stdout
    out = webviz("plan", "--help", cwd=tmp_path)
    assert ".yaml" in out.stdout and ".npz" in out.stdout
