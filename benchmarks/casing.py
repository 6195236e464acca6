"""Benchmarks of the casing: shell box, CAD tet10 housing per factorisation, Craig–Bampton.

Default: a free closed box of shells, first 30 elastic modes.

Prints one JSON document: for meshes of about 10k, 50k and 200k DOF, the DOFs,
assembly seconds (mesh read + element matrices + sparse assembly), modal seconds
(36 modes: 6 rigid + 30 elastic), peak memory, and — where CalculiX (`ccx`) is on the
PATH — CalculiX's wall time for the same mesh (S4 shells, *FREQUENCY 36), the ratio
and the first elastic frequencies of both. One BLAS/OpenMP thread for both codes.
Each size runs in its own process so that its peak memory is its own.

    python benchmarks/casing.py [--sizes 10000 50000 200000] [--ccx-max-dofs 60000]

``--tet10 SIZE_MM …``: the CAD housing of examples/cad_casing meshed by gmsh at each element
size (15 mm: 103k DOF, 8.6 mm: 277k, 5.2 mm: 970k), feet clamped, the first ``--modes``
(100) modes with each factorisation of ``--factorisations`` in its own process: DOFs, mesh
read + assembly seconds, modal seconds, peak RSS; SuperLU only up to ``--superlu-max-dofs``.
Where CalculiX is installed (and the mesh has at most ``--ccx-max-dofs``), C3D10 on the same
mesh and modes (*FREQUENCY, feet clamped) with the time ratio gearframe / CalculiX. Saved:
casing_tet10_100k.json, casing_tet10_300k.json, casing_tet10_970k.json. The 1M-DOF housing goes through the same
path, one factorisation at a time (gmsh needed, as in /work/venv; the mesh is reused from
``--mesh-dir``):

    python benchmarks/casing.py --tet10 5.2 --factorisations pardiso --mesh-dir /tmp/casing_bench

(188,807 tet10, 970,182 DOF), saved as casing_tet10_970k.json: mesh read + assembly 39 s, 100
modes 467 s (PARDISO analysis and factor, then Lanczos), peak 13.8 GiB; first modes 722.35,
888.99, 1266.77 Hz, the same as benchmarks/casing_1m.py's phase-by-phase run on that mesh
(casing_tet10_1M.json: assembly 29 s, analysis 13 s, factor 59 s, Lanczos 350 s, 13.8 GiB).
The assembly guard lets it through (its estimate, 48 B per element-matrix entry, is 7.6 GiB);
nothing guards the factorisation's memory.

``--slepc``: the SLEPc plugin (plugins/gearframe-slepc) against the built-in solver on the
CAD gearbox (examples/cad_casing/gearbox.yaml, 63k DOF): ``gearframe modes CONFIG --fmax 3000
--json`` with the built-in solver, then ``--solver slepc`` under ``mpirun -n 1`` and ``-n 2``,
each in its own process(es), ``--repeat`` times: wall time of the whole command, per MPI
process the model build, the modal solve (the solver's own ``seconds["modal"]``) and the peak
RSS, the number of modes and the largest relative frequency difference to the built-in
solver; the CPU count and load average (the machine may be shared). Without petsc4py/slepc4py,
the plugin or mpirun it prints ``"skipped"`` and the reason. Needs a Python with
slepc4py (see the plugin's README); this checkout's gearframe and plugin go first on the
children's PYTHONPATH. Saved: casing_slepc.json, by

    PETSC_DIR=… SLEPC_DIR=… /work/venv-slepc/bin/python benchmarks/casing.py --slepc --repeat 5

``--summary [JSON …]``: the saved documents (default benchmarks/casing*.json) in one, with a
table of one row per case and solver (DOFs, seconds, peak RSS).

``--quadratic``: accuracy per DOF of the shells on the paper's free box (450 × 280 × 160 mm,
10 mm steel), first ten elastic modes against 10 mm quad9 (117k DOF): structured linear quads
(consistent and lumped mass) at half of each size, so about as many DOFs as quad9 at it, and
quad9, gmsh's second-order quad9, quad8 and triangle6 meshes
(tests/data/make_quadratic_boxes.py; gmsh needed) at ``--quadratic-sizes`` (default 40 and
20 mm), and — where CalculiX is installed — CalculiX's S8R (its shells expanded to C3D20R)
on the gmsh quad8 meshes: DOFs, seconds, largest and fifth-mode error. Saved:
casing_quadratic_shells.json.

``--craig-bampton``: the paper's gearbox with the elastic casing (examples/rigaud_sabot/
elastic_casing.yaml), modes to 5 kHz at sweep points of the Fig. 6 map (all four bearings'
radial stiffness): the full model per point against the Craig–Bampton casing (first point
with the reduction built, then per point with it read back), the speed-up per point after
the first, and the largest frequency difference below 5 kHz.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import re  # noqa: E402
import resource  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

BOX = ((0.0, 0.0, 0.0), (0.45, 0.28, 0.16))
AREA = 2 * (0.45 * 0.28 + 0.45 * 0.16 + 0.28 * 0.16)
N_MODES = 36


def element_size(dofs: int) -> float:
    return float(np.sqrt(AREA * 6 / dofs))


def write_ccx(mesh, path: Path) -> None:
    q = mesh.cells_dict["quad"]
    with open(path, "w") as f:
        f.write("*NODE\n")
        f.writelines(f"{i + 1},{p[0]:.9g},{p[1]:.9g},{p[2]:.9g}\n" for i, p in enumerate(mesh.points))
        f.write("*ELEMENT,TYPE=S4,ELSET=WALLS\n")
        f.writelines(f"{i + 1}," + ",".join(str(x + 1) for x in c) + "\n" for i, c in enumerate(q))
        f.write("*MATERIAL,NAME=STEEL\n*ELASTIC\n2.1e11,0.3\n*DENSITY\n7800\n"
                "*SHELL SECTION,ELSET=WALLS,MATERIAL=STEEL\n0.01\n"
                f"*STEP\n*FREQUENCY\n{N_MODES}\n*END STEP\n")


#: CPU seconds (user + system) of the last CalculiX run: the machine may be shared, CPU is what compares
CCX_CPU = {"seconds": float("nan")}


def children_cpu() -> float:
    """User + system CPU seconds of this process's finished children."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def ccx_job(folder: Path, job: str, timeout: float | None = None):
    """Run CalculiX on ``folder/job.inp`` (one thread): (wall seconds, the frequencies [Hz] of its .dat);
    its CPU seconds in CCX_CPU."""
    t, c = time.perf_counter(), children_cpu()
    subprocess.run(["ccx", job], cwd=folder, capture_output=True, check=True, timeout=timeout,
                   env={**os.environ, "OMP_NUM_THREADS": "1", "CCX_NPROC_EQUATION_SOLVER": "1"})
    seconds = time.perf_counter() - t
    CCX_CPU["seconds"] = children_cpu() - c
    text = (folder / f"{job}.dat").read_text()
    return seconds, [float(m.group(2)) for m in re.finditer(r"^\s+(\d+)\s+\S+\s+\S+\s+(\S+)\s+\S+\s*$", text, re.M)]


def run_ccx(mesh, folder: Path):
    write_ccx(mesh, folder / "box.inp")
    return ccx_job(folder, "box")


def one(dofs_target: int, ccx_max: int) -> dict:
    import meshio  # noqa: PLC0415

    import gearframe as gf  # noqa: PLC0415
    from gearframe.io.box import box_mesh  # noqa: PLC0415
    from gearframe.linalg import resolve_factorisation  # noqa: PLC0415

    h = element_size(dofs_target)
    mesh = box_mesh(*BOX, h)
    folder = Path(tempfile.mkdtemp())
    meshio.write(folder / "box.msh", mesh, file_format="gmsh22", binary=True)
    cfg = {"materials": {"steel": {"E": 2.1e11, "nu": 0.3, "rho": 7800}},
           "components": {"box": {"type": "casing", "mesh": str(folder / "box.msh"), "material": "steel",
                                  "thickness": 0.01}}}
    t0, c0 = time.perf_counter(), time.process_time()
    model = gf.build_model(cfg)
    t1 = time.perf_counter()
    result = gf.default_registry().solver("modal")().solve(model, fmax=None, n_modes=N_MODES)
    t2, cpu = time.perf_counter(), time.process_time() - c0
    f = result.frequencies_hz
    out = {
        "target_dofs": dofs_target, "element_size_m": h, "nodes": int(len(mesh.points)),
        "quads": int(len(mesh.cells_dict["quad"])), "dofs": int(model.n_dofs),
        "assembly_seconds": t1 - t0, "modal_seconds": t2 - t1, "rigid_body_modes": result.n_rigid,
        "first_elastic_hz": [round(float(x), 2) for x in f[~result.rigid][:5]],
        "factorisation": resolve_factorisation(None),
        "peak_rss_gib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20,
        "cpu_seconds": cpu, "loadavg": os.getloadavg()[0],
    }
    if shutil.which("ccx") and model.n_dofs <= ccx_max:
        secs, freqs = run_ccx(mesh, folder)
        elastic = [x for x in freqs if x > 1.0][:5]
        out.update({"calculix_seconds": secs, "gearframe_over_calculix": (t1 - t0 + t2 - t1) / secs,
                    "calculix_cpu_seconds": CCX_CPU["seconds"], "gearframe_over_calculix_cpu": cpu / CCX_CPU["seconds"],
                    "calculix_first_elastic_hz": elastic})
    shutil.rmtree(folder, ignore_errors=True)
    return out


ROOT = Path(__file__).resolve().parents[1]


def housing_mesh(size_mm: float, folder: Path) -> Path:
    """The example's housing at ``size_mm``, built once per folder (gmsh in a subprocess)."""
    out = folder / f"housing_{size_mm:g}mm.msh"
    if not out.is_file():
        subprocess.run([sys.executable, str(ROOT / "examples" / "cad_casing" / "make_housing.py"), "--size",
                        str(size_mm), "-o", str(out)], check=True, capture_output=True)
    return out


def housing_config(mesh: Path) -> dict:
    return {"materials": {"cast_iron": {"E": 1.1e11, "nu": 0.26, "rho": 7200}},
            "components": {"casing": {"type": "casing", "mesh": str(mesh), "units": "mm", "material": "cast_iron",
                                      "supports": [{"nodes": "feet"}]}}}


def one_tet10(mesh: Path, method: str, n_modes: int) -> dict:
    """One run on the housing: build, then the modal solver's path as ``gearframe modes`` takes it,
    with each phase's wall and CPU seconds and peak RSS (a thread samples VmRSS every 50 ms)."""
    import threading  # noqa: PLC0415

    from modes_memory import rss_gib  # noqa: PLC0415 - the one /proc reader

    import gearframe as gf  # noqa: PLC0415
    import gearframe.solvers.modal as modal  # noqa: PLC0415

    peak = [0.0]

    def sample():
        while True:
            peak[0] = max(peak[0], rss_gib())
            time.sleep(0.05)

    threading.Thread(target=sample, daemon=True).start()
    phases, mark = [], [time.perf_counter(), time.process_time()]

    def close(name):
        now = [time.perf_counter(), time.process_time()]
        phases.append({"phase": name, "seconds": round(now[0] - mark[0], 2), "cpu_seconds": round(now[1] - mark[1], 2),
                       "peak_gib": round(max(peak[0], rss_gib()), 2)})
        mark[:] = now
        peak[0] = rss_gib()

    factor = {}
    real = modal.factorise

    def factorise(*args, **kwargs):
        close("modal set-up")
        out = real(*args, **kwargs)
        close("factorisation")
        factor["out"] = out
        return out

    modal.factorise = factorise
    t0, c0 = time.perf_counter(), time.process_time()
    model = gf.build_model(housing_config(mesh))
    close("build (mesh read + assembly)")
    t1, c1 = time.perf_counter(), time.process_time()
    result = gf.default_registry().solver("modal")().solve(model, fmax=None, n_modes=n_modes, factorisation=method)
    close("eigensolver + mode post-processing")
    t2, c2 = time.perf_counter(), time.process_time()
    f = result.frequencies_hz
    made = factor.get("out")
    stats = {k: (round(v, 2) if isinstance(v, float) else v) for k, v in getattr(made, "stats", {}).items()
             if k != "eigen"}
    eigen = {k: (round(v, 2) if isinstance(v, float) else v) for k, v in getattr(made, "stats", {}).get("eigen", {}).items()}
    return {"factorisation": method, "eigensolver": modal.resolve_eigensolver(None, model.n_dofs),
            "precision": getattr(made, "precision", "double"), "dofs": int(model.n_dofs),
            "assembly_seconds": round(t1 - t0, 2), "modal_seconds": round(t2 - t1, 2),
            "assembly_cpu_seconds": round(c1 - c0, 2), "modal_cpu_seconds": round(c2 - c1, 2),
            "peak_rss_gib": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20, 2),
            "phases": phases, "factor": stats, "eigen": eigen,
            "loadavg": os.getloadavg()[0], "first_hz": [round(float(x), 2) for x in f[:5]],
            "last_hz": round(float(f[-1]), 2), "hz": [float(x) for x in f]}


def write_ccx_tet10(mesh_path: Path, path: Path, n_modes: int) -> None:
    """CalculiX input: C3D10 (node order = VTK's tetra10), feet clamped, *FREQUENCY n_modes."""
    import meshio  # noqa: PLC0415

    m = meshio.read(str(mesh_path))
    pts = m.points * 1e-3
    tets = np.vstack([c.data for c in m.cells if c.type == "tetra10"])
    used = np.unique(tets)
    feet = np.unique(np.concatenate([m.cells[b].data.ravel() for b, idx in enumerate(m.cell_sets["feet"])
                                     if idx is not None and len(idx)]))
    with open(path, "w") as f:
        f.write("*NODE\n")
        f.writelines(f"{i + 1},{pts[i, 0]:.9g},{pts[i, 1]:.9g},{pts[i, 2]:.9g}\n" for i in used)
        f.write("*ELEMENT,TYPE=C3D10,ELSET=HOUSING\n")
        f.writelines(f"{e + 1}," + ",".join(str(x + 1) for x in c) + "\n" for e, c in enumerate(tets))
        f.write("*NSET,NSET=FEET\n")
        f.writelines(f"{i + 1},\n" for i in feet)
        f.write("*BOUNDARY\nFEET,1,3\n*MATERIAL,NAME=IRON\n*ELASTIC\n1.1e11,0.26\n*DENSITY\n7200\n"
                "*SOLID SECTION,ELSET=HOUSING,MATERIAL=IRON\n"
                f"*STEP\n*FREQUENCY,SOLVER=SPOOLES\n{n_modes}\n*END STEP\n")


def run_ccx_tet10(mesh_path: Path, n_modes: int, timeout: float):
    folder = Path(tempfile.mkdtemp())
    write_ccx_tet10(mesh_path, folder / "housing.inp", n_modes)
    try:
        seconds, freqs = ccx_job(folder, "housing", timeout)
    except subprocess.TimeoutExpired:
        shutil.rmtree(folder, ignore_errors=True)
        return None, [], f"timed out after {timeout:g} s"
    shutil.rmtree(folder, ignore_errors=True)
    return seconds, freqs, None


def tet10_rows(a) -> list[dict]:
    folder = Path(a.mesh_dir or tempfile.mkdtemp())
    folder.mkdir(parents=True, exist_ok=True)
    rows = []
    for size in a.tet10:
        mesh = housing_mesh(size, folder)
        row = {"size_mm": size, "runs": []}
        for method, eig, prec in [(m, e, p) for m in a.factorisations for e in a.eigensolvers for p in a.precisions]:
            p = subprocess.run([sys.executable, __file__, "--one-tet10", str(mesh), method, str(a.modes)],
                               capture_output=True, text=True,
                               env={**os.environ, "GEARFRAME_EIGENSOLVER": eig, "GEARFRAME_FACTOR_PRECISION": prec})
            if p.returncode:
                row["runs"].append({"factorisation": method, "error": (p.stderr.strip().splitlines() or ["?"])[-1]})
                continue
            run = json.loads(p.stdout.strip().splitlines()[-1])
            row["dofs"] = run["dofs"]
            row["runs"].append(run)
            # SuperLU is only run on meshes small enough for it (its fill runs away)
            if row["dofs"] > a.superlu_max_dofs and "superlu" in a.factorisations:
                a.factorisations = [m for m in a.factorisations if m != "superlu"]
        ok = [r for r in row["runs"] if "error" not in r]
        if len(ok) > 1:  # each run against the first (today's method when it is listed first), same session
            ref = ok[0]
            for r in ok[1:]:
                f, fr = np.array(r["hz"]), np.array(ref["hz"])
                r["against_first"] = {
                    "run": f"{ref['factorisation']} + {ref['eigensolver']} ({ref['precision']})",
                    "cpu_ratio": round((r["assembly_cpu_seconds"] + r["modal_cpu_seconds"])
                                       / (ref["assembly_cpu_seconds"] + ref["modal_cpu_seconds"]), 3),
                    "modal_cpu_ratio": round(r["modal_cpu_seconds"] / ref["modal_cpu_seconds"], 3),
                    "wall_ratio": round((r["assembly_seconds"] + r["modal_seconds"])
                                        / (ref["assembly_seconds"] + ref["modal_seconds"]), 3),
                    "peak_ratio": round(r["peak_rss_gib"] / ref["peak_rss_gib"], 3),
                    "max_rel_freq_diff": float(np.max(np.abs(f - fr) / fr)) if len(f) == len(fr) else None}
        if shutil.which("ccx") and row.get("dofs", 0) <= a.ccx_max_dofs:
            secs, freqs, err = run_ccx_tet10(mesh, a.modes, a.ccx_timeout)
            if err:
                row["calculix_error"] = err
            else:
                best = min((r for r in row["runs"] if "error" not in r),
                           key=lambda r: r["assembly_seconds"] + r["modal_seconds"], default=None)
                row["calculix_seconds"] = round(secs, 2)
                row["calculix_cpu_seconds"] = round(CCX_CPU["seconds"], 2)
                row["calculix_first_hz"] = [round(x, 2) for x in freqs[:5]]
                if best is not None:
                    row["gearframe_over_calculix"] = round((best["assembly_seconds"] + best["modal_seconds"]) / secs, 3)
                    row["gearframe_over_calculix_cpu"] = round(
                        (best["assembly_cpu_seconds"] + best["modal_cpu_seconds"]) / CCX_CPU["seconds"], 3)
                    row["gearframe_best"] = best["factorisation"]
        rows.append(row)
    return rows


def craig_bampton_row(points: int) -> dict:
    import copy  # noqa: PLC0415

    import yaml  # noqa: PLC0415

    import gearframe as gf  # noqa: PLC0415
    from gearframe.assembly import ContributionCache  # noqa: PLC0415

    src = ROOT / "examples" / "rigaud_sabot" / "elastic_casing.yaml"
    raw = yaml.safe_load(src.read_text())
    raw["components"]["casing"]["mesh"] = str(src.parent / "casing.msh")
    values = np.logspace(8, 10, points)

    def point(base, k, cache):
        cfg = copy.deepcopy(base)
        for b in ("bearing_in_1", "bearing_in_2", "bearing_out_1", "bearing_out_2"):
            cfg["components"][b]["radial"] = float(values[k])
        t = time.perf_counter()
        res = gf.modes(gf.build_model(cfg, cache=cache), fmax=5000.0)
        return time.perf_counter() - t, res.frequencies_hz

    folder = Path(tempfile.mkdtemp())
    reduced = copy.deepcopy(raw)
    reduced["components"]["casing"]["reduce"] = {"method": "craig_bampton", "cache": str(folder)}
    full_cache, cb_cache = ContributionCache(), ContributionCache()
    full = [point(raw, k, full_cache) for k in range(points)]
    cb = [point(reduced, k, cb_cache) for k in range(points)]
    shutil.rmtree(folder, ignore_errors=True)
    err = max(float(np.max(np.abs(c[1] - f[1])[f[1] > 1] / f[1][f[1] > 1])) if len(c[1]) == len(f[1]) else np.inf
              for f, c in zip(full, cb))
    full_per = float(np.mean([t for t, _ in full[1:]]))
    cb_per = float(np.mean([t for t, _ in cb[1:]]))
    return {"config": "examples/rigaud_sabot/elastic_casing.yaml", "fmax_hz": 5000.0, "points": points,
            "full_first_seconds": round(full[0][0], 3), "full_per_point_seconds": round(full_per, 3),
            "cb_first_seconds_with_reduction": round(cb[0][0], 3), "cb_per_point_seconds": round(cb_per, 4),
            "speed_up_per_point_after_first": round(full_per / cb_per, 1),
            "max_relative_frequency_difference": err if np.isfinite(err) else None,
            "mode_counts_equal": all(len(c[1]) == len(f[1]) for f, c in zip(full, cb))}


# --- --slepc: the SLEPc plugin against the built-in solver, each run the real CLI in its own process ---

CAD_CONFIG = ROOT / "examples" / "cad_casing" / "gearbox.yaml"
TIMING_TAG = "casing-benchmark-timing "  # the line each process of a --timed-cli run writes on stderr
SLEPC_FILES = (ROOT, ROOT / "plugins" / "gearframe-slepc")  # this checkout's gearframe and plugin come first


def timed_cli(argv: list[str]) -> int:
    """``gearframe`` (gearframe.cli.main) on ``argv``, then one stderr line of timings for this process.

    The model build, ``gearframe.modes`` (solve + modal analysers) and the modal solver's own
    ``seconds["modal"]`` are timed by wrapping them; the command itself runs unchanged.
    """
    import gearframe
    import gearframe.cli
    import gearframe.solvers.modal as modal

    times = {}

    def timed(name, fn):
        def wrapper(*args, **kwargs):
            t = time.perf_counter()
            out = fn(*args, **kwargs)
            times[name] = round(times.get(name, 0.0) + time.perf_counter() - t, 3)
            return out
        return wrapper

    # every modal solver ends in modal_result (the built-in directly, a plugin through
    # ModalSolver.result, which imports it at the call): the solve's own seconds["modal"]
    result = modal.modal_result

    def result_timed(*args, **kwargs):
        res = result(*args, **kwargs)
        times["modal_solve_seconds"] = round(res.seconds["modal"], 3)
        return res

    gearframe.build_model = timed("build_model_seconds", gearframe.build_model)
    gearframe.modes = timed("modes_seconds", gearframe.modes)
    modal.modal_result = result_timed
    rc = gearframe.cli.main(argv)
    rank = int(os.environ.get("OMPI_COMM_WORLD_RANK", os.environ.get("PMI_RANK", "0")))
    use = resource.getrusage(resource.RUSAGE_SELF)
    sys.stderr.write(TIMING_TAG + json.dumps({"rank": rank, **times, "cpu_seconds": round(use.ru_utime + use.ru_stime, 2),
                                              "peak_rss_gib": round(use.ru_maxrss / 2**20, 3)}) + "\n")
    sys.stderr.flush()
    return rc


def child_env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([*map(str, SLEPC_FILES), *filter(None, [env.get("PYTHONPATH")])])
    return env


def slepc_probe() -> dict:
    """What the SLEPc runs need, asked of a child process (importing petsc4py here would start MPI)."""
    code = ("import json, gearframe, gearframe.registry as r\n"
            "out = {'gearframe': gearframe.__file__}\n"
            "try:\n"
            "    import petsc4py, slepc4py\n"
            "    out.update(petsc4py=petsc4py.__version__, slepc4py=slepc4py.__version__)\n"
            "except ImportError as e:\n"
            "    out['missing'] = f'petsc4py/slepc4py do not import ({e})'\n"
            "try:\n"
            "    cls = r.default_registry().solver('slepc')\n"
            "    out['plugin'] = __import__(cls.__module__).__file__\n"
            "except Exception as e:\n"
            "    out.setdefault('missing', f'the gearframe-slepc plugin is not installed ({e})')\n"
            "from gearframe.solvers.modal import resolve_factorisation\n"
            "out['builtin_factorisation'] = resolve_factorisation()\n"
            "print(json.dumps(out))\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=child_env(), timeout=300)
    if p.returncode:
        return {"missing": "the probe failed: " + ((p.stderr.strip().splitlines() or ["?"])[-1])}
    return json.loads(p.stdout.strip().splitlines()[-1])


def mpirun_command(n: int) -> list[str] | None:
    exe = shutil.which("mpirun")
    if exe is None:
        return None
    v = subprocess.run([exe, "--version"], capture_output=True, text=True).stdout
    cmd = [exe, "-n", str(n)]
    if "Open MPI" in v or "OpenRTE" in v:
        cmd.append("--oversubscribe")  # a container may count fewer slots than cores
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            cmd.append("--allow-run-as-root")
    return cmd


def cli_run(label: str, launcher: list[str], cli_args: list[str]) -> dict:
    """One --slepc command, ``launcher python casing.py --timed-cli modes …``; :func:`cli_repeat` runs it."""
    shown = [os.path.basename(launcher[0]), *launcher[1:]] if launcher else []
    return {"run": label, "command": " ".join([*shown, "gearframe", *cli_args]),
            "_cmd": [*launcher, sys.executable, str(Path(__file__).resolve()), "--timed-cli", *cli_args],
            "wall_seconds": [], "load_average_1min_at_start": [], "processes": [], "_f": []}


def cli_repeat(run: dict) -> None:
    """Run ``run``'s command once more: the wall time of the whole command (launcher included),
    each process's timings, CPU seconds and peak RSS, and the frequencies it printed."""
    if "error" in run:
        return
    run["load_average_1min_at_start"].append(round(os.getloadavg()[0], 2))
    t = time.perf_counter()
    p = subprocess.run(run["_cmd"], capture_output=True, text=True, env=child_env(), cwd=ROOT)
    wall = time.perf_counter() - t
    if p.returncode:
        lines = [x for x in p.stderr.strip().splitlines() if not x.startswith(TIMING_TAG)]
        run["error"] = (lines or ["?"])[-1]
        return
    run["wall_seconds"].append(round(wall, 2))
    run["processes"].append(sorted((json.loads(x[len(TIMING_TAG):]) for x in p.stderr.splitlines()
                                    if x.startswith(TIMING_TAG)), key=lambda r: r["rank"]))
    report = json.loads(p.stdout)
    run["_f"].append(np.array([m["frequency_hz"] for m in report["modes"]]))
    run.update({"dofs": report["dofs"], "rigid_body_modes": report["rigid_body_modes"]})


def cli_finish(run: dict, ref: dict | None) -> dict:
    """Best times, and the modes against the built-in run ``ref`` (every repetition's)."""
    run.pop("_cmd")
    fs = run.pop("_f")
    if "error" in run or not fs:
        return run
    solve = [max(p.get("modal_solve_seconds", 0.0) for p in ps) for ps in run["processes"]]  # the slowest process
    run.update({"best_wall_seconds": min(run["wall_seconds"]), "median_wall_seconds": float(np.median(run["wall_seconds"])),
                "best_modal_solve_seconds": min(solve), "median_modal_solve_seconds": float(np.median(solve)),
                "peak_rss_gib_per_process": max(p["peak_rss_gib"] for ps in run["processes"] for p in ps)})
    run["modes"] = len(fs[0])
    run["frequencies_hz"] = [round(float(x), 4) for x in fs[0]]
    if ref is None:
        return run
    f0 = ref["_f"][0]
    run["mode_count_equal"] = all(len(f) == len(f0) for f in fs)
    diffs = []
    for f in fs:
        k = min(len(f), len(f0))
        el = f0[:k] > 0
        if el.any():
            diffs.append(float(np.max(np.abs(f[:k] - f0[:k])[el] / f0[:k][el])))
    run["max_relative_frequency_difference"] = max(diffs) if diffs else None
    return run


def slepc_doc(a) -> dict:
    doc = {"config": str(CAD_CONFIG.relative_to(ROOT)), "fmax_hz": a.fmax, "repeat": a.repeat,
           "cpu_count": os.cpu_count(), "load_average_before": [round(x, 2) for x in os.getloadavg()],
           "blas_threads": 1, "python": sys.executable,
           "how": "each command runs as `[mpirun -n N …] python benchmarks/casing.py --timed-cli <its gearframe "
                  "arguments>`: gearframe.cli.main unchanged, with build_model, gearframe.modes and the modal "
                  "solver's solve timed in every process; wall_seconds is the whole command, launcher included"}
    try:
        doc["cpus_usable"] = len(os.sched_getaffinity(0))
    except AttributeError:
        pass
    probe = slepc_probe()
    doc.update({k: v for k, v in probe.items() if k != "missing"})
    if "missing" in probe:
        doc["skipped"] = probe["missing"]
        return doc
    launchers = {n: mpirun_command(n) for n in a.processes}
    if None in launchers.values():
        doc["skipped"] = "mpirun is not on the PATH"
        return doc
    cli_args = ["modes", doc["config"], "--fmax", f"{a.fmax:g}", "--json"]  # run in ROOT
    runs = [cli_run("builtin", [], cli_args)]
    runs += [cli_run(f"slepc_mpi{n}", launcher, [*cli_args, "--solver", "slepc"]) for n, launcher in launchers.items()]
    for _ in range(a.repeat):  # interleaved, so that a change of load on a shared machine hits every run alike
        for r in runs:
            cli_repeat(r)
    ref = runs[0] if runs[0]["_f"] else None
    for r in runs[1:]:
        cli_finish(r, ref)
    cli_finish(runs[0], None)
    base = runs[0]
    for r in runs[1:]:
        if "best_wall_seconds" in r and "best_wall_seconds" in base and r["best_modal_solve_seconds"] > 0:
            r["speed_up_over_builtin"] = {f"{w}_{k}": round(base[f"{w}_{k}_seconds"] / r[f"{w}_{k}_seconds"], 2)
                                          for w in ("best", "median") for k in ("wall", "modal_solve")}
    doc["runs"] = runs
    doc["load_average_after"] = [round(x, 2) for x in os.getloadavg()]
    return doc


def summary_rows(name: str, doc: dict) -> list[dict]:
    """One row per (case, solver) of a saved casing benchmark document, whichever mode wrote it."""
    rows = []
    for row in doc.get("tet10", []):  # --tet10
        for r in row["runs"]:
            if "error" not in r:
                rows.append({"file": name, "case": f"tet10 housing {row['size_mm']:g} mm", "dofs": r["dofs"],
                             "solver": r["factorisation"] + (f" + {r['eigensolver']}" if "eigensolver" in r else ""),
                             "assembly_seconds": r["assembly_seconds"],
                             "modal_seconds": r["modal_seconds"], "peak_rss_gib": r["peak_rss_gib"]})
        if "calculix_seconds" in row:
            rows.append({"file": name, "case": f"tet10 housing {row['size_mm']:g} mm", "dofs": row.get("dofs"),
                         "solver": "calculix", "total_seconds": row["calculix_seconds"]})
    if "pardiso_factor_seconds" in doc:  # benchmarks/casing_1m.py
        size = re.search(r"--size (\S+?):", doc.get("mesh", ""))
        rows.append({"file": name, "case": f"tet10 housing {size.group(1)} mm" if size else "tet10 housing",
                     "dofs": doc["dofs"],
                     "solver": "pardiso (casing_1m.py)", "assembly_seconds": doc["assembly_seconds"],
                     "modal_seconds": round(doc["pardiso_analysis_seconds"] + doc["pardiso_factor_seconds"]
                                            + doc.get("eigsh_seconds", 0.0), 2),
                     "peak_rss_gib": doc["peak_rss_gib"]})
    for r in doc.get("runs", []):  # --slepc
        if "best_wall_seconds" in r:
            best = r["processes"][r["wall_seconds"].index(r["best_wall_seconds"])]
            rows.append({"file": name, "case": doc["config"], "dofs": r["dofs"], "solver": r["run"],
                         "processes": len(best), "total_seconds": r["best_wall_seconds"],
                         "modal_seconds": max(p.get("modal_solve_seconds", 0.0) for p in best),
                         "peak_rss_gib": [p["peak_rss_gib"] for p in best],
                         "max_relative_frequency_difference": r.get("max_relative_frequency_difference")})
    for r in doc.get("rows", []):  # --quadratic
        if "dofs" in r:
            rows.append({"file": name, "case": f"shell box: {r['mesh']}", "dofs": r["dofs"], "solver": "modal",
                         "total_seconds": r["seconds"], "max_error": r["max_error"]})
    for r in doc.get("sizes", []):  # the shell box (default mode)
        rows.append({"file": name, "case": "shell box", "dofs": r["dofs"], "solver": r["factorisation"],
                     "assembly_seconds": r["assembly_seconds"], "modal_seconds": r["modal_seconds"],
                     "peak_rss_gib": r["peak_rss_gib"]})
    return rows


def summary(files: list[str]) -> dict:
    paths = [Path(f) for f in files] if files else sorted(Path(__file__).resolve().parent.glob("casing*.json"))
    docs, rows = {}, []
    for p in paths:
        doc = json.loads(p.read_text())
        docs[p.name] = doc
        rows += summary_rows(p.name, doc)
    return {"summary_of": [p.name for p in paths], "table": rows, "documents": docs}


def quadratic_doc(sizes) -> dict:
    """Shell accuracy per DOF on the free box (the ``--quadratic`` mode)."""
    import importlib.util

    import meshio

    import gearframe as gf
    from gearframe.io.box import box_mesh

    folder = Path(tempfile.mkdtemp())

    def ours(path, **kw):
        cfg = {"materials": {"steel": {"E": 2.1e11, "nu": 0.3, "rho": 7800}},
               "components": {"box": {"type": "casing", "mesh": str(path), "material": "steel", "thickness": 0.01, **kw}}}
        t = time.perf_counter()
        model = gf.build_model(cfg)
        f = gf.modes(model, n_modes=16).frequencies_hz[6:16]
        return model.n_dofs, time.perf_counter() - t, f

    def structured(h, order, triangles=False):
        path = folder / f"box_{h}_{order}_{triangles}.msh"
        meshio.write(path, box_mesh(BOX[0], BOX[1], h, order=order, triangles=triangles), file_format="gmsh22",
                     binary=True)
        return path

    n_ref, t_ref, ref = ours(structured(0.01, 2))

    def row(label, n, secs, f):
        err = f / ref - 1
        return {"mesh": label, "dofs": int(n), "seconds": round(secs, 2), "max_error": float(np.abs(err).max()),
                "fifth_mode_error": float(err[4]), "elastic_hz": [round(float(x), 2) for x in f]}

    rows = []
    for h in sizes:
        for kw, label in (({"lumped_mass": False}, "linear quads, consistent mass"),
                          ({"lumped_mass": True}, "linear quads, lumped mass (default)")):
            rows.append(row(f"{label}, {h * 500:g} mm", *ours(structured(h / 2, 1), **kw)))  # about quad9's DOFs at h
        rows.append(row(f"quad9 structured, {h * 1e3:g} mm", *ours(structured(h, 2))))
    spec = importlib.util.spec_from_file_location("make_boxes", Path(__file__).parents[1] / "tests" / "data" / "make_quadratic_boxes.py")
    mk = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mk)
    for h in sizes:
        for name, quads, incomplete in (("quad9", True, False), ("quad8", True, True), ("triangle6", False, False)):
            path = folder / f"gmsh_{name}_{h}.msh"
            try:
                mk.write(path, h, quads, incomplete)
            except ImportError:
                rows.append({"mesh": f"gmsh {name}, {h * 1e3:g} mm", "skipped": "gmsh not installed"})
                continue
            rows.append(row(f"gmsh {name}, {h * 1e3:g} mm", *ours(path)))
            if name == "quad8" and shutil.which("ccx"):
                rows.append(row(f"CalculiX S8R on the gmsh quad8, {h * 1e3:g} mm", *ccx_s8r(path, folder)))
    shutil.rmtree(folder, ignore_errors=True)
    return {"reference": {"mesh": "quad9 structured, 10 mm", "dofs": int(n_ref), "seconds": round(t_ref, 2),
                          "elastic_hz": [round(float(x), 2) for x in ref]},
            "calculix": shutil.which("ccx") is not None, "blas_threads": 1, "rows": rows}


def ccx_s8r(path: Path, folder: Path):
    """CalculiX S8R on a quad8 mesh, first 16 modes: (DOFs of its expanded model, seconds, 10 elastic)."""
    import meshio

    m = meshio.read(path)
    q = np.vstack([c.data for c in m.cells if c.type == "quad8"])
    used = np.unique(q)
    idx = np.full(len(m.points), -1)
    idx[used] = np.arange(len(used))
    with open(folder / "s8r.inp", "w") as f:  # meshio's quad8 node order is CalculiX's S8 order
        f.write("*NODE\n")
        f.writelines(f"{i + 1},{p[0]:.9g},{p[1]:.9g},{p[2]:.9g}\n" for i, p in enumerate(m.points[used]))
        f.write("*ELEMENT,TYPE=S8R,ELSET=WALLS\n")
        f.writelines(f"{i + 1}," + ",".join(str(idx[x] + 1) for x in c) + "\n" for i, c in enumerate(q))
        f.write("*MATERIAL,NAME=STEEL\n*ELASTIC\n2.1e11,0.3\n*DENSITY\n7800\n"
                "*SHELL SECTION,ELSET=WALLS,MATERIAL=STEEL\n0.01\n*STEP\n*FREQUENCY\n16\n*END STEP\n")
    secs, freqs = ccx_job(folder, "s8r")
    return 3 * 3 * len(used), secs, np.array(freqs[6:16])  # expanded: three node layers of 3 DOFs


def main():
    if sys.argv[1:2] == ["--timed-cli"]:  # one process of a --slepc run: the gearframe command, timed
        sys.exit(timed_cli(sys.argv[2:]))
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[10_000, 50_000, 200_000])
    ap.add_argument("--ccx-max-dofs", type=int, default=60_000, help="skip CalculiX above this size (it is slow)")
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--tet10", type=float, nargs="+", metavar="SIZE_MM", help="CAD housing meshes at these sizes")
    ap.add_argument("--factorisations", nargs="+", default=["cholmod", "pardiso", "mumps", "superlu"])
    ap.add_argument("--modes", type=int, default=100)
    ap.add_argument("--eigensolvers", nargs="+", default=["auto"], choices=["auto", "arpack", "block"],
                    help="--tet10: each factorisation with each of these (GEARFRAME_EIGENSOLVER)")
    ap.add_argument("--precisions", nargs="+", default=["auto"], choices=["auto", "double", "single"],
                    help="--tet10: each run with each of these factor precisions (GEARFRAME_FACTOR_PRECISION)")
    ap.add_argument("--superlu-max-dofs", type=int, default=150_000)
    ap.add_argument("--ccx-timeout", type=float, default=1800.0)
    ap.add_argument("--mesh-dir", help="keep (and reuse) the gmsh meshes here")
    ap.add_argument("--craig-bampton", action="store_true", help="sweep points with and without the superelement")
    ap.add_argument("--points", type=int, default=5, help="sweep points of --craig-bampton")
    ap.add_argument("--one-tet10", nargs=3, help=argparse.SUPPRESS)
    ap.add_argument("--slepc", action="store_true", help="the SLEPc plugin on 1 and 2 MPI processes against the "
                    "built-in solver on the CAD gearbox (examples/cad_casing/gearbox.yaml)")
    ap.add_argument("--fmax", type=float, default=3000.0, help="modes up to this frequency in --slepc [Hz]")
    ap.add_argument("--processes", type=int, nargs="+", default=[1, 2], help="MPI process counts of --slepc")
    ap.add_argument("--repeat", type=int, default=1, help="runs of each --slepc command (every wall time is kept)")
    ap.add_argument("--quadratic", action="store_true", help="shell accuracy per DOF on the box, linear and quadratic")
    ap.add_argument("--quadratic-sizes", type=float, nargs="+", default=[0.04, 0.02], help="element sizes [m]")
    ap.add_argument("--summary", nargs="*", metavar="JSON",
                    help="collect saved casing benchmark documents (default benchmarks/casing*.json) into one")
    a = ap.parse_args()
    if a.summary is not None:
        print(json.dumps(summary(a.summary), indent=1))
        return
    if a.slepc:
        print(json.dumps(slepc_doc(a), indent=1))
        return
    if a.quadratic:
        print(json.dumps(quadratic_doc(a.quadratic_sizes), indent=1))
        return
    if a.one:
        print(json.dumps(one(a.one, a.ccx_max_dofs)))
        return
    if a.one_tet10:
        print(json.dumps(one_tet10(Path(a.one_tet10[0]), a.one_tet10[1], int(a.one_tet10[2]))))
        return
    if a.tet10 or a.craig_bampton:
        from gearframe.solvers.modal import available_factorisations  # noqa: PLC0415

        doc = {"calculix": shutil.which("ccx") is not None, "blas_threads": 1,
               "installed_factorisations": available_factorisations()}
        if a.tet10:
            a.factorisations = [m for m in a.factorisations if m in doc["installed_factorisations"]]
            doc.update({"modes": a.modes, "tet10": tet10_rows(a)})
        if a.craig_bampton:
            doc["craig_bampton"] = craig_bampton_row(a.points)
        print(json.dumps(doc, indent=1))
        return
    rows = []
    for n in a.sizes:
        p = subprocess.run([sys.executable, __file__, "--one", str(n), "--ccx-max-dofs", str(a.ccx_max_dofs)],
                           capture_output=True, text=True, check=True)
        rows.append(json.loads(p.stdout.strip().splitlines()[-1]))
    print(json.dumps({"calculix": shutil.which("ccx") is not None, "modes": N_MODES, "sizes": rows}, indent=1))


if __name__ == "__main__":
    main()
