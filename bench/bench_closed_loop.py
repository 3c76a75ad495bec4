"""Wall time of the closed loop: ``spacectl run`` of Case C (three controllers, 10 s simulated) in a fresh
process with its on-disk compile caches warm, and the same loop written plainly in Python on Pinocchio.

Run by ``make bench``. The fresh-process figure is what a user waits for; the per-run figures are the
simulator alone. The Pinocchio baseline integrates the same plant (the exported URDF, payload included)
with the same RK4, ZOH and control laws, from a Python loop calling crba / rnea / aba.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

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

    from spacectl.disturbances import evaluate
    from spacectl.scenario_loader import load_scenario
    from spacectl.urdf import robot_to_urdf

    scenario = load_scenario(CASE_C)
    with tempfile.TemporaryDirectory() as tmp:
        models = []
        for robot in (scenario.robot, scenario.plant):
            path = Path(tmp) / f"{len(models)}.urdf"
            path.write_text(robot_to_urdf(robot.spec, robot.overrides))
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

    from spacectl.disturbances import evaluate
    from spacectl.mjcf import robot_to_mjcf
    from spacectl.scenario_loader import load_scenario

    scenario = load_scenario(CASE_C)
    delta, n = scenario.controllers[controller].period, scenario.robot.nv
    substeps = scenario.spec.simulation.substeps_for(delta)
    h = delta / substeps
    plant = mujoco.MjModel.from_xml_string(robot_to_mjcf(scenario.plant.spec, scenario.plant.overrides, timestep=h))
    nominal = mujoco.MjModel.from_xml_string(robot_to_mjcf(scenario.robot.spec, scenario.robot.overrides))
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


def in_process_seconds() -> dict[str, float]:
    from spacectl.scenario_loader import load_scenario

    scenario = load_scenario(CASE_C)
    return {name: scenario.simulate(name).wall_time for name in scenario.controllers}


def main() -> int:
    print("closed loop, Case C (ctc at 0.25 ms; ctc_smc, tde_smc at 1 ms; 10 s simulated)")
    for jobs, label in ((0, "default: a thread per CPU"), (1, "--jobs 1")):
        fresh = fresh_process_seconds(jobs)
        runs = ", ".join(f"{t:.2f}" for t in fresh)
        print(f"  spacectl run ({label}), fresh process, caches warm: median {statistics.median(fresh):.2f} s ({runs})")
    for name, seconds in in_process_seconds().items():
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
