"""Selectable sparse factorisations of the modal solver and the warning for SuperLU at scale."""

import numpy as np
import pytest

import gearframe as gf
from gearframe.cli import main
from gearframe.errors import SolverError
from gearframe.linalg import available_factorisations
from gearframe.solvers import modal

from conftest import EXAMPLES

INSTALLED = modal.available_factorisations()


@pytest.fixture(scope="module")
def casing_model():
    return gf.build_model(EXAMPLES / "elastic_casing.yaml")  # 9602 DOF: shells, beams, RBE2


@pytest.fixture(scope="module")
def reference(casing_model):
    solver = gf.default_registry().solver("modal")()
    return solver.solve(casing_model, fmax=None, n_modes=30, factorisation="superlu").frequencies_hz


@pytest.mark.parametrize("method", modal.FACTORISATIONS)
def test_every_backend_gives_the_same_modes(casing_model, reference, method):
    """Same 30 modes as SuperLU (the reference that is always there) to 1e-8; a solve is exact to 1e-10."""
    if method not in INSTALLED:
        pytest.skip(f"{method} not installed")
    solver = gf.default_registry().solver("modal")()
    ref = reference
    f = solver.solve(casing_model, fmax=None, n_modes=30, factorisation=method).frequencies_hz
    np.testing.assert_allclose(f, ref, rtol=1e-8, atol=1e-6)
    A = (casing_model.K - modal.SHIFT * casing_model.M).tocsc()
    b = np.random.default_rng(1).standard_normal(A.shape[0])
    solve = modal.factorise(A, method)
    assert solve.factorisation == method
    assert np.linalg.norm(A @ solve(b) - b) < 1e-10 * np.linalg.norm(b)


def test_auto_takes_the_first_installed_and_env_overrides(monkeypatch):
    assert modal.resolve_factorisation("auto") == INSTALLED[0]
    monkeypatch.setenv(modal.ENV, "superlu")
    assert modal.resolve_factorisation("auto") == "superlu"
    monkeypatch.setenv(modal.ENV, "nonsense")
    with pytest.raises(SolverError, match="unknown factorisation 'nonsense'"):
        modal.resolve_factorisation()


def test_superlu_on_a_large_model_warns_in_one_line(monkeypatch, capsys):
    from gearframe.linalg.factorisations import SuperLU

    monkeypatch.setattr(SuperLU, "max_dofs", 5000)  # the 9602-DOF casing stands in for a 1M one
    monkeypatch.setenv(modal.ENV, "superlu")
    assert main(["modes", str(EXAMPLES / "elastic_casing.yaml"), "--modes", "8"]) == 0
    lines = [x for x in capsys.readouterr().err.splitlines() if x.startswith("warning:")]
    assert len(lines) == 1
    assert lines[0].startswith("warning: model.factorisation: 9602 DOFs with the SuperLU factorisation, which does "
                               "not scale past about 5k DOFs")
    assert "pip install pypardiso" in lines[0]
    monkeypatch.delenv(modal.ENV)
    if INSTALLED[0] != "superlu":  # auto with a scalable back-end: no warning
        assert modal.scaling_warning(10**6) is None


def test_config_selects_the_factorisation(tmp_path, monkeypatch):
    import yaml

    raw = yaml.safe_load((EXAMPLES / "elastic_casing.yaml").read_text())
    raw["model"]["factorisation"] = "superlu"
    model = gf.build_model(raw, base_dir=EXAMPLES)
    calls = []
    real = modal.factorise
    monkeypatch.setattr(modal, "factorise", lambda A, method=None, **kw: calls.append(method) or real(A, method, **kw))
    gf.default_registry().solver("modal")().solve(model, fmax=None, n_modes=8)
    assert calls == ["superlu"]


@pytest.mark.skipif("pardiso" not in available_factorisations(), reason="pypardiso not installed")
def test_a_factor_that_cannot_fit_is_refused_before_it_is_made(monkeypatch):
    """PARDISO's analysis estimates the factor's memory; beyond FACTOR_SHARE of what is
    available the factorisation is refused in one line naming model.factorisation (the
    1M-DOF housing's `gearframe modes` was killed by the kernel at 24 GiB instead)."""
    import scipy.sparse as sp

    from gearframe import guards
    from gearframe.errors import ConfigError
    from gearframe.linalg import factorise

    n = 2000
    A = sp.diags([-np.ones(n - 1), 2.0 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csc") + sp.eye(n) * 1e-3
    seen = []
    real = guards.check_memory

    def spy(n_bytes, loc, what, available=None, **kw):
        seen.append(n_bytes)
        return real(n_bytes, loc, what, available, **kw)

    monkeypatch.setattr(guards, "check_memory", spy)
    x = factorise(A, "pardiso").solve(np.ones(n))  # fits: factorised and solved as before
    np.testing.assert_allclose(A @ x, np.ones(n), rtol=1e-10)
    # a tridiagonal matrix's factor: n of L's entries and their indices, some kB, not 0
    assert len(seen) == 1 and 8 * n <= seen[0] < 2**28
    monkeypatch.setattr(guards, "available_memory", lambda: int(seen[0] / 2))
    with pytest.raises(ConfigError) as err:
        factorise(A, "pardiso")
    msg = str(err.value)
    assert "\n" not in msg and "model.factorisation" in msg and "PARDISO factor of the 2,000-DOF" in msg
    assert "Craig–Bampton" in msg


@pytest.mark.skipif("pardiso" not in available_factorisations(), reason="pypardiso not installed")
def test_single_precision_factor_solves_to_double_accuracy(casing_model):
    """A single-precision PARDISO factor of the 60 mm tet10 housing's K − σM (21.9k DOF): its raw
    solve (``inexact``) is only about 1e-6 relative, its ``solve`` refined in double is as exact as
    the double factor's (1e-10, the test above), for one vector and for a block; half the factor's
    memory estimate of the double one (float32 entries). Other back-ends give a double factor. The
    paper casing (shells' drilling DOFs, stiff RBE2 couplings: too ill-conditioned for float32) does
    not refine, and is factorised in double instead, its probe recorded."""
    from gearframe.linalg import factorise

    from conftest import DATA

    housing = gf.build_model({"materials": {"cast_iron": {"E": 1.1e11, "nu": 0.26, "rho": 7200}},
                              "components": {"casing": {"type": "casing", "mesh": str(DATA / "housing_60mm.msh"),
                                                        "units": "mm", "material": "cast_iron",
                                                        "supports": [{"nodes": "feet"}]}}})
    A = (housing.K - modal.SHIFT * housing.M).tocsr()
    B = np.random.default_rng(2).standard_normal((A.shape[0], 5))
    nb = np.linalg.norm(B, axis=0)
    double = factorise(A, "pardiso")
    single = factorise(A, "pardiso", precision="single")
    assert (double.precision, single.precision, double.inexact) == ("double", "single", None)
    raw = np.linalg.norm(A @ single.inexact(B) - B, axis=0) / nb
    assert raw.max() > 1e-9  # the single factor alone is not double-accurate (else nothing is tested)
    X = single.solve(B)
    assert (np.linalg.norm(A @ X - B, axis=0) / nb).max() < 1e-10
    x = single(B[:, 0])
    assert x.shape == (A.shape[0],) and np.linalg.norm(A @ x - B[:, 0]) < 1e-10 * nb[0]
    assert single.stats["refinement_solves"] >= 2
    assert single.stats["memory_estimate_bytes"] < 0.75 * double.stats["memory_estimate_bytes"]
    np.testing.assert_allclose(X, double.solve(B), rtol=0, atol=1e-9 * np.abs(X).max())
    assert factorise(A, "superlu", precision="single").precision == "double"
    with pytest.raises(SolverError, match="unknown factor precision 'half'"):
        factorise(A, "pardiso", precision="half")
    paper = factorise(casing_model.K - modal.SHIFT * casing_model.M, "pardiso", precision="single")
    assert paper.precision == "double" and paper.stats["single_probe"]["residual"] > 1e-12


@pytest.mark.skipif("pardiso" not in available_factorisations(), reason="pypardiso not installed")
def test_auto_precision_plans_single_where_double_would_not_fit(monkeypatch):
    """``precision="auto"`` (the modal solver's default): double while its analysis' estimate fits
    the guard's share of the memory; single (a smaller estimate: float32 entries) when double would
    not fit but single does, planned before either factor is made; refused in one line when
    neither fits."""
    import scipy.sparse as sp

    from gearframe import guards
    from gearframe.errors import ConfigError
    from gearframe.linalg import factorise

    m = 24  # a 3D grid Laplacian (24³ unknowns): fill-in enough for the estimates to differ
    T = sp.diags([-np.ones(m - 1), 2.0 * np.ones(m), -np.ones(m - 1)], [-1, 0, 1])
    eye = sp.eye(m)
    A = (sp.kron(sp.kron(T, eye), eye) + sp.kron(sp.kron(eye, T), eye) + sp.kron(sp.kron(eye, eye), T)
         + 1e-2 * sp.eye(m**3)).tocsr()
    n = A.shape[0]
    b = np.random.default_rng(4).standard_normal(n)
    seen = []
    real = guards.check_memory

    def spy(n_bytes, *args, **kw):
        seen.append(n_bytes)
        return real(n_bytes, *args, **kw)

    monkeypatch.setattr(guards, "check_memory", spy)
    assert factorise(A, "pardiso", precision="auto").precision == "double"
    assert factorise(A, "pardiso", precision="single").precision == "single"
    double_need, single_need = seen
    assert single_need < double_need  # the factor in float32 (the analysis peak, the same in both, may weigh more)
    monkeypatch.setattr(guards, "available_memory", lambda: int(0.5 * (double_need + single_need) / guards.FACTOR_SHARE))
    planned = factorise(A, "pardiso", precision="auto")
    assert planned.precision == "single" and "single precision" in planned.stats["planned"]
    assert np.linalg.norm(A @ planned.solve(b) - b) < 1e-10 * np.linalg.norm(b)
    with pytest.raises(ConfigError, match="PARDISO factor"):
        factorise(A, "pardiso", precision="double")
    monkeypatch.setattr(guards, "available_memory", lambda: int(0.5 * single_need / guards.FACTOR_SHARE))
    with pytest.raises(ConfigError, match="PARDISO factor"):
        factorise(A, "pardiso", precision="auto")


def test_a_factor_frees_its_back_end_once_when_released_or_collected():
    """Factor.release() frees the back-end's memory once (a second call does nothing), and a factor
    nobody holds any more frees it too (PARDISO's lives in MKL: 0.7 GB at 151k DOF stayed otherwise)."""
    import gc

    from gearframe.linalg.base import Factor

    freed = []
    f = Factor(lambda b: b, "stub", 3, release=lambda: freed.append(1))
    f.release()
    f.release()
    assert freed == [1]
    Factor(lambda b: b, "stub", 3, release=lambda: freed.append(2))  # dropped at once
    gc.collect()
    assert freed == [1, 2]
