"""The linear-solver interface: :class:`LinearSolver` factorises, :class:`Factor` solves.

A back-end is a :class:`LinearSolver` subclass registered through the pluggy hook
``gearframe_linear_solvers`` (:mod:`gearframe.hookspecs`), exactly as the built-ins are
(:mod:`gearframe.builtin`). ``model.factorisation`` (or the environment variable
``GEARFRAME_FACTORISATION``, which overrides it) names one; ``auto`` takes the first whose
library imports (:meth:`LinearSolver.available`) in order of ``priority``.
"""

from __future__ import annotations

import os
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any, Callable, ClassVar

import numpy as np

from ..config import StrictModel
from ..errors import ConfigError, GearframeError, SolverError, did_you_mean

if TYPE_CHECKING:  # pragma: no cover
    from ..registry import Registry

#: the built-in back-ends, in the order ``auto`` tries them (their ``priority``)
FACTORISATIONS = ("cholmod", "pardiso", "mumps", "superlu")
#: environment variable that overrides the config's ``model.factorisation``
ENV = "GEARFRAME_FACTORISATION"


class NoOptions(StrictModel):
    """No options."""


class Factor:
    """A factorised matrix A (n × n): :meth:`solve` gives A⁻¹B.

    Parameters
    ----------
    solve : callable
        ``solve(b)`` → A⁻¹b for a vector b (n,) (and for a block (n, k) when ``block``).
    name : str
        The back-end (the :class:`LinearSolver`'s ``name``).
    n : int
        Order of A.
    block : bool
        True when ``solve`` takes a block (n, k) at once; otherwise :meth:`solve` loops
        over the columns.
    release : callable, optional
        Frees the back-end's memory (PARDISO's factor lives outside Python).
    keep : object, optional
        Whatever must live as long as the factor (the back-end's own objects).

    precision : str
        ``double`` (every built-in by default), or ``single``: the factor is held in single
        precision and :meth:`solve` refines each solve in double (iterative refinement) to
        the double factor's accuracy; ``inexact`` is then the raw single-precision solve.
    inexact : callable, optional
        With ``precision="single"``: ``inexact(B)`` → S⁻¹B by the single-precision factor S
        alone (about 1e-6 relative), for callers that correct its error themselves (the
        block eigensolver's double-precision Rayleigh–Ritz, :mod:`gearframe.solvers.block_eigen`).

    A Factor is also callable, ``factor(b)`` = ``factor.solve(b)``, so it serves where a
    plain solve function did (``ModalResult.shifted_solve``, a LinearOperator's matvec).
    """

    def __init__(self, solve: Callable[[np.ndarray], np.ndarray], name: str, n: int, block: bool = True,
                 release: Callable[[], None] | None = None, keep: Any = None, precision: str = "double",
                 inexact: Callable[[np.ndarray], np.ndarray] | None = None):
        self._solve, self.name, self.n, self.block = solve, name, int(n), block
        self._release, self.keep = release, keep
        self.precision, self.inexact = precision, inexact

    @property
    def factorisation(self) -> str:
        """The back-end's name (the attribute solve functions had)."""
        return self.name

    def solve(self, B: np.ndarray) -> np.ndarray:
        """A⁻¹B for B (n,) or (n, k); the result has B's shape."""
        B = np.asarray(B)
        if B.ndim == 2 and not self.block:
            return np.column_stack([np.asarray(self._solve(B[:, k])).reshape(-1) for k in range(B.shape[1])]) \
                if B.shape[1] else np.zeros_like(B, float)
        return np.asarray(self._solve(B)).reshape(B.shape)

    __call__ = solve

    def release(self) -> None:
        """Free the back-end's memory now (otherwise when the factor is collected); once only."""
        self._free()

    def _free(self) -> None:
        release, self._release = getattr(self, "_release", None), None
        if release is not None:
            release()

    def __del__(self):
        # PARDISO's factor lives in MKL, outside Python: without this every factor of a sweep or a
        # Craig–Bampton reduction stayed until the process ended (0.7 GB at 151k DOF)
        try:
            self._free()
        except Exception:  # noqa: BLE001, S110 - at interpreter exit the back-end may be gone already
            pass


class LinearSolver(ABC):
    """A sparse factorisation back-end (plugin interface, hook ``gearframe_linear_solvers``).

    Class attributes
    ----------------
    name : str
        The value of ``model.factorisation`` that selects it.
    priority : int
        ``auto`` takes the available back-end of lowest priority (built-ins: 10 to 40).
    Options : type[StrictModel]
        Its options (none for the built-ins).
    module : str or None
        The Python module :meth:`available` looks for (None: always available).
    install : str
        What to install when it is missing (shown in the error).
    label : str
        Its name in messages ("SuperLU").
    max_dofs : int or None
        Above this many unknowns it does not scale: :func:`scaling_warning` says so.
    precisions : tuple of str
        The factor precisions :meth:`factorise` accepts (``precision=``): ``("double",)``
        unless the back-end can also hold a single-precision factor (PARDISO: ``double``,
        ``single`` and ``auto``, single only where double would not fit).
    """

    name: ClassVar[str]
    priority: ClassVar[int] = 100
    Options: ClassVar[type[StrictModel]] = NoOptions
    module: ClassVar[str | None] = None
    install: ClassVar[str] = ""
    label: ClassVar[str] = ""
    max_dofs: ClassVar[int | None] = None
    precisions: ClassVar[tuple[str, ...]] = ("double",)

    def __init__(self, options: StrictModel | None = None, **kwargs: Any):
        self.options = options if options is not None else self.Options(**kwargs)

    @classmethod
    def available(cls) -> bool:
        """True when its library imports here (found, not imported: start-up time)."""
        if cls.module is None:
            return True
        import importlib.util  # noqa: PLC0415

        try:
            return importlib.util.find_spec(cls.module) is not None
        except (ImportError, ValueError):
            return False

    @abstractmethod
    def factorise(self, A, symmetric: bool = True) -> Factor:
        """Factorise the sparse matrix ``A`` (n × n).

        Parameters
        ----------
        A : scipy.sparse matrix (n, n)
        symmetric : bool
            True: A is symmetric positive definite (K − σM, K_ii), which every caller in
            gearframe passes; a back-end may refuse False with a :class:`SolverError`.

        A back-end whose ``precisions`` include ``single`` also takes ``precision="single"``
        (only then is it passed): a :class:`Factor` with ``precision="single"`` and ``inexact``.

        Returns
        -------
        Factor
        """


def _table(registry: "Registry | None") -> dict[str, type[LinearSolver]]:
    if registry is None:
        from ..registry import default_registry  # noqa: PLC0415 - the registry imports the built-ins

        registry = default_registry()
    return registry.linear_solvers


def available_factorisations(registry: "Registry | None" = None) -> list[str]:
    """The back-ends whose library imports here, in ``auto`` order (priority, then name)."""
    table = _table(registry)
    return [n for n, c in sorted(table.items(), key=lambda kv: (kv[1].priority, kv[0])) if c.available()]


def resolve_factorisation(method: str | None = None, registry: "Registry | None" = None) -> str:
    """The back-end ``method`` names: ``auto`` (or None) picks the first available one.

    The environment variable ``GEARFRAME_FACTORISATION`` overrides ``method`` when set. An
    unknown or uninstalled name is a :class:`SolverError` naming the variable when it came
    from there, else a :class:`ConfigError` at ``model.factorisation``.
    """
    env = os.environ.get(ENV)
    method = env or method or "auto"
    table = _table(registry)
    if method == "auto":
        found = available_factorisations(registry)
        if not found:
            raise SolverError("no sparse factorisation is installed (pip install scipy)")
        return found[0]
    where = f"{ENV}={env}: " if env else ""
    if method not in table:
        msg = (f"{where}unknown factorisation '{method}'{did_you_mean(method, table)} "
               f"(choose auto, {', '.join(sorted(table, key=lambda n: (table[n].priority, n)))})")
        raise SolverError(msg) if env else ConfigError(msg, "model.factorisation")
    if not table[method].available():
        msg = f"{where}factorisation '{method}' is not installed (pip install {table[method].install or method})"
        raise SolverError(msg) if env else ConfigError(msg, "model.factorisation")
    return method


def linear_solver(method: str | None = None, registry: "Registry | None" = None) -> LinearSolver:
    """An instance of the back-end ``method`` names (see :func:`resolve_factorisation`)."""
    return _table(registry)[resolve_factorisation(method, registry)]()


def factorise(A, method: str | None = None, symmetric: bool = True, registry: "Registry | None" = None,
              precision: str = "double") -> Factor:
    """A :class:`Factor` of the sparse symmetric positive definite matrix ``A``.

    Parameters
    ----------
    A : scipy.sparse matrix (n, n)
        Symmetric positive definite (K − σM, K_ii).
    method : str, optional
        A registered back-end (built-in: cholmod, pardiso, mumps, superlu) or ``auto``
        (default: the first available by priority); ``GEARFRAME_FACTORISATION`` overrides it.
    symmetric : bool
        Passed to :meth:`LinearSolver.factorise`.
    registry : Registry, optional
        Where the back-ends are looked up (default: everything installed).
    precision : str
        ``double``; ``single``: a single-precision factor where the back-end holds one (its
        ``precisions``; about 0.6 of the memory and 0.7 of the factor time), else double;
        ``auto``: double, or single where the back-end plans it (PARDISO: when the double
        factor would not fit in memory). Either way ``factor.solve`` is accurate to double precision.

    Returns
    -------
    Factor
        ``factor.solve(b)`` → A⁻¹b for b (n,) or (n, k); ``factor.name`` names the back-end,
        ``factor.precision`` the precision it holds.
    """
    if precision not in ("double", "single", "auto"):
        raise SolverError(f"unknown factor precision '{precision}' (choose auto, double, single)")
    solver = linear_solver(method, registry)
    if precision in solver.precisions and precision != "double":
        factor = solver.factorise(A, symmetric=symmetric, precision=precision)
    else:
        factor = solver.factorise(A, symmetric=symmetric)
    if not isinstance(factor, Factor):
        raise SolverError(f"linear solver '{solver.name}' returned {type(factor).__name__} from factorise(), "
                          "not a gearframe.linalg.Factor")
    return factor


def scaling_warning(n_dofs: int, method: str | None = None, registry: "Registry | None" = None) -> str | None:
    """A one-line warning when a model this large would be factorised by a back-end that
    does not scale to it (its ``max_dofs``: SuperLU's 200k), else None.

    A name not registered here is no warning: it may be a plugin of another registry, and
    the solve that uses it names ``model.factorisation`` when it is not.
    """
    try:
        name = resolve_factorisation(method, registry)
    except ConfigError:
        return None
    except GearframeError as exc:
        return str(exc)
    cls = _table(registry)[name]
    if cls.max_dofs is not None and n_dofs > cls.max_dofs:
        return (f"{n_dofs} DOFs with the {cls.label or name} factorisation, which does not scale past about "
                f"{cls.max_dofs // 1000}k DOFs (time and memory run away): pip install pypardiso "
                f"(or scikit-sparse, python-mumps) and set model.factorisation")
    return None
