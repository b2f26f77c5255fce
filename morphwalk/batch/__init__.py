"""Evaluation at scale: many independent robots simulated at once (the compiled engine over robots).

- :class:`BatchSimulator` / :func:`run_batch`: N robots, each with its own commands, pushes, path
  and parameters, on all cores; results equal the single-robot :class:`morphwalk.Simulator`'s.
- :class:`RobotSpec`: the inputs of one robot; :class:`BatchResult`: per-robot results and metrics.
- :func:`run_sweep`: a sweep TOML into a tidy, resumable table (locally or on a Dask cluster).
- :func:`push_map`: push survival over direction × Δv × gait phase, with the LIPM capturability bound.
"""

from morphwalk.batch.pushmap import PushMapResult, one_step_capture_bound, push_map
from morphwalk.batch.result import BatchResult
from morphwalk.batch.robustness import InvariantReport, check_invariants
from morphwalk.batch.simulator import BatchSimulator, available_cores, run_batch
from morphwalk.batch.spec import RobotSpec
from morphwalk.batch.sweep import SweepError, SweepResult, SweepSpec, load_sweep, run_sweep
from morphwalk.engine.robots import RobotRecord

__all__ = ["BatchResult", "BatchSimulator", "InvariantReport", "PushMapResult", "RobotRecord",
           "RobotSpec", "SweepError", "SweepResult", "SweepSpec", "available_cores", "check_invariants",
           "load_sweep", "one_step_capture_bound", "push_map", "run_batch", "run_sweep"]
