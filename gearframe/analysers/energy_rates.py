"""Energy rates (paper §4, docs/theory.md §2): each element's share of a mode's strain energy.

ρ_e(j) = φ_jᵀ K_e φ_j / φ_jᵀ K φ_j for every component and every group (``mesh``,
``bearing_radial``, ``bearing_axial``, ``bearing_rotational``, ``shaft``, ``coupling``,
and whatever groups plugins add). The components' rates of one mode sum to 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..linalg.forms import quadratic_forms
from .base import Analyser, NoOptions


@dataclass
class EnergyRates:
    """Per-mode energy rates; NaN for rigid-body modes (no strain energy)."""

    groups: dict[str, np.ndarray]
    components: dict[str, np.ndarray]

    def mode(self, j: int) -> dict[str, dict[str, float]] | None:
        if np.isnan(next(iter(self.components.values()))[j]):
            return None
        return {
            "groups": {g: float(v[j]) for g, v in self.groups.items()},
            "components": {c: float(v[j]) for c, v in self.components.items()},
        }


#: the element batch's gathered mode shapes are kept under this many bytes [B]: a casing's
#: (n_el, n_dof, m) gather at once was 8 GiB for 100 modes of a 1M-DOF housing
BATCH_BYTES = 64 * 2**20


def strain_energies(model, shapes: np.ndarray):
    """(component, group, φᵀK_eφ per mode) for every stiffness contribution.

    The elements of a contribution are taken in batches of at most :data:`BATCH_BYTES` of
    gathered shapes, so that the memory does not grow with the mesh. Each batch's shapes
    on its node-DOF codes are the rows of T φ it needs (``T[codes] @ φ``, the same row sums
    as ``model.expand``): T φ on every code at once was n_codes × m, 1.5 GB for 100 modes of
    a 970k-DOF housing (6 codes per node, 3 of them DOFs of a solid's node). A contribution's
    stiffness is read batch by batch (:meth:`~gearframe.elements.base.Contribution.batch`),
    so a casing's recomputed element matrices are never all in memory.
    """
    shapes = np.asarray(shapes).reshape(model.T.shape[1], -1)
    m = shapes.shape[1]
    for c in model.contributions:
        if c.stiffness is None:
            continue
        n_el, n_dof = c.dofs.shape
        batch = max(1, BATCH_BYTES // (8 * n_dof * max(m, 1)))
        u = np.zeros(m)
        for s in range(0, n_el, batch):
            d = c.dofs[s:s + batch]
            P = _rows(model.T, d.ravel(), shapes).reshape(*d.shape, m)  # (batch, n_dof, m)
            # two operands: a batched matmul, then a reduction (1.7× the 3-operand einsum)
            u += np.einsum("eim,eim->m", P, c.batch("stiffness", s, s + batch) @ P)
        yield c.component, c.group, u


def _rows(T, codes: np.ndarray, shapes: np.ndarray) -> np.ndarray:
    """(T φ)[codes] (len(codes), m) from the model DOFs those rows of T read: a sparse product
    ravels its dense operand, which for a mode matrix (Fortran order) is a copy of all of φ per
    batch; the rows of φ gathered are few and in C order. Each row is T's same sum."""
    import scipy.sparse as sp  # noqa: PLC0415

    Ts = T[codes]
    cols, local = np.unique(Ts.indices, return_inverse=True)
    Ts = sp.csr_matrix((Ts.data, local.reshape(-1).astype(Ts.indices.dtype), Ts.indptr), shape=(Ts.shape[0], len(cols)))
    return Ts @ np.ascontiguousarray(shapes[cols])


class EnergyRateAnalyser(Analyser):
    name = "energy_rates"
    requires = "modal"
    Options = NoOptions

    def analyse(self, model, result, inputs) -> EnergyRates:
        phi = result.shapes
        total = quadratic_forms(model.K, phi)
        elastic = ~result.rigid
        denom = np.where(elastic, total, np.nan)
        zero = np.where(elastic, 0.0, np.nan)
        # every group an element type declares is reported, 0 where it stores no energy
        groups: dict[str, np.ndarray] = {g: zero.copy() for el in model.elements.values() for g in el.groups}
        comps: dict[str, np.ndarray] = {}
        for cid, group, u in strain_energies(model, phi):
            groups[group] = groups.get(group, 0.0) + u / denom
            comps[cid] = comps.get(cid, 0.0) + u / denom
        return EnergyRates(groups, comps)

    def to_json(self, value: EnergyRates) -> dict:
        """Per mode: ``energy_rates`` {groups, components} (null for a rigid-body mode)."""
        return {"modes": [{"energy_rates": value.mode(j)} for j in range(len(next(iter(value.components.values()), [])))]}
