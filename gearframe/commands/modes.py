"""``gearframe modes``: the modes and energy rates of a config (at standstill), or its modes at
a speed (``--rpm`` of ``--shaft``: gyroscopic, damped)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from .. import guards
from ..config import DEFAULT_FMAX  # the span when neither --fmax nor --modes is given [Hz]
from ..errors import GearframeError
from ..progress import stage
from .base import Command
from .common import check_solver, warn


class Modes(Command):
    name = "modes"
    help = "modes and energy rates of a gearbox config"

    def add_arguments(self, parser):
        m = parser
        m.add_argument("config", help="YAML, TOML or JSON config file")
        m.add_argument("--fmax", type=float, default=None, help="all modes up to this frequency [Hz] (default 10000)")
        m.add_argument("--modes", type=int, default=None, help="the first N modes instead of --fmax")
        m.add_argument("--json", action="store_true", help="print JSON instead of a table")
        m.add_argument("--vtu", metavar="DIR", help="write the mode shapes as VTU files (ParaView) into DIR")
        m.add_argument("--solver", default="modal", help="the modal solver: modal (built in) or a plugin's")
        m.add_argument("--rpm", type=float, help="modes at this speed of --shaft (gyroscopic, damped) [rpm]")
        m.add_argument("--shaft", help="the shaft whose speed --rpm gives")
        m.add_argument("--html", metavar="FILE", help="write an interactive page: animated 3-D mode shapes, energy rates "
                       "(at standstill)")

    def run(self, args) -> int:
        from .. import build_model, modes  # noqa: PLC0415 - the registry imports this module
        from ..linalg.base import Factor  # noqa: PLC0415
        from ..serialise import modes_report, print_modes_table  # noqa: PLC0415

        check_solver(args.solver, "modal", "--solver")
        if args.rpm is not None and args.html:
            raise GearframeError("--html draws the modes at standstill: leave out --rpm (or --html)")
        if args.rpm is not None:  # modes at speed (gyroscopic, damped)
            if args.fmax is None:
                args.fmax = DEFAULT_FMAX
            return speed_modes(args)
        if args.html:  # report.html of the modes (gearframe/html)
            args.html = str(guards.plot_path(args.html, "--html", "modes.html"))
        if args.shaft is not None:  # else silently the standstill modes
            raise GearframeError(f"--shaft {args.shaft} names the shaft of --rpm (modes at speed): give --rpm too, "
                                 "or leave both out for the modes at standstill")

        if args.fmax is not None and args.fmax <= 0:
            raise GearframeError(f"--fmax must be positive (got {args.fmax})")
        if args.modes is not None and args.modes <= 0:
            raise GearframeError(f"--modes must be a positive count (got {args.modes})")
        guards.check_options(args)
        if args.vtu:
            guards.check_output_dir(args.vtu, "--vtu")
        model = build_model(args.config)
        warn(model)
        n_warn = len(model.warnings)
        if args.modes is not None and args.fmax is not None:
            print(f"warning: --modes {args.modes} applies: the first {args.modes} modes; --fmax {args.fmax:g} is ignored",
                  file=sys.stderr)
        # by default no further than a Craig–Bampton casing's cut-off (an explicit --fmax beyond it is refused)
        fmax = None if args.modes is not None else (
            args.fmax if args.fmax is not None else min(DEFAULT_FMAX, guards.superelement_limit(model)))
        with stage(f"modes of {model.n_dofs:,} DOF", quiet=args.json):
            result = modes(model, fmax=fmax, n_modes=args.modes, solver=args.solver)
        # kept by the result for a response's static solves, which this command makes none of: the
        # factor (8 GB at 970k DOFs) is not held through the report, VTU and HTML: released now, not
        # whenever the Factor happens to be collected
        factor, result.shifted_solve = result.shifted_solve, None
        if isinstance(factor, Factor):
            factor.release()
        del factor
        warn(model, n_warn)
        report = modes_report(model, result)
        if args.vtu:
            from ..io.vtu import write_modes  # noqa: PLC0415

            files = write_modes(model, result, args.vtu)
            report["vtu"] = str(files[-1])
        if args.html:
            from ..html import write_modes_html  # noqa: PLC0415

            write_modes_html(args.html, model, result, report, Path(args.config).stem)
        if args.json:
            json.dump(report, sys.stdout, indent=1)
            print()
        else:
            print_modes_table(report, args.config, fmax)
            if args.vtu:
                print(f"mode shapes for ParaView: {report['vtu']}")
        return 0


def _print_speed_modes(res, shaft: str, config: str, fmax: float, out=None) -> None:
    out = out or sys.stdout
    speeds = ", ".join(f"{s} {v:.0f}" for s, v in res.rpm.items())
    print(f"{config}: modes at speed (rpm: {speeds}), {len(res.frequency_hz)} up to {fmax:g} Hz, "
          f"{res.n_rigid} rigid-body", file=out)
    meshes = list(res.rho)
    print(f"{'#':>4} {'f [Hz]':>10} {'ζ':>8} {'whirl':>9} {'type':>10} " + " ".join(f"{'ρ ' + m:>10}" for m in meshes),
          file=out)
    for j in range(len(res.frequency_hz)):
        print(f"{j + 1:>4} {res.frequency_hz[j]:>10.2f} {res.damping_ratio[j]:>8.4f} {res.whirl[j]:>9} "
              f"{res.type[j]:>10} " + " ".join(f"{res.rho[m][j]:>10.3f}" for m in meshes), file=out)


def speed_modes(args) -> int:
    """``gearframe modes CONFIG --rpm R --shaft S``."""
    from .. import build_model  # noqa: PLC0415
    from ..campbell import check_shaft  # noqa: PLC0415 - SciPy's optimiser: only for modes at speed
    from ..solvers.speed_modes import speed_modes as solve  # noqa: PLC0415

    if args.shaft is None:
        raise GearframeError("--rpm needs --shaft: the shaft whose speed it is")
    if args.modes is not None or args.vtu:
        raise GearframeError("--rpm lists the modes up to --fmax; --modes and --vtu are for standstill modes")
    if args.fmax is None or not (np.isfinite(args.fmax) and args.fmax > 0):
        raise GearframeError(f"--fmax must be positive (got {args.fmax})")
    if not (np.isfinite(args.rpm) and args.rpm >= 0):
        raise GearframeError(f"--rpm must be a speed of 0 or more (got {args.rpm})")
    guards.check_rpm(args.rpm, "--rpm")  # 1e300 rpm: overflowing gyroscopic terms, no modes
    model = build_model(args.config)
    warn(model)
    check_shaft(model, args.shaft)
    res = solve(model, args.shaft, args.rpm, fmax=args.fmax)
    if args.json:
        doc = {"shaft": args.shaft, "rpm": res.rpm, "dofs": int(model.n_dofs), "rigid_body_modes": res.n_rigid,
               "overdamped": res.n_overdamped, "modes": [res.mode(j) for j in range(len(res.frequency_hz))]}
        json.dump(doc, sys.stdout, indent=1)
        print()
    else:
        _print_speed_modes(res, args.shaft, args.config, args.fmax)
    return 0
