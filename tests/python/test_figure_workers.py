"""The figure workers ``sensorplan run`` forks before it plans (sensorplan.figure_workers): the files
are those drawn here in one process, byte for byte; an error in a worker is raised here; no worker
outlives its run."""

from __future__ import annotations

import os
import signal
import tempfile
from pathlib import Path

import pytest

import sensorplan as sp
from sensorplan import cli, plotting
from sensorplan.figure_workers import FigureWorkers
from sensorplan.render import render_outputs
from sensorplan.results import FIGURE_OUTPUTS, RunData, read_results, write_results

pytestmark = pytest.mark.skipif(
    not hasattr(os, "fork") or len(os.sched_getaffinity(0)) < 2, reason="the workers need fork and two cores"
)


@pytest.fixture(scope="module")
def data(small_plan: sp.PlanResult) -> RunData:
    return RunData.from_result(small_plan)


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


@pytest.mark.parametrize("submitted", [True, False])
def test_the_workers_draw_the_files_drawn_here_in_one_process(
    data: RunData, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, submitted: bool
) -> None:
    workers = FigureWorkers.start()
    assert workers is not None
    for d in ("workers", "here", "tmp"):
        (tmp_path / d).mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    if submitted:
        workers.submit(data)  # drawing from now on, into a directory of their own
    written = workers.render(data, tmp_path / "workers")
    assert sorted(p.name for p in written) == sorted(FIGURE_OUTPUTS)
    assert all(p.parent == tmp_path / "workers" for p in written)
    assert not list((tmp_path / "tmp").iterdir()), "the workers' directory left behind"
    render_outputs(data, tmp_path / "here", workers=1)  # cold: no warm-up drawing before
    for name in FIGURE_OUTPUTS:
        assert (tmp_path / "workers" / name).read_bytes() == (tmp_path / "here" / name).read_bytes(), name
    assert _gone(workers._pid)


def test_sensorplan_run_draws_through_them(small_scenario: Path, tmp_path: Path, data: RunData) -> None:
    out = tmp_path / "run"
    assert cli.main(["run", str(small_scenario), "-o", str(out)]) == 0
    redrawn = read_results(out)
    render_outputs(redrawn, tmp_path, workers=1)
    for name in FIGURE_OUTPUTS:
        if not name.endswith(".html"):  # the report holds the run's timings
            assert (out / name).read_bytes() == (tmp_path / name).read_bytes(), name


@pytest.mark.parametrize("figure", ["front", "networks"])  # networks: built before the second worker forks
def test_an_error_in_a_worker_is_raised_here_and_keeps_the_old_set(
    data: RunData, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, figure: str
) -> None:
    out = tmp_path / "out"
    write_results(data, out, figures=False)
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def broken(_: RunData) -> None:
        raise RuntimeError(f"no room for the {figure}")

    monkeypatch.setitem(plotting.PLOTS, figure, broken)  # before the fork: the workers inherit it
    workers = FigureWorkers.start()
    assert workers is not None
    with pytest.raises(RuntimeError, match=f"no room for the {figure}"):
        write_results(data, out, workers=workers)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "staging left behind"
    assert _gone(workers._pid)


def test_unused_workers_end_when_closed(data: RunData) -> None:
    workers = FigureWorkers.start()
    assert workers is not None
    workers.close()
    assert _gone(workers._pid)
    workers.close()  # twice is harmless


def test_a_killed_worker_leaves_the_drawing_to_this_process(data: RunData, tmp_path: Path) -> None:
    workers = FigureWorkers.start()
    assert workers is not None
    os.kill(workers._pid, signal.SIGKILL)
    os.waitid(os.P_PID, workers._pid, os.WEXITED | os.WNOWAIT)  # dead, not yet reaped
    written = workers.render(data, tmp_path)
    assert sorted(p.name for p in written) == sorted(FIGURE_OUTPUTS)
    for name in FIGURE_OUTPUTS:
        assert (tmp_path / name).stat().st_size > 0, name
    assert _gone(workers._pid)


def test_a_failed_plan_ends_the_workers(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    started: list[FigureWorkers] = []
    real = FigureWorkers.start.__func__  # type: ignore[attr-defined]

    def start(cls: type[FigureWorkers]) -> FigureWorkers | None:
        w = real(cls)
        started.append(w)
        return w

    def infeasible(*args: object, **kwargs: object) -> None:
        raise sp.InfeasibleScenario("no plan here")

    monkeypatch.setattr(FigureWorkers, "start", classmethod(start))
    monkeypatch.setattr("sensorplan.planner.plan", infeasible)
    assert cli.main(["run", "-o", str(tmp_path / "out")]) == 2
    assert started
    assert started[0] is not None
    assert _gone(started[0]._pid)


def test_the_layout_draws_every_figure_task_once_and_the_shared_figure_after_its_build() -> None:
    """figure_workers.layout: the figures that are not built before the fork in one early share, one
    share per format of each built figure; together every task of render.TASKS but the report, once."""
    from sensorplan.figure_workers import layout
    from sensorplan.render import SHARED, TASKS

    tasks = [t for t, _ in TASKS if t[0] != "report"]
    early, late = layout(tasks)
    assert all(name not in SHARED for name, _ in early)
    assert all(len(share) == 1 and share[0][0] in SHARED for share in late)
    assert sorted([*early, *(t for share in late for t in share)]) == sorted(tasks)
    assert {name for name, _ in early} == {"front", "convergence"}
    assert [share[0] for share in late] == [("networks", ("svg",)), ("networks", ("png",))]
