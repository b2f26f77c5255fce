"""Scenario files: the schema, every mistake a user can make, overrides and the resolved round trip."""

from __future__ import annotations

import inspect
import itertools
import math
import tomllib
from pathlib import Path

import pytest

from morphwalk import Command, ScenarioError
from morphwalk.scenarios import (
    Override,
    builtin_names,
    describe_builtins,
    load_scenario,
    loads_scenario,
    parse_override,
)
from morphwalk.scenarios.loader import _PATH_TYPES

BUILTINS = {"stand", "step-in-place", "straight", "backward", "arc-left", "arc-right", "figure-eight", "slalom",
            "side-step", "sim-a", "sim-b", "stop-from-speed", "push-reflex", "push-standing"}


def _error(text: str, **kwargs: object) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        loads_scenario(text, file="bad.toml", **kwargs)  # type: ignore[arg-type]
    return info.value


def test_builtins_are_all_there_with_one_line_descriptions() -> None:
    """The fourteen built-ins ship as package data, each with a one-line description."""
    assert set(builtin_names()) == BUILTINS
    for row in describe_builtins():
        assert row["description"] and "\n" not in row["description"], row
        assert row["duration_s"] > 0


@pytest.mark.parametrize("name", sorted(BUILTINS))
def test_resolved_builtin_round_trips(name: str) -> None:
    """The resolved TOML of a built-in reads back to the same resolved scenario."""
    scenario = load_scenario(name)
    text = scenario.to_toml("a header\nof two lines")
    assert text.startswith("# a header\n# of two lines\n")
    again = loads_scenario(text, file="scenario.toml")
    assert again.to_dict() == scenario.to_dict()
    data = tomllib.loads(text)
    assert data["commands"]["type"] == "schedule"
    assert set(data["parameters"]) == {"controller", "robot", "limits", "simulation"}
    assert data["parameters"]["controller"]["q_w"] == 1.5


def test_path_defaults_match_the_core_builders() -> None:
    """The defaults the loader fills in are those of the path constructors."""
    for kind, (builder, defaults) in _PATH_TYPES.items():
        signature = inspect.signature(builder)
        for key, default in defaults.items():
            core_default = signature.parameters[key].default
            if default is ...:
                assert core_default is inspect.Parameter.empty, (kind, key)
            elif isinstance(core_default, tuple):
                assert list(core_default) == default, (kind, key)
            else:
                assert core_default == default, (kind, key)


def test_sim_a_expands_random_commands_reproducibly() -> None:
    """Simulation A: random speeds in [-0.1, 0.3], curvatures in [-2, 2], every 1-3 s, then a stop at 32 s."""
    scenario = load_scenario("sim-a")
    entries = scenario.commands.to_list()
    assert len(entries) >= 10
    moving = entries[:-1]
    assert all(-0.1 <= e["speed"] <= 0.3 and -2.0 <= e["curvature"] <= 2.0 for e in moving)
    gaps = [b["time_s"] - a["time_s"] for a, b in itertools.pairwise(moving)]
    assert all(1.0 <= g <= 3.0 for g in gaps)
    assert entries[-1] == {"time_s": 32.0, "speed": 0.0, "curvature": 0.0, "step": False}
    assert load_scenario("sim-a").commands.to_list() == entries
    other = load_scenario("sim-a", [Override("seed", 7, "--seed")]).commands.to_list()
    assert other != entries


def test_sim_b_pushes_every_five_seconds() -> None:
    """Simulation B: a push of Δv in [0.1, 0.3] m/s in a random direction every 5 s, compared with no pushes."""
    scenario = load_scenario("sim-b")
    mass = scenario.parameters.robot.mass_kg
    assert [p.start_s for p in scenario.pushes] == [5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0]
    assert all(0.1 <= p.velocity_change(mass) <= 0.3 for p in scenario.pushes)
    assert len({round(p.direction_rad, 3) for p in scenario.pushes}) == len(scenario.pushes)
    assert scenario.outputs.compare_unpushed


def test_full_schema_example() -> None:
    """Every section of the schema is read into the scenario."""
    scenario = loads_scenario("""
        name = "demo"
        description = "all sections"
        duration_s = 12
        seed = 3
        [parameters.controller]
        q_w = 1.2
        [parameters.simulation]
        log_every = 2
        [commands]
        entries = [{time_s = 0, speed = 0.2, omega = 0.1}, {time_s = 5, step = true}, {time_s = 8, step = false}]
        [[pushes]]
        start_s = 2.0
        delta_v_m_s = 0.2
        direction_deg = 90
        [[pushes]]
        start_s = 1.0
        force_n = 5.0
        duration_s = 0.2
        [initial_pose]
        x_m = 1.0
        heading_rad = 0.5
        [outputs]
        video = false
        fps = 30
        speedup = 2
    """, file="demo.toml")
    assert (scenario.name, scenario.duration_s, scenario.seed) == ("demo", 12.0, 3)
    assert scenario.parameters.controller.q_w == 1.2
    assert scenario.parameters.simulation.log_every == 2
    assert scenario.commands(0.0) == Command(speed=0.2, curvature=0.5)
    assert scenario.commands(6.0) == Command(step=True)
    assert [p.start_s for p in scenario.pushes] == [1.0, 2.0]
    assert scenario.pushes[1].direction_rad == pytest.approx(math.pi / 2)
    assert scenario.pushes[1].velocity_change(6.0) == pytest.approx(0.2)
    assert scenario.initial_pose == (1.0, 0.0, 0.5)
    assert (scenario.outputs.video, scenario.outputs.fps, scenario.outputs.speedup) == (False, 30, 2.0)


def test_given_paths_of_every_type_build() -> None:
    """curvature, polyline, figure-eight and slalom paths are built with their defaults filled in."""
    cases = {
        "curvature": 'arc_length_m = [0, 1, 2]\ncurvature_1_m = [0, 1, 0]',
        "polyline": 'points = [[0, 0], [1, 0], [1, 1]]',
        "figure-eight": 'radius_m = 0.6',
        "slalom": 'periods = 2',
    }
    for kind, body in cases.items():
        scenario = loads_scenario(f'[commands]\nentries = [{{time_s = 0, speed = 0.2}}]\n[path]\ntype = "{kind}"\n'
                                  f'{body}\n', file="p.toml")
        assert scenario.path_spec is not None and scenario.path_spec["type"] == kind
        assert scenario.build_path() is not scenario.build_path()     # a fresh path for each run
        assert scenario.build_path().length_m > 1.0
        assert set(scenario.path_spec) == {"type", *_PATH_TYPES[kind][1]}


BAD_CASES = [
    # (toml, key, words in the reason)
    ("durations_s = 3", "durations_s", ["unknown key 'durations_s'", "did you mean 'duration_s'"]),
    ("[parameters.control]\nq_w = 1", "parameters.control", ["unknown key 'control'", "did you mean 'controller'"]),
    ("[parameters.controller]\nq_ww = 1", "parameters.controller.q_ww", ["did you mean 'q_w'"]),
    ("duration_s = 'long'", "duration_s", ["must be a number", "'long'"]),
    ("duration_s = -2", "duration_s", ["-2", "out of range", "> 0"]),
    ("seed = 1.5", "seed", ["must be an integer"]),
    ("name = 3", "name", ["must be a string"]),
    ("[parameters.controller]\nq_w = -1.0", "parameters.controller.q_w", ["-1 is out of range", "(0, 100]"]),
    ("[parameters.controller]\nq_w = 'x'", "parameters.controller.q_w", ["must be a number"]),
    ("[parameters.simulation]\nconstrain_zmp = 1", "parameters.simulation.constrain_zmp", ["true or false"]),
    ("[parameters.robot]\nmin_step_width_m = 0.06", "parameters.robot.min_step_width_m", ["robot.sole_width_m"]),
    ("parameters = 3", "parameters", ["must be a table"]),
    ("[commands]\ntype = 'randm'", "commands.type", ["did you mean 'random'"]),
    ("[commands]\nentries = [{speed = 0.2}]", "commands.entries[0].time_s", ["missing"]),
    ("[commands]\nentries = [{time_s = 0, sped = 0.2}]", "commands.entries[0].sped", ["did you mean 'speed'"]),
    ("[commands]\nentries = [{time_s = 0, step = 'yes'}]", "commands.entries[0].step", ["true or false"]),
    ("[commands]\nentries = [{time_s = 2}, {time_s = 1}]", "commands.entries[1].time_s",
     ["before the previous entry"]),
    ("[commands]\nentries = [{time_s = 0, speed = 0.2, curvature = 10}]", "commands.entries[0].curvature",
     ["out of range", "8 1/m"]),
    ("[commands]\nentries = [{time_s = 0, curvature = 1, omega = 1}]", "commands.entries[0].omega", ["not both"]),
    ("[commands]\nentries = 3", "commands.entries", ["array of tables"]),
    ("[commands]\ntype = 'random'\ninterval_s = [3, 1]", "commands.interval_s", ["not an interval"]),
    ("[commands]\ntype = 'random'\ninterval_s = [0, 1]", "commands.interval_s[0]", ["out of range"]),
    ("[commands]\ntype = 'random'\ncurvature_range = [-9, 9]", "commands.curvature_range", ["out of range"]),
    ("[commands]\ntype = 'random'\nentries = []", "commands.entries", ["unknown key"]),
    ("[path]\nradius_m = 1", "path.type", ["missing"]),
    ("[path]\ntype = 'slalm'", "path.type", ["did you mean 'slalom'"]),
    ("[path]\ntype = 'curvature'\narc_length_m = [0, 1]", "path.curvature_1_m", ["missing"]),
    ("[path]\ntype = 'slalom'\nradius_m = 1", "path.radius_m", ["unknown key"]),
    ("[path]\ntype = 'slalom'\nperiods = 0", "path.periods", ["out of range"]),
    ("[path]\ntype = 'figure-eight'\nstart_pose = [0, 0]", "path.start_pose", ["exactly 3"]),
    ("[path]\ntype = 'polyline'\npoints = [[0, 0]]", "path.points", ["at least two"]),
    ("[path]\ntype = 'polyline'\npoints = [[0, 0], [1, 0], [1, 1]]\ncorner_radius_m = 0.05", "path",
     ["curvature reaches", "make its turns wider"]),
    ("[path]\ntype = 'curvature'\narc_length_m = [0, 1]\ncurvature_1_m = [0, 1]\nresolution_m = 2",
     "path.resolution_m", ["out of range"]),
    ("[path]\ntype = 'slalom'\n[commands]\nentries = [{time_s = 0, speed = 0.2, curvature = 1}]",
     "commands.entries[0].curvature", ["the [path] sets the curvature"]),
    ("[[pushes]]\nstart_s = 1\nforce_n = 3\ndelta_v_m_s = 0.1", "pushes[0]", ["exactly one of force_n"]),
    ("[[pushes]]\nstart_s = 1", "pushes[0]", ["exactly one of force_n"]),
    ("[[pushes]]\nstart_s = 1\nforce_n = -3", "pushes[0].force_n", ["-3 N is out of range"]),
    ("[[pushes]]\nforce_n = 3", "pushes[0].start_s", ["missing"]),
    ("[[pushes]]\nstart_s = 1\nforce_n = 3\nangle = 1", "pushes[0].angle", ["unknown key"]),
    ("pushes = 3", "pushes", ["array of tables"]),
    ("[pushes_random]\ndelta_v_range_m_s = [0.3, 0.1]", "pushes_random.delta_v_range_m_s", ["not an interval"]),
    ("[pushes_random]\nevery = 5", "pushes_random.every", ["did you mean 'every_s'"]),
    ("[initial_pose]\nz_m = 1", "initial_pose.z_m", ["unknown key"]),
    ("[outputs]\nvideo = 'no'", "outputs.video", ["true or false"]),
    ("[outputs]\nfps = 0", "outputs.fps", ["out of range"]),
    ("[outputs]\nsped = 2", "outputs.sped", ["did you mean 'speedup'"]),
]


@pytest.mark.parametrize(("text", "key", "words"), BAD_CASES, ids=[c[1] for c in BAD_CASES])
def test_mistakes_name_file_key_and_reason(text: str, key: str, words: list[str]) -> None:
    """Every mistake is a ScenarioError naming the file, the dotted key and why."""
    exc = _error(text)
    assert exc.file == "bad.toml"
    assert exc.key == key
    for word in words:
        assert word in exc.reason
    assert str(exc) == f"bad.toml: {key}: {exc.reason}"


def test_bad_toml_reports_line_and_column() -> None:
    """A TOML syntax error names the line and column."""
    exc = _error('name = "x"\nduration_s = = 3\n')
    assert exc.key == "line 2, column 14"
    assert exc.reason.startswith("invalid TOML: ")
    assert _error('name = "x"\nname = "y"\n').reason.startswith("invalid TOML: ")


def test_unknown_builtin_suggests_the_closest() -> None:
    """A name that is neither a file nor a built-in lists the built-ins and suggests the closest."""
    with pytest.raises(ScenarioError) as info:
        load_scenario("strait")
    assert info.value.file == "strait"
    assert "did you mean 'straight'?" in info.value.reason
    assert "sim-a" in info.value.reason
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario("missing.toml")


def test_a_builtin_name_is_not_shadowed_by_a_local_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """``straight`` is the built-in even next to a run folder called straight/; ``./straight`` is the folder."""
    monkeypatch.chdir(tmp_path)
    Path("straight").mkdir()
    Path("straight/scenario.toml").write_text('name = "local"\nduration_s = 1\n')
    assert load_scenario("straight").name == "straight"
    assert load_scenario("./straight").name == "local"
    Path("empty").mkdir()
    with pytest.raises(ScenarioError, match=r"folder without a scenario\.toml"):
        load_scenario("empty")


@pytest.mark.parametrize(("text", "key", "value"), [
    ("controller.q_w=1.2", "parameters.controller.q_w", 1.2),
    ("parameters.robot.mass_kg = 5", "parameters.robot.mass_kg", 5),
    ("duration_s=20", "duration_s", 20),
    ("outputs.video=false", "outputs.video", False),
    ("commands.speed_range=[0.0, 0.2]", "commands.speed_range", [0.0, 0.2]),
    ("name=my-run", "name", "my-run"),
    ('description="a b"', "description", "a b"),
])
def test_set_values_are_toml_literals(text: str, key: str, value: object) -> None:
    """--set key=value: the value is a TOML literal (a bare word is a string); section keys mean parameters."""
    override = parse_override(text)
    assert (override.key, override.value, override.origin) == (key, value, "--set")


def test_set_errors_are_reported_against_set() -> None:
    """A bad --set is reported with --set as the file, and the key it set."""
    with pytest.raises(ScenarioError) as info:
        load_scenario("straight", [parse_override("controller.q_w=-2")])
    assert (info.value.file, info.value.key) == ("--set", "parameters.controller.q_w")
    with pytest.raises(ScenarioError) as info:
        load_scenario("straight", [parse_override("name.first=2")])
    assert info.value.file == "--set" and "not a table" in info.value.reason
    with pytest.raises(ScenarioError, match="expected key=value"):
        parse_override("controller.q_w")
    with pytest.raises(ScenarioError) as info:
        load_scenario("straight", [Override("duration_s", -1.0, "--duration")])
    assert info.value.file == "--duration"


def test_overrides_land_in_the_resolved_scenario() -> None:
    """Overrides change the scenario and appear in its resolved TOML."""
    scenario = load_scenario("straight", [parse_override("controller.q_w=1.2"), parse_override("duration_s=3")])
    data = tomllib.loads(scenario.to_toml())
    assert data["parameters"]["controller"]["q_w"] == 1.2
    assert data["duration_s"] == 3.0
