"""The command line: ``python -m webviz [bench]``."""

from __future__ import annotations

import argparse
import json
import sys

from .errors import WebvizError


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m webviz",
        description="webviz: a browser lab for robot-arm trajectories.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    bench = sub.add_parser("bench", help="time the planning back end (medians and spread)")
    bench.add_argument("--quick", action="store_true", help="fewer repetitions (under 30 s)")
    bench.add_argument("--json", action="store_true", help="print the results as JSON")
    bench.add_argument("--only", action="append", metavar="SECTION",
                       help="run only this section (repeatable)")
    return parser


def _bench(args) -> int:
    from . import bench

    unknown = [s for s in (args.only or []) if s not in bench.SECTIONS]
    if unknown:
        raise WebvizError(f"unknown bench section {unknown[0]!r}; "
                          f"choose from {', '.join(bench.SECTIONS)}")
    result = bench.run(args.only, quick=args.quick)
    print(json.dumps(result, indent=2) if args.json else bench.format_table(result))
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "bench":
            return _bench(args)
        parser.print_help()
        return 0
    except WebvizError as exc:
        print(f"webviz: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
