"""Quadratic forms of many vectors, a block of columns at a time."""

from __future__ import annotations

import numpy as np

#: columns of φ taken at a time: the temporaries (A φ, |φ|) are n × COLUMN_BLOCK, not n × m
#: (0.8 GiB each for 100 modes of a 1M-DOF model)
COLUMN_BLOCK = 32


def quadratic_forms(A, phi: np.ndarray) -> np.ndarray:
    """diag(φᵀ A φ): each column's quadratic form [units of A × φ²].

    Parameters
    ----------
    A : sparse matrix or ndarray, shape (n, n)
    phi : ndarray, shape (n, m) or (n,)
    """
    phi = np.asarray(phi).reshape(A.shape[0], -1)
    out = np.empty(phi.shape[1])
    for s in range(0, phi.shape[1], COLUMN_BLOCK):
        P = phi[:, s:s + COLUMN_BLOCK]
        out[s:s + COLUMN_BLOCK] = np.einsum("im,im->m", P, A @ P)
    return out


#: nonzeros of a sparse A whose |A| is formed at a time by :func:`absolute_quadratic_forms`
SLAB_NNZ = 1 << 22


def absolute_quadratic_forms(A, phi: np.ndarray) -> np.ndarray:
    """diag(|φ|ᵀ |A| |φ|): the round-off scale of :func:`quadratic_forms` (entrywise absolute values).

    A sparse CSR A's |A| is formed a slab of rows (:data:`SLAB_NNZ` nonzeros) at a time, on
    views of A's own indices: the whole |A| was a copy of A (1 GB at 1M DOFs, held beside K
    and the factor), and each row of |A| |φ| is the same sum either way.
    """
    phi = np.asarray(phi).reshape(A.shape[0], -1)
    slabs = _abs_slabs(A)
    absA = abs(A) if slabs is None else None
    out = np.empty(phi.shape[1])
    for s in range(0, phi.shape[1], COLUMN_BLOCK):
        # C order: a sparse product ravels its dense operand, a copy of all of it for each slab otherwise
        # (a mode matrix φ[:, kept] is in Fortran order)
        a = np.abs(phi[:, s:s + COLUMN_BLOCK], order="C")
        if slabs is None:
            y = absA @ a
        else:
            y = np.empty(a.shape)
            for r0, r1, slab in slabs:
                y[r0:r1] = slab() @ a
        out[s:s + COLUMN_BLOCK] = np.einsum("im,im->m", a, y)
    return out


def _abs_slabs(A):
    """[(r0, r1, |A[r0:r1]|)] of a CSR matrix without duplicates, the slabs of about SLAB_NNZ
    nonzeros made on call; None for any other A (whose |A| is formed whole)."""
    if getattr(A, "format", None) != "csr" or not A.has_canonical_format:
        return None  # abs(A) sums duplicates first: |a + b|, not |a| + |b|
    import scipy.sparse as sp  # noqa: PLC0415

    cuts = np.searchsorted(A.indptr, np.arange(SLAB_NNZ, A.nnz, SLAB_NNZ))
    edges = np.unique(np.concatenate([[0], cuts, [A.shape[0]]]))

    def slab(r0, r1):
        p0, p1 = A.indptr[r0], A.indptr[r1]
        return sp.csr_matrix((np.abs(A.data[p0:p1]), A.indices[p0:p1], A.indptr[r0:r1 + 1] - p0),
                             shape=(r1 - r0, A.shape[1]))

    return [(int(a), int(b), lambda a=int(a), b=int(b): slab(a, b)) for a, b in zip(edges[:-1], edges[1:])]
