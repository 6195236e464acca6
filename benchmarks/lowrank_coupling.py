"""The averaging couplings' dense bore blocks in the PARDISO factor of K − σM, and without them.

    python benchmarks/lowrank_coupling.py /tmp/wlow/151/gearbox.yaml /tmp/wlow/277/gearbox.yaml
    python benchmarks/lowrank_coupling.py --together /tmp/wlow/151/gearbox.yaml   # both factors at once

Each gearbox (examples/cad_casing/gearbox.yaml on a housing.msh of make_housing.py) ties its
bearings to the bores by averaging (RBE3-like) couplings, which put a dense block over each
bore's DOFs into K. One process, one MKL thread; per model: the factor of K − σM as the modal
solver made it before (``factorise(K − SHIFT·M, "pardiso")``), then the one of
A0 = K0 − σM without the blocks with the exact Woodbury correction
(gearframe.linalg.lowrank.factorise_shifted, what the modal solver now does): PARDISO's
nnz(L), Mflop and memory estimate, the analysis and factor CPU seconds, the Woodbury set-up
(Z = A0⁻¹W, r columns), the CPU seconds of a solve of a block of 16 right sides (median of
5) and of the same block on A0's factor alone (the difference: the Woodbury correction), the
factorisations made twice each, interleaved, the least CPU seconds kept; the largest relative difference of the two solutions and both residuals
‖A x − b‖/‖b‖, and the process's peak RSS in each phase. The machine may be shared: CPU
seconds compare. With ``--together`` the two factors are also held at once and their solves
(1, 16 and 64 columns, and A0's alone) interleaved one by one, eight times: a load that
changes during the run then falls on all alike. Prints one JSON document
(benchmarks/lowrank_coupling.json: 151k with ``--together``, 277k without).
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pardiso_memory import Peak  # noqa: E402 - the sampled peak RSS

#: factorisations of each kind, interleaved; CPU seconds are the least of them
REPEAT = 2
KEYS = ("factor_nnz", "factor_mflop", "memory_estimate_bytes", "analysis_cpu_seconds", "factor_cpu_seconds",
        "lowrank_rank", "lowrank_setup_cpu_seconds", "lowrank_bytes")


def block_cpu(factor, B, repeat: int = 5) -> tuple[float, np.ndarray]:
    """Median CPU seconds of ``factor.solve(B)`` and its result."""
    times = []
    for _ in range(repeat):
        t = time.process_time()
        X = factor.solve(B)
        times.append(time.process_time() - t)
    return float(np.median(times)), X


def run(path: str, peak: Peak, together: bool = False) -> dict:
    import gearframe as gf  # noqa: PLC0415
    from gearframe.linalg import factorise  # noqa: PLC0415
    from gearframe.linalg.lowrank import factorise_shifted  # noqa: PLC0415
    from gearframe.solvers.modal import SHIFT  # noqa: PLC0415

    t = time.process_time()
    model = gf.build_model(path)
    K, M, split = model.K, model.M, model.K_lowrank
    out = {"config": path, "n_dofs": model.n_dofs, "K_nnz": int(K.nnz), "build_cpu_seconds": round(time.process_time() - t, 1),
           "couplings": split.G.shape[0] // 6, "block_dofs": int(split.block.size), "split_bytes": split.nbytes(),
           "build_peak_gib": peak.reset()}
    A = K - SHIFT * M
    B = np.random.default_rng(1).standard_normal((model.n_dofs, 16))
    rows = {"with_cliques": {}, "split_woodbury": {}}
    for rep in range(REPEAT):  # interleaved: a load that changes during the run falls on both
        for name in rows:
            factor = (factorise(K - SHIFT * M, "pardiso") if name == "with_cliques"
                      else factorise_shifted(K, M, SHIFT, split, "pardiso"))
            row = rows[name]
            for k in KEYS:
                if k in factor.stats:
                    v = factor.stats[k]
                    row[k] = min(row.get(k, v), v) if k.endswith("seconds") else v  # the least of the repeats
            t, X = block_cpu(factor, B)
            row["solve16_cpu_seconds"] = min(row.get("solve16_cpu_seconds", t), t)
            if name == "split_woodbury":  # the correction alone: the same block on A0's factor
                t0, _ = block_cpu(factor.keep[0], B)
                row["a0_solve16_cpu_seconds"] = min(row.get("a0_solve16_cpu_seconds", t0), t0)
            if rep == 0:
                row["residual"] = float(np.linalg.norm(A @ X - B) / np.linalg.norm(B))
                row["X"] = X
            row["peak_gib"] = max(row.get("peak_gib", 0.0), peak.reset())
            factor.release()
            del factor
    X, Y = rows["with_cliques"].pop("X"), rows["split_woodbury"].pop("X")
    out.update(rows)
    out["max_rel_difference"] = float(np.abs(X - Y).max() / np.abs(X).max())
    w = rows["split_woodbury"]
    w["correction16_cpu_seconds"] = round(w["solve16_cpu_seconds"] - w["a0_solve16_cpu_seconds"], 4)
    if together:  # both factors at once (twice the factor memory): solves interleaved one by one
        full = factorise(K - SHIFT * M, "pardiso")
        low = factorise_shifted(K, M, SHIFT, split, "pardiso")
        table = {}
        rng = np.random.default_rng(2)
        for k in (1, 16, 64):
            Bk = rng.standard_normal((model.n_dofs, k)) if k > 1 else rng.standard_normal(model.n_dofs)
            times = {"with_cliques": [], "a0_alone": [], "split_woodbury": []}
            for _ in range(8):
                for name, f in zip(times, (full, low.keep[0], low)):
                    t = time.process_time()
                    f.solve(Bk)
                    times[name].append(time.process_time() - t)
            table[str(k)] = {n: {"min": round(min(v), 4), "median": round(float(np.median(v)), 4)} for n, v in times.items()}
        out["interleaved_solve_cpu_seconds"] = table
        out["interleaved_peak_gib"] = peak.reset()
        full.release()
        low.release()
    w, c = rows["split_woodbury"], rows["with_cliques"]
    out["ratios"] = {k: round(w[k] / c[k], 3) for k in ("factor_nnz", "factor_mflop", "memory_estimate_bytes",
                                                          "factor_cpu_seconds", "solve16_cpu_seconds") if c.get(k)}
    return out


def main(argv: list[str]) -> None:
    together = "--together" in argv  # also both factors held at once, solves interleaved (1, 16, 64 columns)
    argv = [a for a in argv if a != "--together"]
    peak = Peak()
    runs = [run(p, peak, together) for p in argv]
    print(json.dumps({"command": "python benchmarks/lowrank_coupling.py " + " ".join(argv),
                      "blas_threads": 1, "load_average": os.getloadavg()[0], "runs": runs}, indent=1))


if __name__ == "__main__":
    main(sys.argv[1:])
