"""The element protocol shared by built-in and third-party element plugins.

An element is built in three phases by :func:`gearframe.assembly.build_model`:

1. ``place(layout)``: ask for the nodes it needs (``layout.request_station`` on a
   shaft, ``layout.add_node`` for a body of its own);
2. the layout is finalised (shafts create their stations);
3. ``contributions(layout)`` returns stiffness and mass contributions as batches of
   small dense matrices on node DOFs, and ``constraints(layout)`` DOFs fixed to zero;
   an element that excites the gearbox (a gear mesh) also returns ``excitations(layout)``
   (:mod:`gearframe.elements.excitation`), the only thing the forced response reads.

Assembly sums the batches once into sparse CSR matrices; the batches are kept so that
analysers can compute the strain energy of any element or group in any mode (a
:class:`ComputedContribution`, a casing's, computes its matrices again where they are read).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..config import ComponentParams, Material
from ..errors import ConfigError

if TYPE_CHECKING:  # pragma: no cover
    from ..layout import Layout

GROUND = "ground"
DOF_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")
NDOF = 6

#: what the rest of gearframe may ask of any element, each declared on :class:`Element` with the
#: default of an element without it and overridden where an element has it: no capability is
#: found by ``getattr``/``hasattr`` (tests/test_element_capabilities.py holds the package to it)
CAPABILITIES = (
    "spins", "balances", "cutoff_hz", "cutoff_loc", "tooth_mesh", "cached_state", "glyph",
    "kinematic_link", "power_flow", "meshed_gears", "couples", "mount", "planet_shafts", "static_load",
    "point", "centre_node", "node_sets", "node_set", "radiating_faces", "recovered_surface",
    "cache_inputs", "saved_state", "restore_state", "spin_shaft", "excitations", "cells", "describe",
)


@dataclass(frozen=True)
class Reference:
    """A connection that a component names: its field, the target, allowed target types.

    ``target`` may be ``"ground"`` where ``allow_ground`` is true.
    """

    field: str
    target: str
    #: allowed targets: Element classes (a subclass is accepted too) or, for plugins
    #: that cannot import the class, type names; None: any component type
    types: tuple[type | str, ...] | None = None
    allow_ground: bool = False

    def accepts(self, element: "Element") -> bool:
        """Whether ``element`` is an allowed target (by class, so subclasses qualify)."""
        if self.types is None:
            return True
        return any(isinstance(element, t) if isinstance(t, type) else element.type_name == t for t in self.types)

    @property
    def type_names(self) -> str:
        """The allowed types for a message: 'shaft or casing'."""
        names = [getattr(t, "type_name", getattr(t, "__name__", str(t))) if isinstance(t, type) else t
                 for t in self.types or ()]
        return " or ".join(names)


@dataclass
class Contribution:
    """A batch of element matrices on node DOFs.

    Parameters
    ----------
    component : str
        Id of the component the matrices belong to.
    group : str or None
        Energy-rate group of a stiffness contribution (``shaft``, ``mesh``,
        ``bearing_radial`` ...); None for a mass-only contribution.
    dofs : ndarray of int, shape (n_el, n_dof)
        Node-DOF codes ``node * 6 + dof`` (dof index in ``DOF_NAMES``) of each matrix.
    stiffness, mass : ndarray, shape (n_el, n_dof, n_dof), or None
        Element matrices in global axes [N/m, N, N·m/rad; kg, kg·m²]; symmetric.
    damping : ndarray, shape (n_el, n_dof, n_dof), or None
        Viscous damping C [N·s/m, N·m·s/rad] (docs/theory.md §10); not necessarily symmetric
        (cross-coupled fluid-film bearings).
    gyroscopic : ndarray, shape (n_el, n_dof, n_dof), or None
        Skew-symmetric gyroscopic matrix per unit spin speed [kg·m²] of the shaft
        ``spin_shaft`` the element turns with: the element adds Ω_s G q̇ to the
        equations of motion, Ω_s [rad/s] being that shaft's spin about its own axis.
    cross_stiffness : ndarray, shape (n_el, n_dof, n_dof), or None
        Non-symmetric stiffness (the cross-coupled kxy, kyx of fluid-film bearings)
        [N/m]. Kept out of K, which the modal solver needs symmetric: only the at-speed
        solvers (``gearframe.solvers.speed_modes``) add it.
    spin_shaft : str or None
        Id of the shaft whose speed scales ``gyroscopic``; required with it.
    """

    component: str
    group: str | None
    dofs: np.ndarray
    stiffness: np.ndarray | None = None
    mass: np.ndarray | None = None
    damping: np.ndarray | None = None
    gyroscopic: np.ndarray | None = None
    cross_stiffness: np.ndarray | None = None
    spin_shaft: str | None = None

    #: the batches a contribution may carry, in assembly order
    MATRICES = ("stiffness", "mass", "damping", "gyroscopic", "cross_stiffness")

    def __post_init__(self) -> None:
        self.dofs = np.atleast_2d(np.asarray(self.dofs, dtype=np.int64))
        if self.gyroscopic is not None and self.spin_shaft is None:
            raise ValueError(f"{self.component}: a gyroscopic batch needs spin_shaft")
        for name in self.MATRICES:
            mat = getattr(self, name)
            if mat is not None:
                mat = np.asarray(mat, dtype=float)
                if mat.ndim == 2:
                    mat = mat[None]
                n_el, nd = self.dofs.shape
                if mat.shape != (n_el, nd, nd):
                    raise ValueError(f"{self.component}: {name} shape {mat.shape} != {(n_el, nd, nd)}")
                setattr(self, name, mat)

    def batch(self, name: str, start: int, stop: int) -> np.ndarray | None:
        """Matrices ``name`` (one of :attr:`MATRICES`) of the elements ``start:stop``, or None.

        What a reader of a large batch element by element calls (the energy rates): a
        :class:`ComputedContribution` computes that slice alone.
        """
        mat = getattr(self, name)
        return None if mat is None else mat[start:stop]

    def release(self, name: str | None = None) -> None:
        """Drop the matrices (``name``, or all) that can be computed again (:class:`ComputedContribution`);
        no-op here."""


class ComputedContribution(Contribution):
    """A stiffness and mass batch held while the model is assembled, computed again when read later.

    A casing's element matrices are the largest arrays of a model after K and M (2.4 GB for a
    970k-DOF tet10 housing, twice K); once summed, only the strain energies read the stiffness
    again. :meth:`release` (called by the build once K and M are assembled) drops them; a
    later read of ``stiffness`` or ``mass`` computes the whole batch anew (not kept), and
    :meth:`batch` only the slice asked for.

    Parameters
    ----------
    component, group, dofs
        As :class:`Contribution`.
    compute : callable
        ``compute(name, start, stop)``: the matrices ``name`` (``"stiffness"`` or ``"mass"``) of
        the elements ``start:stop``, (stop − start, n_dof, n_dof); each element's the same bit
        for bit whatever the slice (a module-level class of the element, so a model pickles).
    stiffness, mass : ndarray (n_el, n_dof, n_dof)
        The whole batch, as ``compute`` gives it, held until :meth:`release`.
    """

    def __init__(self, component: str, group: str | None, dofs: np.ndarray, compute, stiffness: np.ndarray,
                 mass: np.ndarray | None = None):
        self._compute = compute
        self._held = {"stiffness": stiffness, "mass": mass}
        self._names = tuple(k for k, v in self._held.items() if v is not None)
        super().__init__(component, group, dofs)  # checks dofs; damping and the others stay None
        for name in self._names:
            mat = self._held[name]
            if mat.shape != (*self.dofs.shape, self.dofs.shape[1]):
                raise ValueError(f"{component}: {name} shape {mat.shape} != {(*self.dofs.shape, self.dofs.shape[1])}")

    def _get(self, name: str) -> np.ndarray | None:
        held = self._held.get(name)
        if held is not None or name not in self._names:
            return held
        return self._compute(name, 0, len(self.dofs))

    def _set(self, name: str, value) -> None:
        # the dataclass' __init__ and __post_init__ set None and the held array itself: nothing to do
        if value is not None and value is not self._held.get(name):
            raise AttributeError(f"{name} of a computed contribution is computed, not set")

    stiffness = property(lambda self: self._get("stiffness"), lambda self, v: self._set("stiffness", v))
    mass = property(lambda self: self._get("mass"), lambda self, v: self._set("mass", v))

    def batch(self, name: str, start: int, stop: int) -> np.ndarray | None:
        if name not in self._names:
            return super().batch(name, start, stop)
        held = self._held[name]
        if held is not None:
            return held[start:stop]
        return self._compute(name, start, min(stop, len(self.dofs)))

    def release(self, name: str | None = None) -> None:
        for k in self._held if name is None else (name,):
            self._held[k] = None


@dataclass
class LinearConstraint:
    """Multipoint constraint x[dependent] = coeffs @ x[independent] on node-DOF codes.

    With no independent DOFs it holds the dependent DOFs at zero (a fixed support).
    Constraints are eliminated exactly by a sparse transformation x_full = T x, so that
    the reduced K = TᵀK_full T and M stay symmetric and sparse.
    """

    dependent: np.ndarray
    independent: np.ndarray
    coeffs: np.ndarray

    def __post_init__(self) -> None:
        self.dependent = np.asarray(self.dependent, np.int64).ravel()
        self.independent = np.asarray(self.independent, np.int64).ravel()
        self.coeffs = np.asarray(self.coeffs, float).reshape(len(self.dependent), len(self.independent))

    @classmethod
    def fixed(cls, codes_) -> "LinearConstraint":
        codes_ = np.asarray(codes_, np.int64).ravel()
        return cls(codes_, np.zeros(0, np.int64), np.zeros((len(codes_), 0)))


@dataclass
class BuildContext:
    """What an element may read of the rest of the model while it is built."""

    components: dict[str, ComponentParams]
    materials: dict[str, Material]
    dofs: str  # "all" or "torsion"
    elements: dict[str, "Element"] = field(default_factory=dict)
    base_dir: Path = field(default_factory=Path.cwd)  # relative paths in the config start here
    warnings: list[str] = field(default_factory=list)
    #: the validated config (:class:`gearframe.config.GearboxConfig`), for an element whose
    #: matrices depend on model-wide settings (a superelement casing reads ``model.factorisation``
    #: and ``response.erp.casing_nodes`` from it); None outside ``build_model``
    config: Any = None
    #: senses of rotation of the train (gearframe.kinematics.TrainKinematics), set after the checks
    kinematics: Any = None
    #: values elements derive once per build and share, by key: the gear train's static loads,
    #: ``study_fmax`` (the highest frequency the run's grid and studies ask for [Hz])
    shared: dict[str, Any] = field(default_factory=dict)

    def material(self, cid: str, name: str, field_name: str = "material") -> Material:
        try:
            return self.materials[name]
        except KeyError:
            known = ", ".join(sorted(self.materials)) or "none defined"
            raise ConfigError(
                f"unknown material '{name}' (materials: {known})", f"components.{cid}.{field_name}"
            ) from None


class Element:
    """Base class of element plugins.

    Subclasses set ``type_name`` (the ``type:`` of the config) and ``Params`` (a
    pydantic model deriving from :class:`~gearframe.config.ComponentParams`), and
    override the phases they need.
    """

    type_name: ClassVar[str]
    Params: ClassVar[type[ComponentParams]]
    #: energy-rate groups this element's stiffness contributes to (always reported)
    groups: ClassVar[tuple[str, ...]] = ()
    #: True for elements that own nodes others connect to (shafts, casings): placed first
    owns_nodes: ClassVar[bool] = False

    # --- capabilities: declared here with the default of an element without them, so that
    # the rest of gearframe asks every element alike (no attribute sniffing; a test holds it)
    #: a body spinning about an axis of its own (shafts): the kinematics computes its speed
    spins: ClassVar[bool] = False
    #: a static load scaled so that the total does no work in the rigid-body modes (a
    #: ``torque: reaction``): ``static_load`` then gives its unit load
    balances: bool = False
    #: a superelement's cut-off [Hz] (a Craig–Bampton casing) and its config place; None: exact
    cutoff_hz: float | None = None
    cutoff_loc: str | None = None
    #: the tooth contact of a gear mesh (:func:`gearframe.gears.mesh.evaluate`), set by ``contributions``
    tooth_mesh: Any = None
    #: attributes ``contributions`` sets that later phases read (``excitations``, ``describe``,
    #: the reports): :class:`gearframe.assembly.ContributionCache` keeps them with the matrices
    #: and restores them when it reuses those (:meth:`saved_state`, :meth:`restore_state`)
    cached_state: ClassVar[tuple[str, ...]] = ()

    def __init__(self, cid: str, params: ComponentParams, context: BuildContext):
        self.id = cid
        self.params = params
        self.context = context

    def loc(self, field_name: str) -> str:
        """Config location of one of this component's fields, for error messages."""
        return f"components.{self.id}.{field_name}"

    def references(self) -> list[Reference]:
        """Components this one connects to (the edges of the component graph)."""
        return []

    def check(self) -> None:
        """Checks that need other components (after every reference resolved)."""

    def after_kinematics(self, kinematics) -> None:
        """Checks and derived state that need the senses of rotation (``kinematics``: the
        model's :class:`gearframe.kinematics.TrainKinematics`), after every ``check``."""

    def place(self, layout: "Layout") -> None:
        """Request stations or add nodes."""

    def contributions(self, layout: "Layout") -> list[Contribution]:
        return []

    def constraints(self, layout: "Layout") -> list[LinearConstraint]:
        """Multipoint constraints (fixed DOFs among them), eliminated from the model."""
        return []

    def describe(self) -> dict[str, Any]:
        """Derived quantities worth reporting (inertias, angles, ...)."""
        return {}

    def excitations(self, layout: "Layout") -> list:
        """Periodic excitations this element applies (:mod:`gearframe.elements.excitation`).

        Called after ``contributions``; the default element excites nothing.
        """
        return []

    def static_relinearised(self, layout: "Layout", displacement: np.ndarray) -> "tuple[Element, np.ndarray] | None":
        """Load-dependent stiffness: this element rebuilt about the load it carries at a static state.

        The static deflection (:func:`gearframe.solvers.static.static_deflection`) calls it
        after every solve and iterates until the loads stop changing. The default element's
        stiffness does not depend on its load: None.

        Parameters
        ----------
        layout : Layout
        displacement : ndarray (n_nodes * 6,)
            Values on every node-DOF code [m, rad] (``model.expand(x)``).

        Returns
        -------
        (Element, ndarray) or None
            A new element (its ``contributions(layout)`` give the stiffness to use in the
            static solve) and the load it carries [N, N·m] (the convergence measure).
        """
        return None

    def cells(self) -> list[tuple[str, np.ndarray]]:
        """Cells for drawing the mode shapes (VTU): (meshio cell type, node indices (n, k)).

        Called after ``place``; the default draws nothing (a body with a node of its own
        draws it as a ``vertex``).
        """
        return []

    def spin_shaft(self) -> str | None:
        """Id of the shaft this element turns with, None for a stationary element.

        The nodes of an element that turns (shafts, their gears and discs, a motor
        coupled to a shaft) are rotor nodes: their lateral orbits give the whirl
        direction of a mode at speed, and their DOFs its type (lateral, axial,
        torsional); nodes of stationary elements count as casing.
        """
        return None

    # --- capabilities (defaults: the element has none) ----------------------------
    def kinematic_link(self) -> list:
        """Rolling conditions it imposes, :class:`gearframe.kinematics.KinematicLink` each
        (ω_b − ω_c = ratio (ω_a − ω_c): a gear mesh's); none by default."""
        return []

    def power_flow(self) -> tuple[str, ...]:
        """(driving shaft, driven shaft) of an element that passes power (a gear mesh), else ()."""
        return ()

    def meshed_gears(self) -> tuple[str, ...]:
        """Ids of the two gears a gear mesh couples (gear 1, gear 2); () for any other element."""
        return ()

    def couples(self) -> tuple:
        """The ends a torsional coupling joins (each with ``component``: an id or ``ground``, and
        ``at``), so that they turn as one body in the kinematics; () for any other element."""
        return ()

    def mount(self) -> tuple[str, str] | None:
        """(shaft, housing) ids of an element supporting a shaft in a housing (a bearing:
        ``ground``, a casing or a planet carrier), else None."""
        return None

    def planet_shafts(self) -> list[str]:
        """Ids of the planet shafts an element holds (a planet carrier); none by default."""
        return []

    def static_load(self, layout: "Layout") -> tuple[np.ndarray, np.ndarray] | None:
        """(node-DOF codes, values [N, N·m]) of a static load it applies, or None (the default).

        With ``balances`` the values are a unit load, scaled by the static solve.
        """
        return None

    def point(self, at: float | None) -> np.ndarray | None:
        """Global position [m] of position ``at`` along the element (a shaft), None if it has none."""
        return None

    def centre_node(self, layout: "Layout") -> int | None:
        """The node a response output names by component alone (a gear's centre), None: the
        node ``attached_node(layout, None, ...)`` gives."""
        return None

    def glyph(self, layout: "Layout") -> tuple[str, int, float | None] | None:
        """How the 3-D view of report.html draws the element beside the shafts' and casings'
        cells: ``("ring", node, radius [m])`` for a body on a shaft (a ring about the node, moving
        rigidly with it), ``("marker", node, None)`` for a support, None (default) for neither."""
        return None

    def node_sets(self) -> dict[str, np.ndarray] | None:
        """Named sets of mesh nodes (a casing: ``response.erp.casing_nodes`` names them), None
        for an element without a mesh."""
        return None

    def node_set(self, name: str, loc: str) -> np.ndarray:
        """Mesh nodes of node set ``name`` (an element with ``node_sets``); ``loc`` places the error."""
        raise ConfigError(f"component '{self.id}' (type {self.type_name}) has no node sets", loc)

    def radiating_faces(self) -> list | None:
        """Surface faces whose normal velocity radiates (:mod:`gearframe.analysers.erp`), None: none."""
        return None

    def recovered_surface(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(mesh nodes, faces) of a condensed surface VTU draws (a Craig–Bampton casing), else None."""
        return None

    def saved_state(self) -> dict[str, Any]:
        """The ``cached_state`` attributes ``contributions`` set, to be restored with its matrices."""
        return {name: self.__dict__[name] for name in self.cached_state if name in self.__dict__}

    def restore_state(self, state: dict[str, Any]) -> None:
        """Set what :meth:`saved_state` returned on a fresh element whose matrices are reused."""
        for name, value in state.items():
            setattr(self, name, value)

    def cache_inputs(self) -> str:
        """What its matrices depend on beyond the params, the referenced components' params,
        the materials and the layout (:class:`gearframe.assembly.ContributionCache` keys on
        it; a gear mesh: its sense and its train's static loads); "" by default."""
        return ""

    # --- being connected to (overridden by shafts, bodies, casings) -------------
    def attach(self, layout: "Layout", at: float | None, loc: str, **spec: Any) -> None:
        """Another component connects here (phase 1): create what it needs."""
        raise ConfigError(f"component '{self.id}' (type {self.type_name}) cannot be connected to", loc)

    def attached_node(self, layout: "Layout", at: float | None, loc: str) -> int:
        """The node another component connects to (phase 3)."""
        raise ConfigError(f"component '{self.id}' (type {self.type_name}) cannot be connected to", loc)

    # --- helpers for elements that name ends ---------------------------------------
    def attach_end(self, layout: "Layout", end, loc: str, **spec: Any) -> None:
        if end.component != GROUND:
            self.context.elements[end.component].attach(layout, end.at, loc, **spec)

    def end_node(self, layout: "Layout", end, loc: str) -> int | None:
        """The node of an end, or None for ground."""
        if end.component == GROUND:
            return None
        return self.context.elements[end.component].attached_node(layout, end.at, loc)


def codes(nodes, dofs=range(NDOF)) -> np.ndarray:
    """Node-DOF codes of ``dofs`` at each node, node-major: shape (len(nodes)*len(dofs),)."""
    nodes = np.asarray(nodes, dtype=np.int64).reshape(-1, 1)
    return (nodes * NDOF + np.asarray(list(dofs), dtype=np.int64)[None, :]).ravel()


def frame_from_axis(axis) -> np.ndarray:
    """An orthonormal frame (rows e1, e2, e3) with e3 along ``axis``.

    e1 is global x projected normal to the axis (global y if the axis is along x), so
    that a shaft along +z has the global frame.
    """
    e3 = np.asarray(axis, dtype=float)
    e3 = e3 / np.linalg.norm(e3)
    ref = np.array([1.0, 0.0, 0.0]) if abs(e3[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = ref - ref.dot(e3) * e3
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(e3, e1)
    return np.vstack([e1, e2, e3])
