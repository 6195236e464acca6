"""The built-in factorisation back-ends: CHOLMOD, MKL PARDISO, MUMPS, SuperLU.

``auto`` takes the first installed of CHOLMOD (scikit-sparse), MKL PARDISO (pypardiso, a
core dependency on x86-64), MUMPS (python-mumps) and SuperLU with the MMD_AT_PLUS_A
ordering (several times less fill than SciPy's default COLAMD on FE matrices,
docs/design.md §9) and diagonal pivots. SuperLU does not scale past about 200k DOFs
(:func:`gearframe.linalg.scaling_warning` says so when a model would use it).
"""

from __future__ import annotations

import os
import time

import numpy as np

from ..errors import SolverError
from .base import Factor, LinearSolver

#: PARDISO's fill-reducing ordering, iparm[1]: 2 METIS nested dissection (0 AMD, 3 METIS on threads);
#: measured per ordering in benchmarks/pardiso_memory.py
PARDISO_ORDERING = 2
#: above this many DOFs SuperLU's fill runs away (shell box, 36 modes: 744 s and 14 GiB at 500k DOF)
SUPERLU_LIMIT = 200_000


def _spd_only(name: str, symmetric: bool) -> None:
    if not symmetric:
        raise SolverError(f"the {name} factorisation is set up for symmetric positive definite matrices only")


class Cholmod(LinearSolver):
    """CHOLMOD supernodal Cholesky (scikit-sparse over SuiteSparse)."""

    name, priority, module, label = "cholmod", 10, "sksparse.cholmod", "CHOLMOD"
    install = "scikit-sparse (over libsuitesparse-dev)"

    def factorise(self, A, symmetric: bool = True) -> Factor:
        _spd_only(self.label, symmetric)
        from sksparse.cholmod import cholesky  # noqa: PLC0415 - optional

        factor = cholesky(A.tocsc())
        return Factor(factor, self.name, A.shape[0], keep=factor)


class Pardiso(LinearSolver):
    """MKL PARDISO through pypardiso, real symmetric positive definite (mtype 2): upper triangle.

    ``precision="single"`` holds the factor in single precision (iparm[27] = 1): 0.63× the
    memory and 0.7× the factorisation time at 277k DOF (benchmarks/casing_tet10_277k.json). Its
    :meth:`Factor.solve` then refines in double, x ← x + S⁻¹(b − A x), to
    :data:`REFINE_TOL`; ``factor.inexact`` is the single solve alone. ``precision="auto"``:
    double, or single where the analysis finds that the double factor would not fit in memory
    (the guard's share) and the single one would: planned before the factor is made.
    """

    name, priority, module, label, install = "pardiso", 20, "pypardiso", "PARDISO", "pypardiso"
    precisions = ("double", "single", "auto")

    def factorise(self, A, symmetric: bool = True, precision: str = "double") -> Factor:
        _spd_only(self.label, symmetric)
        import ctypes  # noqa: PLC0415

        import scipy.sparse as sp  # noqa: PLC0415

        from ..libraries import name_mkl_rt  # noqa: PLC0415 - only with this back-end

        # pypardiso looks for libmkl_rt (subprocesses, then a glob of the whole environment) on every
        # solver it makes, one at its own import included: name the library before that import
        name_mkl_rt()
        from pypardiso import PyPardisoSolver  # noqa: PLC0415 - optional: pip wheels bundle MKL

        single = precision == "single"
        dtype = np.float32 if single else np.float64
        U = sp.triu(A, format="csr")
        U.sort_indices()
        values = U.data.astype(np.float32) if single else U.data  # MKL reads a, b and x in the factor's precision
        ps = PyPardisoSolver(mtype=2)
        # where name_mkl_rt found nothing, pypardiso's own search did: not again in this process
        os.environ.setdefault("PYPARDISO_MKL_RT", ps.libmkl._name)
        # iparm (0-based): own settings; the fill-reducing ordering (METIS nested dissection); no
        # iterative refinement inside PARDISO (SPD: exact pivots; the single factor is refined here,
        # in double); CSR input; report nnz(L) and the factor's Mflop (iparm[17], iparm[18]); the
        # factor's precision (iparm[27])
        ps.iparm[0], ps.iparm[1], ps.iparm[7], ps.iparm[12] = 1, PARDISO_ORDERING, 0, 0
        ps.iparm[9] = 13
        ps.iparm[17], ps.iparm[18] = -1, -1
        ps.iparm[27] = 1 if single else 0
        # pypardiso converts the index arrays on every call and hashes the matrix in solve(): call
        # MKL's pardiso directly, with the 1-based int32 indices made once
        ia, ja = (U.indptr + 1).astype(np.int32), (U.indices + 1).astype(np.int32)
        i32, vp = ctypes.POINTER(ctypes.c_int32), ctypes.c_void_p
        n = U.shape[0]

        def call(phase, b):
            b = np.asfortranarray(b, dtype)
            x = np.zeros_like(b)
            err = ctypes.c_int32(0)
            ps._mkl_pardiso(ps.pt.ctypes.data_as(ctypes.POINTER(ps._pt_type[0])), ctypes.byref(ctypes.c_int32(1)),
                            ctypes.byref(ctypes.c_int32(1)), ctypes.byref(ctypes.c_int32(2)),
                            ctypes.byref(ctypes.c_int32(phase)), ctypes.byref(ctypes.c_int32(n)),
                            values.ctypes.data_as(vp), ia.ctypes.data_as(i32), ja.ctypes.data_as(i32),
                            ps.perm.ctypes.data_as(i32),
                            ctypes.byref(ctypes.c_int32(1 if b.ndim == 1 else b.shape[1])),
                            ps.iparm.ctypes.data_as(i32), ctypes.byref(ctypes.c_int32(0)),
                            b.ctypes.data_as(vp), x.ctypes.data_as(vp), ctypes.byref(err))
            if err.value != 0:
                raise RuntimeError(f"PARDISO error {err.value} in phase {phase}")
            return x

        clock = (time.perf_counter(), time.process_time())
        call(11, np.zeros(n))  # the analysis (ordering, symbolic factor) ...
        stats = {"analysis_seconds": time.perf_counter() - clock[0], "analysis_cpu_seconds": time.process_time() - clock[1],
                 "ordering": {0: "amd", 2: "metis", 3: "parallel_metis"}.get(int(ps.iparm[1]), str(ps.iparm[1])),
                 "factor_nnz": int(ps.iparm[17]), "factor_mflop": int(ps.iparm[18]),
                 "memory_estimate_bytes": int(1024 * (int(ps.iparm[15]) + int(ps.iparm[16]))),
                 "precision": precision if single else "double"}
        # ... then refuse, in one line and before the machine does, a factor that cannot fit:
        # iparm[14] is the analysis' peak, iparm[15] + iparm[16] the factor's, in KiB
        from .. import guards  # noqa: PLC0415 - only for this back-end's estimate

        need = 1024.0 * max(int(ps.iparm[14]), int(ps.iparm[15]) + int(ps.iparm[16]))
        try:
            guards.check_memory(need, "model.factorisation", f"the {self.label} factor of the {n:,}-DOF matrix",
                                share=guards.FACTOR_SHARE, advice=guards.FACTOR_ADVICE)
        except Exception as exc:
            call(-1, np.zeros(n))
            if precision != "auto":
                raise
            # planned: the double factor would not fit, a single one (about 0.6 of it) may
            factor = self.factorise(A, symmetric, precision="single")
            factor.stats["planned"] = f"single precision: {exc}"
            return factor
        clock = (time.perf_counter(), time.process_time())
        call(22, np.zeros(n))  # ... and the numerical factorisation, once
        stats.update(factor_seconds=time.perf_counter() - clock[0], factor_cpu_seconds=time.process_time() - clock[1])
        release = lambda: call(-1, np.zeros(n))  # noqa: E731
        if not single:
            # MKL's factor lives as long as ps and U (kept by the Factor)
            factor = Factor(lambda b: call(33, b), self.name, n, release=release, keep=(ps, U))
        else:
            inexact = lambda b: _scaled(call, b)  # noqa: E731
            diag = U.diagonal()
            stats.update(refinement_solves=0, solves=0)
            # a matrix too ill-conditioned for single precision (κ·6e-8 near 1: stiff couplings,
            # shells' drilling DOFs) refines slowly or not at all: probed once, and then factorised
            # in double instead (stats["single_probe"] says why)
            probe = np.random.default_rng(0).standard_normal(n)
            rel = _refined(inexact, U, diag, probe, stats, probe=True)
            stats["single_probe"] = {"residual": rel, "refinement_solves": stats["refinement_solves"]}
            if rel > REFINE_TOL or stats["refinement_solves"] > REFINE_PROBE_MAX:
                release()
                factor = self.factorise(A, symmetric)
                factor.stats["single_probe"] = stats["single_probe"]
                return factor
            stats.update(refinement_solves=0, solves=0)
            factor = Factor(lambda b: _refined(inexact, U, diag, b, stats), self.name, n, release=release,
                            keep=(ps, U, values), precision="single", inexact=inexact)
        factor.stats = stats  # the phases' seconds and PARDISO's own figures (benchmarks/modes_memory.py)
        return factor


#: a single-precision factor's solve is refined until ‖b − A x‖ ≤ REFINE_TOL ‖b‖ per column (the double
#: factor's own residual: 5e-13 at 103k DOF, benchmarks/pardiso_memory.py), or until it stalls
REFINE_TOL = 1e-12
#: at most this many refinement steps (each one residual and one single-precision solve)
REFINE_MAX = 8
#: a single-precision factor whose probe solve needs more refinement steps than this costs more in
#: solves than it saves in factor time: double instead (3 on the tet10 housings, benchmarks/pardiso_memory.py)
REFINE_PROBE_MAX = 4


def _norms(B) -> np.ndarray:
    """Column norms of B (n,) or (n, k), zeros as ones (a zero column stays zero when scaled)."""
    nb = np.linalg.norm(B, axis=0)
    return np.where(nb > 0, nb, 1.0)


def _scaled(call, B) -> np.ndarray:
    """S⁻¹B in double from the single-precision factor, each column scaled to norm 1 first
    (float32 keeps the range of any load)."""
    B = np.asarray(B, float)
    nb = _norms(B)
    return call(33, B / nb).astype(float) * nb


def _refined(inexact, U, diag, B, stats: dict, probe: bool = False):
    """A⁻¹B refined in double: A = U + Uᵀ − diag(U) from its upper triangle U (CSR, double);
    with ``probe`` the largest relative residual ‖b − A x‖/‖b‖ reached instead."""
    B = np.asarray(B, float)
    nb = _norms(B)
    X = inexact(B)
    stats["solves"] += 1
    last = np.inf
    for _ in range(REFINE_MAX):
        AX = U @ X + U.T @ X - (diag * X.T).T
        R = B - AX
        rel = float((np.linalg.norm(R, axis=0) / nb).max())
        if rel <= REFINE_TOL or rel > 0.5 * last:  # converged, or stalled at round-off
            break
        last = rel
        X += inexact(R)
        stats["refinement_solves"] += 1
    return rel if probe else X


class Mumps(LinearSolver):
    """MUMPS (python-mumps) on one process, symmetric: upper triangle."""

    name, priority, module, label, install = "mumps", 30, "mumps", "MUMPS", "python-mumps mpi4py"

    def factorise(self, A, symmetric: bool = True) -> Factor:
        _spd_only(self.label, symmetric)
        try:
            from mpi4py import MPI  # noqa: F401, PLC0415 - MUMPS aborts unless MPI is initialised first
        except ImportError:
            pass
        import mumps  # noqa: PLC0415
        import scipy.sparse as sp  # noqa: PLC0415

        ctx = mumps.Context()
        ctx.set_matrix(sp.triu(A, format="coo"), symmetric=True)
        ctx.factor()
        return Factor(lambda b: ctx.solve(np.asarray(b, float)), self.name, A.shape[0], block=False, keep=ctx)


class SuperLU(LinearSolver):
    """SuperLU (SciPy) with the MMD_AT_PLUS_A ordering and diagonal pivots."""

    name, priority, module, label, install = "superlu", 40, "scipy.sparse.linalg", "SuperLU", "scipy"
    max_dofs = SUPERLU_LIMIT

    def factorise(self, A, symmetric: bool = True) -> Factor:
        import scipy.sparse.linalg as spla  # noqa: PLC0415

        if not symmetric:
            lu = spla.splu(A.tocsc())
        else:
            # SPD: diagonal pivots are stable, and pivoting off the diagonal would wreck the
            # fill-reducing ordering (at 13k shell DOF: 0.3 s and 13× fill against 54 s and 270×)
            lu = spla.splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A",
                           options={"SymmetricMode": True, "DiagPivotThresh": 0.0})
        return Factor(lu.solve, self.name, A.shape[0], keep=lu)


BUILTIN = [Cholmod, Pardiso, Mumps, SuperLU]
