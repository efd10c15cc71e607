"""Type stubs of the compiled module (python/src/lib.rs)."""

from os import PathLike
from typing import Any, Literal, Optional, TypedDict, Union

import numpy as np
import numpy.typing as npt

Backend = Literal["auto", "cpu", "gpu"]
SchemeName = Literal["fs", "cc", "asd", "open"]
Objective = str
"""An ensemble's statistic (MODEL.md §20): "mean", "worst", "pQ" or "cvarQ", Q in 1..99."""

class AsdplanError(Exception):
    """Every error asdplan raises; the message is the command line's."""

class ScenarioError(AsdplanError):
    """A scenario file (or TOML text) that does not validate, naming the file and key."""

class EvaluationError(AsdplanError):
    """Paths or genes of the wrong shape or values, or a backend that cannot run."""

class PlanError(AsdplanError):
    """A plan or mission that cannot run as asked."""

class _EnsembleKeys(TypedDict, total=False):
    members_s: npt.NDArray[np.float64]
    """An ensemble's (P, M): each member's arrival, NaN where undefined."""
    member: list[Optional[int]]
    """An ensemble's first member a path fails in, None where it is feasible in all."""

class Evaluated(_EnsembleKeys):
    cost_s: npt.NDArray[np.float64]
    """Travel time where feasible, NaN elsewhere."""
    feasible: npt.NDArray[np.bool_]
    travel_time_s: npt.NDArray[np.float64]
    """NaN where undefined (current too strong, land, too steep)."""
    reason: list[Optional[str]]
    """None where feasible, else MODEL.md §14's reason."""

class Scenario:
    """A validated scenario (MODEL.md §13). Keeps one evaluator per backend, made at its
    first use and reused by every later call (GPU buffers included)."""

    @staticmethod
    def from_file(path: Union[str, PathLike[str]]) -> Scenario: ...
    @staticmethod
    def from_toml(text: str, path: str = "scenario.toml") -> Scenario: ...
    @property
    def name(self) -> str: ...
    @property
    def dims(self) -> int:
        """2, or 3 for a 3-D scenario (MODEL.md §19)."""
    @property
    def control_points(self) -> int: ...
    @property
    def knots(self) -> int: ...
    @property
    def degree(self) -> int: ...
    @property
    def speed_mps(self) -> float: ...
    @property
    def start(self) -> tuple[float, float]: ...
    @property
    def goal(self) -> tuple[float, float]: ...
    @property
    def domain(self) -> tuple[float, float]:
        """(width, height) in cells."""
    @property
    def cell_size_m(self) -> float: ...
    @property
    def depth_m(self) -> Optional[float]: ...
    @property
    def obstacles(self) -> int: ...
    @property
    def vortices(self) -> int: ...
    @property
    def gridded(self) -> bool: ...
    @property
    def straight_distance_m(self) -> float: ...
    def evaluate(
        self,
        control_points: npt.NDArray[np.float64],
        backend: Backend = "auto",
        objective: Optional[Objective] = None,
    ) -> Evaluated:
        """Paths of shape (P, m, dims) in cells (z in metres), read in place when
        C-contiguous float64; the GIL is released while they are evaluated. On an ensemble
        the cost is `objective`'s over the members (default "mean")."""
    def gene_bounds(
        self, scheme: SchemeName = "asd", per_annulus: int = 1
    ) -> npt.NDArray[np.float64]:
        """(genes, 2): each gene's lo, hi (MODEL.md §7); equal bounds fix a gene."""
    def evaluate_genes(
        self,
        genes: npt.NDArray[np.float64],
        scheme: SchemeName = "asd",
        per_annulus: int = 1,
        backend: Backend = "auto",
        objective: Optional[Objective] = None,
    ) -> Evaluated:
        """Genes of shape (P, 2m) (3m in 3-D) through the scheme's map (MODEL.md §7)."""

class PlanResult:
    @property
    def best_cost_s(self) -> Optional[float]: ...
    @property
    def feasible(self) -> bool: ...
    @property
    def reason(self) -> Optional[str]: ...
    @property
    def control_points(self) -> npt.NDArray[np.float64]:
        """(m, dims), cells (z in metres)."""
    @property
    def path(self) -> npt.NDArray[np.float64]:
        """(n, 3): x_m, y_m, t_s."""
    @property
    def depths_m(self) -> Optional[list[float]]: ...
    @property
    def gap(self) -> Optional[dict[str, Any]]: ...
    @property
    def evaluations(self) -> int: ...
    @property
    def wall_s(self) -> float: ...
    def to_dict(self) -> dict[str, Any]:
        """result.json, as json.loads reads it."""

def plan(
    scenario: Scenario,
    seed: int = 0,
    backend: Backend = "auto",
    *,
    budget: Optional[int] = None,
    algo: Optional[Literal["ga", "qpso", "cmaes"]] = None,
    scheme: Optional[SchemeName] = None,
    per_annulus: int = 1,
    population: Optional[int] = None,
    iterations: Optional[int] = None,
    baseline: bool = True,
    clearance_m: Optional[float] = None,
    objective: Optional[Objective] = None,
) -> PlanResult:
    """The CLI's `plan` with the same defaults: plan(s, seed=1) is `asdplan plan FILE --seed 1`."""

class MissionResult:
    @property
    def succeeded(self) -> bool: ...
    @property
    def failure(self) -> Optional[str]: ...
    @property
    def executed_time_s(self) -> Optional[float]: ...
    @property
    def track(self) -> npt.NDArray[np.float64]:
        """(n, 3): x_cells, y_cells, t_s (truth times)."""
    @property
    def track_depths_m(self) -> Optional[list[float]]: ...
    @property
    def once_executed_time_s(self) -> Optional[float]: ...
    @property
    def plans(self) -> list[dict[str, Any]]: ...
    def to_dict(self) -> dict[str, Any]:
        """mission.json, as json.loads reads it."""

def mission(
    forecast: Scenario,
    truth: Scenario,
    replan_every_s: Optional[float] = None,
    seed: int = 0,
    backend: Backend = "auto",
    *,
    budget: Optional[int] = None,
    baseline: bool = True,
) -> MissionResult:
    """MODEL.md §16: plan on the forecast, fly in the truth, re-plan every replan_every_s."""
