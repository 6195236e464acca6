"""The averaging couplings' dense bore blocks kept out of the factor (gearframe/linalg/lowrank.py).

On the example gearbox (examples/cad_casing/gearbox.yaml, four bearings tied to their bores by
averaging couplings) with the committed 60 mm housing (tests/data/housing_60mm.msh, 22k DOF):

- the Woodbury solve of K − σM (on a PARDISO factor of A0) against SuperLU's direct solve of
  the whole matrix (another library's factorisation), a block of 8 right sides, 1e-10
  relative: both are direct solves of one well-conditioned SPD matrix, and they agree to
  about 1e-13 (the residual of either);
- A0 = K0 − σM, the factorised part, against its physics: the housing with its bores unloaded
  beside the gear train held by its bearings to rigid ground, i.e. the union of two models
  built apart (the casing alone; the train with ``housing`` ground), 1e-8 relative on the 12
  lowest frequencies (eigsh at tol 1e-12);
- the gearbox's modes with and without the split, 1e-10 relative (measured 7e-13).

Mutations checked: the correction dropped (solve returns A0⁻¹b: the first and third tests
fail, by 1e-2 and more), its sign flipped (the same), the wide rows left in T_o (K0 keeps the
bores' blocks and the shaft's coupling: the second test fails).
"""

import copy
import shutil
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse.linalg as spla
import yaml

import gearframe as gf
from gearframe.linalg import factorise, lowrank
from gearframe.linalg.lowrank import _replace_block, factorise_shifted
from gearframe.solvers.modal import SHIFT, LanczosModalSolver

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="module")
def gearbox(tmp_path_factory):
    folder = tmp_path_factory.mktemp("lowrank")
    shutil.copy(DATA / "housing_60mm.msh", folder / "housing.msh")
    raw = yaml.safe_load((ROOT / "examples" / "cad_casing" / "gearbox.yaml").read_text())
    raw.pop("studies")
    raw["components"]["casing"]["mesh"] = str(folder / "housing.msh")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(lowrank, "SPLIT_MIN_DOFS", 0)  # 22k DOF: the split is made from 50k by default
        return raw, gf.build_model(raw)


def test_no_split_below_its_size(gearbox):
    raw, model = gearbox
    assert model.n_dofs < lowrank.SPLIT_MIN_DOFS and gf.build_model(raw).K_lowrank is None


def test_the_split_is_there_and_small(gearbox):
    raw, model = gearbox
    split = model.K_lowrank
    assert split is not None and split.G.shape[0] == 4 * 6  # four couplings, six reference DOFs each
    # the bores' dense blocks are in K, not in K0 on the block: K0 keeps the mesh's couplings only
    KB = model.K[split.block][:, split.block]
    assert split.K0_block.nnz < 0.25 * KB.nnz
    assert split.nbytes() < 0.05 * (model.K.data.nbytes + model.K.indices.nbytes)


def test_woodbury_solve_equals_a_direct_solve_of_the_whole_matrix(gearbox):
    _, model = gearbox
    A = model.K - SHIFT * model.M
    B = np.random.default_rng(3).standard_normal((model.n_dofs, 8))
    ref = factorise(A, "superlu").solve(B)  # the whole matrix, by another library than the split's
    factor = factorise_shifted(model.K, model.M, SHIFT, model.K_lowrank, "pardiso")
    assert factor.stats["lowrank_rank"] > 0  # the split path was taken
    X = factor.solve(B)
    assert np.linalg.norm(X - ref) / np.linalg.norm(ref) < 1e-10
    x = factor.solve(B[:, 0])  # a single vector as well
    assert x.shape == (model.n_dofs,)
    assert np.linalg.norm(x - ref[:, 0]) / np.linalg.norm(ref[:, 0]) < 1e-10
    # GEARFRAME_FACTOR_PRECISION=single: the gearbox's A0 (shafts on 1e9 N/m bearings beside the
    # housing) is too ill-conditioned for float32, so its probe refuses it and A0 is factorised in double
    single = factorise_shifted(model.K, model.M, SHIFT, model.K_lowrank, "pardiso", precision="single")
    assert single.precision == "double" and single.stats["single_probe"]["residual"] > 1e-12
    assert np.linalg.norm(single.solve(B) - ref) / np.linalg.norm(ref) < 1e-10


def test_woodbury_on_a_single_precision_factor():
    """woodbury() over a float32 factor of A0 (the bare 60 mm housing, which float32 takes) and a
    made-up rank-6 W Λ Wᵀ on 300 DOFs: the refined solve exact for A = A0 + WΛWᵀ (SuperLU of the
    whole A, 1e-10), the raw one corrected too (float32's accuracy, not A0's solution: 1e-3)."""
    import scipy.sparse as sp

    from gearframe.linalg.lowrank import woodbury

    housing = gf.build_model({"materials": {"cast_iron": {"E": 1.1e11, "nu": 0.26, "rho": 7200}},
                              "components": {"casing": {"type": "casing", "mesh": str(DATA / "housing_60mm.msh"),
                                                        "units": "mm", "material": "cast_iron",
                                                        "supports": [{"nodes": "feet"}]}}})
    A0 = (housing.K - SHIFT * housing.M).tocsr()
    n = A0.shape[0]
    rng = np.random.default_rng(7)
    block = np.sort(rng.choice(n, 300, replace=False))
    W = np.linalg.qr(rng.standard_normal((300, 6)))[0]
    lam = 1e-3 * float(A0.diagonal().max()) * rng.uniform(0.5, 2.0, 6)
    Wn = sp.csr_matrix((W.ravel(), (np.repeat(block, 6), np.tile(np.arange(6), 300))), shape=(n, 6))
    A = (A0 + Wn @ sp.diags(lam) @ Wn.T).tocsc()
    B = rng.standard_normal((n, 4))
    ref = factorise(A, "superlu").solve(B)
    factor0 = factorise(A0, "pardiso", precision="single")
    assert factor0.precision == "single"
    out = woodbury(factor0, W, lam, block)
    assert out.precision == "single" and out.inexact is not None
    assert np.linalg.norm(out.solve(B) - ref) / np.linalg.norm(ref) < 1e-10
    raw = np.linalg.norm(out.inexact(B) - ref) / np.linalg.norm(ref)
    assert raw < 1e-3
    assert np.linalg.norm(factor0.inexact(B) - ref) / np.linalg.norm(ref) > 10 * raw  # the correction applied


def _lowest_hz(K, M, k):
    """The k lowest frequencies [Hz] of (K, M): shift-invert eigsh on a factor of K − σM, tol 1e-12."""
    solve = factorise(K - SHIFT * M, "pardiso")
    op = spla.LinearOperator(K.shape, matvec=solve, dtype=float)
    lam = spla.eigsh(K, k=k, M=M, sigma=SHIFT, which="LM", OPinv=op, tol=1e-12,
                     v0=np.random.default_rng(0).standard_normal(K.shape[0]))[0]
    return np.sort(np.sqrt(np.maximum(lam, 0)) / (2 * np.pi))


def test_the_factorised_part_is_the_unloaded_housing_beside_the_grounded_train(gearbox):
    raw, model = gearbox
    split = model.K_lowrank
    A0 = _replace_block((model.K - SHIFT * model.M).tocsr(), split.block, split.shifted_block(SHIFT))
    K0 = A0 + SHIFT * model.M
    casing = copy.deepcopy(raw)
    casing["components"] = {"casing": raw["components"]["casing"]}
    train = copy.deepcopy(raw)
    del train["components"]["casing"]
    for c in train["components"].values():
        if c.get("housing") == "casing":
            for key in ("housing", "coupling", "bore_nodes"):
                c.pop(key)
    k = 12
    parts = [gf.build_model(casing), gf.build_model(train)]
    ref = np.sort(np.concatenate([_lowest_hz(p.K, p.M, k) for p in parts]))[:k]
    got = _lowest_hz(K0, model.M, k)
    elastic = ref > 1.0  # the train's rigid rotation (motor to load): 0 Hz in both
    np.testing.assert_allclose(got[elastic], ref[elastic], rtol=1e-8)
    assert np.all(got[~elastic] < 1.0)


def test_modes_with_and_without_the_split_are_identical(gearbox):
    """The modal solver's path (LanczosModalSolver.eigenpairs, ARPACK at tol 1e-10) with model.K_lowrank
    and without."""
    _, model = gearbox
    solver = LanczosModalSolver()
    lam1, _, factor = solver.eigenpairs(model.K, model.M, None, 12, "pardiso", "arpack", lowrank=model.K_lowrank)
    assert factor.stats["lowrank_rank"] > 0  # the split was taken
    lam0, _, factor = solver.eigenpairs(model.K, model.M, None, 12, "pardiso", "arpack")
    assert "lowrank_rank" not in factor.stats
    f1, f0 = [np.sqrt(np.abs(np.sort(v))) / (2 * np.pi) for v in (lam1, lam0)]
    assert f0[0] < 1e-3 and f1[0] < 1e-3  # the train's free rotation
    np.testing.assert_allclose(f1[1:], f0[1:], rtol=1e-10)
    result = solver.solve(model, fmax=None, n_modes=4, factorisation="pardiso", eigensolver="arpack")
    assert result.shifted_solve.stats["lowrank_rank"] > 0  # solve() hands eigenpairs the model's split


def test_a_split_of_another_stiffness_is_not_used(gearbox):
    """A K changed since the build (gears.deflection adds a mesh's change in place) is factorised
    whole: the split's fingerprint no longer matches."""
    _, model = gearbox
    K = model.K.copy()
    K[model.K_lowrank.block[0], model.K_lowrank.block[0]] *= 1.5
    factor = factorise_shifted(K, model.M, SHIFT, model.K_lowrank)
    assert "lowrank_rank" not in getattr(factor, "stats", {})
    b = np.random.default_rng(4).standard_normal(model.n_dofs)
    x = factor.solve(b)
    assert np.linalg.norm((K - SHIFT * model.M) @ x - b) < 1e-10 * np.linalg.norm(b)
