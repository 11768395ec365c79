"""The command line: ``python -m webviz [serve | plan | check | replay | bench | robots |
methods]`` (no command: serve). Every command that needs a robot takes ``--robot NAME`` (an
installed robot, see ``robots``) or ``--urdf PATH`` (any serial-chain URDF), with ``--tip LINK``
and ``--package-dir NAME=PATH``; the default is webviz's built-in 5-DOF arm."""

from __future__ import annotations

import argparse
import json
import sys

from .errors import WebvizError, counted


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (the --help text has the details)."""

    def error(self, message):
        self.exit(2, f"webviz: error: {message} (see {self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="python -m webviz",
        description="webviz: a browser lab for robot-arm trajectories.",
    )
    _serve_options(parser)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    _serve_options(sub.add_parser("serve", help="start the browser app (the default)"))
    p = sub.add_parser(
        "plan",
        help="plan a trajectory from a waypoint file, write CSV + JSON, ROS 2 YAML or .npz",
        description="Plan a trajectory and write it: as CSV with a JSON sidecar (.csv), as a "
        "ROS 2 trajectory_msgs/msg/JointTrajectory (.yaml or .yml) or as a NumPy archive "
        "(.npz), by the extension of --out. Units: SI and radians.",
    )
    p.add_argument("--method", required=True, help="one of: " + ", ".join(_methods()))
    p.add_argument(
        "--waypoints",
        required=True,
        metavar="FILE",
        help="YAML/JSON with points: (m) or joints: (rad), or CSV with a header",
    )
    p.add_argument(
        "--space",
        choices=("joint", "task"),
        default="joint",
        help="interpolate joint angles or the tool position (default: joint)",
    )
    p.add_argument(
        "--duration",
        type=float,
        metavar="S",
        help="total time in s (default: as fast as the limits allow)",
    )
    p.add_argument("--samples", type=int, default=200, metavar="N", help="default: 200")
    p.add_argument(
        "--vmax",
        type=_floats,
        metavar="V",
        help="velocity limit, one or per axis (comma-separated)",
    )
    p.add_argument("--amax", type=_floats, metavar="A", help="acceleration limit")
    p.add_argument("--jmax", type=_floats, metavar="J", help="jerk limit")
    p.add_argument(
        "--via", choices=("stop", "pass"), help="at interior waypoints (default: the method's own)"
    )
    _law_options(p)
    _boundary_flags(p)
    p.add_argument(
        "--pitch",
        type=float,
        metavar="RAD",
        help="the seed arm family's tool approach pitch for position waypoints (default: chosen)",
    )
    p.add_argument(
        "--q-start",
        type=_floats,
        metavar="Q",
        dest="q_start",
        help="the configuration to start near (comma-separated, one per joint); "
        "for position waypoints on most arms, the tool holds its orientation",
    )
    p.add_argument(
        "--joint-vmax",
        type=_floats,
        metavar="V",
        help="the robot's joint speed limit, rad/s (m/s for prismatic joints; default: the URDF's)",
    )
    p.add_argument(
        "--joint-amax",
        type=_floats,
        metavar="A",
        help="the robot's joint acceleration limit, rad/s^2 (default: none)",
    )
    p.add_argument(
        "--joint-jmax",
        type=_floats,
        metavar="J",
        help="the robot's joint jerk limit, rad/s^3 (default: none)",
    )
    p.add_argument(
        "--allow-violations",
        action="store_true",
        help="write the trajectory even if it breaks a limit (each one is printed "
        "to stderr); by default such a plan is refused and nothing is written",
    )
    _robot_options(p)
    p.add_argument(
        "--out",
        required=True,
        metavar="FILE",
        help="traj.csv (CSV + traj.json sidecar), traj.yaml or traj.yml (ROS 2 "
        "JointTrajectory: the joints' positions, velocities, accelerations; time_from_start "
        "to 1 ns) or traj.npz (every array and the sidecar)",
    )
    c = sub.add_parser(
        "check",
        help="audit a trajectory file (CSV, ROS 2 YAML, .npz) against the robot's limits",
        description="Audit a trajectory: a CSV (a 't' column and one column per "
        "joint, named after the robot's joints; optional <joint>_vel, _acc, "
        "_jerk), a ROS 2 JointTrajectory in YAML (.yaml/.yml; its joint_names must "
        "include the robot's) or a webviz .npz: time stamps, joint range, speed (and "
        "acceleration / jerk when given), the ground. Exit status: 0 clean, 1 violations "
        "found, 2 bad input.",
    )
    c.add_argument("file", metavar="FILE", help="the trajectory: .csv, .yaml/.yml or .npz")
    _robot_options(c)
    c.add_argument(
        "--vmax",
        type=_floats,
        metavar="V",
        help="joint speed limit, rad/s, one or per joint (default: the URDF's)",
    )
    c.add_argument(
        "--amax",
        type=_floats,
        metavar="A",
        help="joint acceleration limit, rad/s^2 (default: the sidecar's, else none)",
    )
    c.add_argument(
        "--jmax",
        type=_floats,
        metavar="J",
        help="joint jerk limit, rad/s^3 (default: the sidecar's, else none)",
    )
    r = sub.add_parser(
        "replay",
        help="write a self-contained HTML replay of a planned trajectory",
        description="Write one HTML file that replays a trajectory webviz planned, offline "
        "(it loads nothing from the network): the robot moving in 3D with play/pause and a "
        "time slider, the position, velocity, acceleration and jerk plots with a cursor at "
        "the replay's time, and the limits table with every violation. FILE: the JSON "
        "sidecar 'webviz plan' writes (traj.json: the plan is redone from its "
        "plan_arguments, on the robot it names), the CSV beside it, or a webviz .npz.",
    )
    r.add_argument("file", metavar="FILE", help="traj.json, traj.csv (with its traj.json) or .npz")
    r.add_argument("-o", "--out", required=True, metavar="OUT.html", help="the HTML to write")
    bench = sub.add_parser("bench", help="time the planning back end (medians and spread)")
    bench.add_argument("--quick", action="store_true", help="fewer repetitions (under 30 s)")
    bench.add_argument("--json", action="store_true", help="print the results as JSON")
    bench.add_argument(
        "--only",
        action="append",
        metavar="SECTION",
        help="run only this section (repeatable): " + ", ".join(_bench_sections()),
    )
    bench.add_argument(
        "--svg", metavar="PATH", help="also write a chart of the methods and quality sections"
    )
    bench.add_argument(
        "--robot",
        action="append",
        metavar="NAME",
        dest="robots",
        help="the robots section's robots, by name or URDF path (repeatable; default: "
        "webviz's arm and those of ur5, panda, so100 installed)",
    )
    bench.add_argument(
        "--urdf",
        action="append",
        metavar="PATH",
        dest="robots",
        help="a URDF for the robots section (repeatable, like --robot)",
    )
    sub.add_parser(
        "methods",
        help="list the trajectory methods and what each promises",
        description="Each method's contract, from the registry: waypoint modes (the first "
        "is the default), continuity, derivatives at rest at the ends, the limits it never "
        "exceeds, boundary values and options it takes.",
    )
    sub.add_parser(
        "robots",
        help="list the robots installed to load by name",
        description="The robots --robot NAME and webviz.load_arm(NAME) can load "
        "(pip install '.[robots]' installs example-robot-data's).",
    )
    return parser


def _serve_options(p) -> None:
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to listen on (default 127.0.0.1; 0.0.0.0 exposes it)",
    )
    p.add_argument(
        "--port", type=int, default=8080, help="port (default 8080; if taken, the next free one)"
    )
    _robot_options(p)


def _robot_options(p) -> None:
    group = p.add_mutually_exclusive_group()
    group.add_argument(
        "--robot", metavar="NAME", help="an installed robot by name (see 'python -m webviz robots')"
    )
    group.add_argument("--urdf", metavar="PATH", help="any serial-chain URDF file")
    p.add_argument(
        "--tip", metavar="LINK", help="the tool link (default: the end of the chain, e.g. tool0)"
    )
    p.add_argument(
        "--package-dir",
        action="append",
        metavar="NAME=PATH",
        dest="package_dirs",
        help="where package://NAME/ mesh paths point (repeatable)",
    )


def _arm(args):
    """The robot the arguments name (webviz's arm by default)."""
    from .arm import load_arm
    from .errors import InvalidInputError

    packages = {}
    for item in args.package_dirs or []:
        name, sep, path = item.partition("=")
        if not sep or not name or not path:
            raise InvalidInputError(f"--package-dir {item!r} must be NAME=PATH")
        packages[name] = path
    return load_arm(args.robot or args.urdf, tip=args.tip, package_dirs=packages)


def _bench_sections() -> tuple[str, ...]:
    from .bench import SECTIONS

    return tuple(SECTIONS)


def _methods() -> tuple[str, ...]:
    from .laws import METHODS

    return METHODS


def _law_options(p) -> None:
    """One flag per option of any law (the registry's), e.g. --grid for optimal."""
    from .laws import LAWS

    seen = {}
    for law in LAWS.values():
        for option in law.options:
            seen.setdefault(option.name, (option, []))[1].append(law.name)
    for name, (option, owners) in seen.items():
        what = f"{', '.join(owners)}: {option.help} (default {option.default})"
        if option.choices:
            p.add_argument(f"--{name}", choices=option.choices, help=what)
        else:
            p.add_argument(f"--{name}", type=int, metavar="N", help=what)


def _boundary_flags(p) -> None:
    """One flag per boundary value any law takes (the registry's), e.g. --v0 for scurve."""
    from .laws import LAWS
    from .laws._base import BOUNDARY_KEYS

    what = {"v": "velocity", "a": "acceleration", "j": "jerk"}
    for key in BOUNDARY_KEYS:
        owners = [m for m, law in LAWS.items() if key in law.boundary]
        if owners:
            end = "start" if key[1] == "0" else "end"
            p.add_argument(
                f"--{key}",
                type=_floats,
                metavar="X",
                help=f"{what[key[0]]} at the {end}, one or per axis ({', '.join(owners)})",
            )


def _floats(text: str):
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a number or a comma-separated list of numbers"
        ) from None
    return values[0] if len(values) == 1 else tuple(values)


def _plan(args) -> int:
    from .files import read_waypoints, trajectory_format, write_trajectory
    from .laws import LAWS
    from .laws._base import BOUNDARY_KEYS
    from .limits import Limits
    from .metrics import metrics
    from .planning import plan

    trajectory_format(args.out)  # an unknown format is refused before any planning
    arm = _arm(args)
    waypoints, kind = read_waypoints(args.waypoints, arm)
    options = {
        o.name: getattr(args, o.name)
        for law in LAWS.values()
        for o in law.options
        if getattr(args, o.name) is not None
    }
    traj = plan(
        args.method,
        waypoints,
        kind=kind,
        space=args.space,
        duration=args.duration,
        samples=args.samples,
        limits=Limits(args.vmax, args.amax, args.jmax),
        joint_limits=Limits(args.joint_vmax, args.joint_amax, args.joint_jmax),
        via=args.via,
        pitch=args.pitch,
        arm=arm,
        q_start=args.q_start,
        on_violation="report" if args.allow_violations else "raise",
        **options,
        **{k: getattr(args, k) for k in BOUNDARY_KEYS if getattr(args, k, None) is not None},
    )
    written = write_trajectory(traj, args.out)
    m = metrics(traj)
    print(f"{traj.method}, {traj.space} space: {m.summary()} -> {', '.join(map(str, written))}")
    for v in m.violations:
        print(f"webviz: violation: {v.describe()}", file=sys.stderr)
    return 0


def _check(args) -> int:
    from .check import check
    from .limits import Limits

    named = args.robot or args.urdf or args.tip or args.package_dirs
    arm = _arm(args) if named else None  # None: the robot a webviz sidecar names, else the seed's
    report = check(args.file, arm=arm, limits=Limits(args.vmax, args.amax, args.jmax))
    for v in report.violations:
        print(v.describe())
    print(report.summary())
    return 0 if report.ok else 1


def _replay(args) -> int:
    import time

    from .replay import load_trajectory, write_replay

    start = time.perf_counter()
    traj = load_trajectory(args.file)
    path, size = write_replay(traj, args.out)
    print(
        f"replay of {traj.method}, {traj.space} space, {traj.duration:.4g} s on "
        f"{traj.arm.name} -> {path} ({size / 1e6:.2f} MB, {time.perf_counter() - start:.2f} s)"
    )
    return 0


def _bench(args) -> int:
    from . import bench

    unknown = [s for s in (args.only or []) if s not in bench.SECTIONS]
    if unknown:
        raise WebvizError(
            f"unknown bench section {unknown[0]!r}; choose from {', '.join(bench.SECTIONS)}"
        )
    sections = args.only
    if args.svg and sections and not {"methods", "quality"} <= set(sections):
        raise WebvizError("--svg needs the methods and quality sections")
    result = bench.run(sections, quick=args.quick, robots=args.robots)
    if args.svg:
        from pathlib import Path

        Path(args.svg).write_text(bench.chart_svg(result))
    print(json.dumps(result, indent=2, default=float) if args.json else bench.format_table(result))
    return 0


def _methods_table() -> int:
    from .laws import LAWS

    for law in LAWS.values():
        c = law.contract()
        kept = (
            "never exceeds " + ", ".join(c["guarantees"])
            if c["guarantees"]
            else "the limits time its fastest run; a given duration may exceed them"
        )
        rest = ", ".join(c["at_rest"]) or "none"
        parts = [
            f"via {'/'.join(c['vias'])}",
            c["continuity"],
            f"at rest: {rest}",
            kept,
        ]
        if law.boundary:
            parts.append("boundary: " + ", ".join(law.boundary))
        if law.options:
            parts.append(
                "options: "
                + ", ".join(
                    f"{o.name}={o.default}" + (f" ({'|'.join(o.choices)})" if o.choices else "")
                    for o in law.options
                )
            )
        print(f"{law.name:10s} {law.summary}\n{'':10s} " + "; ".join(parts))
    return 0


def _robots() -> int:
    from . import robots

    names = robots.names()
    for name in names:
        print(f"{name:10s} {robots.describe(name)}")
    if names == ["arm5"]:
        print(
            "no robot packages installed: pip install '.[robots]' adds UR3/5/10, Panda, "
            "SO-100/101, Kinova, xArm7, Z1"
        )
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "plan":
            return _plan(args)
        if args.command == "bench":
            return _bench(args)
        if args.command == "check":
            return _check(args)
        if args.command == "replay":
            return _replay(args)
        if args.command == "robots":
            return _robots()
        if args.command == "methods":
            return _methods_table()
        arm = _arm(args)  # a bad robot is one line, before any server starts
        from .ui.app import serve

        return serve(args.host, args.port, arm)
    except WebvizError as exc:
        print(f"webviz: error: {counted(str(exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
