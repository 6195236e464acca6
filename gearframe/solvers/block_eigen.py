"""Block shift-invert Krylov–Schur eigensolver on a factorisation of K − σM.

ARPACK's shift-invert Lanczos applies the factor to one vector per step, a few hundred
single-vector solves for 100 modes. A sparse direct factor solves a block of 16–64 right
sides at little more than the cost of one (the factor is read from memory once per block,
the triangular solves become BLAS-3), so this solver expands its Krylov space a block at a
time: block Lanczos on the operator Op = (K − σM)⁻¹M, which is self-adjoint in the M-inner
product, with full reorthogonalisation (classical Gram–Schmidt twice, in the M-inner
product) and thick (Krylov–Schur) restarts that keep the wanted Ritz vectors. Converged Ritz
vectors are locked: they stay in the basis, for reorthogonalisation, but their coupling to
the residual block is dropped, so they are no longer expanded (deflation).

The eigenvalues are those of (K, M) nearest σ from above, i.e. the lowest ones when σ < 0
(K − σM is then positive definite even with rigid-body modes, which come out with λ ≈ 0, as
ARPACK's do with the same shift). A pair (θ, y) of the projected matrix has converged when
its Krylov residual ‖Op x − θx‖_M ≤ tol·θ (ARPACK's test, with the same tol); the returned
eigenvalues are the Rayleigh quotients of the final M-orthonormal vectors (a last
Rayleigh–Ritz on K and M), exact to the square of the vectors' error.

On an inexact operator (``exact=False``: a single-precision factor S ≈ K − σM, its solves
about 1e-5 off) the Krylov–Schur converges to the Ritz pairs of S, whose frequencies are
near 1e-8 off those of (K, M) (6e-9 on the 149k-DOF housing). The pairs are then polished
in double: a Rayleigh–Ritz of (K, M) on span[Φ, S⁻¹(KΦ − MΦΛ)], repeated until no λ moves
by more than :data:`POLISH_TOL`. The correction's own error is S's error times the residual,
second order, so each step gains the factor's accuracy again (6e-9 → 3e-11 → 1e-11 there):
an iterative refinement of the eigenpairs instead of one of every solve (which costs three
solves per solve).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

#: default shift [rad²/s²]: a 1 Hz mode's eigenvalue, negative (as gearframe.solvers.modal.SHIFT)
SHIFT = -((2 * np.pi * 1.0) ** 2)
#: on an inexact operator the Krylov residual test stops here at the latest: below it the
#: single-precision operator's own error dominates (the polish does the rest)
INEXACT_TOL = 1e-6
#: polishing stops when no eigenvalue moved by more than this, relative to |λ| + |σ| [-]
POLISH_TOL = 1e-10
#: at most this many polishing steps
POLISH_MAX = 4


@dataclass
class BlockEigenResult:
    """Eigenpairs of (K, M) from :func:`block_eigsh`, lowest first.

    Attributes
    ----------
    eigenvalues : ndarray (m,)
        λ = ω² [rad²/s²], the Rayleigh quotients φᵀKφ of the vectors.
    vectors : ndarray (n, m)
        M-orthonormal eigenvectors (ΦᵀMΦ = I).
    residuals : ndarray (m,)
        ‖Kφ − λMφ‖₂ / ((‖K‖₁ + |λ|‖M‖₁) ‖φ‖₂) per mode [-] (backward error).
    krylov_residuals : ndarray (m,)
        ‖Op x − θx‖_M / θ of the Ritz pairs at convergence [-] (the convergence test).
    info : dict
        ``solve_calls`` and ``solve_columns`` (factor applications, block calls and right-hand
        sides), ``restarts``, ``basis`` (largest basis size), ``block`` (block size); on an
        inexact operator ``polish_steps`` and ``polish_change`` (the last step's largest
        relative move of λ).
    """

    eigenvalues: np.ndarray
    vectors: np.ndarray
    residuals: np.ndarray
    krylov_residuals: np.ndarray
    info: dict = field(default_factory=dict)


def _mdot(V, MV, M, W):
    """(M V)ᵀ W: from the kept M V, else as Vᵀ (M W) (one sparse product of W's few columns)."""
    return MV.T @ W if MV is not None else V.T @ (M @ W)


def _project(R, V, MV, M, passes: int = 2):
    """R minus its M-projection on span V (V M-orthonormal; MV = M V or None): classical Gram–Schmidt."""
    for _ in range(passes if V.shape[1] else 0):
        R = R - V @ _mdot(V, MV, M, R)
    return R


def _m_orthonormalise(R, V, MV, M, op, rng, drop: float = 1e-10):
    """(Q, MQ): R (already M-orthogonal to V) made M-orthonormal within the block, and M Q.

    SVQB (Stathopoulos & Wu 2002) twice: scale the columns, eigen-decompose their M-Gram
    matrix, combine (M Q follows by the same combination of M R: one sparse product). A
    block whose Gram matrix has a direction below ``drop`` of its largest (rank-deficient: an
    invariant subspace has been found) has its weakest columns replaced by Op of random
    vectors projected out of V (only they need a projection here: combinations of columns
    M-orthogonal to V stay so).
    """
    for _ in range(4):
        MR = M @ R
        G = 0.5 * (R.T @ MR + MR.T @ R)
        d = np.sqrt(np.maximum(np.diag(G), 0.0))
        top = max(d.max(initial=0.0), np.finfo(float).tiny)
        bad = d <= drop * top
        if not bad.any():
            s, U = np.linalg.eigh(G / np.outer(d, d))
            weak = s <= drop**2 * s.max()
            if not weak.any():
                T = (U / np.sqrt(s)) / d[:, None]
                R, MR = R @ T, MR @ T
                G = 0.5 * (R.T @ MR + MR.T @ R)
                s, U = np.linalg.eigh(G)
                if s.min() > 0.5:  # a second pass restores what the conditioning of G lost
                    T = (U / np.sqrt(s)) @ U.T
                    return R @ T, MR @ T
                continue
            # the columns that weigh most in the dependent directions
            bad = np.zeros(R.shape[1], bool)
            bad[np.argsort(np.abs(U[:, weak]).max(axis=1))[::-1][: int(weak.sum())]] = True
        R = R.copy()
        R[:, bad] = _project(op(rng.standard_normal((R.shape[0], int(bad.sum())))), V, MV, M)
    raise RuntimeError("block eigensolver: could not extend the M-orthonormal basis")


def _chunks(k: int, width: int = 16) -> list[slice]:
    return [slice(j, min(j + width, k)) for j in range(0, k, width)]


def _polish(Phi, lam, K, M, solve_block, sigma: float, calls: dict, tol: float = POLISH_TOL,
            max_steps: int = POLISH_MAX, wanted: int | None = None):
    """Refine the pairs (λ, Φ) of an inexact operator in place: Rayleigh–Ritz of (K, M) on
    span[Φ, D], D = S⁻¹R, R = KΦ − MΦΛ, until none of the first ``wanted`` λ (default all; the
    rest are a buffer) moves by more than ``tol`` (relative to |λ| + |σ|).

    Products by column chunks, rotations in place by row chunks: beside Φ it holds one n × m
    buffer (R, then D). Returns (λ, Φ, residual norms ‖KΦ − MΦΛ‖₂ of the result, steps, change,
    the index of the input pair behind each output one).
    """
    n, w = Phi.shape
    cols = _chunks(w)
    D = np.empty_like(Phi)
    rnorm = np.empty(w)
    origin = np.arange(w)
    change, steps = np.inf, 0
    rows = max(1, (1 << 24) // max(2 * w, 1))
    for step in range(max_steps + 1):
        Kp, Mp = np.empty((2 * w, 2 * w)), np.empty((2 * w, 2 * w))
        for c in cols:  # Φ's projections and its residuals R (into D)
            KP, MP = K @ Phi[:, c], M @ Phi[:, c]
            Kp[:w, c], Mp[:w, c] = Phi.T @ KP, Phi.T @ MP
            KP -= MP * lam[c]
            rnorm[c] = np.linalg.norm(KP, axis=0)
            D[:, c] = KP
        if change <= tol or step == max_steps:
            break
        for c in cols:  # the corrections, by the factor's own blocks
            t = time.perf_counter()
            D[:, c] = np.asarray(solve_block(np.asfortranarray(D[:, c])), float).reshape(n, -1)
            calls["calls"] += 1
            calls["columns"] += c.stop - c.start
            calls["seconds"] += time.perf_counter() - t
        for c in cols:  # D's projections, D scaled to unit M-norm (its columns are tiny)
            KD, MD = K @ D[:, c], M @ D[:, c]
            Kp[:w, w + c.start:w + c.stop], Mp[:w, w + c.start:w + c.stop] = Phi.T @ KD, Phi.T @ MD
            Kp[w:, w + c.start:w + c.stop], Mp[w:, w + c.start:w + c.stop] = D.T @ KD, D.T @ MD
        d = np.sqrt(np.maximum(np.diag(Mp)[w:], 0.0))
        scale = np.where(d > 0, 1.0 / np.where(d > 0, d, 1.0), 0.0)
        S = np.r_[np.ones(w), scale]
        Kp[w:, :w], Mp[w:, :w] = Kp[:w, w:].T, Mp[:w, w:].T  # then symmetrised whole, below
        Kp = S[:, None] * (0.5 * (Kp + Kp.T)) * S
        Mp = S[:, None] * (0.5 * (Mp + Mp.T)) * S
        # Rayleigh–Ritz on a basis that may be nearly dependent (a correction inside span Φ):
        # the M-Gram matrix's weak directions dropped
        g, U = np.linalg.eigh(Mp)
        keep = g > 1e-12 * g.max()
        T = U[:, keep] / np.sqrt(g[keep])
        mu, Y = np.linalg.eigh(T.T @ Kp @ T)
        Z = (T @ Y[:, :w]) * S[:, None]
        nw = w if wanted is None else wanted
        change = float(np.max(np.abs(mu[:nw] - lam[:nw]) / (np.abs(mu[:nw]) + abs(sigma)), initial=0.0))
        lam = mu[:w]
        origin = origin[np.argmax(np.abs(Z[:w]), axis=0)]
        for i in range(0, n, rows):
            Phi[i:i + rows] = Phi[i:i + rows] @ Z[:w] + D[i:i + rows] @ Z[w:]
        steps += 1
    return lam, Phi, rnorm, steps, change, origin


def block_eigsh(solve_block, K, M, n_modes: int | None = None, lam_max: float | None = None,
                sigma: float = SHIFT, block: int = 16, tol: float = 1e-10, basis: int | None = None,
                max_restarts: int = 200, seed: int = 12345, guess: int = 24, exact: bool = True,
                keep_mv: bool = True) -> BlockEigenResult:
    """Lowest eigenpairs of K φ = λ M φ by block shift-invert Krylov–Schur.

    Parameters
    ----------
    solve_block : callable
        ``solve_block(B) -> X`` with (K − σM) X = B for a block B (n, b) [B in N, X in m].
    K, M : scipy.sparse matrix (n, n)
        Stiffness [N/m] and mass [kg] (symmetric; K − σM positive definite).
    n_modes : int, optional
        Number of modes wanted (the ``n_modes`` lowest, above σ).
    lam_max : float, optional
        Instead of ``n_modes``: every mode with λ ≤ lam_max [rad²/s²], plus the first above it.
    sigma : float
        The shift of the factorisation [rad²/s²] (default: −(2π·1 Hz)²).
    block : int
        Block size: right sides per factor solve.
    tol : float
        Convergence: ‖Op x − θx‖_M ≤ tol·θ for every wanted Ritz pair (θ = 1/(λ − σ)).
    basis : int, optional
        Largest basis size before a restart (default max(2 n_modes, n_modes + 4 block)).
    max_restarts : int
        Restarts before giving up (RuntimeError).
    seed : int
        Seed of the random start block.
    guess : int
        With ``lam_max``: the first guess of the number of modes (grown as they converge).
    exact : bool
        False when ``solve_block`` solves with an approximate factor (single precision): the
        Krylov test stops at :data:`INEXACT_TOL` at the latest, and the pairs are polished in
        double on (K, M) (the module's docstring).
    keep_mv : bool
        Keep M V beside V (faster; False: n × basis less memory, for the modal solver's memory plan).

    Returns
    -------
    BlockEigenResult
    """
    n = K.shape[0]
    if (n_modes is None) == (lam_max is None):
        raise ValueError("block_eigsh: give n_modes or lam_max")
    rng = np.random.default_rng(seed)
    calls = {"calls": 0, "columns": 0, "seconds": 0.0}
    t_start = time.perf_counter()

    def op(X, MX=None):
        t = time.perf_counter()
        calls["calls"] += 1
        calls["columns"] += X.shape[1]
        out = np.asarray(solve_block(np.asfortranarray(M @ X if MX is None else MX)), float).reshape(n, -1)
        calls["seconds"] += time.perf_counter() - t
        return out

    if not exact:
        tol = max(tol, INEXACT_TOL)
    nev = min(n_modes if n_modes is not None else guess, n - 1)
    theta_cut = None if lam_max is None else 1.0 / (lam_max - sigma)
    b = max(1, min(block, n // 4 or 1))

    def size(nev):
        m = basis or max(2 * nev, nev + 4 * b)
        return int(min(max(m, nev + 2 * b), n))

    m = size(nev)
    # the basis V and, with keep_mv, M V (a sparse product per reorthogonalisation saved: 8 % of
    # the CPU at 149k DOF); without it n × m less memory (1.6 GB at 1M DOFs and 100 modes)
    Vbuf = np.empty((n, m))
    MVbuf = np.empty((n, m)) if keep_mv else None
    k = 0  # basis size
    H = np.zeros((0, 0))
    E = np.zeros((b, 0))  # Op V − V H = R E
    R = op(rng.standard_normal((n, b)))  # into the range of Op, where the M-norm is definite
    locked = 0
    lock_rel = np.zeros(0)
    largest = 0
    for restart in range(max_restarts + 1):
        if Vbuf.shape[1] < m:  # more modes below lam_max than guessed: a larger basis
            Vbuf = np.hstack([Vbuf[:, :k], np.empty((n, m - k))])
            if MVbuf is not None:
                MVbuf = np.hstack([MVbuf[:, :k], np.empty((n, m - k))])
        while k + b <= m:
            V, MV = Vbuf[:, :k], None if MVbuf is None else MVbuf[:, :k]
            Q, MQ = _m_orthonormalise(R, V, MV, M, op, rng)
            Vbuf[:, k:k + b] = Q
            V = Vbuf[:, :k + b]
            if MVbuf is not None:
                MVbuf[:, k:k + b] = MQ
                MV = MVbuf[:, :k + b]
            W = op(Q, MQ)
            h = np.zeros((k + b, b))
            for _ in range(2):  # full reorthogonalisation, twice (Kahan: "twice is enough")
                c = _mdot(V, MV, M, W)
                W -= V @ c
                h += c
            Hn = np.zeros((k + b, k + b))
            Hn[:k, :k] = H
            Hn[:, k:] = h
            Hn[k:, :k] = h[:k].T
            Hn[k:, k:] = 0.5 * (h[k:] + h[k:].T)
            H, R = Hn, W
            E = np.zeros((b, k + b))
            E[:, k:] = np.eye(b)
            k += b
        largest = max(largest, k)
        # Rayleigh–Ritz on the active part: the L locked columns are converged Ritz vectors,
        # decoupled (their coupling is their residual, below tol) and left as they are
        L = locked
        theta, Y = np.linalg.eigh(H[L:, L:])
        theta, Y = theta[::-1], Y[:, ::-1]
        C = E[:, L:] @ Y  # the residual of active Ritz pair i is R C[:, i]
        G = R.T @ (M @ R)
        res = np.sqrt(np.maximum(np.einsum("ji,jk,ki->i", C, 0.5 * (G + G.T), C), 0.0))
        rel = res / np.maximum(np.abs(theta), np.finfo(float).tiny)
        conv = rel <= tol
        run = int(np.argmin(conv)) if not conv.all() else len(conv)  # leading converged Ritz pairs
        theta_all = np.r_[np.diag(H)[:L], theta]
        top = np.argsort(theta_all)[::-1]  # the wanted ones first
        conv_all = np.r_[np.ones(L, bool), conv]
        if theta_cut is None:
            want = nev
        else:  # every mode up to lam_max and the first past it (which proves the count complete)
            above = int((theta_all >= theta_cut).sum())
            want = min(above + 1, len(top))
            if above + b > nev:  # more modes below lam_max than guessed: grow the basis
                nev = min(above + b, n - 1)
                m = size(nev)
        if want <= len(top) and conv_all[top[:want]].all():
            break
        if restart == max_restarts:
            raise RuntimeError(f"block eigensolver: {L + run} of {nev} modes converged after {max_restarts} restarts")
        # thick restart: keep the wanted Ritz vectors and half of the rest of the basis; lock
        # the newly converged ones (deflation: no longer expanded, nor rotated)
        keep = min(k - L - b, max(nev + (m - nev) // 2 - L, run + 1))
        rows = max(1, (1 << 24) // max(k, 1))  # in place by row chunks: no n × keep temporary
        for i in range(0, n, rows):
            Vbuf[i:i + rows, L:L + keep] = Vbuf[i:i + rows, L:k] @ Y[:, :keep]
            if MVbuf is not None:
                MVbuf[i:i + rows, L:L + keep] = MVbuf[i:i + rows, L:k] @ Y[:, :keep]
        H = np.diag(np.r_[np.diag(H)[:L], theta[:keep]])
        E = np.zeros((b, L + keep))
        E[:, L + run:] = C[:, run:keep]
        locked = L + min(run, keep)
        lock_rel = np.r_[lock_rel, rel[:min(run, keep)]]
        k = L + keep
    # the wanted vectors in one n × want array (locked columns as they are, active ones rotated by
    # Y), then the basis freed: at 1M DOFs and 100 modes each n × 200 buffer is 1.6 GB
    # on an inexact operator the polish takes a buffer of the next Ritz vectors too (half as many
    # again): the operator's error mixes each wanted vector with its spectral neighbours, which a
    # Rayleigh–Ritz resolves only when they are in its basis (60 mm housing, 30 modes: 1.3e-9 after
    # three steps without, 2e-11 after one with)
    wp = want if exact else min(len(top), want + max(want // 2, b))
    sel = top[:wp]
    S = np.zeros((k, wp))
    lk = sel < L
    S[sel[lk], np.flatnonzero(lk)] = 1.0
    S[L:, ~lk] = Y[:, sel[~lk] - L]
    Phi = Vbuf[:, :k] @ S
    krylov = np.r_[lock_rel, rel][sel]
    del Vbuf, MVbuf, V, MV, Q, MQ, W, R
    norm_k = float(abs(K).sum(axis=0).max())
    norm_m = float(abs(M).sum(axis=0).max())
    cols = _chunks(want)
    polish = {}
    if not exact:  # the Ritz values of the inexact operator, then polished on (K, M)
        lam0 = sigma + 1.0 / theta_all[sel]  # sel is by θ descending: λ ascending
        lam, Phi, r, steps, change, origin = _polish(Phi, lam0, K, M, solve_block, sigma, calls, wanted=want)
        lam, r, krylov = lam[:want], r[:want], krylov[origin[:want]]
        Phi = np.ascontiguousarray(Phi[:, :want])
        polish = {"polish_steps": steps, "polish_change": change}
    else:
        # final Rayleigh–Ritz on K and M: M-orthonormal to round-off, λ the Rayleigh quotients; the
        # products by column chunks, the rotation in place by row chunks (no n × want temporaries)
        import scipy.linalg as la  # noqa: PLC0415

        Kp, Mp = np.empty((want, want)), np.empty((want, want))
        for c in cols:
            Kp[:, c] = Phi.T @ (K @ Phi[:, c])
            Mp[:, c] = Phi.T @ (M @ Phi[:, c])
        lam, Z = la.eigh(0.5 * (Kp + Kp.T), 0.5 * (Mp + Mp.T))
        rows = max(1, (1 << 24) // max(want, 1))  # 128 MB of rows at a time
        for i in range(0, n, rows):
            Phi[i:i + rows] = Phi[i:i + rows] @ Z
        krylov = krylov[np.argmax(np.abs(Z), axis=0)]
        r = np.concatenate([np.linalg.norm(K @ Phi[:, c] - (M @ Phi[:, c]) * lam[c], axis=0) for c in cols]) \
            if want else np.zeros(0)
    residuals = r / ((norm_k + np.abs(lam) * norm_m) * np.linalg.norm(Phi, axis=0))
    info = {"solve_calls": calls["calls"], "solve_columns": calls["columns"], "restarts": restart,
            "basis": largest, "block": b, "locked": locked,
            "solve_seconds": calls["seconds"], "seconds": time.perf_counter() - t_start, **polish}
    return BlockEigenResult(lam, Phi, residuals, krylov, info)
