"""Elastic casing: shell and solid elements from a mesh file read by meshio (paper §7).

Shell nodes carry 6 DOFs and solid nodes 3 (their rotations have no stiffness and
drop out of the model); shells and solids that share nodes are joined there. A
bearing with ``housing: casing`` connects to a reference node at its housing point,
tied to the bore nodes by a multipoint constraint: ``rigid`` (RBE2-like: the bore
nodes' translations follow the reference node's rigid motion) or ``averaging``
(RBE3-like: the reference node moves with the weighted least-squares rigid motion of
the bore nodes, which adds no stiffness).

With ``reduce: {method: craig_bampton}`` the casing enters the model as one superelement:
its interface (the 6 DOFs of every bearing's reference node) plus its fixed-interface modes
up to ``modes_up_to_hz`` (docs/theory.md §11). Supports, springs and couplings stay inside
it. The reduction is built once and stored in a cache folder, keyed by a hash of the mesh
file, units, materials, thicknesses, supports, interface and cut-off; every later run and
sweep point reads it back. The reduction keeps the rows of T that give the translations
of the radiating surface's nodes and of the node sets the response reports
(``response.erp.casing_nodes``), so that the radiated power and those velocities are
recovered from the superelement's coordinates (:meth:`Casing.mesh_translations`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from .. import units as u
from ..config import ComponentParams, StrictModel
from ..errors import ConfigError
from ..guards import check_casing, check_cutoff, check_mesh_file
from ..io.mesh import SHELL_TYPES, CasingMesh, read_mesh
from ..plausibility import check_mesh_extent
from .base import GROUND, NDOF, ComputedContribution, Contribution, Element, LinearConstraint, Reference, codes
from .shaft import Shaft

UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2}
FIRST_ORDER_SHELLS = ("quad", "triangle")
#: default Craig–Bampton cut-off as a multiple of the studies' fmax. On the paper's gearbox the
#: enriched basis (fem/craig_bampton.py) keeps every mode below fmax within 0.002 % at 2×; plain
#: Craig–Bampton left one mode 0.55 % stiff at 2× and 0.8 % at 2.5× with fmax = 2 kHz
CB_CUTOFF_FACTOR = 2.0


class Region(StrictModel):
    thickness: u.PositiveLength | None = Field(None, description="shell thickness in this region [m]")
    material: str | None = None


class Box(StrictModel):
    min: u.Point
    max: u.Point


class Support(StrictModel):
    """Nodes held to ground: clamped, or on springs (the casing's feet)."""

    nodes: str | None = Field(None, description="a node set (or region) of the mesh")
    box: Box | None = Field(None, description="or: every casing node inside this box [m]")
    translational: u.Stiffness | None = Field(None, description="springs per node [N/m]; none: clamped")
    rotational: u.RotationalStiffness = Field(0.0, description="springs per node [N·m/rad]")

    @model_validator(mode="after")
    def _one(self):
        if (self.nodes is None) == (self.box is None):
            raise ValueError("give nodes (a node set) or box")
        return self


class Reduce(StrictModel):
    """Craig–Bampton superelement of the casing (docs/theory.md §11)."""

    method: Literal["craig_bampton"]
    modes_up_to_hz: u.Frequency | None = Field(
        None, description="keep the fixed-interface modes up to this frequency [Hz]; default 2 × the studies' fmax")
    cache: str | None = Field(
        None, description="folder of stored reductions, relative to the config; default .gearframe-cache/ beside it")


class CasingParams(ComponentParams):
    type: Literal["casing"]
    mesh: str = Field(description="mesh file meshio reads (.msh, .inp, .bdf, .vtu, …), relative to the config")
    material: str
    thickness: u.PositiveLength | None = Field(None, description="shell thickness [m]; required when the mesh has shells")
    units: Literal["m", "mm", "cm"] = Field("m", description="length unit of the mesh file")
    regions: dict[str, Region] = Field(default_factory=dict, description="per cell set / physical group")
    supports: list[Support] = Field(default_factory=list)
    drilling: u.PositiveRatio = Field(1e-3, description="shell drilling stiffness as a share of the membrane shear stiffness")
    lumped_mass: bool | None = Field(
        None, description="lumped (diagonal) mass instead of the consistent one; default: lumped for the "
                          "first-order shells (quad, triangle), whose coarse-mesh error it cancels, consistent "
                          "for quadratic shells and solids (docs/theory.md §7)")
    reduce: Reduce | None = Field(None, description="condense the casing to its bearing interfaces (Craig–Bampton)")


#: Craig–Bampton reductions built or read in this process, by key (sweep points reuse them):
#: (Reduced, the mesh nodes whose translations its recovery rows give)
_REDUCED: dict[str, tuple] = {}
#: the radiating surface's nodes of the last mesh a reduced casing recovered: id(mesh) -> (mesh, nodes)
_SURFACE_NODES: dict[int, tuple] = {}
#: meshes read in this process, by (path, size, mtime, scale)
_MESHES: dict[tuple, CasingMesh] = {}


def _read_mesh_memo(path: Path, scale: float, loc: str) -> CasingMesh:
    """read_mesh, once per file version and scale in a process (sweeps rebuild the model per point)."""
    try:
        st = path.stat()
        key = (str(path.resolve()), st.st_size, st.st_mtime_ns, scale)
    except OSError:
        return read_mesh(path, scale, loc)
    mesh = _MESHES.get(key)
    if mesh is None:
        mesh = read_mesh(path, scale, loc)
        if len(_MESHES) >= 4:
            _MESHES.pop(next(iter(_MESHES)))
        _MESHES[key] = mesh
    return mesh


def _read_reduction(file: Path):
    """(Reduced, recovery nodes) from a cache file; None if it is damaged or lacks recovery rows."""
    from ..fem.craig_bampton import Reduced  # noqa: PLC0415

    try:
        with np.load(file) as z:
            red = Reduced(z["K"], z["M"], int(z["n_boundary"]), z["frequencies_hz"], z["recovery"])
            nodes = z["recovery_nodes"].astype(np.int64)
    except Exception:  # noqa: BLE001 - a damaged cache file is rebuilt
        return None
    n = red.n_boundary + red.n_modes
    if red.K.shape != (n, n) or red.M.shape != (n, n) or red.recovery.shape != (3 * len(nodes), n):
        return None
    if not all(np.isfinite(a).all() for a in (red.K, red.M, red.recovery, red.frequencies_hz)):
        return None  # damaged too (a NaN is no fault of the material): rebuilt
    return red, nodes


class _CellMatrices:
    """``compute(name, start, stop)`` of a casing cell block's :class:`ComputedContribution`: the
    stiffness or mass of its cells ``start:stop`` from the mesh (module level: a model pickles)."""

    def __init__(self, points, conn, kind, thick, E, nu, rho, drilling, lumped):
        self.points, self.conn, self.kind = points, conn, kind
        self.thick, self.E, self.nu, self.rho = thick, E, nu, rho
        self.drilling, self.lumped = drilling, lumped

    def __call__(self, name: str, start: int, stop: int) -> np.ndarray:
        from ..fem.shell import shell_matrices  # noqa: PLC0415
        from ..fem.solid import solid_matrices  # noqa: PLC0415

        sl = slice(start, stop)
        xyz = self.points[self.conn[sl]]
        if self.kind in SHELL_TYPES:
            K, M = shell_matrices(xyz, self.thick[sl], self.E[sl], self.nu[sl], self.rho[sl], self.kind,
                                  drilling=self.drilling, lumped=self.lumped)
        else:
            # checked when first computed: the node checks would cost more than the stiffness
            K, M = solid_matrices(xyz, self.E[sl], self.nu[sl], self.rho[sl], self.kind, lumped=self.lumped, only=name,
                                  check=False)
        return K if name == "stiffness" else M


def skew(r: np.ndarray) -> np.ndarray:
    """Cross-product matrices [r]× (…, 3, 3): [r]× a = r × a."""
    r = np.asarray(r, float)
    z = np.zeros(r.shape[:-1])
    return np.stack([np.stack([z, -r[..., 2], r[..., 1]], -1),
                     np.stack([r[..., 2], z, -r[..., 0]], -1),
                     np.stack([-r[..., 1], r[..., 0], z], -1)], -2)


class Casing(Element):
    type_name = "casing"
    Params = CasingParams
    groups = ("casing",)
    owns_nodes = True

    def __init__(self, cid, params, context):
        super().__init__(cid, params, context)
        p = self.params
        context.material(cid, p.material)
        for name, reg in p.regions.items():
            if reg.material:
                context.material(cid, reg.material, f"regions.{name}.material")
        path = Path(p.mesh)
        path = path if path.is_absolute() else context.base_dir / path
        self.mesh_path = path
        check_mesh_file(path, self.loc("mesh"))
        mesh = _read_mesh_memo(path, UNITS[p.units], self.loc("mesh"))
        check_mesh_extent(mesh.points, p.units, self.loc("units"))
        own = {i for i, n in enumerate(mesh.region_names) if n in p.regions and p.regions[n].thickness is not None}
        self.mesh: CasingMesh
        self.mesh, tags = mesh.without_boundary_tags(own)
        if tags and self.mesh.shells:
            context.warnings.append(
                f"{self.loc('mesh')}: {tags} surface cells lie on the solids' boundary and are taken as tags of their "
                f"nodes, not shells; give their region a thickness under regions to make them shells")
        # shells carry 6 DOFs per node, solids 3: the element matrices' sizes
        check_casing([(*b.conn.shape, 6 if b.kind in SHELL_TYPES else 3) for b in self.mesh.blocks], self.loc("mesh"))
        unknown = sorted(set(p.regions) - set(self.mesh.region_names))
        if unknown:
            raise ConfigError(f"no cell set or physical group '{unknown[0]}' in the mesh "
                              f"(it has: {', '.join(self.mesh.region_names) or 'none'})", self.loc(f"regions.{unknown[0]}"))
        if self.mesh.shells and p.thickness is None and not all(
                self._region_value(b, "thickness") is not None for b in self.mesh.shells):
            raise ConfigError("the mesh has shells: give thickness (or one per region)", self.loc("thickness"))
        self.connections: dict[str, dict] = {}
        self.reduced = None
        if p.reduce is not None:
            f_cut = p.reduce.modes_up_to_hz
            fmax = context.shared.get("study_fmax")  # set by build_model (assembly.study_fmax)
            if f_cut is None:
                f_cut = CB_CUTOFF_FACTOR * (fmax if fmax is not None else 5000.0)
            self.f_cut = float(f_cut)
            # read by guards.check_superelements: --fmax, the response's harmonics and Campbell's
            # fmax are checked against it with the same rule as the studies' fmax here
            self.cutoff_hz, self.cutoff_loc = self.f_cut, self.loc("reduce.modes_up_to_hz")
            if fmax is not None:
                check_cutoff(self.f_cut, fmax, self.cutoff_loc, "the studies' fmax", "lower the studies' fmax")

    def references(self):
        # supports hold the casing to the ground: the gearbox on it is not a free body
        return [Reference("supports", GROUND, allow_ground=True)] if self.params.supports else []

    # --- geometry checks -------------------------------------------------------------
    def check(self):
        pts = self.mesh.points[self.mesh.used_nodes()]
        size = float(np.linalg.norm(pts.max(0) - pts.min(0)))
        shafts = [el.length for el in self.context.elements.values() if isinstance(el, Shaft)]
        if shafts:
            ratio = size / max(shafts)
            if not 0.2 < ratio < 50:
                self.context.warnings.append(
                    f"{self.loc('units')}: the casing is {size:.3g} m across against shafts of {max(shafts):.3g} m "
                    f"({ratio:.3g}×): is the mesh in {'mm' if ratio > 50 else 'm'} rather than {self.params.units}?")

    # --- nodes -----------------------------------------------------------------------
    def place(self, layout):
        used = self.mesh.used_nodes()
        self.node_of = np.full(len(self.mesh.points), -1, np.int64)
        if self.params.reduce is not None:
            # the mesh stays inside the superelement; its modal coordinates become nodes of the
            # model once every bearing has attached (create_stations, called by layout.finalise)
            layout.add_station_owner(self.id, self)
            return
        self.node_of[used] = layout.add_nodes([f"{self.id}#{i}" for i in used], self.mesh.points[used], np.eye(3), self.id)

    def attach(self, layout, at, loc, point=None, coupling="rigid", radius=None, nodes=None, **spec):
        if point is None:
            raise ConfigError("a connection to the casing needs a housing point", loc)
        point = np.asarray(point, float)
        used = self.mesh.used_nodes()
        if nodes is not None:
            if nodes not in self.mesh.node_sets:
                raise ConfigError(f"no node set '{nodes}' in the casing mesh (sets: {', '.join(sorted(self.mesh.node_sets)) or 'none'})", loc)
            bore = np.intersect1d(self.mesh.node_sets[nodes], used)
            if bore.size == 0:
                raise ConfigError(f"the node set '{nodes}' has no node of the casing's elements", loc)
        else:
            if radius is None:
                raise ConfigError("give bore_radius or bore_nodes to connect to the casing", loc)
            d = np.linalg.norm(self.mesh.points[used] - point, axis=1)
            bore = used[d <= radius]
            if bore.size == 0:
                near = float(d.min())
                raise ConfigError(f"no casing node within {radius:g} m of the housing point {point.tolist()} "
                                  f"(the nearest is {near:.4g} m away)", loc)
        if bore.size < 3 and coupling == "averaging":
            raise ConfigError(f"an averaging coupling needs at least 3 bore nodes (found {bore.size})", loc)
        ref = layout.add_node(f"{self.id}@{loc.split('.')[1]}", point, np.eye(3), self.id)
        self.connections[loc] = {"ref": ref, "bore": bore, "coupling": coupling, "point": point}

    def attached_node(self, layout, at, loc):
        return self.connections[loc]["ref"]

    def node_sets(self):
        return self.mesh.node_sets

    def node_set(self, name: str, loc: str) -> np.ndarray:
        """Mesh nodes of a node set that belong to the casing's cells (one line naming ``loc`` if there is none)."""
        if name not in self.mesh.node_sets:
            raise ConfigError(f"no node set '{name}' in the casing mesh of '{self.id}' "
                              f"(sets: {', '.join(sorted(self.mesh.node_sets)) or 'none'})", loc)
        return np.intersect1d(self.mesh.node_sets[name], self.mesh.used_nodes())

    def radiating_faces(self):
        """The outer surface as [(faces (n, k) of mesh nodes, areas [m²], unit normals)] (ERP)."""
        from ..fem.surface import radiating_faces  # noqa: PLC0415

        return radiating_faces(self.mesh)

    def mesh_translations(self, model, nodes, x) -> np.ndarray:
        """Translations (3 per node, x y z, node-major) of the mesh nodes ``nodes`` for a model response.

        ``x`` (n_dofs, …): displacements, velocities or mode shapes on the model's DOFs (real or
        complex); the map is linear, so velocities give velocities. A full casing reads its
        nodes' rows of the model's constraint transformation; a Craig–Bampton casing recovers
        them from its superelement coordinates, u = (R T) [x_b; η] with the rows R T stored
        with the reduction (the radiating surface and the node sets the response reports).
        """
        nodes = np.asarray(nodes, np.int64)
        if self.reduced is None:
            return model.T[codes(self.node_of[nodes], range(3))] @ x
        pos = np.searchsorted(self.recovery_nodes, nodes)
        pos = np.minimum(pos, len(self.recovery_nodes) - 1)
        if len(nodes) and not np.array_equal(self.recovery_nodes[pos], nodes):
            raise ConfigError("the Craig–Bampton reduction kept no motion for some of these casing nodes "
                              "(it keeps the radiating surface and response.erp.casing_nodes)", self.loc("reduce"))
        rows = (pos[:, None] * 3 + np.arange(3)).ravel()
        return self.reduced.recovery[rows] @ (model.T[self._superelement_codes()] @ x)

    # --- matrices --------------------------------------------------------------------
    def cells(self):
        if self.params.reduce is not None:
            return []  # a superelement keeps no mesh nodes in the model: nothing to draw
        return [(b.kind, self.node_of[b.conn]) for b in self.mesh.blocks]

    def _region_value(self, block, attr):
        """Per-cell value of a region override (None where no region sets it)."""
        vals = [getattr(self.params.regions.get(n), attr, None) if n in self.params.regions else None
                for n in self.mesh.region_names]
        if not any(v is not None for v in vals):
            return None
        return vals

    def _cell_properties(self, block):
        p = self.params
        n = len(block.conn)
        mats = self.context.materials
        thick = np.full(n, p.thickness if p.thickness is not None else np.nan)
        mat_names = np.full(n, p.material, dtype=object)
        for r, name in enumerate(self.mesh.region_names):
            reg = p.regions.get(name)
            if reg is None:
                continue
            sel = block.region == r
            if reg.thickness is not None:
                thick[sel] = reg.thickness
            if reg.material is not None:
                mat_names[sel] = reg.material
        E = np.array([mats[m].E for m in mat_names])
        nu = np.array([mats[m].nu for m in mat_names])
        rho = np.array([mats[m].rho for m in mat_names])
        if block.kind in SHELL_TYPES and np.isnan(thick).any():
            raise ConfigError("some shell cells have no thickness (give thickness or cover every region)", self.loc("thickness"))
        return thick, E, nu, rho

    def contributions(self, layout):
        if self.reduced is not None:
            red = self.reduced
            dofs = self._superelement_codes()
            return [Contribution(self.id, "casing", dofs[None], stiffness=red.K[None], mass=red.M[None])]
        return self._full_contributions()

    def _lumped(self, kind: str) -> bool:
        """The mass of a cell kind: as given, or by default lumped for first-order shells only.

        On the paper's box meshed with 20 mm quads the consistent mass adds its own upper-bound
        error to the bilinear shells' stiffness excess (+2.0 % in the fifth mode); the lumped
        mass's lower-bound error cancels most of it (+0.25 %). Quadratic shells and solids are
        accurate with the consistent mass, and a row sum of theirs is not positive.
        """
        if self.params.lumped_mass is not None:
            return self.params.lumped_mass
        return kind in FIRST_ORDER_SHELLS

    def _full_contributions(self):
        from ..fem.shell import shell_matrices  # noqa: PLC0415
        from ..fem.solid import solid_matrices  # noqa: PLC0415

        out = []
        for b, block in enumerate(self.mesh.blocks):
            thick, E, nu, rho = self._cell_properties(block)
            xyz = self.mesh.points[block.conn]
            nodes = self.node_of[block.conn]
            try:
                if block.kind in SHELL_TYPES:
                    K, M = shell_matrices(xyz, thick, E, nu, rho, block.kind, drilling=self.params.drilling,
                                          lumped=self._lumped(block.kind))
                    dofs = (nodes[:, :, None] * NDOF + np.arange(6)).reshape(len(nodes), -1)
                else:
                    K, M = solid_matrices(xyz, E, nu, rho, block.kind, lumped=self._lumped(block.kind))
                    dofs = (nodes[:, :, None] * NDOF + np.arange(3)).reshape(len(nodes), -1)
            except ValueError as exc:  # inverted, degenerate or warped elements, named by their index
                raise ConfigError(f"{self.mesh_path.name}, cell block {b} ({block.kind}; element indices count "
                                  f"from 0 within the block): {exc}", self.loc("mesh")) from None
            # held until assembled, then computed again where read (the strain energies): see ComputedContribution
            compute = _CellMatrices(self.mesh.points, block.conn, block.kind, thick, E, nu, rho, self.params.drilling,
                                    self._lumped(block.kind))
            out.append(ComputedContribution(self.id, "casing", dofs, compute, stiffness=K, mass=M))
        for i, sup in enumerate(self.params.supports):
            nodes = self._support_nodes(sup, i)
            if sup.translational is not None:
                k = np.zeros((len(nodes), 6, 6))
                k[:, [0, 1, 2], [0, 1, 2]] = sup.translational
                k[:, [3, 4, 5], [3, 4, 5]] = sup.rotational
                out.append(Contribution(self.id, "casing_support", codes(nodes).reshape(-1, 6), stiffness=k))
        return out

    def _support_nodes(self, sup, i):
        loc = self.loc(f"supports.{i}")
        used = self.mesh.used_nodes()
        if sup.nodes is not None:
            if sup.nodes not in self.mesh.node_sets:
                raise ConfigError(f"no node set '{sup.nodes}' in the mesh (sets: {', '.join(sorted(self.mesh.node_sets)) or 'none'})",
                                  f"{loc}.nodes")
            pts = np.intersect1d(self.mesh.node_sets[sup.nodes], used)
        else:
            x = self.mesh.points[used]
            inside = np.all((x >= np.asarray(sup.box.min) - 1e-12) & (x <= np.asarray(sup.box.max) + 1e-12), axis=1)
            pts = used[inside]
        if pts.size == 0:
            raise ConfigError("selects no casing node", loc)
        return self.node_of[pts]

    def constraints(self, layout):
        if self.reduced is not None:
            return []  # supports and couplings are inside the superelement
        return self._full_constraints({loc: c["ref"] for loc, c in self.connections.items()})

    def _full_constraints(self, refs, flip=False):
        out = []
        for i, sup in enumerate(self.params.supports):
            if sup.translational is None:
                out.append(LinearConstraint.fixed(codes(self._support_nodes(sup, i))))
        for loc, c in self.connections.items():
            out.append(self._coupling(c, refs[loc], flip))
        return out

    # --- Craig–Bampton -----------------------------------------------------------------
    def check_position(self, at, loc):  # a station owner only for its modal coordinates
        raise ConfigError("a casing has no stations along it", loc)

    def create_stations(self, layout, positions):
        """Build (or read back) the reduction, then add its modal coordinates as nodes."""
        key = self._reduction_key()
        needed = self._recovery_nodes()
        folder = self._cache_folder()
        file = folder / f"{self.id}-{key[:20]}.npz"
        hit = _REDUCED.get(key)
        if hit is None and file.is_file():
            hit = _read_reduction(file)  # None if damaged or without recovery rows
        if hit is not None and not np.isin(needed, hit[1]).all():
            # a node set the stored rows lack: rebuild, keeping the rows stored so far
            needed, hit = np.union1d(needed, hit[1]), None
        if hit is None:
            hit = (self._reduce(needed), needed)
            red = hit[0]
            try:
                folder.mkdir(parents=True, exist_ok=True)
                import os  # noqa: PLC0415

                tmp = folder / f"{file.stem}.{os.getpid()}.tmp.npz"  # sweep workers may race: own file, atomic rename
                np.savez(tmp, K=red.K, M=red.M, n_boundary=red.n_boundary, frequencies_hz=red.frequencies_hz,
                         recovery=red.recovery, recovery_nodes=needed)
                tmp.replace(file)
            except OSError as exc:
                self.context.warnings.append(f"{self.loc('reduce.cache')}: cannot store the reduction in {folder} ({exc})")
        _REDUCED[key] = hit
        self.reduced, self.recovery_nodes = hit
        red = self.reduced
        n_nodes = -(-red.n_modes // NDOF)
        centre = self.mesh.points[self.mesh.used_nodes()].mean(axis=0)
        self.modal_nodes = np.array([layout.add_node(f"{self.id}~q{k}", centre, np.eye(3), self.id)
                                     for k in range(n_nodes)], np.int64)
        return np.arange(n_nodes, dtype=float), self.modal_nodes

    def recovered_surface(self):
        """A Craig–Bampton casing's drawing: (mesh nodes, [(cell type, faces in those nodes' order)])
        of its radiating surface, whose motion :meth:`mesh_translations` recovers; None for a full
        casing (its own cells and nodes are the model's)."""
        if self.reduced is None:
            return None
        kinds = {3: "triangle", 4: "quad"}
        groups = [f for f, _, _ in self.radiating_faces() if f.shape[1] in kinds]
        nodes = np.unique(np.concatenate([f.ravel() for f in groups]))
        return nodes, [(kinds[f.shape[1]], np.searchsorted(nodes, f)) for f in groups]

    def _superelement_codes(self) -> np.ndarray:
        """The model's node-DOF codes of the superelement's coordinates [x_b; η], in its order."""
        refs = [c["ref"] for c in self.connections.values()]
        return np.concatenate([codes(refs), codes(self.modal_nodes)[:self.reduced.n_modes]])

    def _recovery_nodes(self) -> np.ndarray:
        """Mesh nodes whose translations the reduction keeps: the radiating surface's corners and
        the node sets the response reports (``response.erp.casing_nodes``; unknown names are left
        to the analyser to report)."""
        from ..fem.surface import radiating_faces  # noqa: PLC0415

        hit = _SURFACE_NODES.get(id(self.mesh))
        if hit is None or hit[0] is not self.mesh:  # once per mesh read (sweep points rebuild the model)
            hit = (self.mesh, np.unique(np.concatenate([f.ravel() for f, _, _ in radiating_faces(self.mesh)])))
            _SURFACE_NODES.clear()
            _SURFACE_NODES[id(self.mesh)] = hit
        parts = [hit[1]] + [self.mesh.node_sets[s] for s in self._response_node_sets() if s in self.mesh.node_sets]
        return np.intersect1d(np.concatenate(parts), self.mesh.used_nodes())

    def _response_node_sets(self) -> tuple[str, ...]:
        """The node sets the response reports (``response.erp.casing_nodes``): a superelement keeps their motion."""
        cfg = self.context.config
        return tuple(cfg.response.erp.casing_nodes) if cfg is not None else ()

    def cache_inputs(self) -> str:
        """A superelement also depends on the settings of its reduction beyond its params."""
        if self.params.reduce is None:
            return ""
        cfg = self.context.config
        return f"{self.f_cut!r};{cfg.model.factorisation if cfg is not None else 'auto'};{self._response_node_sets()}"

    def _cache_folder(self):
        c = self.params.reduce.cache
        folder = Path(c) if c is not None else Path(".gearframe-cache")
        return folder if folder.is_absolute() else self.context.base_dir / folder

    def _reduction_key(self) -> str:
        import hashlib  # noqa: PLC0415

        h = hashlib.sha256(b"gearframe craig_bampton v3\0")  # v3: with recovery rows
        with open(self.mesh_path, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 22), b""):
                h.update(chunk)
        p = self.params
        h.update(p.model_dump_json(exclude={"reduce": {"cache"}, "mesh": True, "id": True}).encode())
        names = {p.material} | {r.material for r in p.regions.values() if r.material}
        for name in sorted(names):
            h.update(f"{name}:{self.context.materials[name].model_dump_json()}".encode())
        for c in self.connections.values():
            h.update(f"{c['coupling']}:{np.round(c['point'], 12).tolist()}".encode())
            h.update(np.asarray(c["bore"], np.int64).tobytes())
        h.update(f"{self.f_cut!r}:{self.context.dofs}".encode())
        return h.hexdigest()

    def _reduce(self, recover_nodes):
        """The casing alone on a local numbering (mesh nodes, then reference nodes), condensed;
        with the rows of T that give the translations of the mesh nodes ``recover_nodes``."""
        from ..assembly import assemble  # noqa: PLC0415
        from ..fem.craig_bampton import craig_bampton  # noqa: PLC0415

        used = self.mesh.used_nodes()
        self.node_of[used] = np.arange(len(used))
        refs = {loc: len(used) + r for r, loc in enumerate(self.connections)}
        try:
            K, M, T, index = assemble(len(used) + len(refs), self._full_contributions(), np.ones(
                (len(used) + len(refs)) * NDOF, bool), self._full_constraints(refs, flip=True), release=True)
            recover = T[codes(self.node_of[recover_nodes], range(3))]  # physical translations from the kept DOFs
        finally:
            self.node_of[:] = -1
        boundary = index[codes(list(refs.values()))]
        if np.any(boundary < 0):
            raise ConfigError("a bearing's reference node has no DOF in the casing (fixed by a support?)",
                              self.loc("reduce"))
        cfg = self.context.config
        method = cfg.model.factorisation if cfg is not None else "auto"
        return craig_bampton(K, M, boundary, self.f_cut, method, recover=recover)

    def _coupling(self, c, ref, flip=False) -> LinearConstraint:
        bore, x0 = self.node_of[c["bore"]], c["point"]
        xb = self.mesh.points[c["bore"]]
        if c["coupling"] == "rigid":
            # RBE2: u_b = u_ref + θ_ref × (x_b − x_ref) for the bore nodes' translations
            r = xb - x0
            coeffs = np.concatenate([np.broadcast_to(np.eye(3), (len(bore), 3, 3)), -skew(r)], axis=2)
            return LinearConstraint(codes(bore, range(3)), codes([ref]), coeffs.reshape(-1, 6))
        # RBE3: least-squares rigid motion of the bore nodes (equal weights)
        w = np.ones(len(bore)) / len(bore)
        xc = w @ xb
        rho = xb - xc
        A = np.einsum("i,ij,ik->jk", w, rho, rho)
        A = np.trace(A) * np.eye(3) - A  # Σ w (|ρ|² I − ρρᵀ)
        Ainv = np.linalg.inv(A)
        S = skew(rho) * w[:, None, None]  # θ = A⁻¹ Σ w ρ × u
        theta = np.einsum("jk,ikl->jil", Ainv, S).reshape(3, -1)  # (3, 3n)
        ubar = np.kron(w[None, :], np.eye(3))  # (3, 3n)
        u_ref = ubar - skew(x0 - xc) @ theta
        R = np.vstack([u_ref, theta])  # u_ref = R u_bore (6 × 3n)
        if not flip:
            return LinearConstraint(codes([ref]), codes(bore, range(3)), R)
        # the same constraint solved for six bore DOFs (pivoted QR picks a well-conditioned six),
        # so that the reference node's DOFs are independent: the superelement's interface
        import scipy.linalg as la  # noqa: PLC0415

        piv = la.qr(R, mode="r", pivoting=True)[1]
        P, rest = piv[:6], piv[6:]
        RPinv = np.linalg.inv(R[:, P])
        bc = codes(bore, range(3))
        return LinearConstraint(bc[P], np.concatenate([codes([ref]), bc[rest]]), np.hstack([RPinv, -RPinv @ R[:, rest]]))
