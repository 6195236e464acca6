"""Block shift-invert Krylov–Schur eigensolver (gearframe/solvers/block_eigen.py).

References: ARPACK's shift-invert Lanczos (scipy eigsh, tol 1e-10) on the same factor — an
independent implementation, whose frequencies are converged to far better than 1e-8 — and a
closed form (a diagonal pencil with a 12-fold eigenvalue). The tolerance 1e-8 relative on the
frequencies is the issue's (both solvers converge each Ritz pair to tol 1e-10 on
‖Op x − θx‖/θ, which bounds the eigenvalue error by about 1e-20 relative, far below it).
"""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import yaml

import gearframe as gf
from gearframe.solvers import modal
from gearframe.solvers.block_eigen import block_eigsh

from conftest import EXAMPLES

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"
RTOL = 1e-8


def _arpack(K, M, solve, k):
    op = spla.LinearOperator(K.shape, matvec=solve, dtype=float)
    v0 = np.random.default_rng(12345).standard_normal(K.shape[0])
    lam = spla.eigsh(K, k=k, M=M, sigma=modal.SHIFT, which="LM", OPinv=op, v0=v0, tol=1e-10,
                     return_eigenvectors=False)
    return np.sort(lam)


def _check(K, M, out, ref, n_rigid=0):
    """Frequencies as ARPACK's to 1e-8, rigid ones at round-off, residuals and M-orthonormality."""
    lam = out.eigenvalues
    assert len(lam) == len(ref)
    el = slice(n_rigid, None)
    np.testing.assert_allclose(np.sqrt(lam[el]), np.sqrt(ref[el]), rtol=RTOL)
    assert np.all(modal.rigid_modes(K, out.vectors[:, :n_rigid]))
    assert not np.any(modal.rigid_modes(K, out.vectors[:, el]))
    assert out.residuals.max() < 1e-10
    assert out.krylov_residuals.max() <= 1e-10
    G = out.vectors.T @ (M @ out.vectors)
    assert np.abs(G - np.eye(len(lam))).max() < 1e-10


def test_repeated_eigenvalue_all_copies_and_closed_form():
    """K = diag(1..n) with the value 5 twelve times, M = 2 I: λ = K_ii / 2 exactly, the twelve
    copies all found (one start block of 16 spans the eigenspace; single-vector Lanczos sees one)."""
    d = np.r_[np.arange(1.0, 400.0), np.full(11, 5.0)]
    K, M = sp.diags(d).tocsc(), sp.diags(np.full(len(d), 2.0)).tocsc()
    lu = spla.splu((K - modal.SHIFT * M).tocsc())
    out = block_eigsh(lu.solve, K, M, n_modes=30, block=16)
    exact = np.sort(d)[:30] / 2
    np.testing.assert_allclose(out.eigenvalues, exact, rtol=1e-12)
    assert np.sum(np.isclose(out.eigenvalues, 2.5)) == 12
    np.testing.assert_allclose(out.vectors.T @ (M @ out.vectors), np.eye(30), atol=1e-10)
    lean = block_eigsh(lu.solve, K, M, n_modes=30, block=16, keep_mv=False)  # M V not held: the same
    np.testing.assert_allclose(lean.eigenvalues, exact, rtol=1e-12)
    assert np.sum(np.isclose(lean.eigenvalues, 2.5)) == 12


@pytest.fixture(scope="module")
def casing_model():
    return gf.build_model(EXAMPLES / "elastic_casing.yaml")  # 9602 DOF: shells, beams, RBE2


def test_paper_casing_matches_arpack(casing_model):
    """The paper's gearbox on its elastic casing, 40 modes: as ARPACK's to 1e-8, fewer solve calls."""
    K, M = casing_model.K, casing_model.M
    solve = modal.factorise((K - modal.SHIFT * M).tocsc())
    calls = []
    ref = _arpack(K, M, lambda v: calls.append(1) or solve(v), 40)
    out = block_eigsh(solve, K, M, n_modes=40)
    n_rigid = int(np.sum(modal.rigid_modes(K, out.vectors)))
    assert n_rigid >= 1  # the motor–load torsion
    _check(K, M, out, ref, n_rigid)
    assert out.info["solve_calls"] < len(calls)


def test_auto_takes_block_from_the_threshold_and_the_names_override(casing_model, monkeypatch):
    """``auto`` (the default): the block solver from BLOCK_MIN_DOFS DOFs, ARPACK below; an explicit
    name and GEARFRAME_EIGENSOLVER override it; an unknown name is one line before any factor."""
    monkeypatch.delenv(modal.ENV_EIGENSOLVER, raising=False)
    n = casing_model.K.shape[0]
    assert modal.resolve_eigensolver(None, modal.BLOCK_MIN_DOFS) == "block"
    assert modal.resolve_eigensolver(None, modal.BLOCK_MIN_DOFS - 1) == "arpack"
    assert modal.resolve_eigensolver("arpack", 10 * modal.BLOCK_MIN_DOFS) == "arpack"
    used = []
    import gearframe.solvers.block_eigen as be

    real = be.block_eigsh
    monkeypatch.setattr(be, "block_eigsh", lambda *a, **k: used.append(1) or real(*a, **k))
    solver = gf.default_registry().solver("modal")()
    monkeypatch.setattr(modal, "BLOCK_MIN_DOFS", n)  # the paper casing (9602 DOF) is now "large"
    solver.solve(casing_model, fmax=None, n_modes=20)
    assert used == [1]
    monkeypatch.setenv(modal.ENV_EIGENSOLVER, "arpack")
    solver.solve(casing_model, fmax=None, n_modes=20)
    assert used == [1]
    monkeypatch.setattr(modal, "BLOCK_MIN_DOFS", n + 1)
    monkeypatch.setenv(modal.ENV_EIGENSOLVER, "block")
    solver.solve(casing_model, fmax=None, n_modes=20)
    assert used == [1, 1]
    # auto plans by the memory left after the factor: a block basis that cannot fit is ARPACK's instead
    import gearframe.guards as guards

    monkeypatch.delenv(modal.ENV_EIGENSOLVER)
    monkeypatch.setattr(modal, "BLOCK_MIN_DOFS", n)
    monkeypatch.setattr(guards, "available_memory", lambda: 8 * n * 1000)
    monkeypatch.setattr(modal, "BLOCK_MEMORY_SHARE", 0.1)  # 84 + 1.5 × 20 + 16 vectors > 0.1 × 1000
    assert not modal.block_fits(n, 20)
    solver.solve(casing_model, fmax=None, n_modes=20)
    assert used == [1, 1]
    monkeypatch.setattr(modal, "BLOCK_MEMORY_SHARE", 0.13)
    assert modal.block_fits(n, 20)  # ≤ 0.13 × 1000
    monkeypatch.setenv(modal.ENV_EIGENSOLVER, "lanczos")
    with pytest.raises(gf.SolverError, match="GEARFRAME_EIGENSOLVER=lanczos: unknown eigensolver"):
        solver.solve(casing_model, fmax=None, n_modes=20)


@pytest.mark.slow  # 3 s; the block path itself is checked by test_paper_casing_matches_arpack
def test_paper_casing_through_the_modal_solver_up_to_fmax(casing_model):
    """``eigensolver='block'`` in ModalSolver, modes to 3 kHz: the same modes and rigid flags as ARPACK's."""
    solver = gf.default_registry().solver("modal")()
    a = solver.solve(casing_model, fmax=3000.0, eigensolver="arpack")
    b = solver.solve(casing_model, fmax=3000.0, eigensolver="block")
    assert len(b.eigenvalues) == len(a.eigenvalues) >= 10
    np.testing.assert_array_equal(b.rigid, a.rigid)
    np.testing.assert_allclose(b.frequencies_hz[~b.rigid], a.frequencies_hz[~a.rigid], rtol=RTOL)
    with pytest.raises(gf.SolverError, match="unknown eigensolver"):
        solver.solve(casing_model, fmax=3000.0, eigensolver="lobpcg")


def _housing(mesh, clamped=True):
    cfg = {"materials": {"cast_iron": {"E": 1.1e11, "nu": 0.26, "rho": 7200}},
           "components": {"casing": {"type": "casing", "mesh": str(mesh), "units": "mm", "material": "cast_iron"}}}
    if clamped:
        cfg["components"]["casing"]["supports"] = [{"nodes": "feet"}]
    return gf.build_model(cfg)


@pytest.mark.slow  # 25-60 s; the paper casing tests cover the path by default, benchmarks/eigen.py the housing
def test_cad_gearbox_on_the_60mm_housing_matches_arpack(tmp_path):
    """The CAD gearbox of tests/test_cad_casing.py (60 mm tet10 housing, bearings on RBE3
    couplings), 30 modes: as ARPACK's to 1e-8."""
    shutil.copy(DATA / "housing_60mm.msh", tmp_path / "housing.msh")
    raw = yaml.safe_load((ROOT / "examples" / "cad_casing" / "gearbox.yaml").read_text())
    raw.pop("studies")
    (tmp_path / "gearbox.yaml").write_text(yaml.safe_dump(raw))
    model = gf.build_model(tmp_path / "gearbox.yaml")
    K, M = model.K, model.M
    solve = modal.factorise((K - modal.SHIFT * M).tocsc())
    ref = _arpack(K, M, solve, 30)
    out = block_eigsh(solve, K, M, n_modes=30)
    _check(K, M, out, ref, int(np.sum(modal.rigid_modes(K, out.vectors))))


@pytest.mark.slow  # 20-50 s; rigid modes by default: tests/test_rigid_modes.py and the paper casing here
def test_free_housing_has_six_rigid_body_modes():
    """The 60 mm housing unsupported: six rigid-body modes (strain energy at round-off, as the
    shift below zero gives them to ARPACK), then the elastic ones as ARPACK's to 1e-8."""
    model = _housing(DATA / "housing_60mm.msh", clamped=False)
    K, M = model.K, model.M
    solve = modal.factorise((K - modal.SHIFT * M).tocsc())
    ref = _arpack(K, M, solve, 20)
    out = block_eigsh(solve, K, M, n_modes=20)
    _check(K, M, out, ref, n_rigid=6)
    assert np.all(np.abs(out.eigenvalues[:6]) < 1e-6 * out.eigenvalues[6])


@pytest.mark.slow  # the default suite covers the block path on the paper casing (tests above)
def test_cad_housing_20mm_matches_arpack(monkeypatch):
    """The example's 20 mm tet10 housing (examples/cad_casing/housing.msh, 62.8k DOF), feet
    clamped, 40 modes: block frequencies as ARPACK's to 1e-8 (issue 21), on one factor and
    through the modal solver's default (``auto``: block at this size). About 30 s of CPU:
    ``pytest -m slow tests/test_block_eigen.py``."""
    monkeypatch.delenv(modal.ENV_EIGENSOLVER, raising=False)
    model = _housing(ROOT / "examples" / "cad_casing" / "housing.msh")
    K, M = model.K, model.M
    assert K.shape[0] >= modal.BLOCK_MIN_DOFS
    solve = modal.factorise((K - modal.SHIFT * M).tocsc())
    ref = _arpack(K, M, solve, 40)
    out = block_eigsh(solve, K, M, n_modes=40)
    _check(K, M, out, ref)
    json.dumps(out.info)  # plain numbers, for the benchmark's JSON
    del solve
    res = gf.default_registry().solver("modal")().solve(model, fmax=None, n_modes=40)
    np.testing.assert_allclose(res.frequencies_hz, np.sqrt(ref) / (2 * np.pi), rtol=RTOL)


@pytest.mark.skipif("pardiso" not in modal.available_factorisations(), reason="pypardiso not installed")
def test_single_precision_factor_polished_to_arpack(monkeypatch):
    """The 60 mm housing (21.9k DOF), 30 modes, on a single-precision PARDISO factor. The Ritz
    values of the single-precision operator alone are off ARPACK's (double factor) by more than
    1e-9 (measured 9e-9): the floor of the float32 factor. Polished in double (exact=False) they
    agree to 1e-10 (measured 1e-12; the issue asks 1e-8). Through the modal solver,
    GEARFRAME_FACTOR_PRECISION=single takes the single factor under the block solver and keeps it
    refined for reuse; ``auto`` (default) keeps double while it fits; an unknown value is one line."""
    from gearframe.linalg import factorise

    monkeypatch.delenv(modal.ENV_EIGENSOLVER, raising=False)
    monkeypatch.delenv(modal.ENV_PRECISION, raising=False)
    model = _housing(DATA / "housing_60mm.msh")
    K, M = model.K, model.M
    A = K - modal.SHIFT * M
    ref = _arpack(K, M, factorise(A, "pardiso"), 30)
    single = factorise(A, "pardiso", precision="single")
    assert single.precision == "single"

    def err(out):
        return float(np.max(np.abs(np.sqrt(out.eigenvalues) - np.sqrt(ref)) / np.sqrt(ref)))

    raw = block_eigsh(single.inexact, K, M, n_modes=30, tol=1e-6)  # no polish: the float32 operator's pairs
    out = block_eigsh(single.inexact, K, M, n_modes=30, exact=False)
    assert err(raw) > 1e-9
    assert err(out) < 1e-10
    assert out.info["polish_steps"] >= 1 and out.residuals.max() < 1e-8
    np.testing.assert_allclose(out.vectors.T @ (M @ out.vectors), np.eye(30), atol=1e-10)
    del single
    solver = gf.default_registry().solver("modal")()
    monkeypatch.setattr(modal, "BLOCK_MIN_DOFS", K.shape[0])
    monkeypatch.setenv(modal.ENV_PRECISION, "single")
    res = solver.solve(model, fmax=None, n_modes=12, factorisation="pardiso")
    assert res.shifted_solve.precision == "single"
    np.testing.assert_allclose(res.frequencies_hz, np.sqrt(ref[:12]) / (2 * np.pi), rtol=RTOL)
    b = np.random.default_rng(3).standard_normal(K.shape[0])
    assert np.linalg.norm(A @ res.shifted_solve(b) - b) < 1e-10 * np.linalg.norm(b)  # refined: exact for reuse
    monkeypatch.delenv(modal.ENV_PRECISION)
    assert solver.solve(model, fmax=None, n_modes=5, factorisation="pardiso").shifted_solve.precision == "double"
    monkeypatch.setenv(modal.ENV_PRECISION, "half")
    with pytest.raises(gf.SolverError, match="GEARFRAME_FACTOR_PRECISION=half: unknown factor precision"):
        solver.solve(model, fmax=None, n_modes=5, factorisation="pardiso")
