"""A resolved scenario: nominal robot, true plant, initial state, reference, f_D and controllers, ready to run.

:func:`resolve` turns a validated :class:`ScenarioFile` and its robot into a :class:`Scenario`, or into the
list of problems (location in the scenario document, message) that prevent it: unknown DOFs, arms or links,
gain vectors of the wrong length, unreachable grasp targets, unknown controller types.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Hashable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydantic import ValidationError

from ..control import Controller, FieldError, get_type
from ..files.errors import error_locations
from ..files.yamlio import dump_yaml
from ..model.ik import Goal, IKError, path_dofs, solve_goals
from ..model.payload import RigidBody
from ..model.robot import Robot
from ..model.spatial import rot_rpy, rot_to_quat
from ..schema.robot import InertiaSpec, RobotFile
from ..schema.scenario import ActuatorSpec, DisturbanceSpec, GoalSpec, PayloadBody, ScenarioFile, SensorSpec
from ..sim import disturbances as dist
from ..sim.actuators import ActuatorModel, peak_at_rest
from ..sim.limits import noise_problems, position_problems, run_problems
from ..sim.metrics import indicator_problems
from ..sim.sensors import SensorModel
from ..sim.trajectory import QuinticReference

__all__ = ["Scenario", "controller_problems", "resolve", "scenario_json_schema"]

Loc = tuple[Hashable, ...]
Problems = list[tuple[Loc, str]]


@dataclass(frozen=True)
class Scenario:
    """Everything a run needs; ``spec`` is the resolved document (every ``extends:`` applied). Simulated by
    :func:`spacectl.run.simulation.simulate` (``spacectl.simulate``): the scenario does not run itself."""

    spec: ScenarioFile
    robot: Robot
    plant: Robot
    q0: np.ndarray
    dq0: np.ndarray
    reference: QuinticReference
    disturbance: tuple[np.ndarray, np.ndarray]
    controllers: dict[str, Controller]
    source: Path | None = None
    documents: tuple[Path, ...] = field(default_factory=tuple)
    document: dict | None = None  # the resolved document (extends applied, robot inline)
    robot_file: Path | None = None  # the robot file the robot was read from (None: given inline)
    sensors: SensorModel | None = None  # None: the controllers read the true state (no section, or neutral)
    actuators: ActuatorModel | None = None  # None: the plant receives the law's F (no section, or neutral)

    @property
    def name(self) -> str:
        return self.spec.name

    @functools.cached_property
    def document_yaml(self) -> str:
        """:attr:`document` as YAML (:func:`~spacectl.files.yamlio.dump_yaml`), dumped once for every run
        stored from this scenario."""
        if self.document is None:
            raise ValueError(f"scenario {self.name!r} has no resolved document (it was not loaded from a file)")
        return dump_yaml(self.document)


def resolve(spec: ScenarioFile, robot: Robot, robot_file: RobotFile) -> tuple[Scenario | None, Problems]:
    """Build the scenario against its robot (read from ``robot_file``), or report every problem found.

    A section that failed the shape check is None (:func:`spacectl.files.errors.check_data`): the others are
    still checked against the robot, so that one pass reports every problem, and no scenario is built.
    Positions that would overflow the IK and noise tables too large to draw skip what would use them.
    """
    too_far, too_much_noise = position_problems(spec), noise_problems(spec)
    problems: Problems = [*too_far, *too_much_noise]
    plant = robot if spec.plant is None else _plant(spec, robot, robot_file, problems)
    nominal = robot
    if spec.payload is not None:
        plant = _with_payloads(spec, plant, "plant", problems)
        nominal = _with_payloads(spec, robot, "model", problems)
    q0, dq0 = (None, None) if spec.initial is None or too_far else _initial_state(spec, robot, problems)
    reference = _reference(spec, robot, q0, problems) if q0 is not None and spec.trajectory is not None else None
    disturbance = None if spec.disturbances is None or too_much_noise else _disturbance(spec, robot, problems)
    controllers = {} if spec.controllers is None else _controllers(spec, nominal, problems, q0)
    if spec.simulation is not None and spec.trajectory is not None:
        problems += run_problems(spec, {name: c.period for name, c in controllers.items()}, robot.nq, robot.nv)
        problems += indicator_problems(spec, {name: c.period for name, c in controllers.items()})
    periods = {name: c.period for name, c in controllers.items()}
    sensors = None if spec.sensors is None else _sensors(spec.sensors, robot, periods, problems)
    actuators = None if spec.actuators is None else _actuators(spec, robot, periods, q0, disturbance, problems)
    if problems or _broken_sections(spec):
        return None, problems
    scenario = Scenario(spec, nominal, plant, q0, dq0, reference, disturbance, controllers)
    scenario = dataclasses.replace(scenario, sensors=sensors, actuators=actuators)
    return scenario, []


def _payload_body(body: PayloadBody) -> RigidBody:
    inertia = np.zeros((3, 3)) if body.inertia is None else body.inertia.matrix()
    return RigidBody(body.mass, np.asarray(body.com, float), inertia)


def _with_payloads(spec: ScenarioFile, robot: Robot, which: str, problems: Problems) -> Robot:
    """``robot`` holding the ``which`` ('plant' or 'model') payloads of the scenario, keyed by tip (an arm's
    name for its sole tip); unknown tips are reported once, with the plant."""
    bodies = {}
    for tip, entry in spec.payload.items():
        if tip not in robot.tip_names:
            if which == "plant":
                msg = f"robot {robot.name!r} has no tip {tip!r} (tips: {', '.join(robot.tip_names)})"
                problems.append((("payload", tip), msg))
        elif getattr(entry, which) is not None:
            bodies[tip] = _payload_body(getattr(entry, which))
    return robot.with_payloads(bodies)


def _broken_sections(spec: ScenarioFile) -> list[str]:
    """The fields of a partial spec that failed validation (None where the schema allows no None)."""
    fields = type(spec).model_fields.items()
    return [
        name
        for name, info in fields
        if getattr(spec, name) is None
        and (info.is_required() or info.get_default(call_default_factory=True) is not None)
    ]


def _plant(spec: ScenarioFile, robot: Robot, robot_file: RobotFile, problems: Problems) -> Robot:
    overrides = {}
    for key, link in spec.plant.links.items():
        arm, _, number = key.rpartition(".")
        i = int(number)
        if arm not in robot.arm_names or i > len(robot.description.arm(arm).links):
            where = (
                f"arm {arm!r} has {len(robot.description.arm(arm).links)} links"
                if arm in robot.arm_names
                else (f"no arm {arm!r} (arms: {', '.join(robot.arm_names)})")
            )
            problems.append((("plant", "links", key), f"robot {robot.name!r} has no link {key}: {where}"))
            continue
        o = {}
        if link.mass is not None:
            o["mass"] = link.mass
        if link.com is not None:
            o["com"] = link.com
        if link.inertia is not None:  # the fields given replace the nominal ones, the others are kept
            nominal = robot_file.arms[arm].links[i - 1].inertia.model_dump(exclude_none=True)
            given = {f: getattr(link.inertia, f) for f in link.inertia.model_fields_set}
            try:
                o["inertia"] = InertiaSpec.model_validate({**nominal, **given}).matrix()
            except ValidationError as exc:
                problems.extend(
                    (("plant", "links", key, "inertia", *sub), msg) for sub, msg in error_locations(exc, {})
                )
                continue
        overrides[(arm, i)] = o
    return robot.with_links(overrides) if overrides else robot


def _base_attitude(spec: ScenarioFile, robot: Robot, problems: Problems):
    base = spec.initial.base
    loc = ("initial", "base")
    if robot.kind == "planar":
        if base.rpy_deg is not None or base.quaternion is not None:
            problems.append((loc, "a planar base takes yaw_deg, not rpy_deg or quaternion"))
        if len(base.position) == 3 and base.position[2] != 0.0:
            problems.append(((*loc, "position"), "a planar base moves in the x-y plane: z must be 0"))
        return math.radians(base.yaw_deg or 0.0)
    if len(base.position) != 3:
        problems.append(((*loc, "position"), "a spatial base needs [x, y, z]"))
    if base.quaternion is not None:
        quat = np.asarray(base.quaternion, float)
        return quat / np.linalg.norm(quat)
    rpy = base.rpy_deg if base.rpy_deg is not None else [0.0, 0.0, base.yaw_deg or 0.0]
    return rot_to_quat(rot_rpy(*np.radians(rpy)))


def _initial_state(spec: ScenarioFile, robot: Robot, problems: Problems):
    n0 = len(problems)
    attitude = _base_attitude(spec, robot, problems)
    joints = {}
    given = spec.initial.joints_deg
    for arm in given:
        if arm not in robot.arm_names:
            problems.append((("initial", "joints_deg", arm), f"robot {robot.name!r} has no arm {arm!r}"))
    for arm in robot.arm_names:
        n = len(robot.description.arm(arm).links)
        if arm not in given:
            problems.append((("initial", "joints_deg"), f"missing the joint angles of arm {arm!r}"))
        elif len(given[arm]) != n:
            problems.append((("initial", "joints_deg", arm), f"arm {arm!r} has {n} joints, got {len(given[arm])}"))
        else:
            joints[arm] = robot.joint_values(arm, given[arm])
    dq0 = np.zeros(robot.nv)
    if spec.initial.velocity is not None:
        if len(spec.initial.velocity) != robot.nv:
            msg = f"needs {robot.nv} values, one per DOF ({', '.join(robot.dof_names)})"
            problems.append((("initial", "velocity"), msg))
        else:
            dq0 = np.asarray(spec.initial.velocity, float)
    if len(problems) > n0:
        return None, dq0
    position = list(spec.initial.base.position) + [0.0] * (3 - len(spec.initial.base.position))
    return robot.configuration(position, attitude, joints), dq0


def _goal_joints(robot: Robot, key: str) -> np.ndarray | None:
    """The velocity indices a goal's ``joints_deg`` sets: an arm's joints under an arm's name, the joints on
    the path to an end effector under its name; None for a name that is neither."""
    if key in robot.arm_names:
        s = robot.arm_dofs(key)
        return np.arange(s.start, s.stop)
    if key in robot.tip_names:
        return path_dofs(robot, key)
    return None


def _joint_values(robot: Robot, dofs: np.ndarray, values: list[float]) -> np.ndarray:
    """Joint coordinates from a goal's ``joints_deg`` at velocity indices ``dofs``: degrees for a revolute
    joint (to rad), metres for a prismatic one (as given), as :meth:`~spacectl.model.robot.Robot.joint_values`."""
    types = robot.joint_types
    return np.array(
        [v if types[i - robot.n_base] == "prismatic" else math.radians(v) for i, v in zip(dofs, values, strict=True)]
    )


def _tip_goal(robot: Robot, key: str, goal: GoalSpec, loc: Loc, problems: Problems) -> Goal | None:
    """A goal's end-effector target, its fields checked against the robot's kind."""
    n0 = len(problems)
    if robot.kind == "planar":
        if goal.rpy_deg is not None:
            problems.append(((*loc, "rpy_deg"), "a planar robot's end-effector attitude is attitude_deg"))
        if len(goal.tip) == 3 and goal.tip[2] != 0.0:
            problems.append(((*loc, "tip"), "a planar robot's end effector moves in the x-y plane: z must be 0"))
        attitude = None if goal.attitude_deg is None else math.radians(goal.attitude_deg)
        position = np.asarray(goal.tip[:2], float)
    else:
        if goal.attitude_deg is not None:
            problems.append(((*loc, "attitude_deg"), "a spatial robot's end-effector attitude is rpy_deg"))
        if len(goal.tip) != 3:
            problems.append(((*loc, "tip"), "a spatial robot's end effector needs [x, y, z]"))
        attitude = None if goal.rpy_deg is None else rot_rpy(*np.radians(goal.rpy_deg))
        position = np.asarray(goal.tip, float)
    return Goal(key, position, attitude) if len(problems) == n0 else None


def _reference(spec: ScenarioFile, robot: Robot, q0: np.ndarray, problems: Problems) -> QuinticReference | None:
    """The quintic from q0 to the goals: joint angles as given, end-effector goals by IK with the base and the
    given joints held (:func:`spacectl.model.ik.solve_goals`, every goal at once)."""
    q_goal = q0.copy()
    shift = robot.nq - robot.nv
    n0 = len(problems)
    held: dict[int, str] = {}  # velocity index -> the goal that set it
    targets: list[Goal] = []
    for key, goal in spec.trajectory.goals.items():
        loc = ("trajectory", "goals", key)
        dofs = _goal_joints(robot, key) if goal.joints_deg is not None else None
        if key not in robot.tip_names and dofs is None:
            kinds = "end effector or arm" if goal.joints_deg is not None else "end effector"
            problems.append(
                (loc, f"robot {robot.name!r} has no {kinds} {key!r} (end effectors: {', '.join(robot.tip_names)})")
            )
            continue
        if goal.joints_deg is None:
            target = _tip_goal(robot, key, goal, loc, problems)
            if target is not None:
                targets.append(target)
            continue
        if len(goal.joints_deg) != dofs.shape[0]:
            names = ", ".join(robot.dof_names[i] for i in dofs)
            problems.append(
                ((*loc, "joints_deg"), f"{key!r} has {dofs.shape[0]} joints ({names}), got {len(goal.joints_deg)}")
            )
            continue
        theta = _joint_values(robot, dofs, goal.joints_deg)
        for i, value in zip(dofs, theta, strict=True):
            if i in held and q_goal[i + shift] != value:
                problems.append(
                    (
                        (*loc, "joints_deg"),
                        f"joint {robot.dof_names[i]} is set by the goal of {held[i]} too, to another angle",
                    )
                )
                break
            held.setdefault(int(i), key)
        q_goal[dofs + shift] = theta
    if len(problems) > n0:
        return None
    try:
        q_goal = solve_goals(robot, q_goal, targets, held=held)
    except IKError as exc:
        problems.extend((("trajectory", "goals", tip), msg) for tip, msg in exc.problems)
        return None
    return QuinticReference(q0.copy(), q_goal, spec.trajectory.duration)


def _disturbance_rows(i: int, d: DisturbanceSpec, dof: int, j: int, duration: float, noise: list[np.ndarray]):
    base_frame = 1.0 if d.frame == "base" else 0.0
    row = np.zeros(dist.TERM_COLS)
    row[dist.DOF], row[dist.FRAME] = dof, base_frame
    rows = []
    for sine in d.sines:
        r = row.copy()
        r[dist.KIND], r[dist.AMP], r[dist.OMEGA], r[dist.PHASE] = (
            dist.SINE,
            sine.amplitude,
            sine.omega,
            math.radians(sine.phase_deg),
        )
        rows.append(r)
    if d.constant != 0.0:
        r = row.copy()
        r[dist.KIND], r[dist.AMP] = dist.CONSTANT, d.constant
        rows.append(r)
    for step in d.steps:
        r = row.copy()
        r[dist.KIND], r[dist.AMP], r[dist.T0] = dist.STEP, step.amplitude, step.time
        rows.append(r)
    if d.noise is not None:
        n = math.ceil(duration / d.noise.dt) + 1
        rng = np.random.default_rng(np.random.SeedSequence(d.noise.seed, spawn_key=(i, j)))
        r = row.copy()
        r[dist.KIND], r[dist.AMP], r[dist.NOISE_DT] = dist.NOISE, d.noise.std, d.noise.dt
        r[dist.NOISE_START], r[dist.NOISE_LEN] = sum(len(a) for a in noise), n
        noise.append(rng.standard_normal(n))
        rows.append(r)
    return rows


def _disturbance(spec: ScenarioFile, robot: Robot, problems: Problems):
    rows, noise = [], []
    index = {name: k for k, name in enumerate(robot.dof_names)}
    for i, d in enumerate(spec.disturbances):
        for j, name in enumerate(d.dofs):
            loc = ("disturbances", i, "dofs", j)
            if name not in index:
                problems.append((loc, f"unknown DOF {name!r} (DOFs: {', '.join(robot.dof_names)})"))
                continue
            if d.frame == "base" and index[name] >= robot.n_base:
                problems.append((loc, f"frame: base applies to base DOFs only, not {name!r}"))
                continue
            duration = 0.0 if spec.simulation is None else spec.simulation.duration  # None: only checked
            rows.extend(_disturbance_rows(i, d, index[name], j, duration, noise))
    terms = dist.link_shared_signals(np.array(rows, dtype=float).reshape(-1, dist.TERM_COLS))
    return terms, (np.concatenate(noise) if noise else np.zeros(0))


def _per_dof(value, robot: Robot, loc: Loc, problems: Problems, neutral: float, applies=None) -> np.ndarray:
    """A sensor or actuator setting per DOF: one value for every DOF it ``applies`` to (a predicate on the DOF's
    index; default all), or ``{<DOF or arm>: value}`` (an arm: each of its joints, a DOF's own entry first);
    the others at ``neutral``. A DOF named that the setting does not apply to is a problem."""
    out = np.full(robot.nv, float(neutral))
    applies = applies or (lambda i: True)
    if not isinstance(value, dict):
        for i in range(robot.nv):
            if applies(i):
                out[i] = value
        return out
    index = {name: i for i, name in enumerate(robot.dof_names)}
    arms = [key for key in value if key in robot.arm_names and key not in index]
    for key in [*arms, *(key for key in value if key not in arms)]:
        if key in arms:
            s = robot.arm_dofs(key)
            dofs = [i for i in range(s.start, s.stop) if applies(i)]
        elif key in index:
            if not applies(index[key]):
                problems.append(((*loc, key), f"does not apply to {key!r}"))
                continue
            dofs = [index[key]]
        else:
            msg = f"unknown DOF or arm {key!r} (DOFs: {', '.join(robot.dof_names)}; arms: {', '.join(robot.arm_names)})"
            problems.append(((*loc, key), msg))
            continue
        out[dofs] = value[key]
    return out


def _whole_periods(delay: float, periods: dict[str, float], loc: Loc, problems: Problems) -> None:
    """A delay must be k whole sampling periods of every controller: one problem naming those it is not."""
    off = [(name, period, delay / period) for name, period in periods.items()]
    off = [
        f"{k:.4g} periods of {name} ({period:g} s)" for name, period, k in off if abs(k - round(k)) > 1e-9 * max(1.0, k)
    ]
    if off:
        problems.append((loc, f"{delay:g} s is {', '.join(off)}: a delay is a whole number of sampling periods"))


def _coordinate(robot: Robot, i: int) -> int | None:
    """The configuration coordinate of velocity index i; None for a spatial base's attitude (a quaternion)."""
    if robot.kind == "planar" or i < 3:
        return i
    return None if i < 6 else i + 1


def _sensors(spec: SensorSpec, robot: Robot, periods: dict[str, float], problems: Problems) -> SensorModel | None:
    """The resolved ``sensors:`` section; None at every neutral value (the loop then skips it)."""
    loc = ("sensors",)
    lengths = [robot.dof_units[d][0] == "m" for d in robot.dof_names]
    with np.errstate(over="ignore"):  # an overflow is the problem below
        q_std = spec.noise_scale * _per_dof(spec.q_noise, robot, (*loc, "q_noise"), problems, 0.0)
        dq_std = spec.noise_scale * _per_dof(spec.dq_noise, robot, (*loc, "dq_noise"), problems, 0.0)
    if not (np.isfinite(q_std).all() and np.isfinite(dq_std).all()):
        problems.append(((*loc, "noise_scale"), f"{spec.noise_scale:g} times a noise std is not a finite number"))
    quantum = np.zeros(robot.nq)
    if spec.counts_per_rev is not None:
        counts = _per_dof(
            spec.counts_per_rev, robot, (*loc, "counts_per_rev"), problems, 0.0,
            lambda i: not lengths[i] and _coordinate(robot, i) is not None,
        )  # fmt: skip
        for i in np.flatnonzero(counts):
            quantum[_coordinate(robot, i)] = 2.0 * math.pi / counts[i]
    if spec.resolution is not None:
        metres = _per_dof(spec.resolution, robot, (*loc, "resolution"), problems, 0.0, lambda i: lengths[i])
        for i in np.flatnonzero(metres):
            quantum[_coordinate(robot, i)] = metres[i]
    _whole_periods(spec.delay, periods, (*loc, "delay"), problems)
    neutral = not (q_std.any() or dq_std.any() or quantum.any() or spec.delay)
    if neutral and spec.velocity == "measured" and spec.velocity_filter_hz is None:
        return None
    difference = spec.velocity == "difference"
    filter_hz, bandwidth_hz = spec.velocity_filter_hz, spec.noise_bandwidth_hz
    return SensorModel(q_std, dq_std, spec.seed, quantum, difference, filter_hz, spec.delay, bandwidth_hz)


def _actuators(
    spec: ScenarioFile, robot: Robot, periods: dict[str, float], q0, disturbance, problems: Problems
) -> ActuatorModel | None:
    """The resolved ``actuators:`` section; None at every neutral value (the loop then skips it). A
    saturation below the peak of f_D on its DOF at rest (:func:`~spacectl.sim.actuators.peak_at_rest`) is a
    problem: no input within it holds the robot still."""
    section: ActuatorSpec = spec.actuators
    loc = ("actuators",)
    f_max = _per_dof(math.inf if section.f_max is None else section.f_max, robot, (*loc, "f_max"), problems, math.inf)
    rate = _per_dof(math.inf if section.rate is None else section.rate, robot, (*loc, "rate"), problems, math.inf)
    tau = _per_dof(section.tau, robot, (*loc, "tau"), problems, 0.0)
    _whole_periods(section.delay, periods, (*loc, "delay"), problems)
    if np.isfinite(f_max).any() and q0 is not None and disturbance is not None and spec.simulation is not None:
        step = min([spec.simulation.max_step, *periods.values()])
        peak = peak_at_rest(robot.model.kind, disturbance, q0, robot.nv, spec.simulation.duration, step)
        given = section.f_max if isinstance(section.f_max, dict) else {}
        arm_of = {i: arm for arm in robot.arm_names for i in range(robot.arm_dofs(arm).start, robot.arm_dofs(arm).stop)}
        below: dict[Loc, list[str]] = {}
        for i in np.flatnonzero(f_max < peak):
            name = robot.dof_names[i]
            key = name if name in given else arm_of.get(i) if arm_of.get(i) in given else None
            unit = robot.dof_units[name][2]
            below.setdefault((*loc, "f_max") + ((key,) if key else ()), []).append(
                f"{f_max[i]:g} {unit} on {name} is below {peak[i]:.4g} {unit}"
            )
        needs = "the peak of the disturbance on that DOF at rest, which holding the robot still needs"
        problems.extend((where, f"{', '.join(found)}: {needs}") for where, found in below.items())
    if np.isinf(f_max).all() and np.isinf(rate).all() and not tau.any() and not section.delay:
        return None
    return ActuatorModel(f_max, rate, tau, section.delay)


def controller_problems(spec: ScenarioFile) -> Problems:
    """The problems of the controller settings that need no robot (types, fields, values): what can still be
    checked when the robot file itself is invalid."""
    problems: Problems = []
    _controllers(spec, None, problems)
    return problems


def _controllers(
    spec: ScenarioFile, robot: Robot | None, problems: Problems, q0: np.ndarray | None = None
) -> dict[str, Controller]:
    """The controllers built for ``robot`` (the nominal model), each ``{per_inertia: k}`` gain as k H_ii(q0);
    with ``robot`` None, their settings only checked, and with ``q0`` None (the initial state has problems of
    its own) those with such a gain too."""
    built = {}
    for name, raw in spec.controllers.items():
        loc: Loc = ("controllers", name)
        try:
            ctype = get_type(str(raw.get("type")))
        except KeyError as exc:
            where = (*loc, "type") if "type" in raw else loc
            problems.append((where, exc.args[0] if "type" in raw else "missing required field: type"))
            continue
        try:
            config = ctype.config.model_validate(raw)
            if robot is not None and (q0 is not None or not config.inertia_factors()):
                built[name] = ctype.build(name, config, robot, q0)
        except ValidationError as exc:
            problems.extend(((*loc, *sub), msg) for sub, msg in error_locations(exc, raw))
        except FieldError as exc:
            problems.append(((*loc, exc.field), exc.message))
    return built


def scenario_json_schema() -> dict:
    """JSON Schema of a resolved scenario document, each controller entry described by the config models of
    the registered controller types (one of them, chosen by ``type``)."""
    from ..control import controller_types

    schema = ScenarioFile.model_json_schema()
    defs = schema.setdefault("$defs", {})
    choices = []
    for name, ctype in controller_types().items():
        sub = ctype.config.model_json_schema(by_alias=True, ref_template="#/$defs/{model}")
        defs.update(sub.pop("$defs", {}))
        defs[f"controller_{name}"] = sub
        choices.append({"$ref": f"#/$defs/controller_{name}"})
    controllers = schema["properties"]["controllers"]
    for pattern in controllers.get("patternProperties", {}):
        controllers["patternProperties"][pattern] = {"oneOf": choices}
    controllers["additionalProperties"] = False  # controller names must match the pattern
    return schema
