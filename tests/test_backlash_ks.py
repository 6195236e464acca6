"""Backlash: the dimensionless single-pair mesh oscillator (Kahraman & Singh's form) by ``--solver hbm``.

The case is examples/backlash/kahraman_singh.yaml: a torsional spur pair whose one elastic mode
is the mesh mode, excited by a transmission error e = e1 cos ωt. With b_c = b/2, x = δ/b_c + 1
(so that the half-backlash is 1), τ = ω_n t and Ω̄ = ω/ω_n, its equation is

    x'' + 2ζ x' + f(x) = F̄m + ē (Ω̄² cos Ω̄τ + 2ζ Ω̄ sin Ω̄τ),   f(x) = x − 1 | 0 | x + 1

(x ≥ 1 | |x| < 1 | x ≤ −1), F̄m = W0/(k̄ b_c), ē = e1/b_c (docs/theory.md, "Backlash").

No published numbers of Kahraman & Singh (1990) could be found to compare with (the search is
in the final report of the branch): the reference here is that equation, written below and
integrated by scipy's solve_ivp from a slow run-up and run-down (each point from the previous
point's end state), not gearframe code. It checks what needs no paper: the softening (the
jumps below the linear resonance Ω̄ = 1), the jump frequencies within one grid step, and the
regions of no impact (x > 1 throughout), single-sided impacts (separation, never x ≤ −1) and
double-sided impacts (back-flank contact) point by point on both sweeps, for a light load
(F̄m = 0.6, ē = 0.4, ζ = 0.05) whose run-down passes all three.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import gearframe as gf
from gearframe.config import read_file

from conftest import ROOT

CASE = ROOT / "examples" / "backlash" / "kahraman_singh.yaml"
ZETA, FM, EBAR, BC = 0.05, 0.6, 0.4, 1e-6  # ζ, F̄m, ē, b_c [m] of the example
NONE, SINGLE, DOUBLE = 0, 1, 2


def f_law(x):
    """The dimensionless mesh force: half-backlash 1 on either side of x = 0."""
    return np.where(x >= 1, x - 1, np.where(x <= -1, x + 1, 0.0))


def ks_sweep(Om, up, periods=30):
    """(RMS of f − mean, contact-loss and back-contact fractions, period-1 defect) at each Ω̄, by solve_ivp.

    Each point starts from the end state of the previous one in the sweep's order; the last of
    ``periods`` excitation periods is sampled (512 points) and compared with the one before.
    """
    order = np.argsort(Om) if up else np.argsort(Om)[::-1]
    y = np.array([1.0 + FM, 0.0])  # the static state: x = 1 + F̄m
    rms, loss, back, defect = (np.zeros(len(Om)) for _ in range(4))
    for i in order:
        W = float(Om[i])
        a_cos, a_sin = EBAR * W * W, 2 * ZETA * EBAR * W
        T = 2 * np.pi / W

        def rhs(t, y, W=W, a_cos=a_cos, a_sin=a_sin):
            x, v = y
            fx = x - 1.0 if x >= 1.0 else (x + 1.0 if x <= -1.0 else 0.0)
            return (v, FM + a_cos * math.cos(W * t) + a_sin * math.sin(W * t) - 2 * ZETA * v - fx)

        sol = solve_ivp(rhs, (0.0, periods * T), y, method="DOP853", rtol=1e-7, atol=1e-10, dense_output=True)
        y = sol.y[:, -1]
        t = (periods - 1) * T + np.arange(512) / 512 * T
        x = sol.sol(t)[0]
        F = f_law(x)
        rms[i] = np.sqrt(np.mean((F - F.mean()) ** 2))
        loss[i] = np.mean(np.abs(x) < 1)
        back[i] = np.mean(x <= -1)
        defect[i] = np.max(np.abs(x - sol.sol(t - T)[0]))
    return rms, loss, back, defect


def regions(loss, back):
    return np.where(np.asarray(back) > 0, DOUBLE, np.where(np.asarray(loss) > 0, SINGLE, NONE))


def changes(Om, reg, up):
    """(Ω̄ before, Ω̄ after, region before, region after) where the region changes, in the sweep's order."""
    order = np.argsort(Om) if up else np.argsort(Om)[::-1]
    return [(Om[a], Om[b], reg[a], reg[b]) for a, b in zip(order[:-1], order[1:]) if reg[a] != reg[b]]


@pytest.fixture(scope="module")
def case():
    out = {}
    for sweep in ("up", "down"):
        cfg = read_file(CASE)
        cfg["response"]["sweep"] = sweep
        m = gf.build_model(cfg)
        r = gf.response(m, solver="hbm")
        p = r.analyses["problem"]
        Om = np.asarray(r.mesh_frequency_hz).ravel() / (np.sqrt(p.omega2[0]) / (2 * np.pi))
        out[sweep] = (cfg, r, p, Om, ks_sweep(Om, up=sweep == "up"))
    return out


def test_the_example_is_the_dimensionless_oscillator(case):
    """The mapping of docs/theory.md from the config's physical numbers, by closed forms: one
    elastic mode at ω_n² = k̄ (rb1²/I1 + rb2²/I2) (a spur pair in torsion; to 1e-7, as the
    "massless" shafts' ρ = 1e-3 kg/m³ shift it by 1e-8), W0 = T/rb1, F̄m = W0/(k̄ b_c) = 0.6,
    ē = e1/b_c = 0.4, b = 2 b_c, ζ the mesh mode's; the grid Ω̄ = 0.55 … 1.05 in steps of 0.025."""
    cfg, r, p, Om, _ = case["up"]
    c = cfg["components"]
    kbar, T = c["mesh"]["stiffness"], c["mesh"]["torque"]
    rb1, rb2, I1, I2 = c["g1"]["base_radius"], c["g2"]["base_radius"], c["g1"]["polar"], c["g2"]["polar"]
    assert len(p.omega2) == 1 and np.allclose(p.residual, 0.0)
    assert p.omega2[0] == pytest.approx(kbar * (rb1**2 / I1 + rb2**2 / I2), rel=1e-7)  # the shafts: ρ = 1e-3
    assert p.W0[0] == pytest.approx(T / rb1, rel=1e-12)
    assert p.W0[0] / (kbar * BC) == pytest.approx(FM, rel=1e-12)
    assert c["mesh"]["transmission_error"][0]["amplitude"] / BC == pytest.approx(EBAR, rel=1e-12)
    assert c["mesh"]["backlash"] == pytest.approx(2 * BC, rel=1e-12)
    assert p.zeta[0] == pytest.approx(ZETA)
    np.testing.assert_allclose(Om, np.linspace(0.55, 1.05, 21), atol=1e-5)


@pytest.mark.parametrize("sweep", ["up", "down"])
def test_the_impact_regions_point_by_point(case, sweep):
    """No impact, single-sided and double-sided impacts at each grid point as the reference
    integration finds them: so each region's boundaries agree within one grid step. The
    reference is period-1 at every point (the HBM's common period applies) and the run-down
    passes all three regions. Also the RMS force within 2 % and the contact-loss fraction
    within 0.02 (the HBM truncation and its n_time phase samples against an integration to
    1e-7; the other branch, or a lost back-side term, is off by 30-300 %)."""
    cfg, r, p, Om, (rms, loss, back, defect) = case[sweep]
    assert r.converged.all()
    assert defect.max() < 1e-3
    ref = regions(loss, back)
    got = regions(r.backlash["contact_loss"][0], r.backlash["back_contact"][0])
    expected_regions = {NONE, SINGLE} if sweep == "up" else {NONE, SINGLE, DOUBLE}
    assert set(ref) == expected_regions
    np.testing.assert_array_equal(got, ref)
    assert changes(Om, got, sweep == "up") == changes(Om, ref, sweep == "up")
    np.testing.assert_allclose(r.rms_raw[:, 0] / (p.kbar[0] * BC), rms, rtol=0.02)
    np.testing.assert_allclose(r.backlash["contact_loss"][0], loss, atol=0.02)
    np.testing.assert_allclose(r.backlash["back_contact"][0], back, atol=0.02)


@pytest.mark.parametrize("sweep", ["up", "down"])
def test_the_jumps_within_a_grid_step(case, sweep):
    """Each jump the sweep makes (a fold of the HBM path) lies within one grid step of the
    interval where the reference's response jumps (changes region), of the same kind: the
    run-up jumps up once (no impact → single-sided), the run-down jumps up onto the
    double-sided branch and then down to no impact."""
    cfg, r, p, Om, (rms, loss, back, _) = case[sweep]
    up = sweep == "up"
    step = Om[1] - Om[0]
    ref = changes(Om, regions(loss, back), up)
    f0 = np.sqrt(p.omega2[0]) / (2 * np.pi)
    jumps = [j for j in r.backlash["jumps"] if j["sweep"] == sweep]
    jumps.sort(key=lambda j: j["x"], reverse=not up)  # in the sweep's order
    assert [j["kind"] for j in jumps] == (["jump_up"] if up else ["jump_up", "jump_down"])
    assert len(jumps) == len(ref)
    for j, (a, b, ra, rb) in zip(jumps, ref):
        om = j["mesh_frequency_hz"][0] / f0
        assert min(a, b) - step <= om <= max(a, b) + step, (sweep, om, a, b)
        ia, ib = int(np.argmin(np.abs(Om - a))), int(np.argmin(np.abs(Om - b)))
        assert (rms[ib] > rms[ia]) == (j["kind"] == "jump_up")


def test_separation_softens_the_mesh(case):
    """The linear resonance of the equation is Ω̄ = 1 (its δ response ē Ω̄²/|1 − Ω̄² + 2iζΩ̄|
    peaks at 1/√(1 − 2ζ²) = 1.0025). Separation softens the mesh: every jump, the run-down's
    jump down included, lies more than four grid steps below it, in the solver and in the
    reference alike, and so does each sweep's largest force."""
    for sweep in ("up", "down"):
        cfg, r, p, Om, (rms, loss, back, _) = case[sweep]
        step = Om[1] - Om[0]
        f0 = np.sqrt(p.omega2[0]) / (2 * np.pi)
        for j in r.backlash["jumps"]:
            assert j["mesh_frequency_hz"][0] / f0 < 1 - 4 * step
        for a, b, _, _ in changes(Om, regions(loss, back), sweep == "up"):
            assert max(a, b) < 1 - 4 * step
        assert Om[np.argmax(rms)] < 1 - 4 * step
        assert Om[np.argmax(r.rms_raw[:, 0])] == Om[np.argmax(rms)]
    down = case["down"][1]
    jd = [j for j in down.backlash["jumps"] if j["sweep"] == "down" and j["kind"] == "jump_down"]
    assert len(jd) == 1 and jd[0]["mesh_frequency_hz"][0] / f0 < 0.7
