"""Sparse assembly of batched element matrices as 3 × 3 blocks (used by gearframe.assembly)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - scipy.sparse is imported where used (start-up time)
    import scipy.sparse as sp


def triplet_blocks(dofs: np.ndarray) -> np.ndarray | None:
    """Triplet index (code // 3) of each 3-DOF group of ``dofs`` (n_el, nd), or None.

    A batch qualifies when its DOFs come in aligned triplets ``3t, 3t+1, 3t+2`` (solid nodes'
    translations; shell and beam nodes' translations and rotations), so that it can be summed
    as 3 × 3 blocks: nine times fewer index pairs to sort than entry by entry.
    """
    n_el, nd = dofs.shape
    if nd % 3:
        return None
    d = dofs.reshape(n_el, nd // 3, 3)
    first = d[..., 0]
    if not (np.all(first % 3 == 0) and np.all(d[..., 1] == first + 1) and np.all(d[..., 2] == first + 2)):
        return None
    return first // 3


class BlockPattern:
    """The 3 × 3 block pattern of batches given on DOF triplets, and its sums as CSR matrices.

    One ``np.unique`` over the element block pairs serves every matrix kind (stiffness, mass).
    :meth:`sum` writes each block entry's sum straight to its place in the CSR arrays (row
    3·br + a holds, for each block of block row br in column order, its entries (a, 0..2)):
    the BSR matrix turned into CSR before was a second copy of the sum (0.8 GB for the
    stiffness of a 970k-DOF housing). The sums are those of the BSR path bit for bit.

    Parameters
    ----------
    triplets : list of (n_el, m) int arrays
        Triplet index (global DOF // 3) of each element's 3-DOF groups (:func:`triplet_blocks`).
    n : int
        Size of the global matrices (a multiple of 3).
    """

    def __init__(self, triplets: list[np.ndarray], n: int):
        nt = n // 3
        keys = []
        for t in triplets:
            t = t.astype(np.int64, copy=False)
            keys.append((t[:, :, None] * nt + t[:, None, :]).ravel())
        self.bounds = np.cumsum([0] + [k.size for k in keys])
        uniq, self.inv = np.unique(np.concatenate(keys), return_inverse=True)
        del keys
        brow, bcol = np.divmod(uniq, nt)
        del uniq
        self.n, self.nb = n, len(brow)
        ib = np.zeros(nt + 1, np.int64)
        np.cumsum(np.bincount(brow, minlength=nt), out=ib[1:])
        cnt = np.diff(ib)
        # CSR position of entry (0, 0) of each block and the stride 3·(blocks in its block row) between its rows
        self.cnt3 = 3 * cnt[brow]
        self.pos0 = 9 * ib[brow] + 3 * (np.arange(self.nb) - ib[brow])
        self.itype = np.int32 if n < 2**31 else np.int64
        self.bcol3 = (3 * bcol).astype(self.itype)
        self.indptr = np.empty(n + 1, self.itype if 9 * self.nb < 2**31 else np.int64)
        for a in range(3):
            self.indptr[a:n:3] = 9 * ib[:-1] + 3 * a * cnt
        self.indptr[n] = 9 * self.nb

    def sum(self, mats: list[np.ndarray | None]) -> sp.csr_matrix:
        """Sum of one kind of matrix of every batch (``mats[c]``: (n_el, 3m, 3m) or None), duplicates summed.

        For each block entry the batches' terms are summed in order per batch and the batch
        sums added in batch order (``np.bincount``), as the BSR path did.
        """
        import scipy.sparse as sp  # noqa: PLC0415

        data = np.zeros(9 * self.nb)
        indices = np.empty(9 * self.nb, self.itype)
        for a in range(3):
            for b in range(3):
                indices[self.pos0 + a * self.cnt3 + b] = self.bcol3 + b
        for c, mat in enumerate(mats):
            if mat is None:
                continue
            n_el, nd, _ = mat.shape
            m = nd // 3
            m5 = mat.reshape(n_el, m, 3, m, 3)
            slot = self.inv[self.bounds[c]:self.bounds[c + 1]]
            if slot.size < self.nb // 4:  # a small batch (a shaft's): its own blocks only, not the whole pattern
                blocks, slot = np.unique(slot, return_inverse=True)
                pos0, cnt3 = self.pos0[blocks], self.cnt3[blocks]
            else:
                pos0, cnt3 = self.pos0, self.cnt3
            # an overflowing sum becomes inf here and is refused, with its cause, by the finiteness check
            with np.errstate(over="ignore", invalid="ignore"):
                for a in range(3):
                    for b in range(3):
                        # the batch's sum of each block entry (in element order, as np.bincount adds), added to
                        # the sums so far; one (a, b)'s entries are at distinct places: a gather, add and scatter
                        data[pos0 + a * cnt3 + b] += np.bincount(slot, weights=m5[:, :, a, :, b].ravel(),
                                                                 minlength=len(pos0))
        return sp.csr_matrix((data, indices, self.indptr), shape=(self.n, self.n))


def assemble_blocks(triplets: list[np.ndarray], batches: list[list[np.ndarray | None]], n: int) -> list[sp.csr_matrix]:
    """Sum batches of element matrices given on DOF triplets, as 3 × 3 blocks sharing one pattern.

    Parameters
    ----------
    triplets : list of (n_el, m) int arrays
        Triplet index (global DOF // 3) of each element's 3-DOF groups (:func:`triplet_blocks`).
    batches : list of lists
        ``batches[k][c]`` is matrix kind k (e.g. stiffness, mass) of contribution c: (n_el, 3m, 3m) or None.
    n : int
        Size of the global matrices (a multiple of 3).

    Returns
    -------
    list of scipy.sparse.csr_matrix, one per kind, duplicates summed (:class:`BlockPattern`).
    """
    pattern = BlockPattern(triplets, n)
    return [pattern.sum(mats) for mats in batches]
