"""asdplan: time-optimal AUV paths through ocean currents, from Python.

The planner of the ``asdplan`` command line (the same library, the same numbers): read a
scenario, evaluate populations of paths as numpy arrays (a vectorised fitness function for
scipy, pymoo, DEAP or evosax), plan, and fly missions.

    >>> import asdplan, numpy as np
    >>> s = asdplan.Scenario.from_file("scenarios/paper-fixed.toml")
    >>> r = s.evaluate(np.zeros((4, s.control_points, s.dims)) + 30.0)
    >>> r["reason"]
    ['collision', ...]

Every error is an :class:`AsdplanError` carrying the command line's message.
"""

from ._asdplan import (
    AsdplanError,
    EvaluationError,
    MissionResult,
    PlanError,
    PlanResult,
    Scenario,
    ScenarioError,
    mission,
    plan,
)

__all__ = [
    "AsdplanError",
    "EvaluationError",
    "MissionResult",
    "PlanError",
    "PlanResult",
    "Scenario",
    "ScenarioError",
    "mission",
    "plan",
]
