"""ROS 2 JointTrajectory YAML and .npz: exact round trips, the message's structure and types,
time stamps to the nanosecond, `check` on both formats, and `plan --out` by extension."""

import subprocess
import sys
from dataclasses import replace
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest
import yaml

import webviz
from webviz.files import (
    POINT_FIELDS,
    _block_message,
    npz_bytes,
    read_npz,
    read_ros_yaml,
    ros_seconds,
    ros_time,
    ros_yaml_bytes,
    sidecar,
    write_ros_yaml,
)

QA = np.radians([44.99, -0.9, 38.32, -41.09, 0.44])
QB = np.radians([-78.69, -24.54, 22.83, -10.93, 0.34])
TASK = [[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25]]
GOOD = "points: [[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25]]\n"
SPACES = [("joint", [QA, QB, QA * 0.3]), ("task", TASK)]


def run(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "webviz", *args], capture_output=True, text=True, cwd=cwd
    )


@pytest.fixture(scope="module", params=SPACES, ids=["joint", "task"])
def traj(request):
    space, waypoints = request.param
    return webviz.plan("septic", waypoints, space=space, samples=157)


@pytest.fixture(scope="module")
def ur5_traj():
    from webviz.robot_chain import home

    ur5 = webviz.load_arm("ur5")
    q0 = np.array(home(ur5))
    return webviz.plan("quintic", [q0, q0 + 0.2, q0 - 0.1], arm=ur5, samples=60)


def exact_seconds(sec: int, nanosec: int) -> float:
    """sec + nanosec * 1e-9 in decimal, then to the nearest float: what the file says."""
    return float(Decimal(f"{sec}.{nanosec:09d}"))


# ----------------------------------------------------------------------------- ROS 2 YAML


def test_ros_yaml_round_trip_is_exact(tmp_path, traj):
    path = webviz.write_ros_yaml(traj, tmp_path / "traj.yaml")
    back = webviz.read_ros_yaml(path)
    assert back["joint_names"] == traj.joint_names == webviz.load_arm().joint_names
    # the joints in both spaces: values, and the law's (joint) or the IK's (task) derivatives
    assert np.array_equal(back["positions"], traj.q)
    assert np.array_equal(back["velocities"], traj.q_vel)
    assert np.array_equal(back["accelerations"], traj.q_acc)
    assert np.isfinite(back["velocities"]).all() and np.abs(back["velocities"]).max() > 0
    assert back["effort"] is None and back["frame_id"] == ""
    # times: each the nearest nanosecond, and read back exactly as written
    ns = back["sec"] * 10**9 + back["nanosec"]
    exact = [round(Fraction(float(x)) * 10**9) for x in traj.t]
    assert ns.tolist() == exact
    assert back["t"].tolist() == [
        exact_seconds(int(s), int(n)) for s, n in zip(back["sec"], back["nanosec"])
    ]
    assert np.abs(back["t"] - traj.t).max() <= 0.5e-9 + 4 * np.spacing(traj.t[-1])
    if traj.space == "joint":
        assert np.array_equal(back["velocities"], traj.vel)  # joint plans: traj.vel itself


def test_the_yaml_is_a_joint_trajectory_message_in_block_style(traj):
    text = ros_yaml_bytes(traj).decode()
    doc = yaml.safe_load(text)
    assert list(doc) == ["header", "joint_names", "points"]
    assert doc["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    assert doc["joint_names"] == list(traj.joint_names)
    assert len(doc["points"]) == traj.samples
    D = len(traj.joint_names)
    previous = -1
    for point in doc["points"]:
        assert list(point) == list(POINT_FIELDS)
        for field in ("positions", "velocities", "accelerations"):
            assert len(point[field]) == D and all(type(v) is float for v in point[field])
        assert point["effort"] == []
        stamp = point["time_from_start"]
        assert list(stamp) == ["sec", "nanosec"]
        assert type(stamp["sec"]) is int and type(stamp["nanosec"]) is int
        assert 0 <= stamp["sec"] < 2**31 and 0 <= stamp["nanosec"] < 10**9
        ns = stamp["sec"] * 10**9 + stamp["nanosec"]
        assert ns > previous
        previous = ns
    assert doc["points"][-1]["time_from_start"]["sec"] == int(traj.duration)
    # block style, as ros2 topic echo prints it: no flow lists but the empty effort
    assert text.startswith("header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\n")
    assert "joint_names:\n- " in text and "points:\n- positions:\n  - " in text
    assert "\n  velocities:\n  - " in text and "\n  time_from_start:\n    sec: " in text
    assert "[" not in text.replace("effort: []", "")
    # the fast block-style reader gives what the YAML parser gives, and so does a trailing ---
    assert _block_message(text) == doc
    assert _block_message(text + "---\n") == doc


def test_the_yaml_reader_falls_back_to_the_parser_for_other_styles(tmp_path, traj):
    doc = yaml.safe_load(ros_yaml_bytes(traj))
    flow = tmp_path / "flow.yaml"
    flow.write_text(yaml.safe_dump(doc, default_flow_style=True))
    assert _block_message(flow.read_text()) is None
    back = read_ros_yaml(flow)
    assert np.array_equal(back["positions"], traj.q)
    assert np.array_equal(back["t"], read_ros_yaml(write_ros_yaml(traj, tmp_path / "b.yml"))["t"])


def test_yaml_floats_are_spelled_so_yaml_reads_floats(tmp_path):
    traj = webviz.plan("quintic", [QA, QB], samples=5)
    q = np.array(traj.q)
    q[2] = [1e-05, -1e16, 5e-324, -0.0, 1.5e-07]  # repr writes 1e-05: YAML 1.1 reads a string
    odd = replace(traj, q=q, q_vel=np.full_like(q, np.nan), q_acc=np.full_like(q, np.nan))
    text = ros_yaml_bytes(odd).decode()
    assert "- 1.0e-05\n" in text and "- -1.0e+16\n" in text and "velocities: []" in text
    back = read_ros_yaml(write_ros_yaml(odd, tmp_path / "odd.yaml"))
    assert np.array_equal(back["positions"], q) and np.signbit(back["positions"][2, 3])
    assert back["velocities"] is None and back["accelerations"] is None
    assert yaml.safe_load(text)["points"][2]["positions"] == q[2].tolist()


def test_time_stamps_round_to_the_nanosecond_and_must_stay_increasing():
    t = np.array([0.0, 1 / 1024, 0.1, 1.0000000005, 2.5e-9 + 1.5, 123456.7890123456])
    sec, nanosec = ros_time(t)
    exact = [round(Fraction(float(x)) * 10**9) for x in t]  # ties to even: 1/1024 s
    assert (sec * 10**9 + nanosec).tolist() == exact
    assert exact[1] == 976562  # 976562.5 ns, exactly
    assert ((0 <= nanosec) & (nanosec < 10**9)).all()
    back = ros_seconds(sec, nanosec)
    assert back.tolist() == [exact_seconds(int(s), int(n)) for s, n in zip(sec, nanosec)]
    rng = np.random.default_rng(7)
    r = np.sort(rng.uniform(0, 5000, 2000))
    s, n = ros_time(r)
    assert (s * 10**9 + n).tolist() == [round(Fraction(float(x)) * 10**9) for x in r]
    with pytest.raises(webviz.InvalidInputError, match=r"closer than 1 ns"):
        ros_time([0.0, 1.0, 1.0 + 4e-10])
    with pytest.raises(webviz.InvalidInputError, match=r"t\[2\] = 0.5 s does not come after"):
        ros_time([0.0, 1.0, 0.5])
    with pytest.raises(webviz.InvalidInputError, match=r"t\[1\] = nan s"):
        ros_time([0.0, float("nan")])
    with pytest.raises(webviz.InvalidInputError, match=r"t\[0\] = -1.0 s"):
        ros_time([-1.0, 0.0])


def test_samples_closer_than_a_nanosecond_are_refused_and_nothing_is_written(tmp_path):
    traj = webviz.plan("cubic", [QA, QB], samples=20)
    t = np.array(traj.t)
    t[5] = t[4] + 3e-10
    with pytest.raises(webviz.InvalidInputError, match=r"t\[4\] = .* and t\[5\] = .* closer"):
        write_ros_yaml(replace(traj, t=t), tmp_path / "x.yaml")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda d: d.update(foo=1), r"unknown field 'foo'"),
        (lambda d: d["points"][3].update(speed=[]), r"points\[3\] has an unknown field 'speed'"),
        (lambda d: d["points"][2]["positions"].pop(), r"points\[2\].positions has 4 values for 5"),
        (
            lambda d: d["points"][1]["positions"].__setitem__(0, "x"),
            r"points\[1\].positions\[0\] \(base_yaw\) is 'x', not a finite number",
        ),
        (
            lambda d: d["points"][1]["time_from_start"].update(nanosec=10**9),
            r"points\[1\].time_from_start is sec 0, nanosec 1000000000",
        ),
        (
            lambda d: d["points"][4].update(velocities=[]),
            r"points\[4\].velocities is empty, but points\[0\].velocities is given",
        ),
        (lambda d: d.update(joint_names=["a", "a", "b", "c", "d"]), r"joint 'a' appears twice"),
        (lambda d: d.pop("points"), r"points must be a non-empty list"),
    ],
)
def test_a_bad_message_is_one_clear_error(tmp_path, edit, message):
    doc = yaml.safe_load(ros_yaml_bytes(webviz.plan("quintic", [QA, QB], samples=8)))
    edit(doc)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    with pytest.raises(webviz.InvalidInputError, match=message) as info:
        read_ros_yaml(path)
    assert "\n" not in str(info.value)


# ----------------------------------------------------------------------------- .npz


def test_npz_round_trip_is_exact(tmp_path, traj):
    path = webviz.write_npz(traj, tmp_path / "traj.npz")
    back = webviz.read_npz(path)
    assert back == traj  # samples and metadata, bit for bit
    for name in ("q_vel", "q_acc", "q_jerk", "tool"):
        assert np.array_equal(getattr(back, name), getattr(traj, name)), name
    with np.load(path, allow_pickle=False) as z:  # plain numpy reads it, no pickles
        assert set(z.files) == {
            "t", "pos", "vel", "acc", "jerk", "q", "q_vel", "q_acc", "q_jerk", "tool",
            "axis_names", "joint_names", "sidecar",
        }  # fmt: skip
        assert z["axis_names"].tolist() == list(traj.axis_names)
        assert z["joint_names"].tolist() == list(traj.joint_names)
        import json

        assert json.loads(z["sidecar"].item()) == json.loads(json.dumps(sidecar(traj)))
    assert npz_bytes(traj) == path.read_bytes()  # the same input gives the same bytes


def test_a_file_that_is_not_an_archive_is_one_clear_error(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_text("t,x\n0,1\n")
    with pytest.raises(webviz.InvalidInputError, match="not a NumPy .npz archive"):
        read_npz(bad)
    np.savez(tmp_path / "other.npz", t=np.arange(3.0))
    with pytest.raises(webviz.InvalidInputError, match="no array 'pos'"):
        read_npz(tmp_path / "other.npz")


# ----------------------------------------------------------------------------- check


def test_check_accepts_a_clean_plans_yaml_and_npz_and_finds_a_tampered_one(tmp_path, traj):
    yml = webviz.write_ros_yaml(traj, tmp_path / "traj.yaml")
    npz = webviz.write_npz(traj, tmp_path / "traj.npz")
    for path in (yml, npz):
        out = run("check", path.name, cwd=tmp_path)
        assert out.returncode == 0, out.stdout + out.stderr
        assert "no violation" in out.stdout and f"{traj.samples:,} samples" in out.stdout
        assert "speed" in out.stdout and "ground" in out.stdout
    # YAML: the elbow beyond its upper limit (2.356 rad) at one point
    doc = yaml.safe_load(yml.read_text())
    doc["points"][80]["positions"][2] = 2.6
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(doc, sort_keys=False))
    out = run("check", "bad.yaml", cwd=tmp_path)
    assert out.returncode == 1, out.stdout + out.stderr
    assert "elbow position 2.6 rad is above its upper limit" in out.stdout
    # .npz: one sample of the shoulder jumps 0.3 rad: a speed far over 2 pi rad/s
    with np.load(npz, allow_pickle=False) as z:
        arrays = dict(z)
    arrays["q"] = arrays["q"].copy()
    arrays["q"][100, 1] += 0.3
    np.savez(tmp_path / "bad.npz", **arrays)
    out = run("check", "bad.npz", cwd=tmp_path)
    assert out.returncode == 1, out.stdout + out.stderr
    assert "shoulder velocity" in out.stdout and "exceeds its limit 6.283 rad/s" in out.stdout
    assert not webviz.check(tmp_path / "bad.npz").ok and webviz.check(npz).ok


def test_a_yaml_for_another_robot_needs_that_robot(tmp_path, ur5_traj):
    path = webviz.write_ros_yaml(ur5_traj, tmp_path / "ur5.yaml")
    doc = yaml.safe_load(path.read_text())
    assert doc["joint_names"] == list(webviz.load_arm("ur5").joint_names)
    out = run("check", "ur5.yaml", cwd=tmp_path)  # the default robot is the seed's arm
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and "Traceback" not in out.stderr
    assert "do not include webviz_arm5's joint 'base_yaw'" in out.stderr
    assert "--robot NAME" in out.stderr
    out = run("check", "ur5.yaml", "--robot", "ur5", cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    # the joints in another order (a ROS message may list them any way) find their columns
    order = [5, 3, 1, 0, 2, 4]
    doc["joint_names"] = [doc["joint_names"][i] for i in order]
    for point in doc["points"]:
        for field in ("positions", "velocities", "accelerations"):
            point[field] = [point[field][i] for i in order]
    (tmp_path / "shuffled.yaml").write_text(yaml.safe_dump(doc))
    report = webviz.check(tmp_path / "shuffled.yaml", arm=webviz.load_arm("ur5"))
    assert report.ok and report.joint_names == ur5_traj.joint_names
    npz = webviz.write_npz(ur5_traj, tmp_path / "ur5.npz")  # the sidecar inside names the robot
    out = run("check", npz.name, cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr


# ----------------------------------------------------------------------------- command line


@pytest.mark.parametrize("space", ["joint", "task"])
@pytest.mark.parametrize("name", ["traj.yaml", "traj.yml", "traj.npz"])
def test_plan_out_picks_the_format_by_extension(tmp_path, space, name):
    (tmp_path / "w.yml").write_text(GOOD)
    out = run(
        "plan", "--method", "quintic", "--waypoints", "w.yml", "--space", space,
        "--samples", "40", "--out", name, cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("\n") == 1 and out.stdout.rstrip().endswith(f"-> {name}")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["w.yml", name])
    from webviz.files import read_waypoints

    W, kind = read_waypoints(tmp_path / "w.yml")
    traj = webviz.plan("quintic", W, kind=kind, space=space, samples=40)
    if name.endswith(".npz"):
        assert webviz.read_npz(tmp_path / name) == traj
    else:
        assert (tmp_path / name).read_bytes() == ros_yaml_bytes(traj)
    assert run("check", name, cwd=tmp_path).returncode == 0


@pytest.mark.parametrize("name", ["traj.txt", "traj", "traj.JSON"])
def test_an_unknown_extension_is_one_line_and_writes_nothing(tmp_path, name):
    (tmp_path / "w.yml").write_text(GOOD)
    before = set(tmp_path.iterdir())
    out = run("plan", "--method", "quintic", "--waypoints", "w.yml", "--out", name, cwd=tmp_path)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert "unknown trajectory format" in out.stderr and ".yaml or .yml" in out.stderr
    assert set(tmp_path.iterdir()) == before


def test_a_non_seed_robot_gets_its_joint_names_from_the_command_line(tmp_path, ur5_traj):
    import json

    (tmp_path / "w.json").write_text(
        json.dumps(
            {"joint_names": list(ur5_traj.joint_names), "joints": ur5_traj.waypoints.tolist()}
        )
    )
    out = run(
        "plan", "--robot", "ur5", "--method", "quintic", "--waypoints", "w.json",
        "--samples", "60", "--out", "ur5.yml", cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    back = read_ros_yaml(tmp_path / "ur5.yml")
    assert back["joint_names"] == webviz.load_arm("ur5").joint_names
    assert np.array_equal(back["positions"], ur5_traj.q)
