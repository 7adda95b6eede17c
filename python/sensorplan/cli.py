"""The sensorplan command line.

    sensorplan run        the main job (for now: the bundled robots and how well they reach)
    sensorplan robots     list the bundled robots
"""

from __future__ import annotations

import argparse
import sys

import numpy as np


def reachability(name: str, samples: int, seed: int) -> dict[str, float]:
    """Reach and cold-start IK success of a bundled robot over random reachable camera poses."""
    from .kinematics import Robot

    robot = Robot.bundled(name)
    rng = np.random.default_rng(seed)
    qs = rng.uniform(robot.lower, robot.upper, size=(samples, robot.dof))
    poses = [robot.fk(q) for q in qs]
    reach = max(float(np.linalg.norm(p[:3, 3])) for p in poses)
    solved = sum(robot.ik(p) is not None for p in poses)
    return {"dof": robot.dof, "reach_m": reach, "ik_success": solved / samples}


def cmd_robots(args: argparse.Namespace) -> int:
    from .kinematics import Robot, bundled_robots

    for name in bundled_robots():
        robot = Robot.bundled(name)
        print(f"{name:10s} dof={robot.dof}  {robot.base_link} -> {robot.tip_link}  ({robot.urdf_path})")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from .kinematics import bundled_robots

    print(f"Bundled robots: reach of the camera and IK success from the zero configuration on "
          f"{args.samples} random reachable camera poses (free roll, seed {args.seed})")
    print(f"{'robot':10s} {'dof':>4s} {'reach [m]':>10s} {'IK success':>11s}")
    for name in bundled_robots():
        r = reachability(name, args.samples, args.seed)
        print(f"{name:10s} {r['dof']:4d} {r['reach_m']:10.3f} {100 * r['ik_success']:10.1f}%")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(prog="sensorplan", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"sensorplan {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    run = sub.add_parser("run", help="run the main job", description="Example: sensorplan run --samples 500")
    run.add_argument("--samples", type=int, default=300, help="random poses per robot (default 300)")
    run.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    run.set_defaults(func=cmd_run)
    robots = sub.add_parser("robots", help="list the bundled robots", description="Example: sensorplan robots")
    robots.set_defaults(func=cmd_robots)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    if getattr(args, "samples", 1) <= 0:
        print("sensorplan: error: --samples must be > 0", file=sys.stderr)
        return 2
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
