"""Physics mode: the humanoid simulated by MuJoCo with contacts, walking with the point-mass controller.

Every control period (``parameters.simulation.dt_s``, 1 ms by default) :func:`run_physics` does::

    measure  → COM position and velocity (MuJoCo subtree COM of the pelvis), sole contacts (touch)
    estimate → blend the (filtered, bias-corrected) measurement into the point-mass state, and the
               measured sole positions into the feet on the ground (Stabilizer)
    control  → Simulator.step(): commands, dynamics morphing, foot control; the LIPM gives the COM
               at the end of the period, the foot controller the sole poses and swing heights
    stabilise→ COM target = planned COM + lead · planned velocity (+ optional DCM feedback)
    IK       → WholeBodyTracker: pelvis at the walking height, upright, heading between the feet;
               soles flat at the planned poses → twelve joint angles → position actuators
    physics  → pushes as xfrc_applied on the pelvis, mj_step (one or more substeps)
    log      → measured ZMP from the contact forces (morphwalk.body.zmp), fall check

See :mod:`morphwalk.body.stabilizer` and ``docs/physics.md`` for the stabiliser. The robot has
fallen when its pelvis drops below ``fall_pelvis_height_m`` or the torso tilts more than
``fall_tilt_rad`` (30°), or when the point-mass controller itself reports a fall.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from morphwalk.commands import Command, CommandSchedule
from morphwalk.errors import ParameterError, require_extra
from morphwalk.parameters import Parameters
from morphwalk.pushes import Push
from morphwalk.results import Event, Footprint

from .mjcf import load_mujoco_model, mujoco_qpos
from .model import HumanoidModel, default_humanoid
from .stabilizer import Stabilizer, StabilizerState
from .tracking import WholeBodyTracker

if TYPE_CHECKING:
    from morphwalk.simulator import Simulator
from .whole_body import Posture, walking_posture
from .zmp import contact_zmp


@dataclass(frozen=True)
class PhysicsSettings:
    """Settings of the MuJoCo simulation and of the loop around it.

    Attributes:
        timestep_s: MuJoCo time step in [s]; the control period must be a whole multiple of it.
        solver_iterations: Largest number of constraint-solver iterations per step.
        line_search_iterations: Largest number of line-search iterations per solver iteration.
        stabilizer: Gains of the stabiliser.
        settle_s: Time the robot stands still in MuJoCo before the controller starts, in [s]
            (the servos take up the weight).
        fall_pelvis_height_m: A pelvis lower than this has fallen, in [m].
        fall_tilt_rad: A torso tilted more than this from the vertical has fallen, in [rad].
        contact_force_n: A sole whose touch sensor reads more than this is in contact, in [N].
        log_every: Log one sample every this many control periods.
        max_speed_m_s: Top walking speed of the physical robot in [m/s]: the controller's
            ``limits.max_speed_m_s`` is lowered to it (None: the parameters' own). The MuJoCo robot
            tracks 0.2 m/s closely; Simulation A's bursts to 0.25 m/s on κ = 1.6 1/m made it fall.
        video_fps: Rate at which the MuJoCo ``qpos`` is recorded for videos in [1/s] (0: never).
    """

    timestep_s: float = 0.001  # [s]
    solver_iterations: int = 10
    line_search_iterations: int = 5
    stabilizer: Stabilizer = field(default_factory=Stabilizer)
    settle_s: float = 0.3  # [s]
    fall_pelvis_height_m: float = 0.14  # [m]
    fall_tilt_rad: float = math.radians(30.0)  # [rad]
    contact_force_n: float = 1.0  # [N]
    log_every: int = 1
    video_fps: float = 30.0
    max_speed_m_s: float | None = 0.2  # [m/s]

    def __post_init__(self) -> None:
        if not (isinstance(self.timestep_s, (int, float)) and 1e-4 <= self.timestep_s <= 0.01):
            raise ParameterError(f"timestep_s = {self.timestep_s!r} is out of range: must be in [0.0001, 0.01] s")
        for name in ("solver_iterations", "line_search_iterations", "log_every"):
            value = getattr(self, name)
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
                raise ParameterError(f"{name} = {value!r} must be an integer >= 1")
        if self.max_speed_m_s is not None and not (isinstance(self.max_speed_m_s, (int, float))
                                                   and 0.0 < self.max_speed_m_s <= 5.0):
            raise ParameterError(
                f"max_speed_m_s = {self.max_speed_m_s!r} is out of range: must be in (0, 5] m/s or None")
        if not isinstance(self.stabilizer, Stabilizer):
            raise ParameterError(f"stabilizer must be a Stabilizer, got {self.stabilizer!r}")
        for name in ("settle_s", "fall_pelvis_height_m", "fall_tilt_rad", "contact_force_n", "video_fps"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"{name} = {value!r} must be a finite number >= 0")


#: Logged channels of :class:`PhysicsResult`: name -> (columns, CSV suffixes).
PHYSICS_CHANNELS: dict[str, tuple[str, ...]] = {
    "time_s": (),
    "com_measured_in_world": ("x", "y", "z"),
    "com_velocity_measured_in_world": ("x", "y"),
    "com_point_mass_in_world": ("x", "y"),
    "com_velocity_point_mass_in_world": ("x", "y"),
    "com_command_in_world": ("x", "y"),
    "zmp_measured_in_world": ("x", "y"),
    "zmp_desired_in_world": ("x", "y"),
    "zmp_applied_in_world": ("x", "y"),
    "left_foot_pose_in_world": ("x", "y", "z", "yaw"),
    "right_foot_pose_in_world": ("x", "y", "z", "yaw"),
    "left_sole_measured_in_world": ("x", "y", "z"),
    "right_sole_measured_in_world": ("x", "y", "z"),
    "left_contact_measured": (),
    "right_contact_measured": (),
    "left_contact_planned": (),
    "right_contact_planned": (),
    "normal_force_n": (),
    "pelvis_height_m": (),
    "torso_tilt_rad": (),
    "push_force_in_world": ("x", "y"),
    "ik_com_residual_m": (),
}
_BOOL_CHANNELS = {"left_contact_measured", "right_contact_measured", "left_contact_planned",
                  "right_contact_planned"}


#: Time after a touch-down left out of :attr:`PhysicsResult.zmp_rms_excluding_impacts_m`, in [s].
IMPACT_WINDOW_S = 0.03


def _rms(a: np.ndarray, b: np.ndarray) -> float:
    """RMS of the horizontal distance between two (N, 2) tracks, ignoring NaN rows, in [m]."""
    d = np.linalg.norm(np.asarray(a)[:, :2] - np.asarray(b)[:, :2], axis=1)
    d = d[np.isfinite(d)]
    return float(np.sqrt(np.mean(d * d))) if d.size else math.nan


class PhysicsResult:
    """Logs of one physics run (every channel of :data:`PHYSICS_CHANNELS` is an array attribute).

    Attributes:
        parameters: The controller's parameters.
        settings: The :class:`PhysicsSettings`.
        robot: Name of the robot that walked.
        events: The point-mass controller's events (lift-off, touch-down, walk, stop, ...) and falls.
        footprints: Planned footprints (initial stance and every touch-down).
        fell: Whether the robot fell.
        fall_time_s: When, in [s] (None if it did not).
        fall_reason: Why (None if it did not).
        wall_time_s: Wall-clock time of the run in [s] (without the settling).
        cpu_time_s: CPU time of the process over the run in [s] (without the settling): the
            measure of the work that does not depend on how busy the machine is.
        simulated_s: Simulated time in [s] (without the settling).
        pushes: The pushes applied.
        peak_joint_torque_n_m: Largest actuator torque of each joint over the run in [N m].
        saturated_time_s: Time each actuator spent at 99 % of its torque limit or more in [s] (robot runs).
        video_time_s: Times of the recorded MuJoCo states in [s], shape (M,).
        video_qpos: MuJoCo ``qpos`` at those times (for :func:`~morphwalk.body.render.render_body_video`),
            shape (M, 19).
    """

    def __init__(self, parameters: Parameters, settings: PhysicsSettings, capacity: int) -> None:
        self.parameters = parameters
        self.settings = settings
        self.robot = "humanoid"
        self.n = 0
        for name, columns in PHYSICS_CHANNELS.items():
            shape = (capacity,) if not columns else (capacity, len(columns))
            setattr(self, name, np.zeros(shape, dtype=bool if name in _BOOL_CHANNELS else float))
        self.events: list[Event] = []
        self.footprints: list[Footprint] = []
        self.fell = False
        self.fall_time_s: float | None = None
        self.fall_reason: str | None = None
        self.wall_time_s = 0.0
        self.cpu_time_s = 0.0
        self.simulated_s = 0.0
        self.pushes: tuple[Push, ...] = ()
        self.peak_joint_torque_n_m: dict[str, float] = {}
        self.saturated_time_s: dict[str, float] = {}
        self.video_time_s = np.zeros(0)
        self.video_qpos = np.zeros((0, 19))

    @classmethod
    def from_table(cls, parameters: Parameters, settings: PhysicsSettings, table: np.ndarray) -> PhysicsResult:
        """A result whose channels are the columns of ``table`` (N rows, channels in order)."""
        result = cls(parameters, settings, 0)
        result.n = len(table)
        j = 0
        for name, columns in PHYSICS_CHANNELS.items():
            width = max(1, len(columns))
            values = table[:, j] if not columns else table[:, j:j + width]
            setattr(result, name, values.astype(bool) if name in _BOOL_CHANNELS else np.array(values))
            j += width
        return result

    # -- metrics -------------------------------------------------------------------------------------
    @property
    def real_time_factor(self) -> float:
        """Simulated time over wall-clock time (> 1: faster than real time)."""
        return self.simulated_s / self.wall_time_s if self.wall_time_s > 0.0 else math.nan

    @property
    def real_time_factor_cpu(self) -> float:
        """Simulated time over the CPU time of the run (the speed on an idle core)."""
        return self.simulated_s / self.cpu_time_s if self.cpu_time_s > 0.0 else math.nan

    @property
    def com_rms_difference_m(self) -> float:
        """RMS horizontal distance between the measured COM and the point-mass COM in [m]."""
        return _rms(self.com_measured_in_world, self.com_point_mass_in_world)

    @property
    def zmp_rms_difference_m(self) -> float:
        """RMS distance between the measured ZMP and the applied desired ZMP (clamped to the soles) in [m]."""
        return _rms(self.zmp_measured_in_world, self.zmp_applied_in_world)

    @property
    def zmp_rms_difference_unclamped_m(self) -> float:
        """RMS distance between the measured ZMP and the controller's raw desired ZMP in [m]."""
        return _rms(self.zmp_measured_in_world, self.zmp_desired_in_world)

    def touch_down_times_s(self, *, planned_only: bool = False) -> np.ndarray:
        """Impact times in [s]: the planned touch-downs and (unless ``planned_only``) every time a sole's
        touch sensor starts to read."""
        planned = [e.time_s for e in self.events if e.kind == "touch-down"]
        measured: list[float] = []
        if not planned_only:
            for contact in (self.left_contact_measured, self.right_contact_measured):
                c = np.asarray(contact, dtype=bool)
                onsets = np.flatnonzero(c[1:] & ~c[:-1]) + 1
                measured.extend(self.time_s[onsets].tolist())
        return np.array(sorted(planned + measured))

    def impact_mask(self, window_s: float = IMPACT_WINDOW_S, *, planned_only: bool = False) -> np.ndarray:
        """Samples within ``window_s`` [s] after a touch-down (:meth:`touch_down_times_s`), shape (N,)."""
        t = self.time_s
        mask = np.zeros(t.shape, dtype=bool)
        for t0 in self.touch_down_times_s(planned_only=planned_only):
            mask |= (t >= t0) & (t < t0 + window_s)
        return mask

    @property
    def zmp_rms_excluding_impacts_m(self) -> float:
        """As :attr:`zmp_rms_difference_m`, leaving out the :data:`IMPACT_WINDOW_S` after each touch-down
        (planned, or a sole's contact starting), in [m]."""
        keep = ~self.impact_mask()
        return _rms(self.zmp_measured_in_world[keep], self.zmp_applied_in_world[keep])

    @property
    def zmp_rms_excluding_planned_touch_downs_m(self) -> float:
        """As :attr:`zmp_rms_excluding_impacts_m`, leaving out only the windows after the planned
        touch-downs, in [m]. A foot that chatters on and off the floor opens a window at each new
        contact and so lowers the other figure; not this one."""
        keep = ~self.impact_mask(planned_only=True)
        return _rms(self.zmp_measured_in_world[keep], self.zmp_applied_in_world[keep])

    @property
    def impact_share(self) -> float:
        """Share of the samples that :attr:`zmp_rms_excluding_impacts_m` leaves out, in [0, 1]."""
        mask = self.impact_mask()
        return float(mask.mean()) if mask.size else 0.0

    def outcome(self) -> dict[str, Any]:
        """The physics run in a few numbers (``summary.json["physics"]`` of ``morphwalk run --physics``)."""
        return {
            "robot": self.robot, "fell": self.fell, "fall_time_s": self.fall_time_s, "fall_reason": self.fall_reason,
            "steps": self.steps, "zmp_rms_m": self.zmp_rms_difference_m,
            "zmp_rms_excluding_impacts_m": self.zmp_rms_excluding_impacts_m,
            "zmp_rms_excluding_planned_touch_downs_m": self.zmp_rms_excluding_planned_touch_downs_m,
            "impact_share": self.impact_share,
            "com_rms_m": self.com_rms_difference_m, "real_time_factor": self.real_time_factor,
            "max_speed_m_s": self.parameters.limits.max_speed_m_s,
        }

    @property
    def max_ik_com_residual_m(self) -> float:
        """Largest horizontal COM residual of the whole-body IK in [m]."""
        r = self.ik_com_residual_m
        return float(np.max(r)) if r.size else math.nan

    @property
    def steps(self) -> int:
        """Planned touch-downs."""
        return sum(1 for e in self.events if e.kind == "touch-down")

    def summary(self) -> dict[str, Any]:
        """The run's numbers as a plain dict (for JSON)."""
        return {
            **self.outcome(),
            "simulated_s": self.simulated_s, "wall_time_s": self.wall_time_s,
            "real_time_factor": self.real_time_factor, "cpu_time_s": self.cpu_time_s,
            "real_time_factor_cpu": self.real_time_factor_cpu, "fell": self.fell, "fall_time_s": self.fall_time_s,
            "fall_reason": self.fall_reason, "steps": self.steps,
            "com_rms_difference_m": self.com_rms_difference_m,
            "zmp_rms_difference_m": self.zmp_rms_difference_m,
            "zmp_rms_difference_unclamped_m": self.zmp_rms_difference_unclamped_m,
            "max_ik_com_residual_m": self.max_ik_com_residual_m,
            "min_pelvis_height_m": float(np.min(self.pelvis_height_m)) if self.n else math.nan,
            "max_torso_tilt_rad": float(np.max(self.torso_tilt_rad)) if self.n else math.nan,
            "settings": {**asdict(self.settings)},
            "pushes": [p.to_dict() for p in self.pushes],
            "peak_joint_torque_n_m": self.peak_joint_torque_n_m,
        }

    def __repr__(self) -> str:
        state = f"fell at {self.fall_time_s:.2f} s ({self.fall_reason})" if self.fell else "no fall"
        return (f"PhysicsResult({self.n} samples, {self.simulated_s:.2f} s, {self.steps} steps, {state}, "
                f"COM RMS {self.com_rms_difference_m * 1e3:.1f} mm, ZMP RMS {self.zmp_rms_difference_m * 1e3:.1f} mm, "
                f"{self.real_time_factor:.1f}x real time, {self.real_time_factor_cpu:.1f}x per CPU second)")

    # -- output --------------------------------------------------------------------------------------
    def to_columns(self) -> dict[str, np.ndarray]:
        """Every channel as flat named columns (``com_measured_in_world.x`` ...)."""
        out: dict[str, np.ndarray] = {}
        for name, columns in PHYSICS_CHANNELS.items():
            values = getattr(self, name)
            if not columns:
                out[name] = values
            else:
                for j, c in enumerate(columns):
                    out[f"{name}.{c}"] = values[:, j]
        return out

    def save(self, directory: str | os.PathLike[str]) -> Path:
        """Write ``physics.csv`` (all channels), ``physics_events.csv`` and ``physics_summary.json``.

        Args:
            directory: Folder to write into (created if needed).

        Returns:
            The folder.
        """
        folder = Path(directory)
        folder.mkdir(parents=True, exist_ok=True)
        columns = self.to_columns()
        names = list(columns)
        table = np.column_stack([columns[c].astype(float) for c in names]) if self.n else np.zeros((0, len(names)))
        np.savetxt(folder / "physics.csv", table, delimiter=",", header=",".join(names), comments="", fmt="%.6g")
        with open(folder / "physics_events.csv", "w", encoding="utf-8") as fh:
            fh.write("time_s,kind,foot,data\n")
            for e in self.events:
                data = json.dumps(e.data).replace('"', "'")
                fh.write(f"{e.time_s:.4f},{e.kind},{e.foot or ''},\"{data}\"\n")
        (folder / "physics_summary.json").write_text(json.dumps(self.summary(), indent=2, default=float) + "\n",
                                                     encoding="utf-8")
        return folder


#: Servo stiffness of :func:`physics_humanoid` in [N m/rad].
PHYSICS_POSITION_GAIN = 300.0
#: Factor on :func:`~morphwalk.body.model.default_humanoid`'s joint torque limits in :func:`physics_humanoid`.
PHYSICS_TORQUE_SCALE = 2.0


def physics_humanoid() -> HumanoidModel:
    """The default humanoid with the servos physics mode walks with: stiffer and stronger.

    :func:`~morphwalk.body.model.default_humanoid` has 60 N m/rad servos and torque limits of 2–6 N m.
    In MuJoCo its legs sag under the weight (the swing foot rose 9 mm of the 20 mm asked and the torso
    tilted 6° stepping in place), and walking at 0.2 m/s saturated the hip pitch, knee and ankle pitch
    servos at touch-down (peaks of 8–10 N m with unlimited torque) until the robot fell. This model
    has 300 N m/rad servos and twice the torque limits (hip yaw 4, hip roll 8, hip pitch 8, knee 12,
    ankle pitch 8, ankle roll 6 N m), roughly the stall torques of the larger servos used in robots
    of this size; everything else is unchanged.
    """
    model = default_humanoid()
    joints = tuple(dataclasses.replace(j, torque_limit=j.torque_limit * PHYSICS_TORQUE_SCALE) for j in model.leg_joints)
    return dataclasses.replace(model, position_gain=PHYSICS_POSITION_GAIN, leg_joints=joints)


def _pelvis_yaw(left_yaw: float, right_yaw: float) -> float:
    return math.atan2(math.sin(left_yaw) + math.sin(right_yaw), math.cos(left_yaw) + math.cos(right_yaw))


def push_force(push_windows: Sequence[tuple[float, float, float, float]], t: float, dt: float) -> tuple[float, float]:
    """Force (x, y) in [N] of the pushes ``(start_s, end_s, fx, fy)`` averaged over the period ``[t, t + dt]``."""
    fx = fy = 0.0
    for start_s, end_s, pfx, pfy in push_windows:
        overlap = min(t + dt, end_s) - max(t, start_s)
        if overlap > 0.0:
            fx += pfx * overlap / dt
            fy += pfy * overlap / dt
    return fx, fy


def physics_log_buffer(duration_s: float, dt_s: float, log_every: int) -> tuple[int, int, np.ndarray]:
    """The preallocated log of a physics run, after checking that it fits in memory.

    Args:
        duration_s: Simulated time [s].
        dt_s: Physics and control period [s].
        log_every: Log every n-th step.

    Returns:
        The number of steps, ``log_every`` and the zeroed buffer (one row per logged step).

    Raises:
        ResourceError: The buffer would not fit in the memory available.
    """
    from morphwalk import budget

    n_steps = round(duration_s / dt_s)
    width = sum(max(1, len(c)) for c in PHYSICS_CHANNELS.values())
    capacity = n_steps // log_every + 1
    budget.check_memory(8.0 * capacity * width, f"physics run of {duration_s:g} s",
                        "a shorter duration_s or a larger physics log_every")
    return n_steps, log_every, np.zeros((capacity, width))


def record_outcome(result: PhysicsResult, sim: Simulator, fall: tuple[float, str] | None) -> None:
    """Copy the controller's events and footprints into ``result``, with the body's fall if it fell.

    Args:
        result: The physics run's result, filled in place.
        sim: The point-mass controller that drove the body.
        fall: ``(time [s], reason)`` of the body's fall, or None.
    """
    result.events = list(sim.events)
    result.footprints = list(sim.footprints)
    if fall is not None:
        result.fell = True
        result.fall_time_s, result.fall_reason = fall
        if not sim.fell:
            result.events.append(Event(fall[0], "fall", None, {"reason": fall[1]}))


def fall_reason(base_height_m: float, up_z: float, *, min_height_m: float, max_tilt_rad: float) -> str | None:
    """Why the body has fallen, or None: the base below ``min_height_m`` [m], the torso's up axis
    (its world z component ``up_z``) tilted more than ``max_tilt_rad`` [rad], or diverged physics."""
    if not math.isfinite(base_height_m):
        return "the physics diverged"
    if base_height_m < min_height_m:
        return f"the base dropped to {base_height_m:.3f} m (< {min_height_m:.3f} m)"
    if up_z < math.cos(max_tilt_rad):
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, up_z))))
        return f"the torso tilted {tilt:.1f} deg (> {math.degrees(max_tilt_rad):g} deg)"
    return None


def _start_mujoco(model: HumanoidModel, tracker: WholeBodyTracker, sim: Any, settings: PhysicsSettings,
                  configure_model: Callable[[Any], None] | None) -> tuple[Any, Any]:
    """Compile the humanoid in the posture under the controller's feet and let it settle: (MjModel, MjData)."""
    mujoco = require_extra("mujoco", "mujoco")
    left, right = sim.feet.left, sim.feet.right
    yaw0 = _pelvis_yaw(left.yaw, right.yaw)
    angles = tracker.solve((sim.com_x, sim.com_y), (left.x, left.y, 0.0, left.yaw),
                           (right.x, right.y, 0.0, right.yaw), yaw0)
    start = walking_posture(model, (float(tracker.pelvis_position_in_world[0]),
                                    float(tracker.pelvis_position_in_world[1])), yaw0)
    start = Posture(start.pelvis_pose, np.array(angles[:6]), np.array(angles[6:]))
    mj_model = load_mujoco_model(model, timestep=settings.timestep_s, initial_posture=start)
    mj_model.opt.iterations = settings.solver_iterations
    mj_model.opt.ls_iterations = settings.line_search_iterations
    if configure_model is not None:
        configure_model(mj_model)
    data = mujoco.MjData(mj_model)
    data.qpos[:] = mujoco_qpos(start)
    data.ctrl[:] = angles
    for _ in range(round(settings.settle_s / settings.timestep_s)):
        mujoco.mj_step(mj_model, data)
    mujoco.mj_forward(mj_model, data)
    return mj_model, data


def _blend_footholds(sim: Any, blend: float, sole_positions: Sequence[Any], touching: Sequence[bool]) -> None:
    """Move each foot the controller has on the ground and that touches a fraction ``blend`` toward its sole."""
    kick = sim.feet.kicking
    for foot, position, touches in zip((sim.feet.left, sim.feet.right), sole_positions, touching, strict=True):
        if foot is not kick and foot.z <= 0.0 and touches:
            sim.set_foothold(foot.side, foot.x + blend * (float(position[0]) - foot.x),
                             foot.y + blend * (float(position[1]) - foot.y))


def run_physics(parameters: Parameters | None, commands: CommandSchedule | Command | Any, *,
                path: Any = None, pushes: Sequence[Push] = (), duration_s: float,
                initial_pose: tuple[float, float, float] | None = None, model: HumanoidModel | None = None,
                settings: PhysicsSettings | None = None,
                progress: Callable[[float], None] | None = None,
                configure_model: Callable[[Any], None] | None = None) -> PhysicsResult:
    """Walk the MuJoCo humanoid with the point-mass controller (see the module docstring).

    Args:
        parameters: Controller parameters (None: defaults). The control period is ``simulation.dt_s``.
        commands: What :class:`~morphwalk.simulator.Simulator` accepts: a schedule, a command or a
            callable.
        path: A given path (:class:`~morphwalk.paths.given.GivenPath`) or None.
        pushes: Pushes, applied in MuJoCo as a force on the pelvis (the controller is not told).
        duration_s: Simulated time in [s] after settling.
        initial_pose: ``(x, y, heading)`` in [m, m, rad]; None as in the Simulator.
        model: The humanoid; None for :func:`physics_humanoid`.
        settings: MuJoCo and loop settings; None for :class:`PhysicsSettings` defaults.
        progress: Called with the fraction done, about a hundred times.
        configure_model: Called with the compiled ``mujoco.MjModel`` before the run, to change
            MuJoCo options or model numbers (e.g. per-joint gains, friction).

    Returns:
        The :class:`PhysicsResult` (a fall ends the run early; the logs up to then are kept).
    """
    mujoco = require_extra("mujoco", "mujoco")
    from morphwalk.simulator import Simulator  # the core; imported here to keep body importable alone

    parameters = Parameters() if parameters is None else parameters
    settings = PhysicsSettings() if settings is None else settings
    model = physics_humanoid() if model is None else model
    if isinstance(duration_s, bool) or not isinstance(duration_s, (int, float)) or not duration_s > 0:
        raise ParameterError(f"duration_s = {duration_s!r} is out of range: must be a finite number > 0 s")
    cap = settings.max_speed_m_s
    if cap is not None and cap < parameters.limits.max_speed_m_s:
        parameters = parameters.with_overrides({"limits.max_speed_m_s": cap})
    dt = parameters.simulation.dt_s
    substeps = round(dt / settings.timestep_s)
    if substeps < 1 or abs(substeps * settings.timestep_s - dt) > 1e-9:
        raise ParameterError(f"the control period {dt:g} s must be a whole multiple of timestep_s = "
                             f"{settings.timestep_s:g} s")
    pushes = tuple(pushes)
    sim = Simulator(parameters, commands, path, (), initial_pose)
    tracker = WholeBodyTracker(model)

    mj_model, data = _start_mujoco(model, tracker, sim, settings, configure_model)

    def sensor(name: str) -> slice:
        s = mj_model.sensor(name)
        return slice(int(s.adr[0]), int(s.adr[0]) + int(s.dim[0]))

    com_slice, vel_slice = sensor("com"), sensor("com_velocity")
    left_touch = int(mj_model.sensor("left_sole_touch").adr[0])
    right_touch = int(mj_model.sensor("right_sole_touch").adr[0])
    left_site, right_site = mj_model.site("left_sole").id, mj_model.site("right_sole").id
    floor = mj_model.geom("floor").id
    left_geom, right_geom = mj_model.geom("left_sole").id, mj_model.geom("right_sole").id
    pelvis = mj_model.body("pelvis").id
    sensordata, xfrc = data.sensordata, data.xfrc_applied

    # Start the point mass where the settled robot is (at rest).
    com = sensordata[com_slice]
    sim.set_estimated_state(float(com[0]), float(com[1]), 0.0, 0.0)
    stabilizer = StabilizerState(settings.stabilizer, parameters.controller.zeta, dt)
    foot_blend = settings.stabilizer.foot_blend
    peak_torque = np.zeros(mj_model.nu)
    video_every = max(1, round(1.0 / (settings.video_fps * dt))) if settings.video_fps > 0 else 0
    video_times: list[float] = []
    video_qpos: list[np.ndarray] = []

    n_steps, every, buffer = physics_log_buffer(duration_s, dt, settings.log_every)
    row = 0
    push_windows = [(p.start_s, p.end_s, *p.force_in_world()) for p in pushes]
    report_every = max(1, n_steps // 100)
    contact_n = settings.contact_force_n
    wall0, cpu0 = _time.perf_counter(), _time.process_time()
    fall: tuple[float, str] | None = None
    for k in range(n_steps):
        t = sim.time_s
        # measure (sensors of the last forward pass: the state at time t)
        com = sensordata[com_slice]
        vel = sensordata[vel_slice]
        measured = (float(com[0]), float(com[1]), float(vel[0]), float(vel[1]))
        predicted = (sim.com_x, sim.com_y, sim.com_vx, sim.com_vy)
        # estimate, then the point-mass controller
        filtered = stabilizer.filter(measured)
        sim.set_estimated_state(*stabilizer.estimate(predicted, filtered))
        if foot_blend > 0.0:
            _blend_footholds(sim, foot_blend, (data.site_xpos[left_site], data.site_xpos[right_site]),
                             (sensordata[left_touch] > contact_n, sensordata[right_touch] > contact_n))
        sim.step()
        if sim.fell:
            fall = (t, f"point-mass controller: {sim.fall_reason}")
        planned = (sim.com_x, sim.com_y, sim.com_vx, sim.com_vy)
        target = stabilizer.command(planned, filtered)
        left, right = sim.feet.left, sim.feet.right
        left_foot = (left.x, left.y, left.z, left.yaw)
        right_foot = (right.x, right.y, right.z, right.yaw)
        data.ctrl[:] = tracker.solve(target, left_foot, right_foot, _pelvis_yaw(left.yaw, right.yaw))
        # pushes on the pelvis (averaged over the control period)
        fx, fy = push_force(push_windows, t, dt)
        xfrc[pelvis, 0], xfrc[pelvis, 1] = fx, fy
        for _ in range(substeps):
            mujoco.mj_step(mj_model, data)
        zmp = contact_zmp(mj_model, data, floor, left_geom, right_geom)
        np.maximum(peak_torque, np.abs(data.actuator_force), out=peak_torque)
        if video_every and k % video_every == 0:
            video_times.append(sim.time_s)
            video_qpos.append(data.qpos.copy())
        # log (one row of all channels, in PHYSICS_CHANNELS order)
        if k % every == 0 and row < len(buffer):
            lz, rz = data.site_xpos[left_site], data.site_xpos[right_site]
            buffer[row] = (
                t, com[0], com[1], com[2], measured[2], measured[3], *predicted, *target, *zmp.zmp_in_world,
                *sim.zmp_desired, *sim.zmp, *left_foot, *right_foot, lz[0], lz[1], lz[2], rz[0], rz[1], rz[2],
                sensordata[left_touch] > contact_n, sensordata[right_touch] > contact_n,
                sim.feet.in_contact(left), sim.feet.in_contact(right), zmp.normal_force_n, data.qpos[2],
                math.acos(min(1.0, float(data.xmat[pelvis, 8]))), fx, fy, tracker.com_residual_m)
            row += 1
        # fall check
        if fall is None:
            reason = fall_reason(float(data.qpos[2]), float(data.xmat[pelvis, 8]),
                                 min_height_m=settings.fall_pelvis_height_m, max_tilt_rad=settings.fall_tilt_rad)
            if reason is not None:
                fall = (sim.time_s, reason.replace("the base", "the pelvis", 1))
        if fall is not None:
            break
        if progress is not None and k % report_every == 0:
            progress(k / n_steps)
    wall_time_s, cpu_time_s = _time.perf_counter() - wall0, _time.process_time() - cpu0
    if progress is not None:
        progress(1.0)
    result = PhysicsResult.from_table(parameters, settings, buffer[:row])
    result.pushes = pushes
    result.wall_time_s = wall_time_s
    result.cpu_time_s = cpu_time_s
    if video_qpos:
        result.video_time_s, result.video_qpos = np.array(video_times), np.array(video_qpos)
    result.simulated_s = sim.time_s
    result.peak_joint_torque_n_m = dict(zip((mj_model.actuator(i).name for i in range(mj_model.nu)),
                                            peak_torque.tolist(), strict=True))
    record_outcome(result, sim, fall)
    return result


def plot_physics(result: PhysicsResult, path: str | os.PathLike[str] | None = None, *,
                 zmp_window_s: tuple[float, float] | None = None, point_mass_run: Any = None) -> Any:
    """Figure: measured vs point-mass COM paths (top view) and measured vs desired ZMP over time.

    Args:
        result: A physics run.
        path: Image file to write (PNG, SVG, PDF ...); None to only return the figure.
        zmp_window_s: Time window of the ZMP panels in [s]; None for 4 s from 30 % of the run.
        point_mass_run: A separate point-mass :class:`~morphwalk.results.SimulationResult` of the same
            scenario, drawn in grey with its RMS distance to the MuJoCo COM; None to leave it out.

    Returns:
        The matplotlib figure.
    """
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(13, 6.5), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=(1.15, 1.0))
    top = fig.add_subplot(grid[:, 0])
    from matplotlib.patches import Polygon

    sole_l, sole_w = result.parameters.robot.sole_length_m, result.parameters.robot.sole_width_m
    for fp in result.footprints:
        c, s = math.cos(fp.yaw), math.sin(fp.yaw)
        corners = [(fp.x + c * dx - s * dy, fp.y + s * dx + c * dy)
                   for dx, dy in ((sole_l / 2, sole_w / 2), (-sole_l / 2, sole_w / 2),
                                  (-sole_l / 2, -sole_w / 2), (sole_l / 2, -sole_w / 2))]
        top.add_patch(Polygon(corners, closed=True, fill=False, lw=0.6,
                              ec="tab:green" if fp.side == "left" else "tab:purple", alpha=0.6))
    com_rms = result.com_rms_difference_m
    top.plot(result.com_point_mass_in_world[:, 0], result.com_point_mass_in_world[:, 1], color="tab:blue",
             lw=1.2, label="COM, point mass")
    top.plot(result.com_measured_in_world[:, 0], result.com_measured_in_world[:, 1], color="tab:red", lw=1.0,
             ls="--", label=f"COM, MuJoCo (RMS diff {com_rms * 1e3:.1f} mm to the controller's point mass)")
    if point_mass_run is not None:
        n = min(result.n, point_mass_run.n)
        d = np.linalg.norm(result.com_measured_in_world[:n, :2] - point_mass_run.com_position_in_world[:n], axis=1)
        rms = math.sqrt(float(np.mean(d * d)))  # [m]
        top.plot(point_mass_run.com_position_in_world[:, 0], point_mass_run.com_position_in_world[:, 1], color="0.5",
                 lw=0.8, label=f"COM, separate point-mass run (RMS diff {rms * 1e3:.0f} mm)")
    for p in result.pushes:
        i = int(np.searchsorted(result.time_s, p.start_s))
        if i < result.n:
            x, y = result.com_measured_in_world[i, :2]
            dx, dy = math.cos(p.direction_rad), math.sin(p.direction_rad)
            top.annotate("", xy=(x, y), xytext=(x - 0.08 * dx, y - 0.08 * dy),
                         arrowprops={"arrowstyle": "->", "color": "black", "lw": 1.5})
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    status = f"fell at {result.fall_time_s:.2f} s" if result.fell else "no fall"
    top.set_title(f"Top view: footprints (planned), COM paths — {status}")
    top.legend(loc="best", fontsize=8)
    top.grid(alpha=0.3)

    t = result.time_s
    if zmp_window_s is None:
        end = t[-1] if t.size else 0.0
        start = min(0.3 * end, max(0.0, end - 4.0))
        zmp_window_s = (start, start + 4.0)
    mask = (t >= zmp_window_s[0]) & (t <= zmp_window_s[1])
    zmp_rms = result.zmp_rms_difference_m
    for row, (axis, name) in enumerate(((0, "x"), (1, "y"))):
        ax = fig.add_subplot(grid[row, 1])
        ax.plot(t[mask], result.zmp_applied_in_world[mask, axis], color="tab:blue", lw=1.2,
                label="ZMP desired (applied, in the soles)")
        ax.plot(t[mask], result.zmp_measured_in_world[mask, axis], color="tab:red", lw=0.8,
                label=f"ZMP measured (RMS diff {zmp_rms * 1e3:.1f} mm, whole run)")
        ax.plot(t[mask], result.com_measured_in_world[mask, axis], color="0.4", lw=0.8, ls=":", label="COM measured")
        ax.set_ylabel(f"{name} [m]")
        ax.grid(alpha=0.3)
        if row == 0:
            ax.set_title("ZMP: measured from contact forces vs desired")
            ax.legend(loc="best", fontsize=7)
        else:
            ax.set_xlabel("time [s]")
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
