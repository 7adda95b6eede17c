"""A long fuzz campaign over every reader of outside data (scripts/fuzz.sh runs it; not in CI).

    python benchmarks/fuzz_campaign.py [--cases 330000] [--workers 2] [--minutes 15] [--out DIR]
    python benchmarks/fuzz_campaign.py --replay TARGET INDEX     # rerun one case, in this process

Targets (each a seed corpus of real files and a reader):

    urdf          URDF text: the bundled robots and a description whose links' collisions are mesh
                  files (STL binary and ASCII, OBJ, PLY, DAE beside it); Robot.from_urdf, then fk/ik
                  and RobotCollision (which loads the meshes) on what loads
    stl_ascii, stl_binary, obj, ply, dae
                  mesh files made from the bundled object; Mesh.load, then occluded() on what loads
    features_csv  the bundled feature file; Features.load
    scenario_toml the paper scenario and variants; Scenario.load, and build_problem on one in 16
    sweep_toml    the bundled sweep; Sweep.load and runs()
    checkpoint    a real checkpoint of the planning engine; nsga2(..., resume=True)
    plans_json    a real plans.json; read_results, with the run's manifest (the SHA-256 check) and with
                  a manifest made to match (so that the parser behind the check is fuzzed too)

A case is a seed mutated by a deterministic stack of byte- and token-level mutations drawn from
(target, index): any case can be replayed. Mutation-based, not coverage-guided: the readers' work is
in C++ libraries (tinyxml via urdfdom, assimp, our own checkpoint reader) not built with coverage
instrumentation here, so Python-level coverage feedback (atheris) would only steer the thin Python
layer; structure-aware mutations of real files reach the deep parser paths instead.

Outcomes: "ok" (loaded), "refused" (ValueError / OSError: the clean failure), "contained" (refused
because assimp died reading the mesh in the child process that Mesh.load runs it in: a parser bug
that would have killed the interpreter, counted apart), "finding" (any other
exception: a reader that fails with an unclear error), "crash" (the worker process died: a signal),
"hang" (a case over --case-timeout seconds). Workers are separate processes fed batches; the parent
watches them, so a crash or a hang is recorded with its input (in --out) and the campaign goes on.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import random
import re
import select
import struct
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

TARGETS = [
    "urdf",
    "stl_ascii",
    "stl_binary",
    "obj",
    "ply",
    "dae",
    "features_csv",
    "scenario_toml",
    "sweep_toml",
    "checkpoint",
    "plans_json",
]
SUFFIX = {
    "urdf": ".urdf",
    "stl_ascii": ".stl",
    "stl_binary": ".stl",
    "obj": ".obj",
    "ply": ".ply",
    "dae": ".dae",
    "features_csv": ".csv",
    "scenario_toml": ".toml",
    "sweep_toml": ".toml",
    "checkpoint": ".bin",
    "plans_json": ".json",
}
NASTY = [
    b"",
    b"nan",
    b"inf",
    b"-inf",
    b"1e308",
    b"-1e308",
    b"1e-320",
    b"0",
    b"-0",
    b"-1",
    b"4294967296",
    b"18446744073709551617",
    b"999999999999999999999999",
    b"abc",
    b"\x00",
    b"\xff\xfe",
    b"<",
    b"&amp;",
    b'"',
    b"[",
    b"{",
    b"1..100000000",
    b"../../etc/passwd",
    b"/dev/zero",
    b"package://x/y.stl",
    b"1 2 3 4 5 6 7 8 9",
]
TOKEN = re.compile(rb"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?|\"[^\"\n]{0,40}\"|[A-Za-z_]+")


# -- mutations ------------------------------------------------------------------------------------
def mutate(seed: bytes, rng: random.Random, others: list[bytes]) -> bytes:
    data = bytearray(seed)
    for _ in range(rng.choice((1, 1, 2, 3, 4, 8))):
        op = rng.randrange(10)
        n = len(data)
        if op == 0 and n:  # flip bits
            for _ in range(rng.randint(1, 4)):
                i = rng.randrange(n)
                data[i] ^= 1 << rng.randrange(8)
        elif op == 1 and n:  # an interesting byte or word
            i = rng.randrange(n)
            v = rng.choice([0, 1, 0x7F, 0x80, 0xFF, 0xFFFFFFFF, 0x7FFFFFFF, 0x80000000, 2**64 - 1])
            width = rng.choice((1, 4, 8))
            data[i : i + width] = (v & (2 ** (8 * width) - 1)).to_bytes(width, "little")
        elif op == 2 and n:  # cut
            i = rng.randrange(n)
            del data[i : i + rng.choice((1, 8, 64, n))]
        elif op == 3 and n:  # duplicate a block
            i = rng.randrange(n)
            block = data[i : i + rng.randint(1, 256)]
            data[i:i] = block * rng.choice((1, 2, 16))
        elif op == 4:  # insert random bytes
            i = rng.randrange(n + 1)
            data[i:i] = rng.randbytes(rng.randint(1, 32))
        elif op == 5 and others:  # splice with another seed
            other = rng.choice(others)
            i, j = rng.randrange(n + 1), rng.randrange(len(other) + 1)
            data = data[:i] + other[j:]
        elif op in (6, 7, 8):  # a token (number, string, word) replaced by a nasty one
            spans = [m.span() for m in TOKEN.finditer(bytes(data[:20000]))]
            if spans:
                a, b = rng.choice(spans)
                data[a:b] = rng.choice(NASTY)
        elif op == 9 and n:  # truncate
            del data[rng.randrange(n) :]
    return bytes(data)


# -- seeds ----------------------------------------------------------------------------------------
def _mesh_arrays() -> tuple[Any, Any]:
    import numpy as np

    import sensorplan as sp

    mesh, _ = sp.bundled_object()
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def stl_ascii(V: Any, F: Any) -> bytes:
    out = ["solid part"]
    for f in F:
        out.append("facet normal 0 0 0\n outer loop")
        out += [f"  vertex {V[i][0]:.6g} {V[i][1]:.6g} {V[i][2]:.6g}" for i in f]
        out.append(" endloop\nendfacet")
    return ("\n".join(out) + "\nendsolid part\n").encode()


def stl_binary(V: Any, F: Any) -> bytes:
    body = b"".join(struct.pack("<12fH", 0, 0, 0, *V[f[0]], *V[f[1]], *V[f[2]], 0) for f in F)
    return b"\0" * 80 + struct.pack("<I", len(F)) + body


def obj(V: Any, F: Any) -> bytes:
    return (
        "".join(f"v {x:.6g} {y:.6g} {z:.6g}\n" for x, y, z in V)
        + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in F)
    ).encode()


def ply(V: Any, F: Any) -> bytes:
    head = (
        f"ply\nformat ascii 1.0\nelement vertex {len(V)}\nproperty float x\nproperty float y\nproperty float z\n"
        f"element face {len(F)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    return (
        head + "".join(f"{x:.6g} {y:.6g} {z:.6g}\n" for x, y, z in V) + "".join(f"3 {a} {b} {c}\n" for a, b, c in F)
    ).encode()


def dae(V: Any, F: Any) -> bytes:
    pos = " ".join(f"{v:.6g}" for v in V.ravel())
    idx = " ".join(str(i) for i in F.ravel())
    return f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries><geometry id="g" name="g"><mesh>
    <source id="p"><float_array id="pa" count="{V.size}">{pos}</float_array>
      <technique_common><accessor source="#pa" count="{len(V)}" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="{len(F)}"><input semantic="VERTEX" source="#v" offset="0"/><p>{idx}</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node></visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
""".encode()


def small_mesh(V: Any, F: Any, k: int = 120) -> tuple[Any, Any]:
    """The first k triangles of the object, re-indexed (small seeds mutate faster)."""
    import numpy as np

    F = F[:k]
    used, inverse = np.unique(F.ravel(), return_inverse=True)
    return V[used], inverse.reshape(F.shape)


def mesh_description(work: Path) -> bytes:
    """The bundled UR5 with every link's collision shapes replaced by mesh files beside the URDF (one
    format per link, scaled to the link): a description with meshes, as real ones come."""
    from sensorplan.kinematics import data_path

    V, F = small_mesh(*_mesh_arrays(), k=400)
    writers = [("stl", stl_binary), ("stl", stl_ascii), ("obj", obj), ("ply", ply), ("dae", dae)]
    for i, (ext, write) in enumerate(writers):
        (work / f"link{i}.{ext}").write_bytes(write(V, F))
    text = data_path("robots", "ur5.urdf").read_text()
    count = 0

    def to_mesh(m: re.Match[str]) -> str:
        nonlocal count
        i = count % len(writers)
        count += 1
        return f'<geometry>\n        <mesh filename="link{i}.{writers[i][0]}" scale="2 2 2"/>\n      </geometry>'

    text = re.sub(r"<geometry>\s*<(?:cylinder|box|sphere)[^>]*/>\s*</geometry>", to_mesh, text)
    assert count > 0
    assert "<mesh" in text
    return text.encode()


def seeds(target: str, work: Path) -> list[bytes]:
    from sensorplan.kinematics import data_path

    V, F = small_mesh(*_mesh_arrays())
    if target == "urdf":
        return [
            data_path("robots", "puma560.urdf").read_bytes(),
            data_path("robots", "ur5.urdf").read_bytes(),
            mesh_description(work),
        ]
    if target in ("stl_ascii", "stl_binary", "obj", "ply", "dae"):
        return [globals()[target](V, F), globals()[target](*small_mesh(V, F, 12))]
    if target == "features_csv":
        text = data_path("objects", "bracket_features.csv").read_bytes()
        return [text, b"\n".join(text.splitlines()[:6]) + b"\n"]
    if target == "scenario_toml":
        paper = data_path("scenarios", "paper.toml").read_bytes()
        small = b'name = "small"\n\n[nsga2]\npopulation = 8\ngenerations = 1\n'
        return [paper, small, small + b"\n[network]\ncameras = 3\nmin_views = 2\n"]
    if target == "sweep_toml":
        return [data_path("sweeps", "cameras.toml").read_bytes()]
    if target == "checkpoint":
        return [_checkpoint_seed(work)]
    if target == "plans_json":
        return [_plans_seed(work)]
    raise ValueError(target)


_CTX: dict[str, Any] = {}


def _planning_problem() -> Any:
    if "problem" not in _CTX:
        import sensorplan as sp
        from sensorplan.planner import build_problem

        scn = sp.Scenario.from_dict({"name": "fuzz", "nsga2": {"population": 8, "generations": 2}})
        _CTX["problem"] = build_problem(scn)[0]
    return _CTX["problem"]


def _checkpoint_seed(work: Path) -> bytes:
    import sensorplan as sp

    path = work / "seed-checkpoint.bin"
    sp.nsga2(_planning_problem(), pop_size=8, generations=2, seed=1, record_history=True, checkpoint_path=path)
    return path.read_bytes()


def _plans_seed(work: Path) -> bytes:
    import sensorplan as sp
    from sensorplan.results import write_results

    # population 8 for 2 generations no longer finds a plan meeting data sufficiency (the survey's
    # repair since): 16 for 3 does
    scn = sp.Scenario.from_dict({"name": "fuzz", "nsga2": {"population": 16, "generations": 3}})
    out = work / "seed-run"
    write_results(sp.plan(scn, threads=1), out, figures=False)
    return (out / "plans.json").read_bytes()


# -- the readers ----------------------------------------------------------------------------------
def run_case(target: str, path: Path, index: int) -> str:
    """Read ``path`` with the target's reader: "ok" or "refused"; anything else raises."""
    import numpy as np

    import sensorplan as sp

    try:
        if target == "urdf":
            robot = sp.Robot.from_urdf(path)
            q = (np.asarray(robot.lower) + np.asarray(robot.upper)) / 2
            robot.ik(robot.fk(q))
            if "scene" not in _CTX:
                mesh, features = sp.bundled_object()
                _CTX["scene"] = sp.Scene(mesh, features, sp.Environment(), 80.0, 0.0)
            sp.RobotCollision(robot, _CTX["scene"]).in_collision(q)
        elif target in ("stl_ascii", "stl_binary", "obj", "ply", "dae"):
            mesh = sp.Mesh.load(path)
            lo, hi = np.asarray(mesh.bounds)
            mesh.occluded(np.array([lo - 1.0, hi + 1.0]), np.array([hi + 1.0, lo - 1.0]))
        elif target == "features_csv":
            sp.Features.load(path)
        elif target == "scenario_toml":
            scn = sp.Scenario.load(path)
            if index % 16 == 0:
                from sensorplan.planner import build_problem

                build_problem(scn)
        elif target == "sweep_toml":
            from sensorplan.sweep import Sweep

            Sweep.load(path).runs()
        elif target == "checkpoint":
            sp.nsga2(
                _planning_problem(),
                pop_size=8,
                generations=3,
                seed=1,
                record_history=True,
                checkpoint_path=path,
                resume=True,
            )
        elif target == "plans_json":
            from sensorplan.outdir import MANIFEST_NAME, write_manifest
            from sensorplan.results import read_results

            d = path.parent / "run"
            d.mkdir(exist_ok=True)
            os.replace(path, d / "plans.json")
            if index % 8 == 0 and "manifest" in _CTX:  # the run's own manifest: the SHA-256 must refuse
                (d / MANIFEST_NAME).write_bytes(_CTX["manifest"])
            else:
                write_manifest(d, "run", ["plans.json"])
            read_results(d)
    except (ValueError, OSError) as e:  # ScenarioError, SweepError, FileNotFoundError, OutputError among them
        # assimp died in the child process that reads meshes (mesh.cpp): refused, and counted apart
        return "contained" if "reader died on it" in str(e) else "refused"
    return "ok"


# -- a worker: cases of one target, one line per case on stdout -------------------------------------
def worker(target: str, start: int, count: int, work: Path) -> None:
    corpus = seeds(target, work)
    if target == "plans_json":
        from sensorplan.outdir import MANIFEST_NAME

        _CTX["manifest"] = (work / "seed-run" / MANIFEST_NAME).read_bytes()
    out = sys.stdout
    path = work / f"case{SUFFIX[target]}"
    for index in range(start, start + count):
        rng = random.Random(f"{target}:{index}")
        data = mutate(rng.choice(corpus), rng, corpus)
        path.write_bytes(data)
        out.write(f"start {index}\n")
        out.flush()
        try:
            outcome = run_case(target, path, index)
        except Exception as e:
            where = traceback.extract_tb(e.__traceback__)[-1]
            outcome = f"finding {type(e).__name__}: {str(e)[:200]!r} at {Path(where.filename).name}:{where.lineno}"
        if outcome == "ok" and target == "checkpoint" and data not in corpus:
            outcome = "finding a changed checkpoint resumed"
        out.write(f"done {index} {outcome}\n")
        out.flush()


# -- the campaign ---------------------------------------------------------------------------------
class Job:
    def __init__(self, target: str, start: int, count: int, work: Path) -> None:
        self.target, self.start, self.count, self.work = target, start, count, work
        self.proc = subprocess.Popen(
            [sys.executable, __file__, "--worker", target, str(start), str(count), str(work)],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
        )
        assert self.proc.stdout is not None
        self.buf = b""
        self.current: int | None = None
        self.started = time.monotonic()
        self.next_index = start

    def fileno(self) -> int:
        assert self.proc.stdout is not None
        return self.proc.stdout.fileno()


def campaign(args: argparse.Namespace) -> dict[str, Any]:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    targets = args.targets or TARGETS
    per_target = args.cases // len(targets)
    todo: collections.deque[tuple[str, int, int]] = collections.deque()
    batch = args.batch
    for k in range(0, per_target, batch):
        for t in targets:
            todo.append((t, k, min(batch, per_target - k)))
    counts: dict[str, collections.Counter[str]] = {t: collections.Counter() for t in targets}
    findings: dict[str, list[str]] = collections.defaultdict(list)
    crashes: list[str] = []
    hangs: list[str] = []
    broken: list[str] = []
    jobs: list[Job] = []
    t0 = time.monotonic()
    deadline = t0 + 60 * args.minutes
    works = [Path(tempfile.mkdtemp(prefix=f"sensorplan-fuzz-{w}-")) for w in range(args.workers)]
    free = list(works)

    def record_input(job: Job, kind: str, index: int) -> None:
        src = job.work / f"case{SUFFIX[job.target]}"
        if job.target == "plans_json":
            src = job.work / "run" / "plans.json"
        dst = out / f"{kind}-{job.target}-{index}{SUFFIX[job.target]}"
        if src.exists():
            dst.write_bytes(src.read_bytes())

    def give_up_case(job: Job, kind: str) -> None:
        """Count and keep the case that crashed or hung its worker; the batch's rest goes back in line."""
        assert job.current is not None
        counts[job.target][kind] += 1
        record_input(job, kind, job.current)
        rest_start = job.current + 1
        left = job.start + job.count - rest_start
        if left > 0:
            todo.appendleft((job.target, rest_start, left))

    while (todo or jobs) and time.monotonic() < deadline:
        while todo and free:
            t, s, c = todo.popleft()
            jobs.append(Job(t, s, c, free.pop()))
        ready, _, _ = select.select(jobs, [], [], 1.0)
        now = time.monotonic()
        for job in list(jobs):
            if job in ready:
                assert job.proc.stdout is not None
                chunk = os.read(job.fileno(), 65536)
                job.buf += chunk
                *lines, job.buf = job.buf.split(b"\n")
                for line in lines:
                    word, index, *rest = line.decode().split(" ", 2)
                    if word == "start":
                        job.current, job.started = int(index), now
                    else:
                        job.current, job.next_index = None, int(index) + 1
                        outcome = rest[0]
                        counts[job.target][outcome.split(" ")[0]] += 1
                        if outcome.startswith("finding"):
                            findings[job.target].append(f"{index}: {outcome[8:]}")
                            if len(findings[job.target]) <= 20:
                                record_input(job, "finding", int(index))
                if chunk:
                    continue
                # End of output: the worker finished its batch, or died.
                rc = job.proc.wait()
                if rc != 0 and job.current is not None:
                    crashes.append(f"{job.target} case {job.current}: exit status {rc}")
                    give_up_case(job, "crash")
                elif rc != 0 and job.next_index == job.start:  # died before its first case: its seeds
                    broken.append(f"{job.target}: a worker died before its first case, exit status {rc}")
                jobs.remove(job)
                free.append(job.work)
            elif job.current is not None and now - job.started > args.case_timeout:
                job.proc.kill()
                job.proc.wait()
                hangs.append(f"{job.target} case {job.current}: over {args.case_timeout} s")
                give_up_case(job, "hang")
                jobs.remove(job)
                free.append(job.work)
    for job in jobs:
        job.proc.kill()
    seconds = time.monotonic() - t0
    total = sum(sum(c.values()) for c in counts.values())
    report = {
        "cases": total,
        "seconds": round(seconds, 1),
        "cases_per_second": round(total / seconds, 1),
        "workers": args.workers,
        "crashes": crashes,
        "hangs": hangs,
        "broken": sorted(set(broken)),
        "per_target": {t: dict(c) for t, c in counts.items()},
        "findings": {t: f[:20] for t, f in findings.items()},
        "finished": not todo,
    }
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    return report


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1] == "--worker":
        target, start, count, work = sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), Path(sys.argv[5])
        worker(target, start, count, work)
        return 0
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--cases", type=int, default=330_000, help="cases over all targets (about 10 min on 2 cores)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.add_argument("--minutes", type=float, default=15.0, help="stop after this long whatever is left")
    p.add_argument("--batch", type=int, default=1000, help="cases per worker process")
    p.add_argument("--case-timeout", type=float, default=20.0, help="seconds before a case counts as a hang")
    p.add_argument("--targets", nargs="+", choices=TARGETS, help="only these targets (default: all)")
    p.add_argument("--out", default="fuzz-out", help="directory for report.json and the inputs of findings")
    p.add_argument("--replay", nargs=2, metavar=("TARGET", "INDEX"), help="rerun one case here, with its traceback")
    args = p.parse_args()
    if args.replay:
        target, index = args.replay[0], int(args.replay[1])
        work = Path(tempfile.mkdtemp(prefix="sensorplan-fuzz-replay-"))
        corpus = seeds(target, work)
        rng = random.Random(f"{target}:{index}")
        path = work / f"case{SUFFIX[target]}"
        path.write_bytes(mutate(rng.choice(corpus), rng, corpus))
        print(f"{path}: {run_case(target, path, index)}")
        return 0
    report = campaign(args)
    print(json.dumps({k: v for k, v in report.items() if k != "findings"}, indent=2))
    for t, f in report["findings"].items():
        print(f"findings in {t}: {len(f)} (first: {f[0]})")
    return 1 if report["crashes"] or report["hangs"] or report["broken"] else 0


if __name__ == "__main__":
    sys.exit(main())
