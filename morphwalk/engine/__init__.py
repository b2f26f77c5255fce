"""The walking engine: the control step written once as scalar code over a flat per-robot state,
compiled with numba, run for one robot (:class:`morphwalk.Simulator`) or for many
(:class:`morphwalk.batch.BatchSimulator`)."""
