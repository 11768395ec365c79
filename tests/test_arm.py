"""The arm model: the URDF file, what load_arm reads from it, and how it refuses bad files."""

import math
import subprocess
import sys
import warnings

import numpy as np
import pytest

import webviz
from webviz.arm import default_urdf

REFERENCE_LENGTHS = (0.155, 0.099, 0.095, 0.055, 0.105)
REFERENCE_LIMITS = [
    (-math.pi, math.pi),
    (-math.pi / 3, math.pi),
    (-math.pi + math.pi / 12, math.pi - math.pi / 4),
    (-math.pi + math.pi / 12, math.pi - math.pi / 12),
    (-math.pi, math.pi),
]


def test_builtin_arm_matches_the_reference(arm):
    assert arm.dof == 5
    assert arm.joint_names == ("base_yaw", "shoulder", "elbow", "wrist_pitch", "wrist_roll")
    assert arm.family.lengths == REFERENCE_LENGTHS
    np.testing.assert_allclose(arm.limits, REFERENCE_LIMITS, rtol=0, atol=1e-15)
    np.testing.assert_allclose(arm.vel_limits, 2 * math.pi, rtol=0, atol=1e-15)
    assert arm.limits.shape == (5, 2)
    assert arm.tool_link == "tool" and arm.base_link == "base_link"


def test_arm_arrays_are_read_only(arm):
    with pytest.raises(ValueError):
        arm.limits[0, 0] = 0.0
    with pytest.raises(ValueError):
        arm.vel_limits[0] = 1.0


def test_urdf_loads_with_yourdfpy_without_warnings():
    import yourdfpy

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = yourdfpy.URDF.load(str(default_urdf()), load_meshes=True)
    assert robot.validate()
    assert "tool" in robot.link_map
    # every link but the tool frame has visual geometry with a colour
    for name, link in robot.link_map.items():
        if name == "tool":
            continue
        assert link.visuals, name
        assert all(v.material is not None for v in link.visuals), name


def test_installed_copy_finds_its_urdf_from_any_directory(tmp_path):
    code = (
        "import webviz, pathlib; arm = webviz.load_arm(); "
        "assert pathlib.Path(arm.urdf_path).is_file(); print(arm.dof, arm.urdf_path)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True
    )
    assert out.stdout.startswith("5 ")


def test_another_urdf_of_the_family(tmp_path):
    text = default_urdf().read_text()
    text = text.replace('xyz="0 0 0.099"', 'xyz="0 0 0.2"').replace(
        'upper="2.8797932657906435"', 'upper="2.5"'
    )
    path = tmp_path / "long.urdf"
    path.write_text(text)
    arm = webviz.load_arm(path)
    assert arm.family.lengths[1] == 0.2
    assert arm.limits[3, 1] == 2.5
    np.testing.assert_allclose(
        webviz.fk(arm, np.zeros(5))[:3, 3], [0, 0, 0.155 + 0.2 + 0.095 + 0.16], atol=1e-12
    )


@pytest.mark.parametrize(
    "content, message",
    [
        ("not xml at all", "is not a readable URDF"),
        ("<robot name='x'><link name='a'/></robot>", "no movable joint between the root link 'a'"),
    ],
)
def test_bad_files_are_refused_with_the_reason(tmp_path, content, message):
    path = tmp_path / "bad.urdf"
    path.write_text(content)
    with pytest.raises(webviz.InvalidInputError, match=message):
        webviz.load_arm(path)


def test_missing_file_is_named(tmp_path):
    missing = tmp_path / "nope.urdf"
    with pytest.raises(webviz.InvalidInputError, match="nope.urdf' does not exist"):
        webviz.load_arm(missing)
    with pytest.raises(webviz.InvalidInputError, match="is not a file"):
        webviz.load_arm(tmp_path)


def test_a_urdf_of_another_geometry_is_any_chain_without_the_familys_extras(tmp_path):
    text = default_urdf().read_text().replace('<axis xyz="0 1 0"/>', '<axis xyz="1 0 0"/>')
    path = tmp_path / "other.urdf"
    path.write_text(text)
    other = webviz.load_arm(path)
    assert other.family is None and other.dof == 5
    q = np.random.default_rng(0).uniform(-1, 1, (50, 5))
    from webviz import chain

    np.testing.assert_allclose(webviz.fk(other, q), chain.fk(other, q), rtol=0, atol=0)
    with pytest.raises(webviz.InvalidInputError, match="no analytic IK.*ik_numeric"):
        webviz.ik(other, webviz.fk(other, q[0]))
    assert webviz.ik_numeric(other, webviz.fk(other, q[0])).converged


def test_golden_zero_configuration(arm):
    T = webviz.fk(arm, np.zeros(5))
    np.testing.assert_allclose(T[:3, 3], [0.0, 0.0, 0.509], rtol=0, atol=1e-15)
    np.testing.assert_allclose(T[:3, 2], [0.0, 0.0, 1.0], rtol=0, atol=1e-15)  # pointing up
    np.testing.assert_allclose(T[:3, :3], np.eye(3), rtol=0, atol=1e-15)
