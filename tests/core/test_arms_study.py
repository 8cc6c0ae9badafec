"""The arms study's closed loops on every built-in arm, ideal variant, default gains (docs/arms.md,
"The arms study"): what each controller does, and why the quaternion CV-SMC cannot on the light wrists."""

import numpy as np
import pytest

from harness.core import arms, arms_study, run
from harness.fmus import arm_tables
from plant_fmu import chain_table, spatial


def _run(name, tmp_path):
    return run.execute(run.prepare(name), tmp_path / name.replace("/", "_"))


@pytest.mark.parametrize("arm", arms_study.ARMS)
def test_the_rv_smc_regulates_and_tracks_on_every_built_in_arm(arm, tmp_path, fmu_dir):
    regulation = _run("arms/%s-regulation/ideal/rv_smc" % arm, tmp_path)
    tracking = _run("arms/%s-tracking/ideal/rv_smc" % arm, tmp_path)
    assert regulation.status == tracking.status == "ok", (regulation.reason, tracking.reason)
    k = regulation.kpis
    assert k["final_error"] < 1e-3 and k["final_angle"] < 0.5, k
    k = tracking.kpis
    assert k["rms_error_after_transient"] < 2e-3 and k["rms_angle_after_transient"] < 1.0, k
    # along both paths the Jacobian stays well conditioned (docs/arms.md, "The built-in arms")
    chain = chain_table.chain(arm_tables.load(arm))
    for result in (regulation, tracking):
        table = result.series
        rho = [_inverse_condition(spatial.jacobian(chain, [table["theta%d" % i][k] for i in range(1, chain.n + 1)]))
               for k in range(0, len(table["time"]), 25)]
        assert min(rho) >= 0.05, (arm, min(rho))


def _inverse_condition(jacobian):
    s = np.linalg.svd(np.array(jacobian), compute_uv=False)
    return s[-1] / s[0]


def sampled_damping(arm):
    """The largest eigenvalue of h M^-1 D at the arm's home: D the joint-space damping of the quaternion
    CV-SMC's boundary layer at its default gains, lam k / eps (J_p^T J_p, J_o^T J_o); the explicit sampled
    loop of step h damps a mode only where this is below 2."""
    from controller_fmus.quat_smc import QuatSmc

    g = {gain.name: gain.start for gain in QuatSmc.GAINS}
    chain = chain_table.chain(arm_tables.load(arm))
    q = arms.HOMES[arm]
    jac, mass = np.array(spatial.jacobian(chain, q)), np.array(spatial.mass_matrix(chain, q))
    damping = (g["lam_p"] * g["k_p"] / g["eps_p"] * jac[:3].T @ jac[:3]
               + g["lam_o"] * g["k_o"] / g["eps_o"] * jac[3:].T @ jac[3:])
    return float(np.linalg.eigvals(arms_study.STEP * np.linalg.solve(mass, damping)).real.max())


def test_the_cv_smcs_default_gains_are_sampled_stable_on_the_ur5_only_and_the_runs_say_so(tmp_path, fmu_dir):
    """The J^T law's gains are forces and torques: tuned on the UR5 (whose URDF gives its last link
    0.017 kg.m^2 about its axis), they over-damp the lighter wrists of the UR3, the UR10 and the Panda
    past the 1 ms loop's limit, and their last joint flips sign from sample to sample."""
    figures = {arm: sampled_damping(arm) for arm in arms_study.ARMS}
    assert figures["ur5"] < 2.0 and all(figures[a] > 2.0 for a in ("ur3", "ur10", "panda")), figures
    stable = _run("arms/ur5-regulation/ideal/cv_smc", tmp_path)
    assert stable.kpis["final_error"] < 1e-3 and stable.kpis["final_angle"] < 0.5
    unstable = _run("arms/ur10-regulation/ideal/cv_smc", tmp_path).series
    last = unstable["omega6"][-200:]
    assert np.all(last[1:] * last[:-1] < 0) and np.abs(last).min() > 1.0   # a period-2 oscillation at the sample rate
