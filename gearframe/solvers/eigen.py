"""The steps every modal solver shares: the eigenpairs made a :class:`~gearframe.results.ModalResult`
(mass-normalised, rigid-body modes found by their strain energy, sorted, cut at fmax or a
count), the dense solve of small models and the check for missed copies of repeated
eigenvalues. Below :mod:`gearframe.solvers.base` (whose ``ModalSolver.result`` calls them) and
:mod:`gearframe.solvers.modal` (the built-in Lanczos), which both import this module.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SolverError
from ..linalg.forms import absolute_quadratic_forms, quadratic_forms
from ..results import ModalResult

if TYPE_CHECKING:  # pragma: no cover
    from ..linalg import Factor

#: shift σ [rad²/s²] of K − σM, a 1 Hz mode's eigenvalue, negative: K − σM is positive definite
#: even with rigid-body modes. ``ModalResult.shifted_solve`` factorises exactly this matrix.
SHIFT = -((2 * np.pi * 1.0) ** 2)

#: below this many DOFs ARPACK's k < n limit bites and LAPACK is exact and instant
DENSE_LIMIT = 120
#: models up to this size also check repeated pairs for missed copies (cheap there)
PAIR_CHECK_DOFS = 5_000
#: complex eigenvalues at speed below this frequency are rigid-body modes [Hz] (solvers/speed_modes.py)
RIGID_HZ = 1e-2
#: a mode is rigid-body when its strain energy is below this many round-offs of it (strain_ratio)
RIGID_ROUNDOFF = 1e3


def strain_ratio(K, phi: np.ndarray) -> np.ndarray:
    """Each mode's strain energy against its round-off scale: φᵀKφ / (ε |φ|ᵀ|K||φ|) [-].

    |φ|ᵀ|K||φ| = Σ_ij |K_ij φ_i φ_j| bounds what the sum φᵀKφ = Σ_ij K_ij φ_i φ_j can lose
    to cancellation: a rigid motion through a stiff element stores exactly nothing, and
    its computed energy is round-off, a few ε of that scale; an elastic mode stores a
    fraction of it far above ε. Both sums change alike under a scaling of K, of the mode
    or of the units of any DOF (D K D, D⁻¹φ), so the ratio has no floor of its own.
    """
    energy = quadratic_forms(K, phi)
    return energy / (np.finfo(float).eps * np.maximum(absolute_quadratic_forms(K, phi), np.finfo(float).tiny))


def rigid_modes(K, phi: np.ndarray) -> np.ndarray:
    """True for the modes whose strain energy is round-off: |φᵀKφ| ≤ RIGID_ROUNDOFF ε |φ|ᵀ|K||φ|.

    Rigid-body modes store no strain energy (docs/theory.md, "Rigid-body modes"). No floor
    on λ or f is used: a floor from the stiffest element against its mass (10 ε
    max K_ii/M_ii) put near-rigid, near-massless stand-ins' elastic modes (727 Hz) among
    the rigid ones, and a fixed one would do the same to a genuinely soft mode.
    """
    return np.abs(strain_ratio(K, phi)) <= RIGID_ROUNDOFF


def mechanism_warning(model, n_rigid: int, n_found: int) -> str | None:
    """One line when the rigid-body modes found are not the model's mechanisms, else None.

    ``n_rigid`` of the ``n_found`` lowest modes computed are rigid; the model's
    mechanisms are counted from its elements (:func:`gearframe.graph.mechanisms`, small
    models only), and at most ``n_found`` of them can show.
    """
    from ..graph import mechanisms  # noqa: PLC0415

    contributions, T = getattr(model, "contributions", None), getattr(model, "T", None)
    if contributions is None or T is None:
        return None
    count = mechanisms(contributions, T)
    if count is None or n_rigid == min(count, n_found):
        return None
    return (f"modes: {n_rigid} rigid-body modes (no strain energy) against {count} mechanism"
            f"{'s' if count != 1 else ''} of the model (motions that strain no element): "
            "the stiffness values span too many orders of magnitude for double precision")


def modal_result(model, lam: np.ndarray, phi: np.ndarray, fmax: float | None, n_modes: int | None,
                 factor: "Factor | None" = None, seconds: float | None = None) -> ModalResult:
    """What every modal solver does to its eigenpairs (:meth:`gearframe.solvers.base.ModalSolver.result`).

    Parameters
    ----------
    model : Model
    lam : ndarray (m,)
        Eigenvalues found [rad²/s²], any order.
    phi : ndarray (n_dofs, m)
        Their eigenvectors, any normalisation.
    fmax : float or None
        Keep the modes up to this frequency [Hz] (when ``n_modes`` is None).
    n_modes : int or None
        Keep the first ``n_modes``.
    factor : Factor, optional
        The factor of K − SHIFT·M, kept as ``shifted_solve`` for the response's static solves.
    seconds : float, optional
        Time of the solve so far [s] (added to this step's).
    """
    t0 = time.perf_counter()
    K, M = model.K, model.M
    n = K.shape[0]
    # mass-normalise (ARPACK's are, LAPACK's from the swapped problem are not); the norms
    # first and the kept columns scaled once at the end, so that at most one copy of φ is
    # made (φ is the largest array of a big model's modal solve after the factor)
    mnorm = np.sqrt(quadratic_forms(M, phi))
    if not (np.isfinite(lam).all() and np.isfinite(mnorm).all() and (mnorm > 0).all()):
        # never hand on (or silently drop past fmax) a NaN frequency or shape (a NaN or
        # infinite entry of φ makes its column's norm NaN; a zero column has none)
        raise SolverError("the modal solve gave non-finite frequencies or mode shapes: "
                          "the stiffness or mass values span too many orders of magnitude")
    ratio = strain_ratio(K, phi)  # the same for any scaling of a column
    rigid = np.abs(ratio) <= RIGID_ROUNDOFF
    # λ = σ + 1/θ resolves no better than ε|σ| (1e-14 rad²/s²): a soft elastic mode near
    # it takes its Rayleigh quotient φᵀKφ / φᵀMφ, exact to 1/ratio of itself
    soft = ~rigid & (np.abs(lam) < 1e-3 * abs(SHIFT))
    lam = np.where(rigid, 0.0, lam)
    if soft.any():
        lam[soft] = quadratic_forms(K, phi[:, soft]) / mnorm[soft] ** 2
    note = mechanism_warning(model, int(rigid.sum()), len(lam))
    if np.any(lam < 0):
        raise SolverError(f"negative eigenvalue {lam.min():.3g}: the stiffness matrix is not positive semi-definite")
    order = np.argsort(lam, kind="stable")
    lam, rigid = lam[order], rigid[order]
    f = np.sqrt(lam) / (2 * np.pi)
    keep = np.ones(len(lam), bool)
    if n_modes is not None:
        keep &= np.arange(len(lam)) < n_modes
    elif fmax is not None:
        keep &= f <= fmax
    if len(lam) >= n - 2:
        complete = np.inf  # every mode of the model was found
    elif n_modes is None and fmax is not None:
        complete = fmax
    else:
        complete = float(f[keep].max()) if keep.any() else 0.0
    kept = order[keep]
    phi = np.asarray(phi)[:, kept]  # the one copy (the solver's φ is still held by its caller)
    phi /= mnorm[kept]  # in place: `φ[:, kept] / mnorm` made a second n × m temporary (0.8 GB at 1M DOFs)
    res = ModalResult(lam[keep], phi, rigid[keep], n, complete, shifted_solve=factor)
    res.seconds["modal"] = (seconds or 0.0) + time.perf_counter() - t0
    if note:
        res.notes.append(note)
        warnings = getattr(model, "warnings", None)
        if isinstance(warnings, list) and note not in warnings:
            warnings.append(note)  # printed on stderr by the CLI, listed in report.json
    return res


def dense_modes(K, M) -> tuple[np.ndarray, np.ndarray]:
    """Every eigenpair of a small model by LAPACK: λ (m,) [rad²/s²], φ (n, m).

    M may be singular (massless DOFs): solve M x = θ (K − σM) x, whose right side is
    positive definite, and map back λ = σ + 1/θ (θ = 0 is an infinite mode).
    """
    A = (K - SHIFT * M).toarray()
    Md = M.toarray()
    # LAPACK sygv's reduction, on numpy (scipy.linalg is 70 ms of the start of a small model's
    # `gearframe modes`): A = L Lᵀ, L⁻¹ M L⁻ᵀ y = θ y, x = L⁻ᵀ y, so xᵀ A x = I as sygv's
    L = np.linalg.cholesky(A)
    C = np.linalg.solve(L, np.linalg.solve(L, Md).T)
    theta, y = np.linalg.eigh(0.5 * (C + C.T))
    x = np.linalg.solve(L.T, y)
    ok = theta > 1e-14 * max(theta.max(), 1e-300)
    x = x[:, ok]
    # λ = σ + 1/θ carries θ's round-off, ε θ_max/θ relative: 1e-8 at the top of a 10 kHz
    # span (with sygv as with this). The Rayleigh quotient xᵀKx / xᵀMx of the same vectors is
    # exact to second order in their error: every mode to round-off
    Kd = K.toarray()
    lam = np.einsum("ij,ij->j", x, Kd @ x) / np.einsum("ij,ij->j", x, Md @ x)
    return lam, x


def missed_copies(K, M, lam, phi, solve, v0, rounds: int = 4):
    """Add the copies of repeated eigenvalues that Lanczos missed.

    From one start vector, Lanczos sees one vector of each eigenspace; ARPACK's
    restarts find further copies only by round-off, and miss some of a highly
    repeated eigenvalue (a planetary set of 6 identical planets rocking on their
    pins: 6 of 10 copies). When the result has repeated eigenvalues, search again
    on the M-orthogonal complement of the modes found, where every copy left is the
    dominant one, and keep what lies below the highest mode found. Above
    ``PAIR_CHECK_DOFS`` only eigenvalues found 3 times or more trigger it: pairs
    (axisymmetric rotors) come out complete in practice, and the search costs a
    long shaft's solve about half again (18k DOF: 3.9 s -> 6.2 s CPU, measured).
    """
    import scipy.linalg as la  # noqa: PLC0415
    import scipy.sparse.linalg as spla  # noqa: PLC0415

    n = K.shape[0]
    for _ in range(rounds):
        srt = np.sort(lam)
        same = np.diff(srt) <= 1e-8 * np.maximum(np.abs(srt[1:]), 1.0)
        if not (same.any() if n <= PAIR_CHECK_DOFS else np.any(same[:-1] & same[1:])):
            break
        k = min(8, n - phi.shape[1] - 2)
        if k < 1:
            break
        Mphi = M @ phi
        G = phi.T @ Mphi

        def project(w, phi=phi, Mphi=Mphi, G=G):
            return w - phi @ la.solve(G, Mphi.T @ w, assume_a="pos")

        op = spla.LinearOperator((n, n), matvec=lambda v: project(solve(v)), dtype=float)
        l2, p2 = spla.eigsh(K, k=k, M=M, sigma=SHIFT, which="LM", OPinv=op, v0=project(v0), tol=1e-10)
        new = np.isfinite(l2) & (l2 <= lam.max() * (1 + 1e-8))
        if not new.any():
            break
        lam, phi = np.concatenate([lam, l2[new]]), np.hstack([phi, p2[:, new]])
    return lam, phi
