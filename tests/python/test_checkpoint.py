"""Checkpoints corrupted in every way are refused, none resumed, none crashing.

A real checkpoint of the planning engine (the small paper scenario, its history recorded) is cut at
every 1/64th of its length, has each of 200 single bits spread over the file flipped, and 8 random
bytes overwritten at 64 random places; each is refused with a ValueError naming the file and saying
it is corrupted (truncated files and every byte of the body are under the CRC-32). A checkpoint of
another scenario and one of the older format 1 are refused with their own messages, through the
command line too. Each case is read in this process: the reader checks the CRC-32 of the whole file
in memory before it parses anything, and parses with bounds checks, so a damaged file cannot make it
read out of bounds (the fuzz campaign, scripts/fuzz.sh, throws 100,000s more at it).
"""

from __future__ import annotations

import random
import subprocess
import sys
from pathlib import Path

import pytest

import sensorplan as sp
from sensorplan.planner import build_problem

GENERATIONS = 3


@pytest.fixture(scope="module")
def engine(small_scenario: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[object, bytes, Path]:
    """The small scenario's planning problem and a checkpoint of 3 generations of it."""
    problem, _ = build_problem(sp.Scenario.load(small_scenario))
    path = tmp_path_factory.mktemp("checkpoint") / "checkpoint.bin"
    sp.nsga2(problem, pop_size=12, generations=GENERATIONS, seed=1, record_history=True, checkpoint_path=path)
    return problem, path.read_bytes(), path


def resume(problem: object, path: Path, tag: str = "") -> sp.Nsga2Result:
    return sp.nsga2(
        problem,  # type: ignore[arg-type]
        pop_size=12,
        generations=GENERATIONS + 1,
        seed=1,
        record_history=True,
        checkpoint_path=path,
        resume=True,
        checkpoint_tag=tag,
    )


def corruptions(good: bytes) -> list[tuple[str, bytes]]:
    rng = random.Random(15)
    cases = [(f"cut at {k}/64", good[: len(good) * k // 64]) for k in range(64)]
    for i in range(200):
        bit = (len(good) * 8 - 1) * i // 199
        bad = bytearray(good)
        bad[bit // 8] ^= 1 << (bit % 8)
        cases.append((f"bit {bit} flipped", bytes(bad)))
    for _ in range(64):
        at = rng.randrange(len(good) - 8)
        bad = bytearray(good)
        bad[at : at + 8] = rng.randbytes(8)
        if bad != good:
            cases.append((f"8 bytes at {at} overwritten", bytes(bad)))
    cases.append(("a byte appended", good + b"\0"))
    return cases


def test_the_checkpoint_resumes_when_whole(engine: tuple[object, bytes, Path], tmp_path: Path) -> None:
    problem, good, _ = engine
    path = tmp_path / "checkpoint.bin"
    path.write_bytes(good)
    assert resume(problem, path).generations == GENERATIONS + 1


def test_every_corruption_is_refused(engine: tuple[object, bytes, Path], tmp_path: Path) -> None:
    problem, good, _ = engine
    path = tmp_path / "checkpoint.bin"
    cases = corruptions(good)
    assert len(cases) >= 64 + 200 + 60
    resumed, messages, unnamed = [], set(), []
    for what, content in cases:
        path.write_bytes(content)
        try:
            resume(problem, path)
        except ValueError as e:
            if str(path) not in str(e):
                unnamed.append((what, str(e)))
            messages.add(" ".join(str(e).replace(str(path), "<path>").split()))
            continue
        resumed.append(what)
    assert resumed == [], f"{len(resumed)} corrupted checkpoints resumed: {resumed[:5]}"
    assert unnamed == [], "every message names the file"
    # Refused for what they are: corrupted (CRC-32) or, cut before the version, not a checkpoint at all.
    assert all(
        "is corrupted" in m or "not a sensorplan NSGA-II checkpoint" in m or "truncated" in m for m in messages
    ), messages


def test_an_older_format_is_refused_as_such(engine: tuple[object, bytes, Path], tmp_path: Path) -> None:
    problem, good, _ = engine
    v1 = bytearray(good[:-4])  # format 1: the same layout without the CRC-32
    v1[8:12] = (1).to_bytes(4, sys.byteorder)
    path = tmp_path / "checkpoint.bin"
    path.write_bytes(bytes(v1))
    with pytest.raises(ValueError, match=r"format version 1, written by an older sensorplan.*without --resume"):
        resume(problem, path)


def test_another_scenarios_checkpoint_is_refused(engine: tuple[object, bytes, Path], tmp_path: Path) -> None:
    problem, good, _ = engine
    path = tmp_path / "checkpoint.bin"
    path.write_bytes(good)
    with pytest.raises(ValueError, match="belongs to another run"):
        resume(problem, path, tag="another scenario")


def test_the_command_line_refuses_a_corrupted_checkpoint(small_scenario: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    run = [sys.executable, "-m", "sensorplan", "run", str(small_scenario), "-o", str(out), "--threads", "1"]
    ok = subprocess.run([*run, "--generations", "4", "--checkpoint-every", "1"], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    checkpoint = out / "checkpoint.bin"
    bad = bytearray(checkpoint.read_bytes())
    bad[len(bad) // 2] ^= 0x01
    checkpoint.write_bytes(bytes(bad))
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    proc = subprocess.run([*run, "--generations", "6", "--resume"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.startswith("sensorplan: error: "), proc.stderr
    assert proc.stderr.count("\n") == 1, proc.stderr
    assert "checkpoint.bin is corrupted" in proc.stderr
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before, "nothing written"
