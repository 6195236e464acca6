"""The averaging couplings' dense bore blocks in the PARDISO factor of K − σM, and without them.

    python benchmarks/lowrank_coupling.py /tmp/wlow/151/gearbox.yaml /tmp/wlow/277/gearbox.yaml

Each gearbox (examples/cad_casing/gearbox.yaml on a housing.msh of make_housing.py) ties its
bearings to the bores by averaging (RBE3-like) couplings, which put a dense block over each
bore's DOFs into K. One process, one MKL thread; per model: the factor of K − σM as the modal
solver made it before (``factorise(K − SHIFT·M, "pardiso")``), then the one of
A0 = K0 − σM without the blocks with the exact Woodbury correction
(gearframe.linalg.lowrank.factorise_shifted, what the modal solver now does): PARDISO's
nnz(L), Mflop and memory estimate, the analysis and factor CPU seconds, the Woodbury set-up
(Z = A0⁻¹W, r columns), the CPU seconds of a solve of a block of 16 right sides (median of
5), the largest relative difference of the two solutions and both residuals
‖A x − b‖/‖b‖, and the process's peak RSS in each phase. The machine may be shared: CPU
seconds compare. Prints one JSON document (benchmarks/lowrank_coupling.json).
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


def run(path: str, peak: Peak) -> dict:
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
    rows = {}
    full = factorise(K - SHIFT * M, "pardiso")
    rows["with_cliques"] = {k: full.stats[k] for k in KEYS if k in full.stats}
    rows["with_cliques"]["solve16_cpu_seconds"], X = block_cpu(full, B)
    rows["with_cliques"]["residual"] = float(np.linalg.norm(A @ X - B) / np.linalg.norm(B))
    rows["with_cliques"]["peak_gib"] = peak.reset()
    full.release()
    del full
    low = factorise_shifted(K, M, SHIFT, split, "pardiso")
    rows["split_woodbury"] = {k: low.stats[k] for k in KEYS if k in low.stats}
    rows["split_woodbury"]["solve16_cpu_seconds"], Y = block_cpu(low, B)
    rows["split_woodbury"]["residual"] = float(np.linalg.norm(A @ Y - B) / np.linalg.norm(B))
    rows["split_woodbury"]["peak_gib"] = peak.reset()
    low.release()
    out.update(rows)
    out["max_rel_difference"] = float(np.abs(X - Y).max() / np.abs(X).max())
    w, c = rows["split_woodbury"], rows["with_cliques"]
    out["ratios"] = {k: round(w[k] / c[k], 3) for k in ("factor_nnz", "factor_mflop", "memory_estimate_bytes",
                                                          "factor_cpu_seconds", "solve16_cpu_seconds") if c.get(k)}
    return out


def main(argv: list[str]) -> None:
    peak = Peak()
    runs = [run(p, peak) for p in argv]
    print(json.dumps({"command": "python benchmarks/lowrank_coupling.py " + " ".join(argv),
                      "blas_threads": 1, "load_average": os.getloadavg()[0], "runs": runs}, indent=1))


if __name__ == "__main__":
    main(sys.argv[1:])
