"""Scenario files (TOML) and the built-in scenarios shipped with morphwalk.

>>> from morphwalk.scenarios import load_scenario
>>> scenario = load_scenario("straight")            # a built-in name, a .toml file or a run directory
>>> result = scenario.simulator().run(scenario.duration_s)

See :mod:`morphwalk.scenarios.loader` for the schema.
"""

from morphwalk.scenarios.loader import (
    Outputs,
    Override,
    Scenario,
    apply_overrides,
    builtin_names,
    describe_builtins,
    load_scenario,
    loads_scenario,
    parse_override,
    parse_scenario,
)

__all__ = [
    "Outputs", "Override", "Scenario", "apply_overrides", "builtin_names", "describe_builtins", "load_scenario",
    "loads_scenario", "parse_override", "parse_scenario",
]
