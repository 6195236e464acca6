"""Peak resident memory of each phase of ``gearframe modes``, on the path users run.

    python examples/cad_casing/make_housing.py --size 12 -o /tmp/h12/housing.msh   # 151k DOF
    cp examples/cad_casing/gearbox.yaml /tmp/h12/
    python benchmarks/modes_memory.py /tmp/h12/gearbox.yaml --modes 100

Runs the command in this process (its output to a temporary file) with a thread sampling
VmRSS every 50 ms, and wraps the model build, the factorisation, the mode post-processing,
the analysers and the JSON: prints one JSON object, each phase's wall and CPU seconds and
peak [GiB], the load average (the machine may be shared: compare CPU seconds), the
eigensolver that ``auto`` took, and PARDISO's own figures of the factor (its analysis and
factorisation seconds apart, ordering, nnz(L), Mflop, memory estimate). ``GEARFRAME_EIGENSOLVER=arpack``
(or ``block``) before the command chooses the eigensolver. ``--save FILE`` (before the command's
arguments) also writes the command's JSON output to FILE, to diff the results of two versions.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import contextlib  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402


def rss_gib() -> float:
    with open("/proc/self/status", encoding="ascii") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 2**20
    return float("nan")


def main(argv: list[str]) -> None:
    save = None
    if argv[:1] == ["--save"]:
        save, argv = argv[1], argv[2:]
    import gearframe as gf
    import gearframe.pipeline as pipeline
    import gearframe.serialise as serialise
    import gearframe.solvers.modal as modal
    from gearframe.cli import main as cli_main

    peak = [0.0]
    phases: list[dict] = []
    extra: dict = {"loadavg_start": os.getloadavg()[0]}
    t0, c0 = time.perf_counter(), time.process_time()

    def sample():
        while True:
            peak[0] = max(peak[0], rss_gib())
            time.sleep(0.05)

    threading.Thread(target=sample, daemon=True).start()
    state = {"name": "start-up", "t": 0.0, "c": 0.0}

    def enter(name):
        now, cpu = time.perf_counter() - t0, time.process_time() - c0
        phases.append({"phase": state["name"], "seconds": round(now - state["t"], 2),
                       "cpu_seconds": round(cpu - state["c"], 2), "peak_gib": round(max(peak[0], rss_gib()), 2)})
        state.update(name=name, t=now, c=cpu)
        peak[0] = rss_gib()

    def wrap(mod, attr, name, after):
        f = getattr(mod, attr)

        def g(*a, **k):
            enter(name)
            try:
                out = f(*a, **k)
            finally:
                enter(after)
            if attr == "factorise":  # its stats dict (not the factor: the command releases that) is read at the end
                extra["factor"] = {"name": out.name, "precision": getattr(out, "precision", "double")}
                factor_stats.append(getattr(out, "stats", {}))
                extra["eigensolver"] = modal.resolve_eigensolver(None, out.n)
            return out
        setattr(mod, attr, g)

    factor_stats: list[dict] = []
    wrap(gf, "build_model", "build (assembly)", "modal set-up")
    wrap(modal, "factorise", "factorisation", "eigensolver")
    wrap(modal, "modal_result", "mode post-processing", "between")
    wrap(pipeline, "run_analysers", "analysers (energy rates)", "between")
    wrap(serialise, "modes_report", "JSON", "output")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        rc = cli_main(["modes", *argv, "--json"])
    enter("end")

    def rounded(v):
        return {k: rounded(x) for k, x in v.items()} if isinstance(v, dict) else round(v, 2) if isinstance(v, float) else v

    for stats in factor_stats[-1:]:  # PARDISO's own figures, the solves and the polish (modal.eigenpairs)
        extra["factor"].update(rounded(stats))
    n_dofs = json.loads(out.getvalue()).get("dofs") if rc == 0 else None
    if save:
        with open(save, "w", encoding="utf-8") as fh:
            fh.write(out.getvalue())
    print(json.dumps({"command": "gearframe modes " + " ".join(argv), "exit": rc, "n_dofs": n_dofs,
                      "blas_threads": int(os.environ["MKL_NUM_THREADS"]), "cpus": os.cpu_count(),
                      **extra, "loadavg_end": os.getloadavg()[0],
                      "phases": [p for p in phases if p["seconds"] > 0 or p["phase"] != "between"],
                      "peak_gib": max(p["peak_gib"] for p in phases)}, indent=1))


if __name__ == "__main__":
    main(sys.argv[1:])
