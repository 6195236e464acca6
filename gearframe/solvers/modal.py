"""Modal solver: sparse shift-invert Lanczos (ARPACK) with a factorisation of :mod:`gearframe.linalg`.

K − σM is factorised once with σ just below zero, where it is positive definite even
when the model has rigid-body modes; ARPACK then finds the eigenvalues nearest σ, i.e.
the lowest, rigid-body modes included. The factorisation is the linear solver that
``model.factorisation`` names (environment ``GEARFRAME_FACTORISATION``; ``auto``: the first
installed of CHOLMOD, PARDISO, MUMPS, SuperLU, :mod:`gearframe.linalg.factorisations`).
The steps every modal solver shares (:func:`modal_result`) and the built-in's small-model
and repeated-eigenvalue steps are public here and on :class:`gearframe.solvers.base.ModalSolver`.
"""

from __future__ import annotations

import os
import time
from typing import TYPE_CHECKING

import numpy as np

from ..config import DEFAULT_FMAX
from ..errors import GearframeError, SolverError
from ..linalg import ENV, FACTORISATIONS, available_factorisations, factorise, resolve_factorisation, scaling_warning
from ..results import ModalResult
from . import base
from .eigen import (  # noqa: F401 - the shared steps, importable from here as before
    DENSE_LIMIT,
    PAIR_CHECK_DOFS,
    RIGID_HZ,
    RIGID_ROUNDOFF,
    SHIFT,
    dense_modes,
    mechanism_warning,
    missed_copies,
    modal_result,
    rigid_modes,
    strain_ratio,
)

if TYPE_CHECKING:  # pragma: no cover
    pass

#: the factorisations moved to gearframe.linalg; their names stay importable from here
__all__ = ["ENV", "FACTORISATIONS", "SHIFT", "available_factorisations", "factorise", "resolve_factorisation",
           "scaling_warning"]
#: environment variable choosing the eigensolver: ``auto`` (default), ``arpack`` or ``block`` (solvers/block_eigen.py)
ENV_EIGENSOLVER = "GEARFRAME_EIGENSOLVER"
#: the eigensolvers of :meth:`LanczosModalSolver.eigenpairs`
EIGENSOLVERS = ("auto", "arpack", "block")
#: ``auto`` takes the block solver (block 16) from this many DOFs, ARPACK below. Measured on the
#: 15 mm CAD housing (103k DOF, 100 modes, one thread, benchmarks/eigen_tet10_100k.json): block 16
#: 1.19× less CPU and 2.4× less wall time than ARPACK on the same factor; below about 50k DOFs a
#: modal solve takes seconds either way and ARPACK's single vectors cost less memory (n × 2·modes)
BLOCK_MIN_DOFS = 50_000


#: environment variable choosing the precision of the factor of K − σM: ``auto`` (default: double,
#: or single where the back-end finds that double would not fit in memory, PARDISO), ``single`` or ``double``
ENV_PRECISION = "GEARFRAME_FACTOR_PRECISION"
#: the factor precisions of ENV_PRECISION
PRECISIONS = ("auto", "double", "single")


def resolve_precision() -> str:
    """The factor precision ``GEARFRAME_FACTOR_PRECISION`` names (default ``auto``). A single-precision
    factor refines every solve in double; under the block eigensolver its raw solves drive the
    Krylov space and the pairs are polished in double instead (block_eigen). At 277k DOF single
    cost 1.3× the CPU of double (700 solve columns against 496), for 0.63× the factor's memory:
    hence ``auto`` takes it only where double would not fit. An unknown value is a SolverError."""
    name = os.environ.get(ENV_PRECISION) or "auto"
    if name not in PRECISIONS:
        raise SolverError(f"{ENV_PRECISION}={name}: unknown factor precision (choose {', '.join(PRECISIONS)})")
    return name


#: ``auto``'s block solver must fit its vectors in this share of the memory available after the factor
#: (as the factor must in guards.FACTOR_SHARE of what is available before it)
BLOCK_MEMORY_SHARE = 0.85


def block_fits(n_dofs: int, n_modes: int, keep_mv: bool = False) -> bool:
    """True when the block solver's vectors for ``n_modes`` modes fit in :data:`BLOCK_MEMORY_SHARE`
    of the memory available now (after the factor): its basis V (block 16) beside the result with
    the polish's buffer, 1.5 n_modes (2.7 GB at 970k DOFs and 100 modes), and with ``keep_mv`` M V
    too (n × basis more); ``auto`` takes ARPACK, whose basis is smaller, when not even V fits."""
    from .. import guards  # noqa: PLC0415

    basis = max(2 * n_modes, n_modes + 64)
    return 8.0 * n_dofs * ((2 if keep_mv else 1) * basis + 1.5 * n_modes + 16) \
        <= BLOCK_MEMORY_SHARE * guards.available_memory()


def resolve_eigensolver(name: str | None, n_dofs: int) -> str:
    """``arpack`` or ``block``: ``name`` (else ``GEARFRAME_EIGENSOLVER``, else ``auto``); ``auto``
    is the block solver from :data:`BLOCK_MIN_DOFS` DOFs, ARPACK below. An unknown name is a SolverError."""
    where = ""
    if not name and os.environ.get(ENV_EIGENSOLVER):
        name = os.environ[ENV_EIGENSOLVER]
        where = f"{ENV_EIGENSOLVER}={name}: "
    name = name or "auto"
    if name not in EIGENSOLVERS:
        raise SolverError(f"{where}unknown eigensolver '{name}' (choose {', '.join(EIGENSOLVERS)})")
    if name == "auto":
        return "block" if n_dofs >= BLOCK_MIN_DOFS else "arpack"
    return name


class LanczosModalSolver(base.ModalSolver):
    """All modes up to ``fmax`` [Hz] (default 10 kHz), or the first ``n_modes``: shift-invert
    Lanczos on a factor of K − SHIFT·M (ARPACK, or from ``BLOCK_MIN_DOFS`` DOFs the block
    Krylov–Schur of :mod:`gearframe.solvers.block_eigen`), dense LAPACK below ``DENSE_LIMIT`` DOFs."""

    name = "modal"
    Options = base.NoOptions

    def solve(self, model, fmax: float | None = DEFAULT_FMAX, n_modes: int | None = None,
              factorisation: str | None = None, eigensolver: str | None = None) -> ModalResult:
        """Modes of ``model``; ``factorisation`` overrides the config's ``model.factorisation``,
        ``eigensolver`` (``auto``, ``arpack`` or ``block``; default ``GEARFRAME_EIGENSOLVER``, else
        ``auto``: block from :data:`BLOCK_MIN_DOFS` DOFs) the Lanczos."""
        K, M = model.K, model.M
        method = factorisation or getattr(getattr(getattr(model, "config", None), "model", None), "factorisation", None)
        t0 = time.perf_counter()
        factor = None
        if K.shape[0] <= DENSE_LIMIT:
            lam, phi = self._dense(K, M)  # the former private name: code that replaced it still works
        else:
            lam, phi, factor = self.eigenpairs(K, M, fmax, n_modes, method, eigensolver,
                                               lowrank=getattr(model, "K_lowrank", None))
        return modal_result(model, lam, phi, fmax, n_modes, factor, time.perf_counter() - t0)

    def eigenpairs(self, K, M, fmax, n_modes, method=None, eigensolver="arpack", lowrank=None):
        """The lowest eigenpairs by ARPACK, or the block solver (up past ``fmax``, or ``n_modes``), and the
        factor used; ``eigensolver`` as in :func:`resolve_eigensolver` (``auto`` takes ARPACK where the
        block basis would not fit beside the factor, :func:`block_fits`)."""
        import scipy.sparse.linalg as spla  # noqa: PLC0415

        n = K.shape[0]
        auto = (eigensolver or os.environ.get(ENV_EIGENSOLVER) or "auto") == "auto"
        eigensolver = resolve_eigensolver(eigensolver, n)  # before the factor: a wrong name costs nothing
        precision = resolve_precision()
        try:
            # K − σM in the format the sum gives: each back-end converts it to its own (PARDISO takes
            # the upper triangle in CSR), and a CSC copy first would be one more matrix held (0.9 GB at 1M DOFs)
            # lowrank (model.K_lowrank): the averaging couplings' dense bore blocks kept out of the factor (Woodbury)
            from ..linalg.lowrank import factorise_shifted  # noqa: PLC0415

            solve = factorise_shifted(K, M, SHIFT, lowrank, method, registry=self.registry, factorise=factorise,
                                      precision=precision)
        except GearframeError:
            raise
        except Exception as exc:  # noqa: BLE001 - SuperLU "exactly singular", CHOLMOD/PARDISO/MUMPS errors
            raise SolverError(
                f"K − σM is singular ({exc}): a DOF has neither stiffness nor mass coupling to the rest"
            ) from None
        op = spla.LinearOperator((n, n), matvec=solve, dtype=float)
        k = min(n_modes if n_modes is not None else 24, n - 2)
        if eigensolver == "block" and auto and not block_fits(n, k):
            eigensolver = "arpack"  # planned, not met: the factor left too little for the block basis
        if eigensolver == "block":  # block shift-invert Krylov–Schur: the factor solves 16 vectors at a time
            from .block_eigen import block_eigsh  # noqa: PLC0415

            lam_max = (2 * np.pi * fmax) ** 2 if n_modes is None and fmax is not None else None
            # a single-precision factor: its raw solves, and the pairs polished in double (block_eigen)
            inexact = getattr(solve, "inexact", None)
            # M V kept beside the basis where it fits (8 % less CPU), else n × basis less memory
            out = block_eigsh(inexact or solve, K, M, n_modes=None if lam_max is not None else k, lam_max=lam_max,
                              sigma=SHIFT, exact=inexact is None, keep_mv=block_fits(n, k, keep_mv=True))
            if isinstance(getattr(solve, "stats", None), dict):  # the solves, restarts and polish (benchmarks/)
                solve.stats["eigen"] = out.info
            return out.eigenvalues, out.vectors, solve
        # a seeded random start: a symmetric one (all ones) is orthogonal to every
        # antisymmetric mode of a symmetric gearbox, which Lanczos could then miss
        v0 = np.random.default_rng(12345).standard_normal(n)
        while True:
            lam, phi = spla.eigsh(K, k=k, M=M, sigma=SHIFT, which="LM", OPinv=op, v0=v0, tol=1e-10)
            f_top = np.sqrt(max(lam.max(), 0)) / (2 * np.pi)
            done = n_modes is not None or fmax is None or f_top > fmax
            if done or k >= n - 2:
                lam, phi = missed_copies(K, M, lam, phi, solve, v0)
                return lam, phi, solve
            # modes up to fmax: guess the count from the modal density so far (linear in f,
            # 20 % margin) rather than doubling; each ARPACK run starts afresh
            guess = int(np.ceil(1.2 * k * fmax / f_top)) if f_top > 0 else 2 * k
            k = min(max(k + 8, guess), n - 2)

    # the former private names, for code written against them
    _dense = staticmethod(dense_modes)


#: the built-in modal solver under its former name
ModalSolver = LanczosModalSolver
