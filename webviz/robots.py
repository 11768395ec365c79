"""Real robots by name, from packages installed beside webviz (nothing is downloaded).

``pip install ".[robots]"`` installs ``example-robot-data``, whose wheel ships the URDFs and
meshes of many real robots. ``names()`` lists those installed; ``load_arm("ur5")`` loads one.
Each entry below says where its URDF sits inside the package and, where the default rule of
``webviz.arm`` would pick another link, which link is its tool (the SO-100's is the gripper
body: its jaw is a gripper joint, held still). Adding a robot is one line of this table, or no
line at all: ``load_arm(path_to_any_urdf)`` takes any serial chain.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from .errors import InvalidInputError

#: name -> (distribution, path inside its data directory, tool link or None, description);
#: distribution None: a robot webviz itself ships
ROBOTS = {
    "arm5": (None, "urdf/arm5.urdf", None, "webviz's built-in 5-DOF arm (the seed's), the default"),
    "ur3": (
        "example-robot-data",
        "robots/ur_description/urdf/ur3_robot.urdf",
        None,
        "Universal Robots UR3, 6 DOF",
    ),
    "ur5": (
        "example-robot-data",
        "robots/ur_description/urdf/ur5_robot.urdf",
        None,
        "Universal Robots UR5, 6 DOF",
    ),
    "ur10": (
        "example-robot-data",
        "robots/ur_description/urdf/ur10_robot.urdf",
        None,
        "Universal Robots UR10, 6 DOF",
    ),
    "panda": (
        "example-robot-data",
        "robots/panda_description/urdf/panda.urdf",
        None,
        "Franka Emika Panda, 7 DOF (fingers held closed)",
    ),
    "so100": (
        "example-robot-data",
        "robots/so_arm_description/urdf/so100.urdf",
        "gripper",
        "SO-100 desktop arm, 5 DOF (jaw held)",
    ),
    "so101": (
        "example-robot-data",
        "robots/so_arm_description/urdf/so101.urdf",
        "gripper_link",
        "SO-101 desktop arm, 5 DOF (jaw held)",
    ),
    "kinova": (
        "example-robot-data",
        "robots/kinova_description/robots/kinova.urdf",
        None,
        "Kinova Jaco 2, 6 DOF",
    ),
    "xarm7": (
        "example-robot-data",
        "robots/xarm_description/urdf/xarm7.urdf",
        None,
        "UFactory xArm 7, 7 DOF",
    ),
    "z1": (
        "example-robot-data",
        "robots/z1_description/urdf/z1.urdf",
        "gripperStator",
        "Unitree Z1, 6 DOF (gripper held)",
    ),
}
#: where each distribution keeps its data, and the package:// name its URDFs use
DATA = {"example-robot-data": ("cmeel.prefix/share/example-robot-data", "example-robot-data")}


def is_name(text: str) -> bool:
    """Whether ``text`` reads as a robot name (a word of the table) rather than a path."""
    return text in ROBOTS or ("/" not in text and "\\" not in text and "." not in text)


@lru_cache(maxsize=8)
def _data_dir(distribution: str) -> Path | None:
    import importlib.metadata as md

    try:
        dist = md.distribution(distribution)
    except md.PackageNotFoundError:
        return None
    path = Path(dist.locate_file(DATA[distribution][0]))
    return path if path.is_dir() else None


def names() -> list[str]:
    """The robots whose files are installed, in the table's order."""
    out = ["arm5"]
    for name, (dist, rel, _, _) in ROBOTS.items():
        if dist is None:
            continue
        base = _data_dir(dist)
        if base is not None and (base / rel).is_file():
            out.append(name)
    return out


def describe(name: str) -> str:
    return ROBOTS[name][3]


def resolve(name: str) -> tuple[Path, str | None, dict]:
    """(URDF path, tool link or None, {package name: directory}) of a robot by name."""
    if name not in ROBOTS:
        known = ", ".join(ROBOTS)
        raise InvalidInputError(f"unknown robot {name!r}: give a URDF path, or one of {known}")
    dist, rel, tip, _ = ROBOTS[name]
    if dist is None:
        from .arm import default_urdf

        return default_urdf(), tip, {}
    base = _data_dir(dist)
    if base is None or not (base / rel).is_file():
        raise InvalidInputError(
            f"robot {name!r} needs the {dist} package: "
            'pip install ".[robots]" (or pip install ' + dist + ")"
        )
    return base / rel, tip, {DATA[dist][1]: base}
