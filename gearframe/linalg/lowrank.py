"""Wide multipoint constraints (averaging, RBE3-like couplings) kept out of the factor (docs/theory.md §7).

A reference node whose six DOFs are the weighted average u_r = G u of many bore DOFs
is eliminated exactly by the constraint transformation T, so the bearing's spring between
the shaft node and u_r puts Gᵀ k G into K: a dense block over every DOF of the bore (a
clique), which nested dissection cannot cut and which fills the factor. With T_o = T without
the wide constraints' rows, K = K0 + U C Uᵀ where K0 = T_oᵀ K_full T_o (the housing with its
bores unloaded and each shaft held by its bearings' shaft side, as sparse as the housing)
and

    U = [Gᵀ, Y],  Y = T_oᵀ K_full[:, D],  C = [[K_DD, I], [I, 0]]

(D: the reference nodes' DOFs; r ≤ 12 per coupling). :class:`WideSplit` keeps what gives
both for K and M (the rows D of the full matrices, and K0 on the few DOFs where it differs
from K); :func:`factorise_shifted` factorises A0 = K0 − σM and solves A = K − σM exactly by
Woodbury:

    A⁻¹b = A0⁻¹b − Z (Λ⁻¹ + WᵀZ)⁻¹ Wᵀ A0⁻¹b,   Z = A0⁻¹W,

with U C Uᵀ = W Λ Wᵀ (W orthonormal, from a QR of U and the eigenvalues of the small
R C Rᵀ; C is indefinite, so no Cholesky of it). A0 keeps the shafts on their bearings'
shaft-side stiffness: it is as well conditioned as A, and the correction loses no digits
(a split that moved the whole bearing out of A0, r = 6, would leave the shafts floating on
−σM alone, and the correction would have to cancel parts of A0⁻¹b about k/(|σ| m) larger
than the solution: an estimate of 1e7 here, k = 1e9 N/m, |σ| m ≈ 40 s⁻² × 6 kg).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .base import Factor, factorise

if TYPE_CHECKING:  # pragma: no cover
    import scipy.sparse as sp

    from ..registry import Registry

#: a constraint whose dependent DOFs each combine at least this many independent ones is split off
#: (an averaging coupling over a bore: 3 × its node count; a rigid one: 6 per dependent DOF)
WIDE_MIN = 24
#: the split from this many DOFs. Each solve adds a gemm over Z = A0⁻¹W (n × r, r = 10 to 12 per
#: coupling), about r·n/(2 nnz(L)) of the factor's solve; the bores' blocks cost about 10 % of
#: nnz(L) and 15 % of the factor's flops at 151k and 277k DOFs (benchmarks/lowrank_coupling_277k.json). On the
#: 60 mm housing (22k DOF) a 16-mode ARPACK solve took 1.29 CPU s with the split against 1.00 s
#: without: below this a modal solve takes seconds either way (as BLOCK_MIN_DOFS in solvers/modal.py)
SPLIT_MIN_DOFS = 50_000
#: eigenvalues of U C Uᵀ below this share of the largest are dropped (rounding of the QR)
RANK_TOL = 1e-13


@dataclass
class WideSplit:
    """K = K0 + U_K C_K U_Kᵀ and M = M0 + U_M C_M U_Mᵀ for the wide constraints (module docstring).

    Attributes
    ----------
    n : int
        Order of K and M.
    block : ndarray of int (b,)
        Sorted model DOFs where K0, M0 differ from K, M (the bores' DOFs and the shaft nodes'):
        K − K0 is zero outside block × block.
    K0_block, M0_block : scipy.sparse.csr_matrix (b, b)
        K0 and M0 on block × block [N/m …; kg …].
    G : scipy.sparse.csr_matrix (d, n)
        The wide constraints' rows of T: u_D = G x.
    YK, YM : scipy.sparse.csr_matrix (n, d)
        T_oᵀ K_full[:, D] and T_oᵀ M_full[:, D].
    KDD, MDD : ndarray (d, d)
        K_full and M_full on the dependent DOFs D.
    """

    n: int
    block: np.ndarray
    K0_block: Any
    M0_block: Any
    G: Any
    YK: Any
    YM: Any
    KDD: np.ndarray
    MDD: np.ndarray
    #: :meth:`fingerprint` of the K and M it was made for (set by the assembly)
    checksum: str | None = None

    def fingerprint(self, K, M) -> str:
        """A digest of the rows ``block`` of K and M (where K0 differs from K): a K changed there since
        (``gears.deflection`` adds a mesh's change in place) no longer matches and is factorised whole."""
        import hashlib  # noqa: PLC0415

        h = hashlib.blake2b(digest_size=16)
        for A in (K, M):
            rows = A[self.block].tocsr()
            rows.sum_duplicates()
            h.update(np.asarray(A.shape, np.int64).tobytes())
            for arr in (rows.indptr, rows.indices, rows.data):
                h.update(np.ascontiguousarray(arr).tobytes())
        return h.hexdigest()

    @property
    def rank(self) -> int:
        """Columns of U: 2 d (12 per coupling) before the rank-revealing step."""
        return 2 * self.G.shape[0]

    def correction(self, sigma: float) -> tuple[np.ndarray, np.ndarray]:
        """(W_block (b, r), λ (r,)) with A − A0 = W Λ Wᵀ for A = K − σM, W zero outside ``block``.

        W's rows on ``block`` are orthonormal columns; eigenvalues below :data:`RANK_TOL` of the
        largest are dropped (zero bearing stiffnesses give zero columns of U).
        """
        d = self.G.shape[0]
        Y = (self.YK - sigma * self.YM)[self.block].toarray()
        Gt = self.G[:, self.block].T.toarray()
        Ub = np.hstack([Gt, Y])  # U on the block's rows
        C = np.zeros((2 * d, 2 * d))
        C[:d, :d] = self.KDD - sigma * self.MDD
        C[:d, d:] = C[d:, :d] = np.eye(d)
        Q, R = np.linalg.qr(Ub)
        S = R @ C @ R.T
        lam, V = np.linalg.eigh(0.5 * (S + S.T))
        keep = np.abs(lam) > RANK_TOL * np.abs(lam).max() if lam.size else np.zeros(0, bool)
        return Q @ V[:, keep], lam[keep]

    def shifted_block(self, sigma: float):
        """A0 = K0 − σM0 on block × block (csr (b, b))."""
        return (self.K0_block - sigma * self.M0_block).tocsr()

    def nbytes(self) -> int:
        """Memory held [bytes]."""
        mats = (self.K0_block, self.M0_block, self.G, self.YK, self.YM)
        return int(self.block.nbytes + self.KDD.nbytes + self.MDD.nbytes
                   + sum(m.data.nbytes + m.indices.nbytes + m.indptr.nbytes for m in mats))


class WideSplitBuilder:
    """The :class:`WideSplit` of K = TᵀK_full T, M = TᵀM_full T, one full matrix at a time.

    The assembly hands each full matrix to :meth:`add` (K, then M) before it drops it, so that
    no two are held at once; :attr:`split` is the result (None without a wide constraint row).

    Parameters
    ----------
    T : scipy.sparse.csr_matrix (n_codes, n)
        The constraint transformation (x_full = T x).
    dependent : ndarray of int
        Node-DOF codes of the wide constraints' dependent DOFs (rows of T).
    coupled : ndarray of int
        Node-DOF codes of every element that has a DOF in ``dependent`` (a superset of where
        K_full and M_full couple to them): their DOFs and the bores' make the block.
    """

    def __init__(self, T, dependent: np.ndarray, coupled: np.ndarray):
        import scipy.sparse as sp  # noqa: PLC0415

        self.D = np.unique(np.asarray(dependent, np.int64))
        ncode, self.n = T.shape
        self.G = T[self.D].tocsr()
        self.active = self.D.size > 0 and self.G.nnz > 0
        mask = np.ones(ncode)
        mask[self.D] = 0.0
        self.To = (sp.diags(mask) @ T).tocsr()  # T without the wide rows
        self.To.eliminate_zeros()
        near = self.To[np.setdiff1d(np.asarray(coupled, np.int64), self.D)].indices
        self.block = np.union1d(np.unique(self.G.indices), near)
        ToB = self.To.tocsc()[:, self.block].tocsr()
        self.codes = np.unique(ToB.nonzero()[0])  # the node-DOF codes the block's DOFs move
        self.ToB = ToB[self.codes]
        self.parts = []

    def add(self, A_full) -> None:
        """Take one full matrix (csr (n_codes, n_codes), symmetric): its rows D, T_oᵀA[:, D] and
        T_oᵀ A T_o on the block."""
        if not self.active:
            return
        rows = A_full[self.D].tocsr()  # A_full[D, :] (symmetric: the columns D too)
        Y = (self.To.T @ rows.T).tocsr()
        Y.eliminate_zeros()
        sub = A_full[self.codes][:, self.codes]  # the few rows and columns the block needs, not all of A_full
        block0 = (self.ToB.T @ (sub @ self.ToB)).tocsr()
        self.parts.append((block0, Y, rows[:, self.D].toarray()))

    @property
    def split(self) -> WideSplit | None:
        if not self.active or len(self.parts) != 2:
            return None
        (K0B, YK, KDD), (M0B, YM, MDD) = self.parts
        return WideSplit(self.n, self.block, K0B, M0B, self.G, YK, YM, KDD, MDD)


def _replace_block(A, block: np.ndarray, B0) -> "sp.csr_matrix":
    """A (csr, owned: changed in place) with its block × block entries replaced by B0's."""
    import scipy.sparse as sp  # noqa: PLC0415

    n = A.shape[0]
    A.sum_duplicates()  # canonical: sorted indices, no duplicates
    where = np.full(n, -1, np.int64)
    where[block] = np.arange(block.size)
    starts, ends = A.indptr[block], A.indptr[block + 1]
    counts = ends - starts
    pos = np.repeat(starts - np.cumsum(counts) + counts, counts) + np.arange(int(counts.sum()))
    rows = np.repeat(np.arange(block.size), counts)
    cols = where[A.indices[pos]]
    inb = cols >= 0
    pos, key = pos[inb], rows[inb] * block.size + cols[inb]  # A's block entries, by (row, col) in the block
    A.data[pos] = 0.0
    B0 = B0.tocoo()
    bkey = B0.row.astype(np.int64) * block.size + B0.col
    order = np.argsort(key)
    at = np.searchsorted(key, bkey, sorter=order)
    at = np.minimum(at, max(key.size - 1, 0))
    found = key.size > 0 and bool(np.all(key[order[at]] == bkey)) if bkey.size else True
    if found:
        A.data[pos[order[at]]] = B0.data  # B0's pattern lies in A's (K ⊇ K0): in place
        A.eliminate_zeros()
        return A
    A.eliminate_zeros()  # an entry of K0 that K lost to an exact cancellation: add it
    full = sp.csr_matrix((B0.data, (block[B0.row], block[B0.col])), shape=A.shape)
    return (A + full).tocsr()


def woodbury(factor0: Factor, W: np.ndarray, lam: np.ndarray, block: np.ndarray) -> Factor:
    """The Factor of A = A0 + W Λ Wᵀ from ``factor0`` of A0 (W (b, r): rows ``block`` of an n × r matrix).

    One block solve Z = A0⁻¹W (r columns) here; then every solve of a block B (n, k) costs one of
    A0's, Wᵀ on b rows, an r × r solve and Z times (r, k). ``stats`` of ``factor0`` carry over, with
    ``lowrank_rank``, ``lowrank_setup_cpu_seconds`` and ``lowrank_bytes`` (Z) added.
    """
    import time  # noqa: PLC0415

    import scipy.linalg as la  # noqa: PLC0415

    n = factor0.n
    clock = time.process_time()
    r = W.shape[1]
    Wn = np.zeros((n, r))
    Wn[block] = W
    Z = factor0.solve(Wn) if r else np.zeros((n, 0))
    del Wn
    H = np.diag(1.0 / lam) + W.T @ Z[block]  # capacitance Λ⁻¹ + WᵀA0⁻¹W (r × r, symmetric, indefinite)
    # P = H⁻¹Wᵀ (r × b) once, by an LU of H: a solve then adds Z (P y_block), one gemm over Z (n × r),
    # which costs about r·n/(2 nnz(L)) of the factor's own solve (5 % at 277k DOF)
    P = la.lu_solve(la.lu_factor(0.5 * (H + H.T)), W.T) if r else np.zeros((0, block.size))
    Z = np.ascontiguousarray(Z)

    def corrected(solve0):
        def solve(b):
            y = solve0(b)
            if r:
                y = y if y.flags.writeable else y.copy()
                y -= Z @ (P @ y[block])
            return y
        return solve

    # a single-precision factor0: its refined solve corrected is exact for A, its raw one (Z from
    # the refined) is as inexact for A as factor0's for A0
    inexact = corrected(factor0.inexact) if getattr(factor0, "inexact", None) is not None else None
    out = Factor(corrected(factor0.solve), factor0.name, n, block=True, release=factor0.release, keep=(factor0, Z),
                 precision=getattr(factor0, "precision", "double"), inexact=inexact)
    stats = getattr(factor0, "stats", None)
    stats = stats if isinstance(stats, dict) else {}  # the back-end's own dict: its counters go on counting
    stats.update(lowrank_rank=int(r), lowrank_setup_cpu_seconds=time.process_time() - clock,
                 lowrank_bytes=int(Z.nbytes))
    out.stats = stats
    return out


def factorise_shifted(K, M, sigma: float, split: WideSplit | None = None, method: str | None = None,
                      registry: "Registry | None" = None, factorise=factorise, precision: str = "double") -> Factor:
    """A :class:`Factor` of K − σM; with a ``split``, by a factor of A0 = K0 − σM and Woodbury.

    Parameters
    ----------
    K, M : scipy.sparse matrix (n, n)
        Stiffness [N/m …] and mass [kg …]; K − σM symmetric positive definite.
    sigma : float
        The shift [rad²/s²].
    split : WideSplit, optional
        ``model.K_lowrank``: the wide constraints' part of K and M (None, or one made for another K
        or M, :meth:`WideSplit.fingerprint`: K − σM as it is).
    method, registry, precision
        As for :func:`gearframe.linalg.factorise` (A0's factor in that precision).
    factorise : callable, optional
        ``factorise(A, method, registry=registry)`` → Factor (default :func:`gearframe.linalg.factorise`;
        the modal solver passes its module's name for it, which tests and callers may replace).

    Returns
    -------
    Factor
        Solves with K − σM (blocks too); its ``stats`` are the back-end's for A0.
    """
    A = K - sigma * M
    if split is None or split.n != K.shape[0] or split.fingerprint(K, M) != split.checksum:
        return factorise(A, method, registry=registry, precision=precision)  # no split, or one of another K
    A = _replace_block(A.tocsr(), split.block, split.shifted_block(sigma))
    W, lam = split.correction(sigma)
    factor0 = factorise(A, method, registry=registry, precision=precision)
    del A
    return woodbury(factor0, W, lam, split.block)
