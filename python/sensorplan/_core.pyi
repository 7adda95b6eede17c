# Hand-written stubs of the C++ extension. Public API lives in the sensorplan package.
__version__: str
with_openmp: bool

# --- nsga2, problems ---
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

class Problem:
    @property
    def n_var(self) -> int: ...
    @property
    def n_obj(self) -> int: ...
    @property
    def lower(self) -> NDArray[np.float64]: ...
    @property
    def upper(self) -> NDArray[np.float64]: ...
    @property
    def periodic(self) -> list[bool]: ...
    def evaluate(
        self, X: NDArray[np.float64], threads: int = 0
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...

class ParallelProblem(Problem):
    parallel_grain: int

class TestProblem(ParallelProblem):
    @property
    def name(self) -> str: ...
    def pareto_front(self, k: int = 1000) -> NDArray[np.float64]: ...

class CallableProblem(Problem):
    def __init__(
        self,
        function: Callable[..., Any],
        lower: NDArray[np.float64],
        upper: NDArray[np.float64],
        n_obj: int,
        periodic: list[bool] = ...,
    ) -> None: ...

def make_zdt(which: int, n_var: int) -> TestProblem: ...
def make_dtlz(which: int, n_var: int, n_obj: int) -> TestProblem: ...
def make_tnk() -> TestProblem: ...
def nsga2(
    problem: Problem,
    pop_size: int,
    generations: int,
    seed: int,
    crossover_prob: float,
    crossover_eta: float,
    mutation_prob: float,
    mutation_eta: float,
    threads: int,
    record_history: bool,
    checkpoint_path: str,
    checkpoint_every: int,
    resume: bool,
    checkpoint_tag: str,
    callback: Callable[..., Any] | None,
) -> dict[str, Any]: ...
def non_dominated_sort(F: NDArray[np.float64], violation: NDArray[np.float64]) -> NDArray[np.int32]: ...
def crowding_distance(F: NDArray[np.float64]) -> NDArray[np.float64]: ...
