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

import os as _os
import tempfile as _tempfile

# Mesa's Vulkan drivers print "error: XDG_RUNTIME_DIR is invalid or not set" for every
# device opened where the variable is unset (a headless machine, a CI job); the command line
# gives itself a private folder then, and so does the module, so that importing prints
# nothing.
if not _os.environ.get("XDG_RUNTIME_DIR"):
    _os.environ["XDG_RUNTIME_DIR"] = _tempfile.mkdtemp(prefix="asdplan-runtime-")

from ._asdplan import (  # noqa: E402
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
