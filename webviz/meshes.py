"""Where a robot's meshes are, for drawing it (no viser here: the app hands the result to it).

A URDF names its mesh files as ``package://NAME/path``, ``file://path`` or a plain path.
``package://NAME/...`` resolves against ``arm.packages[NAME]`` (a robot by name brings its
package; ``load_arm(..., package_dirs={NAME: dir})`` or ``--package-dir NAME=PATH`` adds
others), then against the URDF's own directory and its parents (the layout of a ROS package
checked out beside its URDF: ``<pkg>/urdf/robot.urdf`` with ``<pkg>/meshes/``); any other
path resolves relative to the URDF's directory.

``display_model(arm)``: the yourdfpy model with its meshes loaded. A visual mesh that cannot
be found is an error naming the file, unless the link's collision geometry can stand in for
it: then the collision geometry is drawn instead, and the note says so (explicitly: the user
sees which links).
"""

from __future__ import annotations

from pathlib import Path

from .errors import InvalidInputError


def resolve(arm, filename: str) -> Path | None:
    """The file a URDF mesh name points to, or None when none of the candidates exists."""
    for candidate in _candidates(arm, filename):
        if candidate.is_file():
            return candidate
    return None


def _candidates(arm, filename: str) -> list[Path]:
    here = Path(arm.urdf_path).parent
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://") :].partition("/")
        out = []
        if package in arm.packages:
            base = Path(arm.packages[package])
            out += [base / rest, base / package / rest]
        for parent in (here, *here.parents):  # a ROS package around the URDF
            if parent.name == package:
                out.append(parent / rest)
            out.append(parent / package / rest)
        return out
    if filename.startswith("file://"):
        return [Path(filename[len("file://") :])]
    path = Path(filename)
    return [path if path.is_absolute() else here / path]


def mesh_files(arm, robot) -> list[tuple[str, str, str, Path | None]]:
    """(link, "visual" or "collision", name in the URDF, resolved path or None) per mesh."""
    out = []
    for link in robot.links:
        for kind, items in (("visual", link.visuals), ("collision", link.collisions)):
            for item in items:
                mesh = item.geometry.mesh if item.geometry is not None else None
                if mesh is not None:
                    out.append((link.name, kind, mesh.filename, resolve(arm, mesh.filename)))
    return out


def display_model(arm):
    """(yourdfpy.URDF with meshes, note): see the module docstring. Raises InvalidInputError
    naming the first missing mesh that has no collision geometry to stand in for it."""
    import yourdfpy

    def handler(fname: str) -> str:
        found = resolve(arm, fname)
        return str(found) if found is not None else fname

    bare = yourdfpy.URDF.load(
        str(arm.urdf_path),
        load_meshes=False,
        build_scene_graph=False,
        build_collision_scene_graph=False,
        load_collision_meshes=False,
    )
    robot = bare.robot
    files = mesh_files(arm, robot)
    missing = {
        (link, name) for link, kind, name, path in files if kind == "visual" and path is None
    }
    replaced = []
    for link in robot.links:
        gone = [
            v
            for v in link.visuals
            if v.geometry is not None
            and v.geometry.mesh is not None
            and (link.name, v.geometry.mesh.filename) in missing
        ]
        if not gone:
            continue
        stand_in = [
            c
            for c in link.collisions
            if c.geometry is not None
            and (c.geometry.mesh is None or resolve(arm, c.geometry.mesh.filename) is not None)
        ]
        if not stand_in:
            name = gone[0].geometry.mesh.filename
            tried = ", ".join(str(p) for p in _candidates(arm, name)[:3])
            raise InvalidInputError(
                f"{arm.name}: the mesh {name!r} of link '{link.name}' is missing (looked "
                f"in {tried}); give its package's directory (--package-dir NAME=PATH) or "
                "install the package"
            )
        link.visuals = [v for v in link.visuals if v not in gone] + [
            yourdfpy.Visual(name=c.name, origin=c.origin, geometry=c.geometry) for c in stand_in
        ]
        replaced.append(link.name)
    model = yourdfpy.URDF(
        robot=robot,
        build_scene_graph=True,
        load_meshes=True,
        build_collision_scene_graph=False,
        load_collision_meshes=False,
        filename_handler=handler,
    )
    note = ""
    if replaced:
        note = (
            f"visual meshes missing for {', '.join(replaced)}: drawn with their collision "
            "geometry instead"
        )
    return model, note
