"""Trajectory CSV + JSON sidecar, and waypoint files."""

import json

import numpy as np
import pytest

import webviz
from webviz.files import csv_bytes, parse_waypoints, waypoints_text

QA = np.radians([44.99, -0.9, 38.32, -41.09, 0.44])
QB = np.radians([-78.69, -24.54, 22.83, -10.93, 0.34])
TASK = [[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25]]


@pytest.mark.parametrize("space, waypoints", [("joint", [QA, QB, QA * 0.3]), ("task", TASK)])
def test_csv_round_trip_is_exact(tmp_path, space, waypoints):
    traj = webviz.plan("septic", waypoints, space=space, samples=123)
    csv_path, json_path = webviz.write_csv(traj, tmp_path / "traj.csv")
    assert json_path == tmp_path / "traj.json" and json_path.exists()
    back = webviz.read_csv(csv_path)
    assert back == traj  # every sample bit for bit, and the metadata
    assert np.array_equal(back.tool, traj.tool)
    header = csv_path.read_text().splitlines()[0].split(",")
    names = list(traj.axis_names)
    assert header[: 1 + len(names)] == ["t", *names]
    assert header[1 + len(names)] == f"{names[0]}_vel"
    assert header[-1] == ("ee_z" if space == "joint" else "wrist_roll")
    assert len(csv_path.read_text().splitlines()) == 124


def test_same_input_gives_byte_identical_files(tmp_path):
    a = webviz.plan("trapezoid", [QA, QB], samples=300)
    b = webviz.plan("trapezoid", [QA, QB], samples=300)
    pa, ja = webviz.write_csv(a, tmp_path / "a.csv")
    pb, jb = webviz.write_csv(b, tmp_path / "b.csv")
    assert pa.read_bytes() == pb.read_bytes() and ja.read_bytes() == jb.read_bytes()
    assert csv_bytes(a) == pa.read_bytes()


def test_sidecar_reproduces_the_file(tmp_path):
    traj = webviz.plan("spline", TASK, space="task", samples=64)
    _, json_path = webviz.write_csv(traj, tmp_path / "t.csv")
    meta = json.loads(json_path.read_text())
    assert meta["method"] == "spline" and meta["space"] == "task"
    assert meta["samples"] == 64 and meta["duration"] == traj.duration
    assert meta["webviz"] == webviz.__version__
    assert meta["limits"]["vel"] == traj.limits.vel.tolist()
    again = webviz.plan(**meta["plan_arguments"])
    assert csv_bytes(again) == csv_bytes(traj)


def test_no_files_when_writing_fails(tmp_path):
    traj = webviz.plan("cubic", [QA, QB], samples=10)
    with pytest.raises(webviz.InvalidInputError, match="cannot write"):
        webviz.write_csv(traj, tmp_path / "missing" / "t.csv")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "name, text, kind, shape",
    [
        ("w.yml", "points: [[0.15, 0.15, 0.35],\n  [0.16, -0.05, 0.25],]", "position", (2, 3)),
        (
            "w.yaml",
            "joints:\n  - [0, 0.1, 0.2, 0.3, 0.4]\n  - [0.1, 0.1, 0.2, 0.3, 0.4]\n",
            "joint",
            (2, 5),
        ),
        (
            "w.json",
            '{"points": [[0.1, 0, 0.3], [0.2, 0, 0.3], [0.2, 0.1, 0.3]]}',
            "position",
            (3, 3),
        ),
        ("w.csv", "x,y,z\n0.1,0,0.3\n0.2,0,0.3\n", "position", (2, 3)),
        (
            "w.csv",
            "base_yaw,shoulder,elbow,wrist_pitch,wrist_roll\n0,0,0,0,0\n1,0,0,0,0\n",
            "joint",
            (2, 5),
        ),
    ],
)
def test_waypoint_formats(name, text, kind, shape):
    W, k = parse_waypoints(text, name)
    assert k == kind and W.shape == shape


@pytest.mark.parametrize(
    "name, text, message",
    [
        ("w.yml", "points: [[0.1, 0.2]", "not valid YAML"),
        ("w.yml", "stuff: [[0, 0, 0], [1, 1, 1]]", "exactly one of 'points'"),
        ("w.yml", "points: [[0, 0, 0], [1, 1]]", "all of the same length"),
        ("w.yml", "points: [[0, 0, .nan], [1, 1, 1]]", "waypoint 1 value 3 is nan"),
        ("w.yml", "points: [[0, 0, 0]]", "need at least 2 waypoints, found 1"),
        ("w.json", "{points: 1}", "not valid JSON"),
        ("w.csv", "0.1,0,0.3\n0.2,0,0.3\n", "the first row must be a header"),
        ("w.csv", "x,y,z\n0.1,0\n", "line 2 has 2 values, the header has 3"),
        ("w.csv", "x,y,z\n0.1,a,0\n0,0,0\n", "line 2 holds a value that is not a number"),
        ("w.txt", "points: []", "unknown waypoint format '.txt'"),
    ],
)
def test_bad_waypoint_files(name, text, message):
    with pytest.raises(webviz.InvalidInputError, match=message):
        parse_waypoints(text, name)


def test_oversized_upload_is_refused():
    with pytest.raises(webviz.InvalidInputError, match="at most 1,000,000 bytes"):
        parse_waypoints(b"#" * 1_000_001, "big.yml")


def test_waypoints_text_reads_back():
    W = np.array(TASK)
    back, kind = parse_waypoints(waypoints_text(W, "position"), "w.yml")
    assert kind == "position" and np.array_equal(back, W)
