"""The scenario file: robot, true plant, payloads, initial state, trajectory, disturbances, simulation,
controllers.

``payload: {<tip>: {plant: BODY, model: BODY}}`` fixes a rigid body (``mass``, ``com`` in the end-effector
frame, ``inertia`` about its own CoM in end-effector axes; no inertia: a point mass) to an end effector (a
tip's name; an arm's name for its sole tip) in the true plant, in the controllers' model, or in both with
different values; each is folded exactly into the link the tip is fixed to (:mod:`spacectl.model.payload`),
after any ``plant.links`` override of it.
``joints_deg`` (initial and goal) gives a revolute joint's angle in degrees and a prismatic joint's
displacement in metres. ``trajectory.reference_latency`` (tau, s) hands the controllers q_d(t - tau) while e
stays against q_d(t).
Before this schema sees a document, the loader has applied ``extends:`` and expanded the reuse forms
(:mod:`spacectl.scenario.reuse`): ``controllers: {<name>: {from: <other>, <fields that differ>}}``, and
``scale: k`` on a disturbance entry or, in an extending file, ``disturbances: {scale: k}`` for the inherited
list (every amplitude, constant and noise std times k).

Units SI; angles in degrees in fields named ``*_deg``. The schema is checked in two stages: the shape here
(pydantic, unknown fields forbidden), then, once the robot is known, :meth:`ScenarioFile.robot_problems`
(DOF names, arms, links, controller settings, reachability), each problem with its location in the file.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Discriminator, Field, Tag, model_validator

from .robot import Finite, InertiaSpec, NonNegativeFinite, PositiveFinite, RobotFile, RunName, Strict
from .units import per_dof, unit

__all__ = [
    "ActuatorSpec",
    "BaseState",
    "DisturbanceSpec",
    "GoalSpec",
    "IndicatorsSpec",
    "InitialState",
    "LimitsSpec",
    "LinkOverride",
    "NoiseSpec",
    "PayloadBody",
    "PayloadSpec",
    "PlantSpec",
    "ScenarioFile",
    "SensorSpec",
    "SimulationSpec",
    "SineSpec",
    "StepSpec",
    "TrajectorySpec",
]


def _link_key(key: str) -> str:
    arm, sep, number = key.rpartition(".")
    if not sep or not arm or not number.isdigit() or int(number) < 1:
        raise ValueError("link keys are <arm>.<link number from 1>, e.g. arm1.3")
    return key


LinkKey = Annotated[str, AfterValidator(_link_key)]


class LinkOverride(Strict):
    """The true inertial data of one link where it differs from the robot file (a payload, say)."""

    mass: PositiveFinite | None = Field(default=None, json_schema_extra=unit("kg"))
    com: Annotated[list[Finite], Field(min_length=3, max_length=3)] | None = Field(
        default=None, description="CoM in the link frame", json_schema_extra=unit("m")
    )
    inertia: InertiaSpec | None = Field(
        default=None, description="about the link's CoM, in the link's axes", json_schema_extra=unit("kg m^2")
    )


class PlantSpec(Strict):
    """The true model the simulator integrates; the controllers keep the robot file's nominal model."""

    links: dict[LinkKey, LinkOverride] = Field(default_factory=dict)


class PayloadBody(Strict):
    """A rigid body held in an arm's end-effector frame; folded exactly into the arm's last link."""

    mass: PositiveFinite = Field(json_schema_extra=unit("kg"))
    com: Annotated[list[Finite], Field(min_length=3, max_length=3)] = Field(
        default_factory=lambda: [0.0, 0.0, 0.0],
        description="CoM in the end-effector frame",
        json_schema_extra=unit("m"),
    )
    inertia: InertiaSpec | None = Field(
        default=None,
        description="about the payload's CoM, end-effector axes; omitted: a point mass",
        json_schema_extra=unit("kg m^2"),
    )


class PayloadSpec(Strict):
    """An arm's payload as the true plant has it and as the controllers' model believes it (either may be
    absent: a payload unknown to the controllers, or one they expect that is not there)."""

    plant: PayloadBody | None = None
    model: PayloadBody | None = None

    @model_validator(mode="after")
    def _some(self) -> PayloadSpec:
        if self.plant is None and self.model is None:
            raise ValueError("give plant, model or both")
        return self


class BaseState(Strict):
    position: Annotated[list[Finite], Field(min_length=2, max_length=3)] = Field(
        default_factory=lambda: [0.0, 0.0, 0.0], json_schema_extra=unit("m")
    )
    yaw_deg: Finite | None = Field(default=None, description="planar base attitude", json_schema_extra=unit("deg"))
    rpy_deg: Annotated[list[Finite], Field(min_length=3, max_length=3)] | None = Field(
        default=None, description="spatial base attitude, roll-pitch-yaw", json_schema_extra=unit("deg")
    )
    quaternion: Annotated[list[Finite], Field(min_length=4, max_length=4)] | None = Field(
        default=None, description="spatial base attitude [x, y, z, w]"
    )

    @model_validator(mode="after")
    def _one_attitude(self) -> BaseState:
        given = [x is not None for x in (self.yaw_deg, self.rpy_deg, self.quaternion)]
        if sum(given) > 1:
            raise ValueError("give one of yaw_deg, rpy_deg, quaternion")
        if self.quaternion is not None and math.hypot(*self.quaternion) < 1e-9:
            raise ValueError("quaternion must not be zero")
        return self


class InitialState(Strict):
    """Initial state; the paper starts at rest on the trajectory (q(0) = q_d(0), dq(0) = 0)."""

    base: BaseState = Field(default_factory=BaseState)
    joints_deg: dict[str, list[Finite]] = Field(description="arm -> its joint angles", json_schema_extra=unit("deg"))
    velocity: list[Finite] | None = Field(
        default=None, description="dq(0), one value per DOF; default 0", json_schema_extra=per_dof("m/s", "rad/s")
    )


class GoalSpec(Strict):
    """An end effector's goal (keyed by its name; a single-tip arm's is named after the arm): a target (tip,
    with attitude_deg or rpy_deg for a pose goal) reached by IK on the joints of its path, base held, the
    posture nearest the initial one when the path has joints to spare; or joint angles."""

    tip: Annotated[list[Finite], Field(min_length=2, max_length=3)] | None = Field(
        default=None, description="end-effector position, inertial", json_schema_extra=unit("m")
    )
    attitude_deg: Finite | None = Field(
        default=None, description="planar EE attitude, absolute", json_schema_extra=unit("deg")
    )
    rpy_deg: Annotated[list[Finite], Field(min_length=3, max_length=3)] | None = Field(
        default=None, description="spatial EE attitude, roll-pitch-yaw", json_schema_extra=unit("deg")
    )
    joints_deg: list[Finite] | None = Field(
        default=None,
        description="the joint values instead: an arm's joints or an end effector's path's (prismatic in m)",
        json_schema_extra=unit("deg"),
    )

    @model_validator(mode="after")
    def _one_kind(self) -> GoalSpec:
        if (self.tip is None) == (self.joints_deg is None):
            raise ValueError("give either tip (with attitude_deg or rpy_deg) or joints_deg")
        if self.joints_deg is not None and (self.attitude_deg is not None or self.rpy_deg is not None):
            raise ValueError("attitude_deg / rpy_deg go with tip, not with joints_deg")
        return self


class TrajectorySpec(Strict):
    kind: Literal["quintic"] = "quintic"
    duration: PositiveFinite = Field(description="t_f: rest-to-rest time", json_schema_extra=unit("s"))
    base: Literal["hold"] = "hold"
    goals: dict[str, GoalSpec] = Field(
        default_factory=dict,
        description="end effector (or arm, for joints_deg) -> its goal; joints in no goal keep their initial angles",
    )
    reference_latency: Annotated[float, Field(ge=0.0, allow_inf_nan=False)] = Field(
        default=0.0,
        description="tau: the controllers receive q_d(t - tau) (the reference at 0 before t = tau), a "
        "planner-to-controller delay; the error e stays measured against q_d(t)",
        json_schema_extra=unit("s"),
    )


_FORCE = per_dof("N", "N m")
"""The unit of a generalized force f_D on a DOF (Eq. 42): a force on a length, a moment on a rotation."""


class SineSpec(Strict):
    amplitude: Finite = Field(description="A of A sin(omega t + phase)", json_schema_extra=_FORCE)
    omega: Finite = Field(description="angular frequency", json_schema_extra=unit("rad/s"))
    phase_deg: Finite = Field(default=0.0, json_schema_extra=unit("deg"))


class StepSpec(Strict):
    amplitude: Finite = Field(description="added from its time on", json_schema_extra=_FORCE)
    time: Annotated[float, Field(ge=0.0, allow_inf_nan=False)] = Field(json_schema_extra=unit("s"))


class NoiseSpec(Strict):
    std: Annotated[float, Field(ge=0.0, allow_inf_nan=False)] = Field(
        description="standard deviation of the seeded samples, each held for dt", json_schema_extra=_FORCE
    )
    dt: PositiveFinite = Field(description="hold time of each sample: band limit 1/(2 dt)", json_schema_extra=unit("s"))
    seed: Annotated[int, Field(ge=0)] = 0


class DisturbanceSpec(Strict):
    """f_D on some DOFs: the sum of its sines, constant, steps and noise, the same on each listed DOF."""

    dofs: list[str] = Field(min_length=1)
    frame: Literal["inertial", "base"] = "inertial"
    sines: list[SineSpec] = Field(default_factory=list)
    constant: Finite = Field(default=0.0, json_schema_extra=_FORCE)
    steps: list[StepSpec] = Field(default_factory=list)
    noise: NoiseSpec | None = None


class LimitsSpec(Strict):
    """What one run may need at most (spacectl.sim.limits checks them before anything runs); raise a limit
    here when a scenario means it."""

    floats: Annotated[int, Field(ge=1)] = Field(default=100_000_000, description="time-series values one run records")
    steps: Annotated[int, Field(ge=1)] = Field(default=10_000_000, description="RK4 steps of one run")
    substeps: Annotated[int, Field(ge=1)] = Field(default=10_000, description="RK4 steps per control period")
    noise_values: Annotated[int, Field(ge=1)] = Field(default=10_000_000, description="tabulated noise values")


class SimulationSpec(Strict):
    """How the plant is integrated: RK4 steps of at most ``max_step`` within each control period (F held),
    i.e. ceil(delta / max_step) substeps per period, unless ``substeps`` fixes the count for every controller."""

    duration: PositiveFinite = Field(description="simulated time, from t = 0", json_schema_extra=unit("s"))
    integrator: Literal["rk4"] = "rk4"
    max_step: PositiveFinite = Field(default=1e-3, description="longest RK4 step", json_schema_extra=unit("s"))
    substeps: Annotated[int, Field(ge=1, le=10_000)] | None = None
    max_error: PositiveFinite = Field(
        default=1.0,
        description="divergence bound on |q_d - q|: beyond it the run is 'diverged'",
        json_schema_extra=per_dof("m", "rad"),
    )
    limits: LimitsSpec = Field(default_factory=LimitsSpec)

    def substeps_for(self, period: float) -> int:
        """RK4 steps per control period of length ``period``."""
        if self.substeps is not None:
            return self.substeps
        return max(1, math.ceil(period / self.max_step - 1e-9))


def _not_nan(v: float) -> float:
    if math.isnan(v):
        raise ValueError("must be a number, not NaN")
    return v


Limit = Annotated[float, Field(gt=0.0), AfterValidator(_not_nan)]
"""A bound > 0, ``.inf`` for none (the neutral value)."""
PerDofSetting = (
    Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
    | dict[str, Annotated[float, Field(ge=0.0, allow_inf_nan=False)]]
)
"""A sensor or actuator setting: one value for every DOF it applies to, or ``{<DOF or arm>: value}`` (an arm's
name: each of its joints; a DOF's own entry before its arm's), the DOFs not named at the neutral value."""
PerDofLimit = Limit | dict[str, Limit]
PerDofCount = Annotated[int, Field(ge=1)] | dict[str, Annotated[int, Field(ge=1)]]
PerDofQuantum = PositiveFinite | dict[str, PositiveFinite]


def _whole_delay() -> Any:
    return Field(
        default=0.0,
        ge=0.0,
        allow_inf_nan=False,
        description="k whole sampling periods of each controller (refused otherwise); 0: none",
        json_schema_extra=unit("s"),
    )


class SensorSpec(Strict):
    """What the controllers read instead of the true state: noisy, quantised, delayed q and dq (the error
    indicators stay against the true state). Noise (seeded, white, held over a sampling period), then
    quantisation, then the velocity, then the delay."""

    q_noise: PerDofSetting = Field(
        default=0.0,
        description="std of white noise on q (a spatial base's attitude: a rotation vector)",
        json_schema_extra=per_dof("m", "rad"),
    )
    dq_noise: PerDofSetting = Field(
        default=0.0, description="std of white noise on a measured dq", json_schema_extra=per_dof("m/s", "rad/s")
    )
    noise_scale: NonNegativeFinite = Field(
        default=1.0,
        description="a factor on every noise std (q_noise, dq_noise), for a study over the noise level; 0: none",
        json_schema_extra=unit("1"),
    )
    seed: Annotated[int, Field(ge=0)] = 0
    noise_bandwidth_hz: PositiveFinite | None = Field(
        default=None,
        description="band-limited noise: white noise through a first-order low-pass of this corner, its std "
        "kept; none: white",
        json_schema_extra=unit("Hz"),
    )
    counts_per_rev: PerDofCount | None = Field(
        default=None, description="encoder counts per revolution of a revolute joint or a planar base's yaw"
    )
    resolution: PerDofQuantum | None = Field(
        default=None,
        description="metres per count of a length (the base's x, y, z, a prismatic joint)",
        json_schema_extra=unit("m"),
    )
    velocity: Literal["measured", "difference"] = Field(
        default="measured", description="dq measured, or the backward difference of the measured q over delta"
    )
    velocity_filter_hz: PositiveFinite | None = Field(
        default=None,
        description="first-order low-pass on the velocity, its corner frequency",
        json_schema_extra=unit("Hz"),
    )
    delay: float = _whole_delay()

    @model_validator(mode="after")
    def _velocity_noise(self) -> SensorSpec:
        if self.velocity == "difference" and self.dq_noise != 0.0:
            raise ValueError("dq_noise is for velocity: measured; a difference takes its noise from q_noise")
        return self


class ActuatorSpec(Strict):
    """What the plant receives of the law's F: delayed, lagged, rate-limited, saturated (in that order)."""

    f_max: PerDofLimit | None = Field(
        default=None, description="saturation |F_i| <= f_max; none or .inf: no limit", json_schema_extra=_FORCE
    )
    rate: PerDofLimit | None = Field(
        default=None,
        description="rate limit |dF_i/dt| <= rate; none or .inf: no limit",
        json_schema_extra=per_dof("N/s", "N m/s"),
    )
    tau: PerDofSetting = Field(
        default=0.0, description="first-order lag's time constant; 0: none", json_schema_extra=unit("s")
    )
    delay: float = _whole_delay()


class IndicatorsSpec(Strict):
    """How the indicators of a sliding-mode study are computed (spacectl.sim.metrics): the band of the
    chattering indicator and the start of the window of the settled RMS error."""

    chattering_hz: PositiveFinite | None = Field(
        default=None,
        description="f_c: input_hf_power is the fraction of the input's power above it, below every controller's "
        "Nyquist rate 1/(2 delta); default 10 Hz",
        json_schema_extra=unit("Hz"),
    )
    settled_after: NonNegativeFinite | None = Field(
        default=None,
        description="rms_error_settled is Eq. 43a over t >= settled_after, before simulation.duration; default "
        "the end of the reference's motion if it ends within the first half of the run, else half the run",
        json_schema_extra=unit("s"),
    )


def _robot_kind(value: Any) -> str:
    return "inline" if isinstance(value, dict | RobotFile) else "path"


# ``robot:`` is a robot file's path or the robot itself (the robot file's schema, inline); the callable
# discriminator validates only the branch the value is, so an inline robot's problems are its own.
RobotRef = Annotated[
    Annotated[str, Tag("path")] | Annotated[RobotFile, Tag("inline")],
    Discriminator(_robot_kind),
]


class ScenarioFile(Strict):
    """A scenario document after every ``extends:`` has been applied."""

    name: RunName
    description: str = ""
    extends: str | None = Field(default=None, description="a scenario file this one overrides")
    robot: RobotRef = Field(
        description="robot file, relative to the scenario file that names it, or the robot inline (robot file schema)"
    )
    plant: PlantSpec = Field(default_factory=PlantSpec)
    payload: dict[str, PayloadSpec] = Field(
        default_factory=dict,
        description="tip (an arm's name for its sole tip) -> the body fixed to its frame (plant and/or model)",
    )
    initial: InitialState
    trajectory: TrajectorySpec
    disturbances: list[DisturbanceSpec] = Field(default_factory=list)
    simulation: SimulationSpec
    sensors: SensorSpec | None = Field(default=None, description="what the controllers read (default: the true state)")
    actuators: ActuatorSpec | None = Field(
        default=None, description="what the plant receives (default: the law's F, exactly)"
    )
    controllers: dict[RunName, dict[str, Any]] = Field(
        min_length=1, description="name -> {type: <registered type>, period: delta, ...}"
    )
    indicators: IndicatorsSpec = Field(default_factory=IndicatorsSpec)
