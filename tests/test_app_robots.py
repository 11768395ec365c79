"""The app on other robots, headless: widgets sized by the robot, full-pose IK, prismatic joints
in mm, waypoints at the tool's orientation, joint-named uploads, switching robots, meshes."""

from pathlib import Path

import numpy as np
import pytest

import webviz
from webviz import meshes
from webviz.ui import model

from conftest import Recorder

viser = pytest.importorskip("viser")
from webviz.ui.session import Session  # noqa: E402

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def server():
    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


def open_session(server, robot):
    rec = Recorder()
    s = Session(server, webviz.load_arm(robot), notify=rec.notify, download=rec.download)
    s.rec = rec
    assert s.wait_idle(30)
    return s


def test_a_ur5_session_plans_exports_and_solves_the_whole_pose(server):
    s = open_session(server, "ur5")
    try:
        assert s.state.outcome is not None and not s.rec.notes
        assert len(s.arm_panel.joints) == 6 and s.plots.plots["pos"].data[1:7]
        assert not s.trajectory.pitch.visible  # the seed family's control only
        s.export()
        header = s.rec.files["trajectory.csv"].decode().splitlines()[0].split(",")
        assert header[1:7] == list(s.arm.joint_names)
        # the IK gizmo: the whole pose, from the current configuration
        goal = s.state.q + np.array([0.2, -0.15, 0.1, 0.2, -0.1, 0.3])
        T = webviz.fk(s.arm, goal)
        s.arm_panel.ik.value = True
        s.scene.ik_gizmo.position = T[:3, 3]
        s.scene.ik_gizmo.wxyz = viser.transforms.SO3.from_matrix(T[:3, :3]).wxyz
        s.solve_ik()
        np.testing.assert_allclose(webviz.fk(s.arm, s.state.q), T, atol=1e-8)
        assert "1 numerical solution(s)" in s.arm_panel.ik_note.content
        np.testing.assert_allclose(s.arm_panel.joint_values(), s.state.q, atol=0.01)
        # a jog keeps the tool's orientation on a 6-joint arm
        R = webviz.fk(s.arm, s.state.q)[:3, :3]
        s.jog("z+")
        np.testing.assert_allclose(webviz.fk(s.arm, s.state.q)[:3, :3], R, atol=1e-4)
    finally:
        s.close()


def test_waypoints_are_reached_at_the_tools_current_orientation(server):
    s = open_session(server, "panda")
    try:
        R = webviz.fk(s.arm, s.state.q)[:3, :3]
        p = webviz.fk(s.arm, s.state.q)[:3, 3]
        s.waypoints.plane.value = float(p[2]) - 0.05
        s.on_scene_click((p[0] + 0.05, p[1], 2.0), (0.0, 0.0, -1.0))
        s.trajectory.space.value = "task"
        assert s.wait_idle(30) and len(s.state.waypoints) == 4, s.rec.notes
        traj = s.state.outcome.traj
        assert traj.space == "task"
        poses = webviz.fk(s.arm, traj.q)
        np.testing.assert_allclose(poses[:, :3, :3], np.repeat(R[None], len(poses), 0), atol=1e-8)
        np.testing.assert_allclose(poses[-1, :3, 3], s.state.waypoints[-1], atol=1e-9)
    finally:
        s.close()


def test_prismatic_joints_show_in_mm(server):
    s = open_session(server, DATA / "scara4_prismatic.urdf")
    try:
        quill = s.arm_panel.joints[2]
        assert quill.label == "quill (mm)" and quill.max == 300.0
        quill.value = 120.0
        assert s.state.q[2] == pytest.approx(0.12)
        assert model.units("joint", "vel", s.arm) == "deg/s | mm/s"
        assert s.trajectory.vel.label == "vmax (deg/s | mm/s)"
        limits = model.limits_for(s.arm, s.trajectory.settings(s.arm))
        assert limits.vel[2] == pytest.approx(limits.vel[0] * 180 / np.pi / 1000)
    finally:
        s.close()


def test_joint_waypoints_upload_by_joint_name(server):
    s = open_session(server, "ur5")
    try:
        names = list(s.arm.joint_names)
        q = np.array([s.state.q, s.state.q + 0.1])
        order = names[::-1]
        rows = "\n".join(",".join(str(v) for v in row[::-1]) for row in q)
        s.upload("w.csv", (",".join(order) + "\n" + rows + "\n").encode())
        assert s.state.kind == "joint"  # kept as joints, in the arm's order
        np.testing.assert_array_equal(s.state.waypoints, q)
        s.upload("bad.csv", b"a,b,c,d,e,f\n0,0,0,0,0,0\n1,1,1,1,1,1\n")
        assert "is not one webviz reads" in s.rec.notes[-1][1]
        assert "the joint names of ur5 in any order: " + ",".join(names) in s.rec.notes[-1][1]
    finally:
        s.close()


def test_switching_robots_keeps_the_session_working(server):
    s = open_session(server, None)
    try:
        s.compare.boxes["trapezoid"].value = True
        s.arm_panel.robot.value = "so100"
        assert s.wait_idle(30) and s.arm.name == "so_arm100"
        assert len(s.arm_panel.joints) == 5 and s.state.outcome.traj.arm is s.arm
        assert [r.method for r in s.state.compared] == ["trapezoid"]
        assert not [n for n in s.rec.notes if n[0] != "Cannot plan"]
        s.arm_panel.robot.value = "arm5"
        assert s.wait_idle(30) and s.arm.family is not None
        assert s.trajectory.pitch.visible
    finally:
        s.close()


def test_a_missing_mesh_is_named_or_drawn_with_collision_geometry(tmp_path):
    ur5 = webviz.load_arm("ur5")
    text = ur5.urdf_path.read_text()
    # absolute package paths so the copy finds every other mesh
    base = ur5.packages["example-robot-data"]
    text = text.replace("package://example-robot-data/", f"file://{base}/")
    broken = text.replace("visual/forearm.dae", "visual/no_such_forearm.dae", 1)
    path = tmp_path / "ur5_broken.urdf"
    path.write_text(broken)
    arm = webviz.load_arm(path)
    model_, note = meshes.display_model(arm)  # the collision mesh stands in
    assert "forearm_link" in note and "collision geometry" in note
    gone = text.replace("visual/forearm.dae", "visual/no_such_forearm.dae").replace(
        "collision/forearm.stl", "collision/no_such_forearm.stl"
    )
    path.write_text(gone)
    with pytest.raises(webviz.InvalidInputError, match="no_such_forearm.dae.*forearm_link"):
        meshes.display_model(webviz.load_arm(path))


def test_package_paths_resolve_against_given_directories(tmp_path):
    arm = webviz.load_arm(DATA / "arm6_continuous.urdf", package_dirs={"mypkg": tmp_path})
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "a.stl").write_text("solid a\nendsolid a\n")
    assert meshes.resolve(arm, "package://mypkg/meshes/a.stl") == tmp_path / "meshes" / "a.stl"
    assert meshes.resolve(arm, "package://otherpkg/meshes/a.stl") is None


def test_links_of_one_colour_go_as_plain_meshes_in_the_colour_the_page_showed(server):
    """A link of one colour is sent as vertices and faces (drawn in the frame it arrives), not
    as a GLB the page parses asynchronously; its colour is the URDF's as written, or for a mesh
    file's material the sRGB of the linear glTF base colour its GLB had."""
    import trimesh

    from webviz.ui import scene as scene_mod

    box = trimesh.creation.box()
    box.visual.face_colors = (237, 124, 33, 255)
    assert scene_mod.solid_color(box) == ((237, 124, 33), None)
    box.visual.face_colors[0] = (0, 0, 0, 255)  # two colours: stays a GLB
    assert scene_mod.solid_color(box) is None
    pbr = trimesh.visual.material.PBRMaterial(baseColorFactor=(16, 16, 16, 128))
    box.visual = trimesh.visual.TextureVisuals(material=pbr)
    (rgb, opacity) = scene_mod.solid_color(box)
    lin = 16 / 255  # glTF's linear 0.0627 is sRGB 0.2777: 71 of 255
    assert rgb == (round(255 * (1.055 * lin ** (1 / 2.4) - 0.055)),) * 3 == (71, 71, 71)
    assert opacity == pytest.approx(128 / 255)
    image = trimesh.visual.material.PBRMaterial(
        baseColorFactor=(255, 255, 255, 255), baseColorTexture=np.zeros((2, 2, 3), np.uint8)
    )
    box.visual = trimesh.visual.TextureVisuals(material=image)
    assert scene_mod.solid_color(box) is None  # a texture: a GLB

    rec = Recorder()
    for robot in (None, "ur5"):
        s = Session(server, webviz.load_arm(robot), notify=rec.notify, download=rec.download)
        try:
            model_, _ = meshes.display_model(s.arm)
            handles = s.scene.urdf._meshes
            assert len(handles) == len(model_.scene.geometry)
            for h, mesh in zip(handles, model_.scene.geometry.values()):
                solid = scene_mod.solid_color(mesh)
                if solid is None:
                    assert isinstance(h, viser.GlbHandle)
                    continue
                assert isinstance(h, viser.MeshHandle)
                assert tuple(h.color) == solid[0]
                assert h.vertices.shape == mesh.vertices.shape  # (placed in its link's frame)
                np.testing.assert_array_equal(h.faces, mesh.faces)
            if robot is None:  # webviz's arm: every link one colour
                assert all(isinstance(h, viser.MeshHandle) for h in handles)
        finally:
            s.close()
