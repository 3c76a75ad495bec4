"""Wall time of the closed loop: ``spacectl run`` of Case C (three controllers, 10 s simulated) in a fresh
process with its on-disk compile caches warm, and the same loop written plainly in Python on Pinocchio and
on MuJoCo.

Run by ``make bench``. The fresh-process figure is what a user waits for; the per-run figures are the
simulator alone. The Pinocchio baseline integrates the same plant (the exported URDF, payload included)
with the same RK4, ZOH and control laws, from a Python loop calling crba / rnea / aba; the MuJoCo one steps
the exported MJCF with mj_step's RK4. The scripts' figures are their loops alone (no imports, no model
loading): the comparison is the harder one for spacectl, whose figure includes its start-up.

Two tables explain the figure: the time per control step of each loop beside its dynamics calls alone
(4 forward dynamics per RK4 step, plus H and C for a model-based law, each timed from compiled code), and
the floor a Python process starts from (interpreter, numpy, numba), with MuJoCo's own C step for scale.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np
from numba import njit

import spacectl
from spacectl.model import dynamics

ROOT = Path(__file__).resolve().parents[1]
CASE_C = ROOT / "scenarios" / "paper" / "case_c.yaml"
SPACECTL = Path(sys.executable).with_name("spacectl")


def fresh_process_seconds(jobs: int, repeats: int = 3) -> list[float]:
    """Wall seconds of ``spacectl run case_c.yaml --jobs N`` in new processes (first run warms the caches)."""
    times = []
    with tempfile.TemporaryDirectory() as out:
        for i in range(repeats + 1):
            start = time.perf_counter()
            cmd = [str(SPACECTL), "run", str(CASE_C), "--out", out, "--force", "--quiet", "--jobs", str(jobs)]
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            if i:
                times.append(time.perf_counter() - start)
    return times


def scripted_law(scenario, controller: str, model_terms):
    """The controller's law as a user would script it: ``F(t, q, v)``; ``model_terms(q, v)`` gives the
    nominal H and C (only the CTC and CTC-SMC call it). Memory (the TDE's F_{k-1}, dq_{k-1}) in the closure."""
    ctrl = scenario.controllers[controller]
    cfg = scenario.spec.controllers[controller]
    ref, n, delta = scenario.reference, scenario.robot.nv, ctrl.period
    lam, G, psi = (np.broadcast_to(np.asarray(cfg.get(k, 1.0), float), n) for k in ("lambda", "gain", "boundary_layer"))
    memory = {"F": np.zeros(n), "v": None}

    def law(t, q, v):
        q_d, dq_d, ddq_d = ref.sample(0, t)
        e, de = q_d - q, dq_d - v
        s = de + lam * e
        sat = np.where(np.abs(s) > psi, np.sign(s), s / psi)
        if ctrl.type == "tde_smc":
            h_bar = np.asarray(cfg["h_bar"], float)
            v_prev = memory["v"]
            N_hat = np.zeros(n) if v_prev is None else memory["F"] - h_bar * (v - v_prev) / delta
            F = h_bar * (ddq_d + lam * de) + N_hat + G * sat
            memory["F"], memory["v"] = F, v.copy()
            return F
        H, C = model_terms(q, v)
        if ctrl.type == "ctc":
            return H @ ddq_d + C + np.asarray(cfg["kp"]) * e + np.asarray(cfg["kd"]) * de
        return H @ (ddq_d + lam * de) + C + G * sat

    return law


def pinocchio_baseline(controller: str) -> float:
    """Seconds of a plain-Python closed loop on Pinocchio for one Case C controller."""
    import pinocchio as pin

    from spacectl.formats.urdf import robot_to_urdf
    from spacectl.scenario.load import load_scenario
    from spacectl.sim.disturbances import evaluate

    scenario = load_scenario(CASE_C)
    with tempfile.TemporaryDirectory() as tmp:
        models = []
        for robot in (scenario.robot, scenario.plant):
            path = Path(tmp) / f"{len(models)}.urdf"
            path.write_text(robot_to_urdf(robot.description, robot.overrides))
            model = pin.buildModelFromUrdf(str(path))
            model.gravity.setZero()
            models.append((model, model.createData()))
    (nominal, nd), (plant, pd) = models
    terms, noise = scenario.disturbance
    n, delta = scenario.robot.nv, scenario.controllers[controller].period
    q, v = scenario.q0.copy(), np.zeros(n)

    def model_terms(q, v):
        H = pin.crba(nominal, nd, q)
        return np.triu(H) + np.triu(H, 1).T, pin.rnea(nominal, nd, q, v, np.zeros(n))

    law = scripted_law(scenario, controller, model_terms)

    def accel(t, q, v, F):
        return pin.aba(plant, pd, q, v, F - evaluate(0, terms, noise, t, q, n))

    start = time.perf_counter()
    steps = round(scenario.spec.simulation.duration / delta)
    for k in range(steps):
        t = k * delta
        F = law(t, q, v)
        substeps = scenario.spec.simulation.substeps_for(delta)
        h = delta / substeps
        for j in range(substeps):
            tj = t + j * h
            k1v = accel(tj, q, v, F)
            k2v = accel(tj + h / 2, q + h / 2 * v, v + h / 2 * k1v, F)
            k3v = accel(tj + h / 2, q + h / 2 * (v + h / 2 * k1v), v + h / 2 * k2v, F)
            k4v = accel(tj + h, q + h * (v + h / 2 * k2v), v + h * k3v, F)
            q = q + h / 6 * (v + 2 * (v + h / 2 * k1v) + 2 * (v + h / 2 * k2v) + (v + h * k3v))
            v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return time.perf_counter() - start


def mujoco_baseline(controller: str) -> float:
    """Seconds of a plain-Python closed loop on MuJoCo for one Case C controller: the same ZOH and laws, the
    plant stepped by MuJoCo's own RK4 (mj_step, F in ctrl, f_D in qfrc_applied held over each step), H and C
    of the nominal model from mj_fullM and qfrc_bias. The planar MJCF's coordinates are spacectl's."""
    import mujoco

    from spacectl.formats.mjcf import robot_to_mjcf
    from spacectl.scenario.load import load_scenario
    from spacectl.sim.disturbances import evaluate

    scenario = load_scenario(CASE_C)
    delta, n = scenario.controllers[controller].period, scenario.robot.nv
    substeps = scenario.spec.simulation.substeps_for(delta)
    h = delta / substeps
    plant = mujoco.MjModel.from_xml_string(
        robot_to_mjcf(scenario.plant.description, scenario.plant.overrides, timestep=h)
    )
    nominal = mujoco.MjModel.from_xml_string(robot_to_mjcf(scenario.robot.description, scenario.robot.overrides))
    pd, nd = mujoco.MjData(plant), mujoco.MjData(nominal)
    terms, noise = scenario.disturbance
    pd.qpos[:] = scenario.q0
    H = np.zeros((n, n))

    def model_terms(q, v):
        nd.qpos[:], nd.qvel[:] = q, v
        mujoco.mj_forward(nominal, nd)
        mujoco.mj_fullM(nominal, nd, H)
        return H, nd.qfrc_bias.copy()

    law = scripted_law(scenario, controller, model_terms)
    start = time.perf_counter()
    for k in range(round(scenario.spec.simulation.duration / delta)):
        t = k * delta
        F = law(t, pd.qpos.copy(), pd.qvel.copy())
        pd.ctrl[:] = F
        for j in range(substeps):
            pd.qfrc_applied[:] = -evaluate(0, terms, noise, t + j * h, pd.qpos, n)
            mujoco.mj_step(plant, pd)
    return time.perf_counter() - start


def in_process_seconds() -> dict[str, tuple[float, int]]:
    """(wall seconds, control samples) of each Case C run, simulated in this process (caches warm)."""
    from spacectl.scenario.load import load_scenario

    scenario = load_scenario(CASE_C)
    runs = {name: spacectl.simulate(scenario, name) for name in scenario.controllers}
    return {name: (run.wall_time, run.t.size) for name, run in runs.items()}


INNER = 2000


@njit
def _dynamics_alone(model, data, nominal, nominal_data, q, v, F, with_model: bool, rk4_steps: int) -> None:
    """INNER control steps' dynamics calls: 4 forward dynamics per RK4 step, H and C if the law uses them."""
    for _ in range(INNER):
        q[-1] += 1e-9
        if with_model:
            dynamics.mass_matrix_and_bias(nominal, nominal_data, q, v)
        for _ in range(4 * rk4_steps):
            dynamics.forward_dynamics(model, data, q, v, F)


def per_step_rows(seconds: dict[str, tuple[float, int]]) -> list[tuple[str, float, float]]:
    """(controller, us per control step of the loop, us of its dynamics calls alone)."""
    from spacectl.scenario.load import load_scenario

    scenario = load_scenario(CASE_C)
    plant, nominal = scenario.plant.kernel_model, scenario.robot.kernel_model
    q, v, F = scenario.q0.copy(), np.zeros(scenario.robot.nv), np.zeros(scenario.robot.nv)
    rows = []
    for name, (wall, samples) in seconds.items():
        ctrl = scenario.controllers[name]
        steps = scenario.spec.simulation.substeps_for(ctrl.period)
        pd, nd = scenario.plant.data, scenario.robot.data
        args = (plant, pd, nominal, nd, q, v, F, ctrl.type != "tde_smc", steps)
        _dynamics_alone(*args)
        best = min(timeit.repeat(lambda: _dynamics_alone(*args), number=5, repeat=5)) / 5  # noqa: B023
        rows.append((name, 1e6 * wall / samples, 1e6 * best / INNER))
    return rows


CACHED_CALL = """
from numba import njit
@njit(cache=True)
def f(x):
    return x + 1.0
f(1.0)
"""


def floor_seconds() -> dict[str, float]:
    """Median wall seconds of a fresh interpreter doing nothing, importing numpy, importing numba, and
    calling one trivial function from numba's disk cache (numba then loads its typing and lowering
    registries, and scipy.linalg for its BLAS): the floor of any numba program."""
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / "cached_call.py"
        script.write_text(CACHED_CALL)
        subprocess.run([sys.executable, str(script)], check=True)  # fills the cache
        cases = (("python -c pass", ["-c", "pass"]), ("import numpy", ["-c", "import numpy"]),
                 ("import numba", ["-c", "import numba"]), ("numba, 1 cached call", [str(script)]))  # fmt: skip
        for label, args in cases:
            times = []
            for _ in range(5):
                start = time.perf_counter()
                subprocess.run([sys.executable, *args], check=True)
                times.append(time.perf_counter() - start)
            out[label] = statistics.median(times)
    return out


def mujoco_c_step_us() -> float:
    """Microseconds of one mj_step (RK4) of the Case C plant inside MuJoCo's C loop (nstep), no Python."""
    import mujoco

    from spacectl.formats.mjcf import robot_to_mjcf
    from spacectl.scenario.load import load_scenario

    scenario = load_scenario(CASE_C)
    plant = mujoco.MjModel.from_xml_string(
        robot_to_mjcf(scenario.plant.description, scenario.plant.overrides, timestep=1e-3)
    )
    data = mujoco.MjData(plant)
    data.qpos[:] = scenario.q0
    mujoco.mj_step(plant, data, nstep=100)
    best = min(timeit.repeat(lambda: mujoco.mj_step(plant, data, nstep=10000), number=1, repeat=5))
    return 1e6 * best / 10000


def main() -> int:
    print("closed loop, Case C (ctc at 0.25 ms; ctc_smc, tde_smc at 1 ms; 10 s simulated)")
    for jobs, label in ((0, "default: a thread per CPU"), (1, "--jobs 1")):
        fresh = fresh_process_seconds(jobs)
        runs = ", ".join(f"{t:.2f}" for t in fresh)
        print(f"  spacectl run ({label}), fresh process, caches warm: median {statistics.median(fresh):.2f} s ({runs})")
    alone = in_process_seconds()
    for name, (seconds, _) in alone.items():
        print(f"  simulator alone, {name:8s} {seconds:6.2f} s")
    totals = {}
    for engine, label, baseline in (
        ("Pinocchio", "", pinocchio_baseline),
        ("MuJoCo", " (mj_step RK4)", mujoco_baseline),
    ):
        totals[engine] = 0.0
        for name in ("ctc", "ctc_smc", "tde_smc"):
            seconds = baseline(name)
            totals[engine] += seconds
            print(f"  plain Python on {engine}{label}, {name:8s} {seconds:6.2f} s")
        print(f"  plain Python on {engine}, total {totals[engine]:6.2f} s")
    total, total_mj = totals["Pinocchio"], totals["MuJoCo"]
    spacectl_run = statistics.median(fresh_process_seconds(0))
    print(
        f"  spacectl run (fresh process) / Pinocchio script: {spacectl_run / total:.2f}; / MuJoCo script: "
        f"{spacectl_run / total_mj:.2f}"
    )
    print()
    print(f"  {'per control step':<18} {'loop us':>8} {'dynamics alone us':>18} {'rest us':>8}")
    for name, loop_us, dyn_us in per_step_rows(alone):
        print(f"  {name:<18} {loop_us:>8.2f} {dyn_us:>18.2f} {loop_us - dyn_us:>8.2f}")
    print("  (dynamics alone: 4 forward dynamics per RK4 step, plus H and C for ctc and ctc_smc, from compiled code)")
    print()
    for label, seconds in floor_seconds().items():
        print(f"  floor: {label:<20} {seconds:6.3f} s (fresh process)")
    print(f"  MuJoCo's own C loop: {mujoco_c_step_us():.2f} us per mj_step (RK4) of the Case C plant")
    return 0


if __name__ == "__main__":
    sys.exit(main())
