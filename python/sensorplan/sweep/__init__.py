"""Sweeps: many plans over the Cartesian product of scenario settings, run on Dask, then compared.

A sweep file (TOML) names a base scenario and the axes to vary::

    name = "cameras"
    base = "my_scenario.toml"          # optional, relative to this file; absent: the paper experiment
    [axes]
    "network.cameras" = [2, 4, 6, 8, 12]
    "nsga2.seed" = "1..10"              # an inclusive integer range, or a list
    [run]
    threads = 1                         # threads of each plan
    figures = true                      # each run's figures (as `sensorplan run`); false saves ~2.5 s a run

Every run is an ordinary plan of the base scenario with one value of every axis. Runs go to a
``distributed`` cluster (a LocalCluster of one single-threaded worker process per core by default,
or an existing scheduler), one task per run; each task plans and writes its run directory itself, so
finished runs are on disk as soon as they finish and a killed sweep resumes where it stopped.

``OUTDIR`` after a sweep::

    sweep.json          the sweep as expanded: axes, and every run's name, key and axis values
    runs/<name>/        what ``sensorplan run`` writes, plus run.json (key and axis values, written last)
                        or error.txt (the traceback of a failed run)
    failures.json       the failed runs: name, key, axis values, one-line error
    fronts.csv          every front plan of every finished run, with its run's axis values
    runs.csv            per run: status, front size, hypervolume
    attainment.csv      per setting: the 25/50/75 % attainment surfaces of its runs' fronts over seeds
    hypervolume.csv     per setting: hypervolume over seeds (mean, std, quartiles)
    cameras_law.csv     with a network.cameras axis: the best f1 per number of cameras and its c/n fit
    fronts.png/.svg, hypervolume.png/.svg   the figures

A run's identity is its key: the SHA-256 of its resolved scenario (``Scenario.to_dict()``, keys
sorted). A run is done when its run.json holds that key and its plans.json reads back; anything else
is planned (again) on the next ``run_sweep`` of the same OUTDIR.

A *setting* is one combination of every axis but ``nsga2.seed``, which is the replicate axis: the
attainment surfaces and the spread of the hypervolume are taken over the seeds of a setting.
"""

from __future__ import annotations

from .analysis import (
    PERCENTILES,
    SEED_AXIS,
    Analysis,
    RunFront,
    Setting,
    analyse,
    attainment_surfaces,
    front_hypervolume,
    fronts_table,
    hv_space,
)
from .execution import (
    CONNECT_TIMEOUT,
    SweepProgress,
    SweepResult,
    default_workers,
    describe_runs,
    plan_run,
    run_sweep,
    write_sweep_record,
)
from .layout import ERROR_FILE, FORMAT, RUN_FILE, SWEEP_FILE, finished_results, is_done, run_dir, write_atomic
from .spec import Sweep, SweepError, SweepRun, bundled_sweeps, scenario_key, value_text

__all__ = [
    "CONNECT_TIMEOUT",
    "ERROR_FILE",
    "FORMAT",
    "PERCENTILES",
    "RUN_FILE",
    "SEED_AXIS",
    "SWEEP_FILE",
    "Analysis",
    "RunFront",
    "Setting",
    "Sweep",
    "SweepError",
    "SweepProgress",
    "SweepResult",
    "SweepRun",
    "analyse",
    "attainment_surfaces",
    "bundled_sweeps",
    "default_workers",
    "describe_runs",
    "finished_results",
    "front_hypervolume",
    "fronts_table",
    "hv_space",
    "is_done",
    "plan_run",
    "run_dir",
    "run_sweep",
    "scenario_key",
    "value_text",
    "write_atomic",
    "write_sweep_record",
]
