"""The payload Monte Carlo of Case C (scenarios/sweeps/payload_mc.yaml) scripted on MuJoCo's batch API, as a
good MuJoCo user would write it: the anchor ``bench/bench_batch_mc.py`` measures ``spacectl sweep`` against.

The same study as spacectl's: the paper's planar dual-arm robot exported by spacectl as MJCF (base: slide x,
slide y, hinge z; gravity off, no armature, damping or limits), MuJoCo's RK4 with timestep = the control
period delta (CTC 0.25 ms, the SMCs 1 ms: one RK4 step per period, as spacectl's ``max_step`` of 1 ms gives),
the input F held over the step (``ctrl``, one motor per DOF), Eq. 42's disturbances as ``qfrc_applied``
(the base terms given in the base frame, rotated by the base's yaw; the joint terms), evaluated at the start
of each step and held over it (spacectl evaluates f_D(t, q) at every RK4 stage: the one difference in the
physics, quantified by ``--no-disturbance`` and the suite's agreement test). The laws are Case C's, their
gains read from the resolved scenario, vectorised in numpy across the batch: CTC (Eq. 25), CTC-SMC
(Eqs. 29-35) and TDE-SMC (Eqs. 36-40, 44) with the boundary layer sat(s, psi). The CTC and the CTC-SMC need
the nominal model's H(q) and C(q, dq) (no payload): a second batch of the nominal model is set to the
measured states and run to the velocity stage (``forward(stage=mjSTAGE_VEL)``), its sparse mass matrix
``M`` scattered into (nsim, n, n) once per step by indices found once. Each sample's payload is the mass of
its arm's tip link (``body_mass`` expanded per simulation; Case C's payload CoM and inertia are fixed), drawn
by spacectl's own sweep expansion, so both simulate the same samples. No Python runs per sample per step.

Two halves, so that the timed one imports numpy and MuJoCo alone:

* ``prepare`` (imports spacectl): the sweep expanded, the models exported, the gains, the reference and the
  disturbance table read; the per-sample plant checked against spacectl's resolved plant of the sample at
  the first, lightest and heaviest draws. Written as one JSON file (``--write-study``).
* ``run_study`` (numpy and MuJoCo): each controller's samples in one ``mujoco.batch.Batch`` on ``--threads``
  threads; the per-sample RMS errors (Eq. 43), final states and divergence times, to ``--out`` (.npz).

  python bench/mujoco_payload_mc.py --samples 100 --threads 2 --out rms.npz
  python bench/mujoco_payload_mc.py --samples 300 --write-study study.json     # spacectl side, untimed
  python bench/mujoco_payload_mc.py --study study.json --threads 1 --out rms.npz  # the timed study
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PAYLOAD_MC = ROOT / "scenarios" / "sweeps" / "payload_mc.yaml"
CONTROLLERS = ("ctc", "ctc_smc", "tde_smc")

# the columns of spacectl's disturbance term table (spacectl/sim/disturbances.py), written out here so that
# the timed half needs no spacectl
_DOF, _FRAME, _KIND, _AMP, _OMEGA, _PHASE, _T0 = range(7)
_CONSTANT, _SINE, _STEP = 0, 1, 2
_BASE_FRAME = 1
# what the exported model does not use (no constraints, springs, dampers, sensors, gravity; F enters as
# qfrc_applied, so the motors need not run either): about 20 % of an RK4 step (measured)
_UNUSED = (
    "mjDSBL_CONSTRAINT", "mjDSBL_EQUALITY", "mjDSBL_FRICTIONLOSS", "mjDSBL_LIMIT", "mjDSBL_CONTACT", "mjDSBL_SPRING",
    "mjDSBL_DAMPER", "mjDSBL_GRAVITY", "mjDSBL_ACTUATION", "mjDSBL_SENSOR", "mjDSBL_AUTORESET", "mjDSBL_ISLAND",
)  # fmt: skip


def sweep_file(folder: Path, samples: int, controllers: tuple[str, ...] = CONTROLLERS) -> Path:
    """payload_mc with ``samples`` draws (its seed: the first N are payload_mc's own) and ``controllers``,
    its scenario path made absolute, written in ``folder``."""
    text = PAYLOAD_MC.read_text()
    scenario = (PAYLOAD_MC.parent / "../paper/case_c.yaml").resolve()
    text = text.replace("scenario: ../paper/case_c.yaml", f"scenario: {scenario}")
    text = text.replace("samples: 200", f"samples: {samples}")
    text = text.replace("controllers: [ctc, ctc_smc, tde_smc]", f"controllers: [{', '.join(controllers)}]")
    path = folder / "payload_mc.yaml"
    path.write_text(text)
    return path


def prepare(sweep_path: Path, *, disturbance: bool = True) -> dict[str, Any]:
    """The study as plain data (JSON-able): MJCF of the nominal robot and of Case C's plant, each sample's
    tip-link masses, the reference, the disturbance rows and each controller's gains, from spacectl's
    expansion of the sweep file and its resolved scenario. ``disturbance=False``: Eq. 42 left out."""
    import mujoco

    from spacectl.formats.mjcf import robot_to_mjcf
    from spacectl.run.expand import load_sweep
    from spacectl.sim import disturbances

    sweep, source = load_sweep(sweep_path)
    first = sweep.samples[0]
    scenario = source.load(sweep.overrides(first))
    robot, plant = scenario.robot, scenario.plant
    nominal_xml = robot_to_mjcf(robot.description, robot.overrides)
    plant_xml = robot_to_mjcf(plant.description, plant.overrides)
    nominal_model = mujoco.MjModel.from_xml_string(nominal_xml)
    joints = [mujoco.mj_id2name(nominal_model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(nominal_model.njnt)]
    if joints != list(robot.dof_names) or nominal_model.nv != robot.nv or nominal_model.nq != robot.nq:
        raise SystemExit(f"the MJCF's joints {joints} are not spacectl's DOFs {list(robot.dof_names)}")
    # each drawn axis is the payload mass of an arm, held at its tip link's CoM: that body's mass
    bodies, draws = [], []
    for path in sweep.spec.draws:
        parts = path.split(".")
        if len(parts) != 4 or parts[0] != "payload" or parts[2:] != ["plant", "mass"]:
            raise SystemExit(f"{path}: this script draws payload.<arm>.plant.mass only")
        site = mujoco.mj_name2id(nominal_model, mujoco.mjtObj.mjOBJ_SITE, f"{parts[1]}_tip")
        body = int(nominal_model.site_bodyid[site])
        bodies.append(mujoco.mj_id2name(nominal_model, mujoco.mjtObj.mjOBJ_BODY, body))
        draws.append([float(s.values[path]) for s in sweep.samples])
    link_mass = [float(nominal_model.body(b).mass[0]) for b in bodies]
    masses = (np.asarray(link_mass)[:, None] + np.asarray(draws)).T  # (samples, drawn bodies)
    _check_plants(sweep, source, plant_xml, bodies, masses)
    terms = scenario.disturbance[0] if disturbance else np.zeros((0, 11))
    if np.any(terms[:, _KIND] > _STEP):
        raise SystemExit("this script takes sines, constants and steps as disturbances, not noise")
    controllers = {}
    for name in sweep.controllers:
        law = scenario.controllers[name]
        params = {k: np.asarray(v, float).tolist() for k, v in law.params._asdict().items() if k != "switching"}
        params["switching"] = int(getattr(law.params, "switching", 1))  # 1: sat (Eq. 35), 0: sgn (Eq. 32)
        controllers[name] = {"type": law.type, "period": law.period, "params": params}
    sim = scenario.spec.simulation
    return {
        "sweep": sweep.name,
        "samples": list(sweep.sample_ids),
        "nominal_xml": nominal_xml,
        "plant_xml": plant_xml,
        "bodies": bodies,
        "masses": masses.tolist(),
        "q_start": scenario.reference.q_start.tolist(),
        "q_goal": scenario.reference.q_goal.tolist(),
        "trajectory_duration": scenario.reference.duration,
        "q0": scenario.q0.tolist(),
        "dq0": scenario.dq0.tolist(),
        "duration": sim.duration,
        "max_error": sim.max_error,
        "max_step": sim.max_step,
        "disturbance": terms[:, : _T0 + 1].tolist(),
        "controllers": controllers,
        "planar": robot.model.kind == disturbances.PLANAR,
    }


def _check_plants(sweep, source, plant_xml: str, bodies: list[str], masses: np.ndarray) -> None:
    """The per-sample plant this script builds (Case C's plant, the drawn bodies' masses replaced) is
    spacectl's resolved plant of the sample, at the first, the lightest and the heaviest draws."""
    import mujoco

    from spacectl.formats.mjcf import robot_to_mjcf

    ours = mujoco.MjModel.from_xml_string(plant_xml)
    for i in sorted({0, *np.argmin(masses, axis=0), *np.argmax(masses, axis=0)}):
        theirs = source.load(sweep.overrides(sweep.samples[i])).plant
        model = mujoco.MjModel.from_xml_string(robot_to_mjcf(theirs.description, theirs.overrides))
        mass = ours.body_mass.copy()
        for b, m in zip(bodies, masses[i], strict=True):
            mass[ours.body(b).id] = m
        for field, a, b in (
            ("body_mass", mass, model.body_mass),
            ("body_ipos", ours.body_ipos, model.body_ipos),
            ("body_inertia", ours.body_inertia, model.body_inertia),
            ("body_iquat", ours.body_iquat, model.body_iquat),
        ):
            if not np.allclose(a, b, rtol=1e-12, atol=0.0):
                raise SystemExit(f"sample {sweep.samples[i].id}: {field} {a} is not spacectl's plant's {b}")


def _reference(study: dict[str, Any], period: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q_d, dq_d, ddq_d) at t_k = k delta, k < n: the quintic rest-to-rest reference (Fig. 8), (n, nv) each,
    computed as spacectl's quintic_sample does (planar: every coordinate interpolated)."""
    q_start, q_goal, T = np.asarray(study["q_start"]), np.asarray(study["q_goal"]), study["trajectory_duration"]
    tau = np.clip(np.arange(n) * period / T, 0.0, 1.0)
    t2 = tau * tau
    t3 = t2 * tau
    s = t3 * (10.0 - 15.0 * tau + 6.0 * t2)
    ds = 30.0 * t2 * (1.0 - 2.0 * tau + t2) / T
    dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / (T * T)
    delta = q_goal - q_start
    return q_start + s[:, None] * delta, ds[:, None] * delta, dds[:, None] * delta


def _disturbance(study: dict[str, Any], period: float, n: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 42 at t_k, k < n: the inertial-frame part (n, nv) and the base-frame wrench [f_x, f_y, tau_z]
    (n, 3), which each step rotates by its sample's base yaw."""
    rows = np.asarray(study["disturbance"], float).reshape(-1, _T0 + 1)
    t = np.arange(n) * period
    inertial, base = np.zeros((n, nv)), np.zeros((n, 3))
    for dof, frame, kind, amp, omega, phase, t0 in rows:
        if kind == _SINE:
            value = amp * np.sin(omega * t + phase)
        elif kind == _CONSTANT:
            value = np.full(n, amp)
        else:
            value = np.where(t >= t0, amp, 0.0)
        if frame == _BASE_FRAME and dof < 3:
            base[:, int(dof)] += value
        else:
            inertial[:, int(dof)] += value
    return inertial, base


def _mass_matrix_scatter(model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rows, columns, transposed) indices that scatter MjData.M (the CSR mass matrix, lower triangle) into
    a dense (n, n) H; checked against mj_fullM at a state off the origin."""
    import mujoco

    rows = np.repeat(np.arange(model.nv), model.M_rownnz)
    cols = np.asarray(model.M_colind)
    data = mujoco.MjData(model)
    data.qpos[:] = np.linspace(0.3, 1.1, model.nq)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    dense = np.zeros_like(full)
    dense[rows, cols] = data.M
    dense[cols, rows] = data.M
    if not np.allclose(dense, full, rtol=1e-14, atol=0.0):
        raise SystemExit("MjData.M does not scatter into mj_fullM's matrix")
    return rows, cols, (cols * model.nv + rows)


def run_controller(study: dict[str, Any], name: str, threads: int) -> dict[str, np.ndarray]:
    """One controller over every sample, in one batch: per-sample RMS errors (Eq. 43), final q and dq, the
    time each diverged (NaN: it did not), and the wall seconds of the loop."""
    import mujoco
    from mujoco.batch import Batch, SimulationError

    law = study["controllers"][name]
    kind, period, p = law["type"], law["period"], {k: np.asarray(v) for k, v in law["params"].items()}
    masses = np.asarray(study["masses"], float)
    nsim = masses.shape[0]
    substeps = max(1, int(np.ceil(period / study["max_step"] - 1e-9)))
    plant = mujoco.MjModel.from_xml_string(study["plant_xml"])
    plant.opt.timestep = period / substeps
    for flag in _UNUSED:
        plant.opt.disableflags |= int(getattr(mujoco.mjtDisableBit, flag))
    nv = plant.nv
    n = int(np.floor(study["duration"] / period + 1e-9)) + 1  # sampling instants t_k <= duration
    q_d, dq_d, ddq_d = _reference(study, period, n)
    f_inertial, f_base = _disturbance(study, period, n, nv)
    has_base = bool(np.any(f_base))

    batch = Batch(plant, nsim=nsim, nthread=threads)
    for j, body in enumerate(study["bodies"]):
        batch.body(body).mass = masses[:, j, None]
    batch.set_const()
    qpos, qvel, qfrc = (batch.bind(f) for f in ("qpos", "qvel", "qfrc_applied"))
    qpos[:] = study["q0"]
    qvel[:] = study["dq0"]

    model_based = kind in ("ctc", "ctc_smc")
    if model_based:  # the controllers' nominal model (no payload): H and C at the measured state
        nominal = mujoco.MjModel.from_xml_string(study["nominal_xml"])
        nominal_batch = Batch(nominal, nsim=nsim, nthread=threads)
        n_qpos, n_qvel = nominal_batch.bind("qpos"), nominal_batch.bind("qvel")
        n_M, n_bias = nominal_batch.bind("M"), nominal_batch.bind("qfrc_bias")
        rows, cols, _ = _mass_matrix_scatter(nominal)
        H = np.zeros((nsim, nv, nv))

        def nominal_terms(q: np.ndarray, v: np.ndarray) -> None:
            """H(q) into H and C(q, dq) into n_bias, of the nominal model at the measured states."""
            n_qpos[:], n_qvel[:] = q, v
            nominal_batch.forward(ids, stage=mujoco.mjtStage.mjSTAGE_VEL)
            H[:, rows, cols] = n_M
            H[:, cols, rows] = n_M

    def gain(x: np.ndarray, y: np.ndarray) -> np.ndarray:  # a gain per DOF, or a matrix (Lambda)
        return y @ x.T if x.ndim == 2 else x * y

    lam, G, psi = p.get("lambda_"), p.get("gain"), p.get("boundary_layer")
    sat = p.get("switching", 1) == 1
    max_error = study["max_error"]
    sum_e2 = np.zeros((nsim, nv))
    alive = np.ones(nsim, dtype=bool)
    diverged_at = np.full(nsim, np.nan)
    ids = None  # every simulation steps until one diverges
    F_prev = dq_prev = None
    start = time.perf_counter()
    for k in range(n):
        t = k * period
        q, v = qpos.copy(), qvel.copy()
        e, de = q_d[k] - q, dq_d[k] - v
        bad = ~(np.abs(e).max(axis=1) + 0.0 * v.sum(axis=1) <= max_error)  # NaN in q or dq fails too
        if bad.any() and (bad & alive).any():
            newly = bad & alive
            diverged_at[newly] = t
            alive &= ~bad
            ids = np.flatnonzero(alive)
            if ids.size == 0:
                break
        if ids is not None:
            e[~alive] = 0.0
        sum_e2 += e * e
        if k == n - 1:
            break
        if kind == "ctc":  # Eq. 25
            nominal_terms(q, v)
            F = (H @ ddq_d[k]) + n_bias + p["kp"] * e + p["kd"] * de
        else:
            s = de + gain(lam, e)  # Eq. 29
            u = ddq_d[k] + gain(lam, de)
            robust = G * (np.clip(s / psi, -1.0, 1.0) if sat else np.sign(s))  # Eqs. 35, 32
            if kind == "ctc_smc":  # Eqs. 31-32
                nominal_terms(q, v)
                F = np.einsum("sij,sj->si", H, u) + n_bias + robust
            else:  # TDE-SMC, Eqs. 37b, 38, 40, 44: N_hat = F_{k-1} - Hbar (dq_k - dq_{k-1}) / delta
                F = p["h_bar"] * u + robust
                if F_prev is not None:
                    F += F_prev - p["h_bar"] * (v - dq_prev) / period
                F_prev, dq_prev = F, v
        applied = F - f_inertial[k]  # F - f_D (Eq. 28), held over the step
        if has_base:  # the base-frame force and moment rotated by the base's yaw into the inertial frame
            c, sn = np.cos(q[:, 2]), np.sin(q[:, 2])
            fx, fy, tz = f_base[k]
            applied[:, 0] -= c * fx - sn * fy
            applied[:, 1] -= sn * fx + c * fy
            applied[:, 2] -= tz
        qfrc[:] = applied
        try:
            batch.step(ids, nstep=substeps)
        except SimulationError as exc:  # MuJoCo refused those simulations' state: diverged here
            diverged_at[exc.ids] = t
            alive[exc.ids] = False
            ids = np.flatnonzero(alive)
            if ids.size == 0:
                break
    wall = time.perf_counter() - start
    rms = np.sqrt(sum_e2 / n)
    rms[~alive] = np.nan
    return {"rms": rms, "q": qpos.copy(), "dq": qvel.copy(), "diverged_at": diverged_at, "wall": np.float64(wall)}


def run_study(study: dict[str, Any], threads: int) -> dict[str, dict[str, np.ndarray]]:
    """Every controller of the study over every sample (a batch per controller)."""
    return {name: run_controller(study, name, threads) for name in study["controllers"]}


def save(results: dict[str, dict[str, np.ndarray]], study: dict[str, Any], out: Path) -> None:
    """The per-sample results as one .npz: ``<controller>.rms`` (samples, nv) and the others, and the ids."""
    arrays = {f"{c}.{k}": v for c, r in results.items() for k, v in r.items()}
    np.savez(out, samples=np.asarray(study["samples"]), **arrays)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=100, help="payload_mc's first N draws (default 100)")
    parser.add_argument("--controllers", nargs="+", default=list(CONTROLLERS), choices=CONTROLLERS)
    parser.add_argument("--study", type=Path, help="a study written by --write-study (spacectl not imported)")
    parser.add_argument("--write-study", type=Path, help="write the study as JSON and stop")
    parser.add_argument("--no-disturbance", action="store_true", help="Eq. 42 left out (for the validation)")
    parser.add_argument("--threads", type=int, default=1, help="the batch's threads (default 1)")
    parser.add_argument("--out", type=Path, help="the per-sample results (.npz)")
    args = parser.parse_args()
    start = time.perf_counter()
    if args.study is not None:
        study = json.loads(args.study.read_text())
    else:
        with tempfile.TemporaryDirectory() as folder:
            study = prepare(
                sweep_file(Path(folder), args.samples, tuple(args.controllers)), disturbance=not args.no_disturbance
            )
        if args.write_study is not None:
            args.write_study.write_text(json.dumps(study))
            return 0
    results = run_study(study, args.threads)
    if args.out is not None:
        save(results, study, args.out)
    nsim = len(study["samples"])
    for name, r in results.items():
        worst = np.nanmax(r["rms"]) if np.isfinite(r["rms"]).any() else float("nan")
        diverged = int(np.isfinite(r["diverged_at"]).sum())
        print(f"{name:8s} {nsim} samples in {float(r['wall']):7.2f} s ({args.threads} threads); "
              f"worst RMS error {worst:.3e}; diverged {diverged}")  # fmt: skip
    print(f"total {time.perf_counter() - start:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
