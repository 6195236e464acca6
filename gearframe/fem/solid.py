"""Isoparametric solid elements (bearing housings), vectorised over elements.

docs/theory.md §7. Isotropic linear elasticity, 3 DOF per node (ux, uy, uz) in global axes,
node-major DOF order ``[u0x, u0y, u0z, u1x, ...]`` (DOF = 3·node + component). Nodes follow
meshio's (VTK's) ordering.

Formulations
------------
``hexahedron`` (8 nodes)
    Trilinear displacement enriched with the nine incompatible (bubble) modes of Wilson et
    al. (1973), ``α (1 − ξ²), β (1 − η²), γ (1 − ζ²)`` per displacement component, with
    Taylor's correction (Taylor, Beresford & Wilson 1976, *IJNME* 10, 1211–1219): the
    gradients of the bubbles use the Jacobian at the element centre, ``∇P = (det J₀ / det J)
    J₀⁻¹ ∂P/∂ξ``, so that ``∫ ∇P dV = 0`` and the element passes the patch test on any
    distorted mesh. The bubbles are condensed statically per element (batched 9 × 9
    solves). 2 × 2 × 2 Gauss. This is the "QM6"/"incompatible modes" brick of SAP/ADINA/
    FEAP (C3D8I in Abaqus), free of shear locking in bending; Wilson, "Three-Dimensional
    Static and Dynamic Analysis of Structures", ch. 10; Bathe, *FE Procedures* (1996) §4.4.
    Mass: consistent (trilinear shape functions, 3 × 3 × 3 Gauss).
``hexahedron20``
    20-node serendipity brick (Zienkiewicz & Taylor, *The FEM* vol. 1, §8.7), full 3 × 3 × 3
    Gauss for stiffness and mass.
``tetra`` (4 nodes)
    Linear, constant-strain tetrahedron; exact consistent mass ``ρV/20 (1 + δᵢⱼ)``.
``tetra10``
    Quadratic tetrahedron; stiffness with the degree-2 (4-point) rule, exact for straight
    edges; mass with the degree-4 (11-point Keast) rule, exact for straight edges.

Lumped mass (``lumped=True``): row sums for the linear elements (``hexahedron``, ``tetra``),
HRZ diagonal scaling (Hinton, Rock & Zienkiewicz 1976, *Earthq. Eng. Struct. Dyn.* 4, 245–249)
for the quadratic ones, whose row sums would be negative at the corners. Both keep the
element's total mass ρV.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .lumping import hrz
from .quadrature import gauss_cube, tetra_rule

__all__ = [
    "HEX20_EDGES",
    "KINDS",
    "NODES",
    "TET10_EDGES",
    "element_volume",
    "reference_nodes",
    "shape_functions",
    "solid_matrices",
]

#: meshio cell type → number of nodes
NODES = {"hexahedron": 8, "hexahedron20": 20, "tetra": 4, "tetra10": 10}
KINDS = tuple(NODES)

_HEX8_REF = np.array(
    [[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1], [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]], float
)
#: VTK edge order of the quadratic hexahedron's mid-edge nodes 8…19
HEX20_EDGES = ((0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7))
_HEX20_REF = np.vstack([_HEX8_REF, [(_HEX8_REF[a] + _HEX8_REF[b]) / 2 for a, b in HEX20_EDGES]])
_TET4_REF = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
#: VTK edge order of the quadratic tetrahedron's mid-edge nodes 4…9
TET10_EDGES = ((0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3))
_TET10_REF = np.vstack([_TET4_REF, [(_TET4_REF[a] + _TET4_REF[b]) / 2 for a, b in TET10_EDGES]])

# elements per internal batch: bounds the temporaries, keeps the work vectorised
_CHUNK = 1024


def reference_nodes(kind: str) -> np.ndarray:
    """Node coordinates (n_nodes, 3) of the reference element in VTK order.

    Hexahedra live on [−1, 1]³; tetrahedra on the unit tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1).
    """
    _check_kind(kind)
    return {"hexahedron": _HEX8_REF, "hexahedron20": _HEX20_REF, "tetra": _TET4_REF, "tetra10": _TET10_REF}[
        kind
    ].copy()


def shape_functions(kind: str, xi: np.ndarray):
    """Shape functions and their reference derivatives at reference points.

    Parameters
    ----------
    kind : str
        ``'hexahedron'``, ``'hexahedron20'``, ``'tetra'`` or ``'tetra10'``.
    xi : (n_pts, 3) array_like
        Reference coordinates (ξ, η, ζ) [-].

    Returns
    -------
    N : (n_pts, n_nodes) ndarray
        Shape function values [-], VTK node order.
    dN : (n_pts, n_nodes, 3) ndarray
        ∂Nᵢ/∂ξ_a [-].
    """
    _check_kind(kind)
    xi = np.atleast_2d(np.asarray(xi, float))
    if kind == "hexahedron":
        return _hex8_shape(xi)
    if kind == "hexahedron20":
        return _hex20_shape(xi)
    L, dL = _barycentric(xi)
    if kind == "tetra":
        return L, np.broadcast_to(dL, (len(xi), 4, 3)).copy()
    # tetra10: corners L(2L − 1), edges 4 La Lb
    n_pts = len(xi)
    N = np.empty((n_pts, 10))
    dN = np.empty((n_pts, 10, 3))
    N[:, :4] = L * (2 * L - 1)
    dN[:, :4] = (4 * L - 1)[:, :, None] * dL[None]
    for k, (a, b) in enumerate(TET10_EDGES):
        N[:, 4 + k] = 4 * L[:, a] * L[:, b]
        dN[:, 4 + k] = 4 * (L[:, a, None] * dL[b] + L[:, b, None] * dL[a])
    return N, dN


def _barycentric(xi):
    L = np.column_stack([1 - xi.sum(axis=1), xi])
    dL = np.array([[-1.0, -1.0, -1.0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    return L, dL


def _hex8_shape(xi):
    f = 1 + xi[:, None, :] * _HEX8_REF[None]  # (n_pts, 8, 3): 1 + ξ ξᵢ per axis
    N = f.prod(axis=2) / 8
    dN = np.empty(f.shape)
    dN[..., 0] = _HEX8_REF[:, 0] * f[..., 1] * f[..., 2] / 8
    dN[..., 1] = _HEX8_REF[:, 1] * f[..., 0] * f[..., 2] / 8
    dN[..., 2] = _HEX8_REF[:, 2] * f[..., 0] * f[..., 1] / 8
    return N, dN


def _hex20_shape(xi):
    n_pts = len(xi)
    N = np.empty((n_pts, 20))
    dN = np.empty((n_pts, 20, 3))
    # corners: (1/8) Π(1 + ξ ξᵢ) (ξ ξᵢ + η ηᵢ + ζ ζᵢ − 2)
    c = _HEX20_REF[:8]
    f = 1 + xi[:, None, :] * c[None]
    s = (xi[:, None, :] * c[None]).sum(axis=2) - 2
    N[:, :8] = f.prod(axis=2) * s / 8
    for a in range(3):
        others = f[..., [b for b in range(3) if b != a]].prod(axis=2)
        dN[:, :8, a] = c[:, a] * others * (s + f[..., a]) / 8
    # mid-edge nodes: (1/4) Π over axes of (1 − ξ²) where ξᵢ = 0, (1 + ξ ξᵢ) otherwise
    m = _HEX20_REF[8:]
    zero = m == 0
    g = np.where(zero[None], 1 - xi[:, None, :] ** 2, 1 + xi[:, None, :] * m[None])
    dg = np.where(zero[None], -2 * xi[:, None, :], np.broadcast_to(m[None], g.shape))
    N[:, 8:] = g.prod(axis=2) / 4
    for a in range(3):
        others = g[..., [b for b in range(3) if b != a]].prod(axis=2)
        dN[:, 8:, a] = dg[..., a] * others / 4
    return N, dN


def _check_kind(kind):
    if kind not in NODES:
        raise ValueError(f"unknown solid element kind {kind!r}; expected one of {', '.join(KINDS)}")


def _rules(kind):
    """(stiffness points, weights), (mass points, weights)."""
    if kind == "hexahedron":
        return gauss_cube(2), gauss_cube(3)
    if kind == "hexahedron20":
        return gauss_cube(3), gauss_cube(3)
    if kind == "tetra":
        return tetra_rule(1), tetra_rule(1)
    return tetra_rule(2), tetra_rule(4)


def _jacobian(dN, xyz):
    """J[e, g, a, b] = ∂x_b/∂ξ_a at the points of dN (g, n, 3), and det J (e, g)."""
    J = np.matmul(dN.transpose(0, 2, 1)[None], xyz[:, None])
    return J, _det3(J)


def _det3(J):
    return (
        J[..., 0, 0] * (J[..., 1, 1] * J[..., 2, 2] - J[..., 1, 2] * J[..., 2, 1])
        - J[..., 0, 1] * (J[..., 1, 0] * J[..., 2, 2] - J[..., 1, 2] * J[..., 2, 0])
        + J[..., 0, 2] * (J[..., 1, 0] * J[..., 2, 1] - J[..., 1, 1] * J[..., 2, 0])
    )


def _inv3(J, det):
    """Inverse of batched 3×3 matrices from their cofactors (much faster than LAPACK for 3×3)."""
    C = np.empty(J.shape)
    for r in range(3):
        r1, r2 = (r + 1) % 3, (r + 2) % 3
        for c in range(3):
            c1, c2 = (c + 1) % 3, (c + 2) % 3
            # inverse[c, r] = cofactor[r, c] / det
            C[..., c, r] = J[..., r1, c1] * J[..., r2, c2] - J[..., r1, c2] * J[..., r2, c1]
    return C / det[..., None, None]


def _gradients(Jinv, dN):
    """∂Nᵢ/∂x_b as (e, g, n, 3) from J⁻¹ (e, g, 3, 3) and reference derivatives dN (g, n, 3)."""
    return np.matmul(dN[None], Jinv.swapaxes(-1, -2))


def _check_det(det, offset, kind, where="a Gauss point", hint="check the node ordering (VTK/meshio) and the mesh"):
    bad = np.flatnonzero((det <= 0).any(axis=1))
    if bad.size:
        idx = ", ".join(str(int(i) + offset) for i in bad[:5]) + (" …" if bad.size > 5 else "")
        raise ValueError(
            f"{bad.size} {kind} element(s) inverted or degenerate (det J ≤ 0 at {where}): "
            f"element index {idx}; {hint}"
        )


@lru_cache(maxsize=None)
def _check_points(kind):
    """Reference derivatives (g, n, 3) at the nodes and the mass rule's points: where det J must
    stay positive besides the stiffness rule's points."""
    pts = np.vstack([reference_nodes(kind), _rules(kind)[1][0]])
    return shape_functions(kind, pts)[1]


def _check_nodes(xyz, offset, kind):
    """A mid-edge node past the quarter point of its edge folds the map near a corner while det J
    stays positive at the stiffness rule's points (a tet10 with node 4 at 0.8 of edge 0–1: det J
    −0.2 at corner 1, +0.46 at the Gauss points), so the element is accepted with a negative
    volume near that corner. det J at every node (Abaqus' and Ansys' element checks) and at the
    mass rule's points catches it; a linear tetrahedron's det J is constant."""
    if kind != "tetra":
        _check_det(_jacobian(_check_points(kind), xyz)[1], offset, kind, "a node or a mass-rule point",
                   "a mid-edge node lies past the quarter point of its edge or off the element; check the mesh")


def _geometric_stiffness(G, wdet):
    """S[e, (i,a), (j,b)] = Σ_g w det J ∂ₐNᵢ ∂_bNⱼ from gradients G (e, g, n, 3)."""
    n_el, n_gp, n, _ = G.shape
    Gf = G.reshape(n_el, n_gp, 3 * n)
    return np.matmul((Gf * wdet[:, :, None]).transpose(0, 2, 1), Gf)


def _isotropic(S, lam, mu):
    """K[ia, jb] = λ S[ia, jb] + μ S[ib, ja] + μ δ_ab Σ_c S[ic, jc] (isotropic elasticity)."""
    n_el, nd, _ = S.shape
    n = nd // 3
    S5 = S.reshape(n_el, n, 3, n, 3)
    mu3 = mu[:, None, None]
    trace = mu3 * (S5[:, :, 0, :, 0] + S5[:, :, 1, :, 1] + S5[:, :, 2, :, 2])
    K = S * lam[:, None, None]
    K5 = K.reshape(n_el, n, 3, n, 3)
    K5 += (S * mu3).reshape(n_el, n, 3, n, 3).transpose(0, 1, 4, 3, 2)
    for a in range(3):
        K5[:, :, a, :, a] += trace
    return K


def _stiffness(kind, xyz, lam, mu, offset=0, incompatible=True, taylor=True, check=True):
    """Stiffness (e, 3n, 3n) [N/m] from Lamé constants λ, μ [Pa].

    ``incompatible`` / ``taylor`` (hexahedron only) switch off the incompatible modes or Taylor's
    correction; they exist for the tests that show why both are there.
    """
    (p, w), _ = _rules(kind)
    N, dN = shape_functions(kind, p)
    J, det = _jacobian(dN, xyz)
    if check:
        _check_det(det, offset, kind)
        _check_nodes(xyz, offset, kind)
    G = _gradients(_inv3(J, det), dN)
    wdet = w[None, :] * det
    if not (kind == "hexahedron" and incompatible):
        return _isotropic(_geometric_stiffness(G, wdet), lam, mu)
    # Incompatible modes P_k = 1 − ξ_k², ∂P_k/∂ξ_a = −2 ξ_k δ_ka; Taylor: J₀ and det J₀ / det J.
    dP = np.zeros((len(p), 3, 3))
    dP[:, [0, 1, 2], [0, 1, 2]] = -2 * p
    if taylor:
        _, dN0 = shape_functions(kind, np.zeros((1, 3)))
        J0, det0 = _jacobian(dN0, xyz)
        Gi = _gradients(_inv3(J0, det0), dP) * (det0 / det)[:, :, None, None]
    else:
        Gi = _gradients(_inv3(J, det), dP)
    Kf = _isotropic(_geometric_stiffness(np.concatenate([G, Gi], axis=2), wdet), lam, mu)
    Kcc, Kci, Kii = Kf[:, :24, :24], Kf[:, :24, 24:], Kf[:, 24:, 24:]
    K = Kcc - Kci @ np.linalg.solve(Kii, Kci.transpose(0, 2, 1))
    return 0.5 * (K + K.transpose(0, 2, 1))  # symmetric to round-off


def _mass(kind, xyz, rho, lumped):
    """Mass (e, 3n, 3n) [kg]: the scalar n × n mass ∫ ρ Nᵢ Nⱼ dV on each displacement component."""
    _, (p, w) = _rules(kind)
    n_el, n, _ = xyz.shape
    if kind == "tetra":  # exact: ρV/20 (1 + δᵢⱼ)
        V = element_volume(xyz, kind)
        m = (rho * V / 20)[:, None, None] * (np.ones((4, 4)) + np.eye(4))
    else:
        N, dN = shape_functions(kind, p)
        _, det = _jacobian(dN, xyz)
        wdet = rho[:, None] * w[None, :] * det
        m = np.matmul(wdet[:, None, :] * N.T[None], N)  # Σ_g ρ w det J Nᵢ Nⱼ
    if lumped and kind in ("hexahedron", "tetra"):  # row sums: positive for linear shape functions
        d = m.sum(axis=2)
        m = np.zeros_like(m)
        m[:, np.arange(n), np.arange(n)] = d
    elif lumped:
        m = hrz(m, 1)
    M = np.zeros((n_el, n, 3, n, 3))
    for a in range(3):
        M[:, :, a, :, a] = m
    return M.reshape(n_el, 3 * n, 3 * n)


def element_volume(xyz, kind) -> np.ndarray:
    """Element volumes [m³], (n_el,), from the element's geometry map (Gauss, exact for straight edges)."""
    _check_kind(kind)
    xyz = np.asarray(xyz, float)
    if kind == "tetra":
        a, b, c = (xyz[:, k] - xyz[:, 0] for k in (1, 2, 3))
        return np.einsum("ei,ei->e", np.cross(a, b), c) / 6
    p, w = gauss_cube(3) if kind.startswith("hex") else tetra_rule(4)
    _, dN = shape_functions(kind, p)
    _, det = _jacobian(dN, xyz)
    return det @ w


def solid_matrices(xyz, E, nu, rho, kind, lumped=False, only=None, check=True):
    """Stiffness and mass matrices of a batch of solid elements.

    Parameters
    ----------
    xyz : (n_el, n_nodes, 3) array_like
        Node coordinates [m], meshio/VTK node order: ``hexahedron`` 8 corners (0–3 one face,
        counter-clockwise seen from 4–7, then 4–7); ``hexahedron20`` the 8 corners, then the
        12 mid-edge nodes on edges (0,1) (1,2) (2,3) (3,0) (4,5) (5,6) (6,7) (7,4) (0,4) (1,5)
        (2,6) (3,7); ``tetra`` 4 corners with (p1 − p0) × (p2 − p0) · (p3 − p0) > 0;
        ``tetra10`` the 4 corners, then edges (0,1) (1,2) (0,2) (0,3) (1,3) (2,3).
    E : float or (n_el,) array_like
        Young's modulus [Pa].
    nu : float or (n_el,) array_like
        Poisson's ratio [-], in (−1, 0.5).
    rho : float or (n_el,) array_like
        Density [kg/m³].
    kind : {'hexahedron', 'hexahedron20', 'tetra', 'tetra10'}
        meshio cell type.
    lumped : bool, optional
        Diagonal mass: row sums (linear elements) or HRZ scaling (quadratic); default consistent.
    only : {'stiffness', 'mass'}, optional
        Compute that matrix alone and return None for the other (a casing's element matrices
        recomputed for its strain energies need no mass). Each element's matrices are the
        same, bit for bit, whatever the batch it is computed in.
    check : bool, optional
        Refuse inverted or degenerate elements (det J at the Gauss points, the nodes and the
        mass rule's points); False only for elements already checked (matrices computed again),
        where the node checks cost more than the stiffness.

    Returns
    -------
    K : (n_el, 3 n_nodes, 3 n_nodes) ndarray
        Stiffness [N/m], symmetric positive semi-definite with six rigid-body zero modes.
    M : (n_el, 3 n_nodes, 3 n_nodes) ndarray
        Mass [kg], symmetric positive definite; ``1ₓᵀ M 1ₓ = ρ V``.

    DOFs are node-major ``(u0x, u0y, u0z, u1x, …)`` in global axes. Elements are processed in
    vectorised batches of about a thousand (bounded temporaries); the hexahedron's incompatible
    modes are condensed per element, so K is 24 × 24 with no internal DOFs left.

    Raises
    ------
    ValueError
        Unknown ``kind``, wrong array shapes, non-physical material, or an inverted or degenerate
        element (the message names the element indices).
    """
    _check_kind(kind)
    xyz = np.asarray(xyz, float)
    n_nodes = NODES[kind]
    if xyz.ndim != 3 or xyz.shape[1:] != (n_nodes, 3):
        raise ValueError(f"{kind} coordinates must have shape (n_el, {n_nodes}, 3), got {xyz.shape}")
    n_el = len(xyz)
    try:
        E, nu, rho = (np.broadcast_to(np.asarray(v, float), (n_el,)) for v in (E, nu, rho))
    except ValueError:
        raise ValueError(f"E, nu and rho must be scalars or arrays of length n_el = {n_el}") from None
    if not (np.all(E > 0) and np.all(rho > 0) and np.all((nu > -1) & (nu < 0.5))):
        raise ValueError("solid material needs E > 0, rho > 0 and −1 < nu < 0.5")
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))
    if only not in (None, "stiffness", "mass"):
        raise ValueError(f"only must be 'stiffness', 'mass' or None, got {only!r}")
    nd = 3 * n_nodes
    K = np.empty((n_el, nd, nd)) if only != "mass" else None
    M = np.empty((n_el, nd, nd)) if only != "stiffness" else None
    for s in range(0, n_el, _CHUNK):
        sl = slice(s, s + _CHUNK)
        if K is not None:
            K[sl] = _stiffness(kind, xyz[sl], lam[sl], mu[sl], offset=s, check=check)
        if M is not None:
            M[sl] = _mass(kind, xyz[sl], rho[sl], lumped)
    return K, M
