"""What `gearframe modes` holds: a casing's element matrices released once assembled and computed
again batch by batch, the energy rates' per-batch gather, |K| by row slabs (issue 21).

References: the element routines themselves (fem/solid.py, fem/shell.py) called on the mesh
directly, and K_casing assembled independently by scipy's COO sum. Bit-for-bit equality where
the new path must compute the very same sums (results of `gearframe modes` stay identical);
1e-12 against the independent COO sum, whose order of summation differs.
"""

from pathlib import Path

import meshio
import numpy as np
import pytest
import scipy.sparse as sp

import gearframe as gf
from gearframe.assembly import ContributionCache
from gearframe.elements.base import ComputedContribution, Contribution
from gearframe.fem.shell import shell_matrices
from gearframe.fem.solid import solid_matrices
from gearframe.io.box import Housing, box_mesh

from conftest import STEEL, config

DATA = Path(__file__).resolve().parent / "data"
TET10 = DATA / "housing_60mm.msh"


def _box(tmp_path):
    """Quad shells and two hexahedron housings sharing nodes (both casing cell kinds)."""
    hs = [Housing((0.22, 0.135, 0.0), 2, 0.1, 0.04, "h0"), Housing((0.22, 0.135, 0.15), 2, 0.1, 0.04, "h1")]
    m = box_mesh((0.0, 0.0, 0.0), (0.44, 0.27, 0.15), 0.04, housings=hs, feet=0.05)
    path = tmp_path / "box.msh"
    meshio.write(path, m, file_format="gmsh22", binary=False)
    return path


def _casing_models(tmp_path):
    box = {"type": "casing", "mesh": str(_box(tmp_path)), "material": "steel", "thickness": 0.01,
           "supports": [{"nodes": "feet"}]}
    tet = {"type": "casing", "mesh": str(TET10), "units": "mm", "material": "steel"}
    return [config({"casing": box}), config({"casing": tet})]


def _direct(model, k, name):
    """Block k's matrices from the element routine on the mesh (the reference); the casing's
    k-th computed contribution is its mesh's k-th cell block."""
    block = model.elements["casing"].mesh.blocks[k]
    xyz = model.elements["casing"].mesh.points[block.conn]
    n = len(xyz)
    if block.kind in ("quad", "triangle"):
        K, M = shell_matrices(xyz, np.full(n, 0.01), np.full(n, STEEL["E"]), np.full(n, STEEL["nu"]),
                              np.full(n, STEEL["rho"]), block.kind, lumped=True)
    else:
        K, M = solid_matrices(xyz, STEEL["E"], STEEL["nu"], STEEL["rho"], block.kind)
    return K if name == "stiffness" else M


def _computed(model):
    return [c for c in model.contributions if isinstance(c, ComputedContribution)]


@pytest.mark.parametrize("case", [0, 1], ids=["shells+hexahedra", "tetra10"])
def test_released_casing_matrices_are_computed_again_bit_for_bit(tmp_path, case):
    model = gf.build_model(_casing_models(tmp_path)[case])
    computed = _computed(model)
    kinds = {b.kind for b in model.elements["casing"].mesh.blocks}
    assert kinds == ({"quad", "hexahedron"} if case == 0 else {"tetra10"})
    assert len(computed) == len(model.elements["casing"].mesh.blocks)
    assert all(v is None for c in computed for v in c._held.values())  # nothing held after the build
    for k, c in enumerate(computed):
        n = len(c.dofs)
        for name in ("stiffness", "mass"):
            ref = _direct(model, k, name)
            assert np.array_equal(getattr(c, name), ref)
            # slices that cut the element routine's own chunks anywhere, and one past the end
            for s, e in [(0, 1), (3, 17), (n // 2 - 5, n // 2 + 1030), (n - 2, n + 40)]:
                assert np.array_equal(c.batch(name, s, e), ref[s:e])


def test_a_computed_contribution_refuses_being_set_and_keeps_the_other_batches():
    K = np.arange(2 * 36, dtype=float).reshape(2, 6, 6)
    c = ComputedContribution("x", "g", np.arange(12).reshape(2, 6), lambda name, s, e: K[s:e] * 2, stiffness=K)
    assert c.stiffness is K and c.batch("stiffness", 1, 2) is not None and c.mass is None
    assert c.batch("mass", 0, 2) is None and c.batch("damping", 0, 2) is None
    c.release()
    assert np.array_equal(c.stiffness, 2 * K)  # from compute once released
    with pytest.raises(AttributeError):
        c.stiffness = K
    plain = Contribution("y", "g", np.arange(6)[None], stiffness=np.eye(6))
    plain.release()  # a plain batch keeps its matrices
    assert np.array_equal(plain.batch("stiffness", 0, 1), np.eye(6)[None])


def test_a_sweep_cache_keeps_the_casing_matrices_held(tmp_path):
    cache = ContributionCache()
    model = gf.build_model(_casing_models(tmp_path)[1], cache=cache)
    c = _computed(model)[0]
    assert c._held["stiffness"] is not None  # the next sweep point sums them again: not recomputed


def test_casing_energy_rates_against_an_independent_coo_sum(tmp_path):
    """The casing cells' share of strain energy φᵀ Tᵀ K_c T φ / φᵀ K φ, with K_c summed by scipy's
    COO from the element routine; the feet on springs hold the rest. And the energy rates equal,
    bit for bit, those of a model that kept its element matrices (a sweep's, on the same modes)."""
    from gearframe.analysers.energy_rates import EnergyRateAnalyser

    cfg = _casing_models(tmp_path)[0]
    cfg["components"]["casing"]["supports"] = [{"nodes": "feet", "translational": 3e6}]
    model = gf.build_model(cfg)
    r = gf.modes(model, n_modes=14)
    phi = r.shapes
    rows, cols, vals = [], [], []
    for k, c in enumerate(_computed(model)):
        K = _direct(model, k, "stiffness")
        nd = c.dofs.shape[1]
        rows.append(np.repeat(c.dofs, nd, axis=1).ravel())
        cols.append(np.tile(c.dofs, (1, nd)).ravel())
        vals.append(K.ravel())
    ncode = model.T.shape[0]
    Kc = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(ncode, ncode)).tocsr()
    full = model.T @ phi
    ref = np.einsum("im,im->m", full, Kc @ full) / np.einsum("im,im->m", phi, model.K @ phi)
    er = r.analyses["energy_rates"]
    el = ~r.rigid
    # the springs hold most of the six near-rigid modes' energy, the box most of the rest
    assert el.sum() == 14 and ref[:6].max() < 0.2 and ref[6:].min() > 0.8
    # atol: in the near-rigid modes the box's energy is a small difference of large element
    # energies (round-off 5e-11 of the mode's total measured), far below any share reported
    np.testing.assert_allclose(er.groups["casing"][el], ref[el], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(er.groups["casing"][el] + er.groups["casing_support"][el], 1.0, rtol=0, atol=1e-9)
    held_model = gf.build_model(cfg, cache=ContributionCache())
    assert (held_model.K != model.K).nnz == 0
    held = EnergyRateAnalyser().analyse(held_model, r, {})
    for g, v in held.groups.items():
        assert np.array_equal(v, er.groups[g], equal_nan=True)


def test_absolute_forms_by_row_slabs_equal_the_whole(monkeypatch):
    import gearframe.linalg.forms as forms

    A = sp.random(3000, 3000, density=0.01, random_state=2, format="csr")
    A = (A + A.T).tocsr()
    A.data -= 0.4
    phi = np.random.default_rng(1).standard_normal((3000, 70))
    absA = abs(A)
    whole = np.concatenate([np.einsum("im,im->m", a, absA @ a)
                            for a in (np.abs(phi[:, s:s + forms.COLUMN_BLOCK]) for s in range(0, 70, forms.COLUMN_BLOCK))])
    monkeypatch.setattr(forms, "SLAB_NNZ", 997)  # slabs end mid-row-range, and many of them
    assert len(forms._abs_slabs(A)) > 50
    assert np.array_equal(forms.absolute_quadratic_forms(A, phi), whole)
    # duplicates (not canonical): |a + b| of the summed entry, as abs(A) gives, not |a| + |b|
    D = sp.csr_matrix((np.array([1.0, -3.0, 2.0]), np.array([0, 0, 1]), np.array([0, 2, 3])), shape=(2, 2))
    assert forms._abs_slabs(D) is None
    assert forms.absolute_quadratic_forms(D, np.ones(2))[0] == pytest.approx(4.0)


def _batches(rng, values):
    tri = [rng.integers(0, 40, (60, 4)), rng.integers(0, 40, (25, 2)), rng.integers(0, 40, (9, 1))]
    kinds = [[values((60, 12, 12)), None, values((9, 3, 3))], [values((60, 12, 12)), values((25, 6, 6)), None]]
    return tri, kinds


def test_block_csr_sum_equals_the_coo_sum_exactly():
    """Small integers: every order of summation gives the exact sum, so the CSR written in place
    must equal scipy's COO → CSR sum entry for entry (a dropped term, batch or misplaced entry shows)."""
    from gearframe.fem.assemble import assemble_blocks

    rng = np.random.default_rng(3)
    tri, kinds = _batches(rng, lambda shape: rng.integers(-9, 10, shape).astype(float))
    n = 3 * 40
    for A, mats in zip(assemble_blocks(tri, kinds, n), kinds):
        rows, cols, vals = [], [], []
        for t, mat in zip(tri, mats):
            if mat is None:
                continue
            d = (3 * t[:, :, None] + np.arange(3)).reshape(len(t), -1)  # the triplets' DOFs
            nd = d.shape[1]
            rows.append(np.repeat(d, nd, axis=1).ravel())
            cols.append(np.tile(d, (1, nd)).ravel())
            vals.append(mat.ravel())
        ref = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).toarray()
        assert A.format == "csr" and A.has_sorted_indices and np.all(np.diff(A.indptr) >= 0)
        assert np.array_equal(A.toarray(), ref)
        # the pattern is that of the element block pairs (duplicates summed once): 9 entries per block pair
        pairs = {(int(a), int(b)) for t in tri for e in t for a in e for b in e}
        assert A.nnz == 9 * len(pairs)



def assemble_blocks_bsr(triplets, batches, n: int):
    """The former BSR → CSR path of gearframe.fem.assemble.assemble_blocks, kept here as its reference."""
    import scipy.sparse as sp

    nt = n // 3
    keys = []
    for t in triplets:
        t = t.astype(np.int64, copy=False)
        keys.append((t[:, :, None] * nt + t[:, None, :]).ravel())
    uniq, inv = np.unique(np.concatenate(keys), return_inverse=True)
    bounds = np.cumsum([0] + [k.size for k in keys])
    brow, bcol = np.divmod(uniq, nt)
    indptr = np.zeros(nt + 1, np.int64)
    np.cumsum(np.bincount(brow, minlength=nt), out=indptr[1:])
    out = []
    for mats in batches:
        data = np.zeros((len(uniq), 3, 3))
        for c, mat in enumerate(mats):
            if mat is None:
                continue
            n_el, nd, _ = mat.shape
            m = nd // 3
            m5 = mat.reshape(n_el, m, 3, m, 3)
            slot = inv[bounds[c]:bounds[c + 1]]
            # an overflowing sum becomes inf here and is refused, with its cause, by the finiteness check
            with np.errstate(over="ignore", invalid="ignore"):
                for a in range(3):
                    for b in range(3):
                        data[:, a, b] += np.bincount(slot, weights=m5[:, :, a, :, b].ravel(), minlength=len(uniq))
        out.append(sp.bsr_matrix((data, bcol, indptr), shape=(n, n)).tocsr())
    return out


def test_block_csr_sum_equals_the_former_bsr_path_bit_for_bit():
    from gearframe.fem.assemble import assemble_blocks

    rng = np.random.default_rng(4)
    tri, kinds = _batches(rng, rng.standard_normal)
    for new, old in zip(assemble_blocks(tri, kinds, 120), assemble_blocks_bsr(tri, kinds, 120)):
        assert np.array_equal(new.indptr, old.indptr) and np.array_equal(new.indices, old.indices)
        assert np.array_equal(new.data, old.data)


def test_strain_energies_gather_the_same_rows_as_expanding_every_code(tmp_path):
    """Each batch's rows of T φ taken from the rows of φ it reads equal, bit for bit, the rows of
    the whole T φ (the former path), on a gearbox whose bearings tie shafts to the casing by
    averaging couplings (rows of T mixing many DOFs) and on the Fortran-order φ of the modes."""
    import copy

    from gearframe.analysers.energy_rates import strain_energies

    cad = Path(__file__).resolve().parents[1] / "examples" / "cad_casing" / "gearbox.yaml"
    import yaml

    raw = yaml.safe_load(cad.read_text())
    raw.pop("studies")
    raw["components"]["casing"]["mesh"] = str(TET10)
    model = gf.build_model(copy.deepcopy(raw))
    r = gf.modes(model, n_modes=10)
    assert r.shapes.flags["F_CONTIGUOUS"] and not r.shapes.flags["C_CONTIGUOUS"]
    from gearframe.analysers.energy_rates import BATCH_BYTES

    full = model.T @ r.shapes
    got = list(strain_energies(model, r.shapes))
    ref = []
    for c in model.contributions:
        if c.stiffness is None:
            continue
        K, u = c.stiffness, np.zeros(r.n_modes)
        batch = max(1, BATCH_BYTES // (8 * c.dofs.shape[1] * r.n_modes))
        for s in range(0, len(c.dofs), batch):
            P = full[c.dofs[s:s + batch]]
            u += np.einsum("eim,eim->m", P, K[s:s + batch] @ P)
        ref.append(u)
    assert len(got) == len(ref) > 10
    for (_, _, u), v in zip(got, ref):
        assert np.array_equal(u, v)


def test_gearframe_modes_frees_the_factor_after_the_modes(tmp_path, monkeypatch, capsys):
    """The command makes no static solve: the factor of K − σM (PARDISO's lives outside Python and is
    freed when collected at the latest) is released explicitly once the modes are found, before the report."""
    import json

    import yaml

    from gearframe.cli import main
    from gearframe.linalg.base import Factor

    released = []
    monkeypatch.setattr(Factor, "release", lambda self: released.append(self.n))
    cfg = tmp_path / "casing.yaml"
    cfg.write_text(yaml.safe_dump(_casing_models(tmp_path)[1]))
    assert main(["modes", str(cfg), "--modes", "8", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert released == [doc["dofs"]] and doc["dofs"] > 120  # one factor (not the dense path), released
