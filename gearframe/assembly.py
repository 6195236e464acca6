"""From a config to the global sparse model: validation, graph, layout, assembly."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from pydantic import ValidationError

from . import guards
from .config import ComponentParams, GearboxConfig, parse_config, read_file, validation_error
from .elements.base import DOF_NAMES, GROUND, NDOF, BuildContext, Contribution, Element, LinearConstraint
from .elements.shaft import Shaft
from .errors import ConfigError, did_you_mean
from .fem.assemble import BlockPattern, triplet_blocks
from .graph import build_graph, free_bodies
from .layout import Layout
from .plausibility import check_model
from .registry import Registry, default_registry

if TYPE_CHECKING:  # pragma: no cover - imported where used: `gearframe --help` stays fast
    import networkx as nx
    import scipy.sparse as sp


@dataclass
class Model:
    """The assembled global model.

    Attributes
    ----------
    K, M : scipy.sparse.csr_matrix
        Global stiffness [N/m …] and mass [kg …] on the kept DOFs.
    contributions : list of Contribution
        Every element matrix batch on node-DOF codes, for energy analysers.
    T : scipy.sparse.csr_matrix (n_codes × n_dofs)
        Node-DOF codes (node*6 + dof) from the model's DOFs: x_full = T x. Constrained
        DOFs are rows combining the independent ones; fixed and dropped ones are zero.
    code_index : ndarray (n_codes,)
        Model DOF of each code that is a DOF of the model, −1 otherwise.
    C : scipy.sparse.csr_matrix
        Viscous damping of the elements (bearings, dampers) [N·s/m …]; zero when no
        element has any. Modal damping (config ``damping``) is not in it.
    K_cross : scipy.sparse.csr_matrix
        Non-symmetric stiffness (cross-coupled bearings) [N/m]: only the at-speed
        solvers add it to K (docs/theory.md §10).
    G_by_shaft : dict of str -> scipy.sparse.csr_matrix
        Skew-symmetric gyroscopic matrix per unit spin [kg·m²] of the elements turning
        with each shaft; ``gyroscopic(ratios)`` sums them.
    """

    config: GearboxConfig
    components: dict[str, ComponentParams]
    elements: dict[str, Element]
    graph: nx.Graph
    layout: Layout
    contributions: list[Contribution]
    K: sp.csr_matrix
    M: sp.csr_matrix
    T: sp.csr_matrix
    code_index: np.ndarray
    free_bodies: list[list[str]] = field(default_factory=list)
    source: Path | None = None
    warnings: list[str] = field(default_factory=list)
    C: sp.csr_matrix | None = None
    K_cross: sp.csr_matrix | None = None
    G_by_shaft: dict[str, sp.csr_matrix] = field(default_factory=dict)
    #: senses of rotation of every shaft and mesh (gearframe.kinematics.TrainKinematics)
    kinematics: Any = None
    #: the averaging couplings' part of K and M (gearframe.linalg.lowrank.WideSplit), or None: the
    #: modal solver factorises K0 − σM without the bores' dense blocks and corrects by Woodbury
    K_lowrank: Any = None

    def __post_init__(self) -> None:
        import scipy.sparse as sp  # noqa: PLC0415

        n = self.K.shape[0]
        if self.C is None:
            self.C = sp.csr_matrix((n, n))
        if self.K_cross is None:
            self.K_cross = sp.csr_matrix((n, n))

    def gyroscopic(self, ratios: dict[str, float]) -> sp.csr_matrix:
        """G per unit spin of the reference shaft: Σ_s ratio_s G_s [kg·m²] (docs/theory.md §10).

        ``ratios`` maps each shaft to its signed spin about its own axis per unit spin
        of the reference shaft (``gearframe.kinematics.speed_ratios``).
        """
        import scipy.sparse as sp  # noqa: PLC0415

        n = self.K.shape[0]
        G = sp.csr_matrix((n, n))
        for s, Gs in self.G_by_shaft.items():
            if s not in ratios:
                raise ConfigError(f"shaft '{s}' has no speed ratio to the reference shaft", f"components.{s}")
            G = G + ratios[s] * Gs
        return G.tocsr()

    @property
    def n_dofs(self) -> int:
        return self.K.shape[0]

    @property
    def dof_codes(self) -> np.ndarray:
        """Node-DOF code of each model DOF."""
        return np.flatnonzero(self.code_index >= 0)[np.argsort(self.code_index[self.code_index >= 0])]

    def dof_label(self, i: int) -> str:
        node, d = divmod(int(self.dof_codes[i]), NDOF)
        return f"{self.layout.nodes[node].key}.{DOF_NAMES[d]}"

    def load_vector(self, codes_: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Model load vector Tᵀb of values given on node-DOF codes (work-consistent)."""
        b = np.zeros(self.T.shape[0])
        np.add.at(b, np.asarray(codes_), values)
        return self.T.T @ b

    def expand(self, x: np.ndarray) -> np.ndarray:
        """Values on every node-DOF code (rows) from model DOFs: T x."""
        return self.T @ x

    def dof(self, node: int, dof: str | int) -> int:
        """Global index of a node DOF, or −1 if it was eliminated."""
        d = DOF_NAMES.index(dof) if isinstance(dof, str) else dof
        return int(self.code_index[node * NDOF + d])


def validate_components(raw: dict[str, dict[str, Any]], registry: Registry) -> dict[str, ComponentParams]:
    out: dict[str, ComponentParams] = {}
    known = ", ".join(sorted(registry.elements))
    for cid, spec in raw.items():
        loc = f"components.{cid}"
        if cid == GROUND:
            raise ConfigError("'ground' is reserved for the fixed frame; rename the component", loc)
        if not isinstance(spec, dict):
            raise ConfigError("must be a mapping of fields", loc)
        typ = spec.get("type")
        if typ is None:
            raise ConfigError(f"missing field 'type' (known types: {known})", loc)
        if typ not in registry.elements:
            raise ConfigError(f"unknown component type '{typ}'{did_you_mean(typ, registry.elements)} "
                              f"(known types: {known})", f"{loc}.type")
        try:
            out[cid] = registry.element(typ).Params.model_validate(spec)
        except ValidationError as exc:
            raise validation_error(exc, prefix=loc) from None
        guards.check_bounds(cid, out[cid])  # stiffnesses, torques, masses beyond any real part
    return out


def _torsion_axis(elements) -> int:
    axes = {tuple(np.round(el.axis, 12)) for el in elements.values() if isinstance(el, Shaft)}
    dirs = {tuple(abs(a) for a in ax) for ax in axes}
    if len(dirs) != 1 or sorted(next(iter(dirs))) != [0.0, 0.0, 1.0]:
        raise ConfigError("model.dofs: torsion needs every shaft along one global axis (x, y or z)")
    return 3 + list(next(iter(dirs))).index(1.0)


def check_finite(contributions: list[Contribution]) -> None:
    """Refuse a NaN or inf in any element matrix batch, naming its component.

    One ``isfinite`` per batch: cheap against assembly, and it points at the component
    whose values (or material) are out of range rather than at a failed solve later.
    """
    for c in contributions:
        for name in ("stiffness", "mass"):
            mat = getattr(c, name)
            if mat is not None and not np.isfinite(mat).all():
                raise ConfigError(f"its {name} matrix has NaN or inf entries: a value of this component "
                                  "or of its material is out of any physical range", f"components.{c.component}")


def _transformation(ncode: int, keep: np.ndarray, constraints: list[LinearConstraint]):
    """Sparse T (ncode × n_kept): x_full = T x over kept DOFs, dependent rows from constraints."""
    import scipy.sparse as sp  # noqa: PLC0415 - 0.1 s at import, only needed to build
    index = np.full(ncode, -1, np.int64)
    index[keep] = np.arange(int(keep.sum()))
    rows, cols, vals = [np.flatnonzero(keep)], [index[keep]], [np.ones(int(keep.sum()))]
    for c in constraints:
        if c.independent.size == 0:
            continue
        j = index[c.independent]
        r = np.repeat(c.dependent, len(j))
        q = np.tile(j, len(c.dependent))
        v = c.coeffs.ravel()
        ok = q >= 0  # an independent DOF the model does not keep contributes nothing
        rows.append(r[ok])
        cols.append(q[ok])
        vals.append(v[ok])
    T = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(ncode, int(keep.sum()))).tocsr()
    T.sum_duplicates()
    return T, index


def assemble(n_nodes: int, contributions: list[Contribution], active: np.ndarray,
             constraints: list[LinearConstraint], wide: int | None = None, release: bool = False):
    """Sum contributions into sparse matrices, then eliminate the constraints.

    ``release``: drop each kind of the contributions' recomputable matrices
    (:meth:`~gearframe.elements.base.Contribution.release`) once it is summed, so that a
    casing's stiffness batch is not held while the mass is summed and reduced.

    A DOF is kept when the model type keeps it (``active``), no constraint makes it
    dependent, and some element gives it stiffness or mass or a constraint depends on
    it: a DOF with none of these (the translations of a pure polar inertia) is not part
    of the mechanics. Returns K = TᵀK_full T, M = TᵀM_full T, T and the code→index map;
    with ``wide`` (a width, :data:`gearframe.linalg.lowrank.WIDE_MIN`) also the
    :class:`~gearframe.linalg.lowrank.WideSplit` of the constraints whose dependent DOFs each
    combine at least ``wide`` independent ones (averaging couplings), or None (none, or fewer
    than :data:`~gearframe.linalg.lowrank.SPLIT_MIN_DOFS` DOFs).
    """
    import scipy.sparse as sp  # noqa: PLC0415

    from .linalg import lowrank  # noqa: PLC0415 - numpy only
    ncode = n_nodes * NDOF
    present = np.zeros(ncode, bool)
    for c in contributions:
        for mat in (c.stiffness, c.mass):
            if mat is not None:
                diag = np.abs(np.diagonal(mat, axis1=1, axis2=2)) > 0
                present[c.dofs[diag]] = True
    dependent = np.zeros(ncode, bool)
    for c in constraints:
        if dependent[c.dependent].any():
            raise ConfigError("a DOF is constrained twice (two supports or couplings on one node DOF)")
        dependent[c.dependent] = True
    for c in constraints:
        if dependent[c.independent].any():
            raise ConfigError("a multipoint constraint depends on a DOF that is itself constrained")
        present[c.independent] = True
    keep = active & present & ~dependent
    if int(keep.sum()) == 0:
        raise ConfigError("the model has no degrees of freedom left (everything is fixed or massless)")
    T, index = _transformation(ncode, keep, [c for c in constraints if active[c.dependent].all()])
    T = T.multiply(active[:, None]).tocsr()  # DOFs the model type drops are zero
    itype = np.int32 if ncode < 2**31 else np.int64
    names = ("stiffness", "mass")
    pattern = {name: ([], [], []) for name in names}
    blocked, blocked_c = [], []
    for c in contributions:
        t = triplet_blocks(c.dofs) if ncode % 3 == 0 else None
        if t is not None:
            # 3 × 3 blocks: one sorted pattern for stiffness and mass (large solid and shell meshes)
            blocked.append(t)
            blocked_c.append(c)
            continue
        # one index pattern per batch, shared by its stiffness and mass
        d = c.dofs.astype(itype, copy=False)
        nd = d.shape[1]
        rows = np.repeat(d, nd, axis=1).ravel()
        cols = np.tile(d, (1, nd)).ravel()
        for name, (r, q, v) in pattern.items():
            mat = getattr(c, name)
            if mat is not None:
                r.append(rows)
                q.append(cols)
                v.append(mat.reshape(-1))
    blocks = BlockPattern(blocked, ncode) if blocked else None
    del blocked
    out = []
    Tt = T.T.tocsr()
    split = None
    if wide is not None and T.shape[1] >= lowrank.SPLIT_MIN_DOFS:
        from .linalg.lowrank import WideSplitBuilder  # noqa: PLC0415

        dep = [c.dependent for c in constraints if c.independent.size >= wide and active[c.dependent].all()]
        if dep:
            dep = np.concatenate(dep)
            is_dep = np.zeros(ncode, bool)
            is_dep[dep] = True
            near = [c.dofs[is_dep[c.dofs].any(axis=1)].ravel() for c in contributions]
            split = WideSplitBuilder(T, dep, np.concatenate(near))
    # one kind at a time, each sum on the node-DOF codes freed as soon as it is reduced: a 970k-DOF
    # housing's stiffness on the codes and its two products with T are 1 GB each
    for name, (r, q, v) in pattern.items():
        A = blocks.sum([getattr(c, name) for c in blocked_c]) if blocks is not None else None
        if release:
            for c in contributions:
                c.release(name)
        if r:
            P = sp.csr_matrix((np.concatenate(v), (np.concatenate(r), np.concatenate(q))), shape=(ncode, ncode))
            A = P if A is None else P + A
            del P
        elif A is None:
            A = sp.csr_matrix((ncode, ncode))
        if split is not None:
            split.add(A)  # the averaging couplings' part, before A_full is dropped
        # explicit zeros stay (a solid's 3 × 3 mass blocks are diagonal): an entry first met through a
        # zero term keeps its place in the product's rows, hence the order of the next product's sums
        A = Tt @ A
        A = (A @ T).tocsr()
        A.sum_duplicates()
        A.eliminate_zeros()
        out.append(A)
        del A
    if wide is None:
        return out[0], out[1], T, index
    split = split.split if split is not None else None
    if split is not None:
        split.checksum = split.fingerprint(out[0], out[1])
    return out[0], out[1], T, index, split


def _reduced(batches, T, Tt) -> sp.csr_matrix:
    """TᵀAT of the sum of (dofs, matrices) batches on node-DOF codes."""
    import scipy.sparse as sp  # noqa: PLC0415

    ncode = T.shape[0]
    if not batches:
        return sp.csr_matrix((T.shape[1], T.shape[1]))
    rows, cols, vals = [], [], []
    for d, mat in batches:
        nd = d.shape[1]
        rows.append(np.repeat(d, nd, axis=1).ravel())
        cols.append(np.tile(d, (1, nd)).ravel())
        vals.append(mat.reshape(-1))
    A = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(ncode, ncode))
    A = (Tt @ A @ T).tocsr()
    A.sum_duplicates()
    A.eliminate_zeros()
    return A


def assemble_speed(contributions: list[Contribution], T: sp.csr_matrix):
    """The speed-dependent matrices on the model's DOFs (docs/theory.md §10).

    Returns C (damping), K_cross (non-symmetric stiffness) and {shaft: G_s}, the
    gyroscopic matrix per unit spin of the elements turning with each shaft, all
    reduced by the constraint transformation T as K and M are (TᵀAT keeps G
    skew-symmetric). A DOF the model does not keep drops its terms: damping or
    gyroscopic coupling alone does not make a DOF part of the mechanics.
    """
    Tt = T.T.tocsr()
    C = _reduced([(c.dofs, c.damping) for c in contributions if c.damping is not None], T, Tt)
    Kx = _reduced([(c.dofs, c.cross_stiffness) for c in contributions if c.cross_stiffness is not None], T, Tt)
    shafts: dict[str, list] = {}
    for c in contributions:
        if c.gyroscopic is not None:
            shafts.setdefault(c.spin_shaft, []).append((c.dofs, c.gyroscopic))
    G = {s: _reduced(b, T, Tt) for s, b in shafts.items()}
    return C, Kx, {s: g for s, g in G.items() if g.nnz}


class ContributionCache:
    """Element matrices kept between builds of variants of one gearbox (sweeps).

    An element's contributions are reused when its own params, the params of the
    components it references, the materials, the model type and the layout's nodes are
    all unchanged (and what ``Element.cache_inputs`` adds), so a sweep of bearing stiffness
    recomputes only the bearings. With the matrices it keeps the state the element declares
    it derives while building them (``Element.cached_state``), restored on a reuse.
    """

    def __init__(self, max_entries: int = 256):
        #: key -> (contributions, the element's saved_state())
        self.entries: dict[tuple, tuple[list[Contribution], dict[str, Any]]] = {}
        self.max_entries = max_entries
        self.hits = 0
        self.misses = 0

    @staticmethod
    def layout_key(layout: Layout) -> int:
        xyz = np.array([n.xyz for n in layout.nodes]) if layout.nodes else np.zeros((0, 3))
        return hash((tuple(n.key for n in layout.nodes), np.round(xyz, 12).tobytes()))

    def key(self, el: Element, elements: dict[str, Element], context: BuildContext, layout_key: int) -> tuple:
        refs = sorted({r.target for r in el.references()} - {GROUND})
        deps = tuple(elements[r].params.model_dump_json() for r in refs if r in elements)
        mats = tuple(sorted((k, m.model_dump_json()) for k, m in context.materials.items()))
        # what else the element reads (a mesh: its sense from the train, the train's loads)
        return (el.id, el.params.model_dump_json(), deps, mats, context.dofs, str(context.base_dir), layout_key,
                el.cache_inputs())

    def contributions(self, el, elements, context, layout, layout_key) -> list[Contribution]:
        """``el.contributions(layout)``, or the stored ones of an equal element (its
        ``cached_state`` restored on it: what its later phases read)."""
        k = self.key(el, elements, context, layout_key)
        hit = self.entries.get(k)
        if hit is not None:
            self.hits += 1
            el.restore_state(hit[1])
            return hit[0]
        self.misses += 1
        out = el.contributions(layout)
        state = el.saved_state()
        if len(self.entries) >= self.max_entries:
            self.entries.pop(next(iter(self.entries)))
        self.entries[k] = (out, state)
        return out


def study_fmax(cfg: GearboxConfig, registry: Registry | None = None) -> float:
    """The highest frequency the config's response grid and studies ask for [Hz] (each study's
    :meth:`~gearframe.studies.base.Study.max_frequency`)."""
    registry = registry or default_registry()
    out = [cfg.response.fmax]
    for study in cfg.studies.values():
        f = registry.studies[study.type](study).max_frequency()
        if f is not None:
            out.append(f)
    return float(max(out))


def build_model(source: str | Path | dict, registry: Registry | None = None, base_dir: Path | None = None,
                cache: ContributionCache | None = None) -> Model:
    """Read, validate and assemble a gearbox config (a path or an already-parsed dict).

    ``base_dir`` resolves relative paths (casing meshes) of a dict config; ``cache``
    reuses element matrices between variants of one gearbox.
    """
    registry = registry or default_registry()
    path = None
    if isinstance(source, (str, Path)):
        path = Path(source)
        source = read_file(path)
    cfg = parse_config(source, registry)
    components = validate_components(cfg.components, registry)
    if not components:
        raise ConfigError("components: the config defines no components")
    check_model(cfg, components)  # a model in millimetres: one line with the fix, before any element error
    context = BuildContext(components, dict(cfg.materials), cfg.model.dofs,
                           base_dir=path.parent if path is not None else (base_dir or Path.cwd()), config=cfg)
    # the highest frequency the run asks for: a superelement's default cut-off is a multiple of it
    context.shared["study_fmax"] = study_fmax(cfg, registry)
    elements: dict[str, Element] = {}
    context.elements = elements
    for cid, params in components.items():
        elements[cid] = registry.element(params.type)(cid, params, context)
    graph = build_graph(elements)
    for el in elements.values():
        el.check()
    from .kinematics import TrainKinematics  # noqa: PLC0415

    # the senses of rotation, once, from the input's (docs/theory.md §8): every element and command reads them
    context.kinematics = TrainKinematics(elements, cfg.model.input)
    for el in elements.values():
        el.after_kinematics(context.kinematics)
    layout = Layout()
    for el in sorted(elements.values(), key=lambda e: not e.owns_nodes):
        el.place(layout)
    layout.finalise()
    if cache is None:
        contributions = [c for el in elements.values() for c in el.contributions(layout)]
    else:
        lk = cache.layout_key(layout)
        contributions = [c for el in elements.values() for c in cache.contributions(el, elements, context, layout, lk)]
    check_finite(contributions)
    ncode = layout.n_nodes * NDOF
    constraints = [c for el in elements.values() for c in el.constraints(layout)]
    active = np.ones(ncode, bool)
    if cfg.model.dofs == "torsion":
        active[:] = False
        active[_torsion_axis(elements)::NDOF] = True
    from .linalg.lowrank import WIDE_MIN  # noqa: PLC0415

    # a sweep's cache keeps the element matrices held: its next point sums them again
    K, M, T, index, lowrank = assemble(layout.n_nodes, contributions, active, constraints, wide=WIDE_MIN,
                                       release=cache is None)
    for name, A in (("stiffness", K), ("mass", M)):
        if not np.isfinite(A.data).all():  # finite batches whose sum overflows
            raise ConfigError(f"the assembled {name} matrix overflows (inf): a stiffness, mass or material value "
                              "is out of any physical range")
    C, K_cross, G_by_shaft = assemble_speed(contributions, T)
    from .linalg import scaling_warning  # noqa: PLC0415

    slow = scaling_warning(K.shape[0], cfg.model.factorisation)
    if slow:
        context.warnings.append(f"model.factorisation: {slow}")
    return Model(cfg, components, elements, graph, layout, contributions, K, M, T, index,
                 free_bodies(graph), path, context.warnings, C, K_cross, G_by_shaft, context.kinematics, lowrank)
