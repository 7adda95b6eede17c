"""The sensorplan command line.

    sensorplan run [SCENARIO.toml]   plan a scenario (default: the paper's experiment), write its files
    sensorplan plot OUTDIR           redraw the figures of a run from its plans.json
    sensorplan report OUTDIR         write the interactive report.html of a run (or of a sweep) again
    sensorplan sweep SWEEP.toml      plan every run of a sweep on Dask, compare the settings over seeds
    sensorplan export OUTDIR --plan A  write one plan as a joint trajectory (JSON or CSV)
    sensorplan validate SCENARIO     check a scenario file and print it as resolved
    sensorplan robots                list the bundled robots
    sensorplan objects               list the bundled objects

A bad scenario prints one line naming the file, the key and the reason, and exits with status 2
(--debug shows the traceback instead).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .progress import Progress, SweepProgress

if TYPE_CHECKING:
    from .figure_workers import FigureWorkers
    from .run_data import RunData

EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


def _format_cameras(
    viewpoints: NDArray[np.float64], order: NDArray[np.int64], distances: NDArray[np.float64] | None = None
) -> str:
    r = [""] * len(viewpoints) if distances is None else [f",{d:.2f}" for d in distances]
    return " ".join(f"({viewpoints[b, 0]:.0f},{viewpoints[b, 1]:.0f}{r[b]})" for b in order)


def summary_table(data: RunData) -> str:
    """The chosen plans A-F: f1, f2 and the cameras (azimuth, elevation in degrees, visiting order)."""
    from .run_data import LABELS

    unit = data.motion_unit
    f2 = f"f2 [{unit}]"
    cover = f"  {'covered':>8s}" if data.reports_coverage else ""
    cameras = "(azimuth, elevation [deg], distance [m])" if data.free_distance else "(azimuth, elevation) [deg]"
    head = f"{'plan':4s}  {'f1 [m^2]':>10s}  {f2:>10s}{cover}  cameras {cameras} in visiting order"
    rows = [head, "-" * len(head)]
    for a, i in enumerate(data.chosen):
        c = f"  {100 * data.coverage[i]:7.1f}%" if data.reports_coverage else ""
        rows.append(
            f"{LABELS[a]:4s}  {data.F[i, 0]:10.3e}  {data.F[i, 1]:10.4g}{c}  "
            f"{_format_cameras(data.viewpoints[i], data.order[i], data.distances[i] if data.free_distance else None)}"
        )
    return "\n".join(rows)


def dropped_summary(data: RunData) -> str:
    """How many and which features were left out as unseeable (``[network] unseeable = "drop"``)."""
    if not data.dropped:
        return ""
    shown = ", ".join(str(j) for j in data.dropped[:20]) + (", ..." if len(data.dropped) > 20 else "")
    return (
        f"{len(data.dropped)} of {data.all_features} features seen from no viewpoint of the sphere were left out "
        f'(network.unseeable = "drop"): {shown} (all in plans.json, dropped_features)'
    )


def default_outdir(scenario_name: str) -> Path:
    return Path("sensorplan-out") / scenario_name


def cmd_run(args: argparse.Namespace) -> int:
    from .figure_workers import FigureWorkers

    workers = FigureWorkers.start()  # matplotlib imported there while this process plans
    try:
        return _run(args, workers)
    finally:
        if workers is not None:
            workers.close()


def _run(args: argparse.Namespace, workers: FigureWorkers | None) -> int:
    from . import __version__
    from .planner import plan
    from .results import CHECKPOINT_NAME, prepare_outdir, write_results
    from .run_data import RunData
    from .scenario import Scenario

    scn = Scenario.load(args.scenario) if args.scenario else Scenario.default()
    overrides = {
        k: v
        for k, v in (
            ("seed", args.seed),
            ("generations", args.generations),
            ("population", args.population),
            ("time_limit", args.time_limit),
        )
        if v is not None
    }
    if overrides:
        scn = scn.with_overrides(nsga2=overrides)
    outdir = Path(args.output) if args.output else default_outdir(scn.name)
    checkpoint = outdir / CHECKPOINT_NAME
    if args.resume and not checkpoint.is_file():
        raise FileNotFoundError(f"{checkpoint}: no checkpoint to resume from (write one with --checkpoint-every K)")
    # Refused now, not after the planning: an OUTDIR that is not sensorplan's, a file, not writable.
    prepare_outdir(outdir, force=args.force, create=bool(args.checkpoint_every))
    if workers is None:  # no figure workers (one core, no fork): matplotlib imported in a thread here
        from .render import preload_in_background

        preload_in_background()
    g = scn.nsga2
    source = args.scenario or "the bundled paper experiment"
    print(
        f"sensorplan {__version__}: planning {scn.name!r} ({source}): {scn.network.cameras} cameras, "
        f"robot {scn.robot.urdf or scn.robot.model}, population {g.population}, {g.generations} generations, "
        f"seed {g.seed}",
        flush=True,
    )
    terminal = sys.stdout.isatty()
    # A scenario with no feasible plan raises InfeasibleScenario, a ScenarioError: main() gives its
    # one line and status 2.
    with Progress(g.generations, terminal) as progress:
        result = plan(
            scn,
            callback=progress,
            threads=args.threads,
            checkpoint_path=checkpoint if (args.checkpoint_every or args.resume) else None,
            checkpoint_every=args.checkpoint_every,
            resume=args.resume,
        )
    data = RunData.from_result(result)
    if workers is not None:
        workers.submit(data)  # the figures drawn from now on, while plans.json and the report are written
    files = write_results(
        data, outdir, timings=_timings(result.statistics, args.threads), force=args.force, workers=workers
    )
    s = result.statistics
    print(
        f"\n{len(result)} plans on the front after {s['generations']} generations, "
        f"{s['evaluations']:,} evaluations, {s['seconds']:.1f} s"
    )
    if s["stopped_by"] == "time_limit":
        print(
            f"stopped by the time limit of {g.time_limit:g} s after {s['generations']} of {g.generations} "
            f"generations; replay exactly with --generations {s['generations']} (and no --time-limit)"
        )
    if data.dropped:
        print(dropped_summary(data))
    print(summary_table(data))
    print(f"\nfiles in {outdir}/: " + ", ".join(sorted(p.name for p in files.values())))
    return 0


def _timings(statistics: dict[str, Any], threads: int) -> dict[str, Any]:
    from .run_data import VOLATILE_STATISTICS

    return {**{k: statistics.get(k) for k in VOLATILE_STATISTICS}, "threads": threads}


def cmd_sweep(args: argparse.Namespace) -> int:
    from . import __version__
    from .sweep import Sweep, default_workers, describe_runs, run_sweep

    sweep = Sweep.load(args.sweep)
    outdir = Path(args.output) if args.output else default_outdir(sweep.name)
    threads = sweep.threads if args.threads_per_run is None else args.threads_per_run
    axes = ", ".join(f"{k} ({len(v)})" for k, v in sweep.axes.items())
    if args.dry_run:
        states = describe_runs(sweep, outdir)
        for run, state in states:
            print(f"{state:6s} {run.name}  {run.key[:12]}")
        todo = sum(state != "done" for _, state in states)
        print(f"{len(states)} runs over {axes}: {len(states) - todo} done, {todo} to run, in {outdir}/")
        return 0
    where = (
        f"scheduler {args.scheduler}"
        if args.scheduler
        else f"a local cluster of {args.workers or default_workers()} worker processes"
    )
    print(
        f"sensorplan {__version__}: sweep {sweep.name!r} ({args.sweep}): {len(sweep)} runs over {axes}, on {where}, "
        f"{threads} thread(s) per plan, into {outdir}/",
        flush=True,
    )
    with SweepProgress(len(sweep), sys.stdout.isatty()) as progress:
        result = run_sweep(
            sweep,
            outdir,
            scheduler=args.scheduler,
            workers=args.workers,
            threads=threads,
            progress=progress,
            figures=False if args.no_run_figures else None,
            force=args.force,
        )
    print(f"\n{len(result.done)} runs planned, {len(result.skipped)} done before, {len(result.failed)} failed")
    for law in result.analysis.cameras_law if result.analysis else []:
        pairs = ", ".join(
            f"n={n}: {f1:.3g} (c/n {law['c'] / n:.3g})" for n, f1 in zip(law["cameras"], law["best_f1"], strict=True)
        )
        print(f"best f1 per number of cameras ({law['label']}): {pairs}; log-log slope {law['slope']:.2f}")
    print(f"files in {outdir}/: " + ", ".join(sorted(result.files)))
    for name, message in result.failed.items():
        print(
            f"sensorplan: failed run {name}: {message} (traceback in {outdir / 'runs' / name / 'error.txt'})",
            file=sys.stderr,
        )
    return 1 if result.failed else 0


def cmd_plot(args: argparse.Namespace) -> int:
    from .results import redraw_figures

    outdir = Path(args.outdir)
    written = redraw_figures(outdir, force=args.force)
    print(f"redrew {len(written)} figures in {outdir}/: " + ", ".join(p.name for p in written))
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    outdir = Path(args.outdir)
    if (outdir / "sweep.json").is_file():
        from .sweep.execution import rewrite_sweep_report

        path = rewrite_sweep_report(outdir, force=args.force)
    else:
        from .results import redraw_figures

        (path,) = redraw_figures(outdir, force=args.force, report_only=True)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB): open it in a browser")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from .results import read_results
    from .trajectory import write_trajectory

    outdir = Path(args.outdir)
    data = read_results(outdir)
    data.ensure_geometry(str(outdir / "plans.json"))
    by_label = {label: i for i, label in data.labels.items()}
    plan = args.plan.upper()
    if plan in by_label:
        index = by_label[plan]
    elif args.plan.isdigit() and int(args.plan) < len(data.F):
        index = int(args.plan)
    else:
        choices = ", ".join(sorted(by_label))
        raise ValueError(f"--plan {args.plan}: not a chosen plan ({choices}) nor a front index below {len(data.F)}")
    label = data.labels.get(index, str(index))
    path = Path(args.output) if args.output else outdir / f"trajectory_{label}.{args.format}"
    write_trajectory(data.trajectory(index), path, args.format)
    print(f"plan {label}: {len(data.order[index]) + 1} waypoints (home, then the views in visiting order) -> {path}")
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    from .planner import build_problem
    from .scenario import Scenario

    scn = Scenario.load(args.scenario)
    build_problem(scn)  # the robot, the mesh and the features load and fit together
    print(json.dumps(scn.to_dict(), indent=2))
    print(f"{args.scenario}: valid", file=sys.stderr)
    return 0


def cmd_robots(args: argparse.Namespace) -> int:
    from .kinematics import Robot, bundled_robots

    for name in bundled_robots():
        robot = Robot.bundled(name)
        print(f"{name:10s} dof={robot.dof}  {robot.base_link} -> {robot.tip_link}  ({robot.urdf_path})")
    return 0


def cmd_objects(args: argparse.Namespace) -> int:
    from .scene import OBJECTS_DIR, bundled_object, bundled_objects

    for name in bundled_objects():
        mesh, features = bundled_object(name)
        size = np.ptp(np.asarray(mesh.bounds), axis=0)
        print(
            f"{name:10s} {mesh.num_triangles} triangles, {len(features)} features, "
            f"{size[0]:.3f} x {size[1]:.3f} x {size[2]:.3f} m  ({OBJECTS_DIR / (name + '.obj')})"
        )
    return 0


def _nonnegative(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def _nonnegative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (value >= 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text}")
    return value


def _positive(text: str) -> int:
    value = int(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {value}")
    return value


def _command(
    sub: argparse._SubParsersAction[argparse.ArgumentParser],
    name: str,
    help: str,
    example: str,
    func: Callable[[argparse.Namespace], int],
) -> argparse.ArgumentParser:
    p = sub.add_parser(
        name,
        help=help,
        description=f"{help[0].upper()}{help[1:]}.",
        epilog=f"example:\n  {example}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--debug", action="store_true", help="show the traceback of an error")
    p.set_defaults(func=func)
    return p


def _force_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--force",
        action="store_true",
        help="write into an OUTDIR that is not a sensorplan output, or whose files were changed by hand: "
        "sensorplan's files (front.csv, plans.json, ...) are replaced, every other file is kept",
    )


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="sensorplan",
        description=__doc__,
        epilog="example:\n  sensorplan run -o out --generations 20",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"sensorplan {__version__}")
    parser.add_argument("--debug", action="store_true", dest="debug_top", help="show the traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    run = _command(
        sub,
        "run",
        "plan a scenario and write its front, plans and figures",
        "sensorplan run my_cell.toml -o out/my_cell --seed 3 --generations 50",
        cmd_run,
    )
    run.add_argument(
        "scenario", nargs="?", metavar="SCENARIO.toml", help="scenario file (default: the bundled paper experiment)"
    )
    run.add_argument(
        "-o", "--output", metavar="OUTDIR", help="output directory (default: ./sensorplan-out/<scenario name>)"
    )
    run.add_argument("--seed", type=_nonnegative, help="random seed (default: the scenario's nsga2.seed)")
    run.add_argument("--generations", type=_positive, help="generations (default: the scenario's)")
    run.add_argument("--population", type=_positive, help="population size (default: the scenario's)")
    run.add_argument(
        "--time-limit",
        type=_nonnegative_float,
        metavar="S",
        help="stop after the last generation that ends within S seconds (default: the scenario's "
        "nsga2.time_limit; 0 = none); the summary says how many generations ran, to replay with --generations",
    )
    run.add_argument(
        "--threads",
        type=_nonnegative,
        default=0,
        help="worker threads, 0 = all cores (the result is the same for any number)",
    )
    run.add_argument(
        "--checkpoint-every",
        type=_nonnegative,
        default=0,
        metavar="K",
        help="write OUTDIR/checkpoint.bin every K generations (default 0: never)",
    )
    run.add_argument("--resume", action="store_true", help="continue the run from OUTDIR/checkpoint.bin")
    _force_option(run)

    plot = _command(
        sub, "plot", "redraw the figures of a run from its plans.json", "sensorplan plot sensorplan-out/paper", cmd_plot
    )
    plot.add_argument("outdir", metavar="OUTDIR", help="output directory of `sensorplan run`")
    _force_option(plot)

    report = _command(
        sub,
        "report",
        "write the interactive report.html of a run (or of a sweep) from its files",
        "sensorplan report sensorplan-out/paper",
        cmd_report,
    )
    report.add_argument("outdir", metavar="OUTDIR", help="output directory of `sensorplan run` or `sensorplan sweep`")
    _force_option(report)

    export = _command(
        sub,
        "export",
        "write one plan as a joint trajectory (JointTrajectory-like JSON, or CSV) a robot controller takes",
        "sensorplan export sensorplan-out/paper --plan A --format json",
        cmd_export,
    )
    export.add_argument("outdir", metavar="OUTDIR", help="output directory of `sensorplan run`")
    export.add_argument("--plan", required=True, help="a chosen plan's letter (A-F) or a front index")
    export.add_argument("--format", choices=("json", "csv"), default="json", help="file format (default: json)")
    export.add_argument(
        "-o", "--output", metavar="FILE", help="where to write (default: OUTDIR/trajectory_<plan>.<format>)"
    )

    validate = _command(
        sub,
        "validate",
        "check a scenario file and print it as resolved (every key)",
        "sensorplan validate my_cell.toml",
        cmd_validate,
    )
    validate.add_argument("scenario", metavar="SCENARIO.toml")

    sweep = _command(
        sub,
        "sweep",
        "plan every run of a sweep file on Dask and compare the settings over seeds",
        "sensorplan sweep cameras.toml -o out/cameras --workers 2",
        cmd_sweep,
    )
    sweep.add_argument(
        "sweep",
        metavar="SWEEP.toml",
        help="sweep file: a base scenario and the axes to vary (or a bundled sweep's name: cameras)",
    )
    sweep.add_argument(
        "-o",
        "--output",
        metavar="OUTDIR",
        help="output directory (default: ./sensorplan-out/<sweep name>); a rerun resumes it",
    )
    sweep.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="address of a running Dask scheduler (default: a local cluster on this machine)",
    )
    sweep.add_argument(
        "--workers", type=_positive, help="worker processes of the local cluster (default: one per core)"
    )
    sweep.add_argument(
        "--threads-per-run",
        type=_nonnegative,
        metavar="T",
        help="threads of each plan, 0 = all cores (default: the sweep file's [run].threads)",
    )
    sweep.add_argument(
        "--no-run-figures",
        action="store_true",
        help="skip each run's figures (about 2.5 s a run); the sweep's own figures are drawn",
    )
    sweep.add_argument("--dry-run", action="store_true", help="list the runs and which are done, plan nothing")
    _force_option(sweep)

    _command(sub, "robots", "list the bundled robots", "sensorplan robots", cmd_robots)
    _command(sub, "objects", "list the bundled objects", "sensorplan objects", cmd_objects)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        return _main(argv)
    finally:
        if argv is None:  # the program (not a call from Python): it ends now
            _exit_quickly()


def _main(argv: list[str] | None) -> int:
    from .scenario import ScenarioError

    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return int(args.func(args))
    except (ScenarioError, ValueError, OSError) as e:  # OSError: OUTDIR refused, the disk failing
        if args.debug or args.debug_top:
            raise
        print(f"sensorplan: error: {_one_line(str(e))}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        if args.debug or args.debug_top:
            raise
        print("sensorplan: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def _exit_quickly() -> None:
    """Every object alive now, frozen out of the collector's sight (:func:`gc.freeze`): the interpreter's
    shutdown then no longer walks them in its collections (0.1 s of the 3 s of ``sensorplan run``,
    docs/benchmarks.md). The atexit handlers still run and objects are still freed by their reference
    counts; what is left in a reference cycle is no longer collected, so its finalizers do not run.
    The program relies on none: every file it writes is written and closed before this. Only for
    the program itself (``argv`` None: the console script, ``python -m sensorplan``); a caller from
    Python passes ``argv`` and its process is left as it was."""
    import gc

    gc.freeze()


def _one_line(message: str) -> str:
    return " ".join(message.split())


if __name__ == "__main__":
    sys.exit(main())
