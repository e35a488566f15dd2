"""Benchmark: import a folder of 60 mixed user meshes with jobs 1 and 2.

The folder holds the adversarial meshes of ``tests/fixtures/adversarial.py`` (open shell,
overlapping primitives, flipped and mixed normals, duplicate and degenerate faces, 200k faces,
a flat sheet, millimetres, kilometres), 45 meshes of the generated families in four file
formats, and six generated meshes with defects (holes punched, vertices jittered into
self-intersections, two objects overlapping). Each jobs setting imports into a fresh cache;
then every usable object of the jobs=1 run is checked like the generated set (every stable pose
rests in MuJoCo) and in every task (make, reset, a few random steps).

Writes ``benchmarks/results/user_meshes.md`` (command, versions, machine, commit, worker
count, fallback counts, median and max seconds per mesh) and ``user_meshes.json`` (one record
per mesh and jobs setting). Run: ``python benchmarks/user_meshes.py [--timeout 120]``; the
published file was run in a clean ``git archive`` export of the commit it names (``GIT_COMMIT``),
so that uncommitted edits elsewhere in the tree cannot change it.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the adversarial meshes

import numpy as np  # noqa: E402
import trimesh  # noqa: E402
from fixtures.adversarial import EXPECTED, write_adversarial  # noqa: E402

from tactofind_envs.atomic import atomic_write  # noqa: E402
from tactofind_envs.objects.builder.generators import FAMILIES, generate  # noqa: E402
from tactofind_envs.objects.builder.process import manifold_to_trimesh  # noqa: E402
from tactofind_envs.seeds import EVAL_SEED_START  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
FORMATS = (".stl", ".obj", ".ply", ".glb")
TASKS = ("TactoFind/Localize-v1", "TactoFind/Identify-v1", "TactoFind/Grasp-v1",
         "TactoFind/Retrieve-v1")
SEED = EVAL_SEED_START  # meshes for published figures come from the published seeds


def _generated(family: str, seed: int, band: str = "train") -> trimesh.Trimesh:
    return manifold_to_trimesh(generate(family, seed, band)[0])


def build_folder(folder: Path) -> dict[str, dict]:
    """Write the 60 meshes; return name -> {kind, expected} (names as the importer gives)."""
    meta = {}
    for path in write_adversarial(folder):
        meta[f"user_{path.stem}"] = {"kind": "adversarial", "expected": EXPECTED[path.stem]}
    bands = ("train", "train", "train", "val", "test")
    for f_idx, family in enumerate(FAMILIES):
        for k, band in enumerate(bands):
            name = f"{family}_{k}"
            suffix = FORMATS[(f_idx + k) % len(FORMATS)]
            _generated(family, SEED + 100 * f_idx + k, band).export(folder / f"{name}{suffix}")
            meta[f"user_{name}"] = {"kind": "generated", "expected": "imported"}
    rng = np.random.default_rng(SEED)
    for family in ("mug", "bottle"):  # holes: 2 % of the faces removed
        mesh = _generated(family, SEED + 7)
        mesh.update_faces(rng.uniform(size=len(mesh.faces)) > 0.02)
        mesh.export(folder / f"holes_{family}.ply")
        meta[f"user_holes_{family}"] = {"kind": "defect", "expected": "imported"}
    for family in ("cup", "ring"):  # jitter: 0.8 mm noise folds thin walls through each other
        mesh = _generated(family, SEED + 8)
        mesh.vertices += rng.normal(0.0, 0.0008, mesh.vertices.shape)
        mesh.export(folder / f"jitter_{family}.stl")
        meta[f"user_jitter_{family}"] = {"kind": "defect", "expected": "imported"}
    for a, b in (("box", "cone"), ("mug", "prism")):  # overlapping, not united
        one, two = _generated(a, SEED + 9), _generated(b, SEED + 9)
        two.apply_translation((0.03, 0.0, 0.01))
        trimesh.util.concatenate([one, two]).export(folder / f"overlap_{a}_{b}.obj")
        meta[f"user_overlap_{a}_{b}"] = {"kind": "defect", "expected": "imported"}
    return meta


def _run(folder: Path, jobs: int, timeout: float):
    from tactofind_envs.objects.builder.importer import import_folder

    with tempfile.TemporaryDirectory(prefix="tf-bench-cache-") as cache:
        os.environ["TACTOFIND_CACHE"] = cache
        load = os.getloadavg()[0]
        start = time.perf_counter()
        result = import_folder(folder, jobs=jobs, timeout=timeout, progress=True)
        wall = time.perf_counter() - start
        result.load = (round(load, 2), round(os.getloadavg()[0], 2))
        checks = _checks(result.assets) if jobs == 1 else {}
    return result, wall, checks


def _checks(assets) -> dict[str, dict]:
    """Physical checks (every pose rests) and one episode start in every task, per asset."""
    import gymnasium as gym

    import tactofind_envs  # noqa: F401
    from tactofind_envs.objects.builder.settle import settle

    out = {}
    for asset in assets:
        rests = all(settle(asset.build_spec(), p.quat, p.z).rests() for p in asset.stable_poses)
        tasks = {}
        for task in TASKS:
            try:
                env = gym.make(task, object_set=[asset], num_objects=1)
                env.reset(seed=SEED)
                for _ in range(3):
                    _, _, terminated, truncated, _ = env.step(env.action_space.sample())
                    if terminated or truncated:
                        env.reset()
                env.close()
                tasks[task] = "ok"
            except Exception as err:  # recorded, not hidden
                tasks[task] = f"{type(err).__name__}: {err}"
        out[asset.name] = {"rests_in_every_pose": rests, "tasks": tasks,
                           "mass": asset.mass, "poses": len(asset.stable_poses)}
    return out


def _versions() -> dict[str, str]:
    from importlib.metadata import version

    out = {"python": platform.python_version()}
    for pkg in ("numpy", "trimesh", "coacd", "manifold3d", "mujoco", "scipy", "gymnasium"):
        try:
            out[pkg] = version(pkg)
        except Exception:  # noqa: BLE001
            out[pkg] = "?"
    return out


def _machine() -> str:
    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cores = len(os.sched_getaffinity(0))
    return f"{platform.system()} {platform.machine()}, {cpu}, {cores} usable cores"


def _commit() -> str:
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "tactofind_envs/objects",
                                "tests/fixtures", "benchmarks/user_meshes.py"], cwd=ROOT, capture_output=True,
                               text=True).stdout.strip()
        return head + (" (objects/ modified)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):  # a clean export of a commit (git archive)
        return os.environ.get("GIT_COMMIT", "?")


def _summary(result, wall: float) -> dict:
    seconds = [r.seconds for r in result.reports if r.files and r.status != "cached"]
    attempts = [a for r in result.reports for a in r.attempts]
    return {
        "jobs": result.jobs, "meshes": len(result.reports), "wall_s": round(wall, 1),
        "usable": sum(r.usable for r in result.reports),
        "refused": sum(r.status == "refused" for r in result.reports),
        "failed": sum(r.status == "failed" for r in result.reports),
        "methods": result.counts(),
        "fallbacks": sum(r.fallback for r in result.reports),
        "worker_crashes": sum(a["outcome"] == "crashed" for a in attempts),
        "worker_timeouts": sum(a["outcome"] == "timeout" for a in attempts),
        "median_s": round(statistics.median(seconds), 2), "max_s": round(max(seconds), 2),
        "caller_crashes": 0,  # this process survived to write the file
        "load_before_after": list(result.load),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timeout", type=float, default=120.0,
                        help="per-mesh limit (s; default 120, the importer's default)")
    parser.add_argument("--jobs", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--limit", type=int, default=None,
                        help="keep only the first N meshes (a quick smoke run)")
    args = parser.parse_args(argv)
    command = shlex.join([sys.executable.rsplit("/", 1)[-1], *sys.argv])
    with tempfile.TemporaryDirectory(prefix="tf-bench-meshes-") as tmp:
        folder = Path(tmp) / "meshes"
        folder.mkdir()
        meta = build_folder(folder)
        if args.limit is not None:
            for path in sorted(folder.iterdir())[args.limit:]:
                path.unlink()
            meta = {k: v for k, v in meta.items()
                    if any(p.stem == k.removeprefix("user_") for p in folder.iterdir())}
        runs = {}
        for jobs in args.jobs:
            print(f"jobs={jobs}: importing {len(meta)} meshes", flush=True)
            runs[jobs] = _run(folder, jobs, args.timeout)
    records = []
    for jobs, (result, _, checks) in runs.items():
        for r in result.reports:
            records.append({"jobs": jobs, "name": r.name, **meta.get(r.name, {}),
                            "status": r.status, "method": r.method, "faces": r.faces,
                            "parts": r.parts, "seconds": r.seconds, "warnings": r.warnings,
                            "attempts": r.attempts, "reason": r.reason,
                            "checks": checks.get(r.name)})
    summaries = {jobs: _summary(result, wall) for jobs, (result, wall, _) in runs.items()}
    doc = {"command": command, "commit": _commit(), "machine": _machine(),
           "versions": _versions(), "timeout_s": args.timeout, "summaries": summaries,
           "records": records}
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write(args.out / "user_meshes.json", json.dumps(doc, indent=1) + "\n")
    atomic_write(args.out / "user_meshes.md", render(doc, meta))
    print((args.out / "user_meshes.md").read_text())
    return 0


def render(doc: dict, meta: dict) -> str:
    s = doc["summaries"]
    jobs = list(s)
    from tactofind_envs.objects.builder.stages import METHODS

    seen = {m for v in s.values() for m in v["methods"]}
    methods = ["convex", *METHODS, "refused", "failed"]
    methods += sorted(seen - set(methods))
    lines = [
        "# User meshes: import of a mixed folder", "",
        "Written by `benchmarks/user_meshes.py` from the records in `user_meshes.json`.", "",
        f"- Command: `{doc['command']}`", f"- Commit: {doc['commit']}",
        f"- Machine: {doc['machine']}",
        "- Versions: " + ", ".join(f"{k} {v}" for k, v in doc["versions"].items()),
        f"- Per-mesh time limit: {doc['timeout_s']:g} s (all steps of one mesh together); "
        "every run imports into a fresh cache.",
        f"- Folder: {len(meta)} meshes: "
        + ", ".join(f"{sum(m['kind'] == k for m in meta.values())} {k}"
                    for k in ("adversarial", "generated", "defect")), "",
        "| | " + " | ".join(f"jobs={j}" for j in jobs) + " |",
        "|---|" + "---:|" * len(jobs),
    ]
    rows = [("worker processes (real)", "jobs"), ("meshes", "meshes"), ("usable", "usable"),
            ("refused", "refused"), ("failed", "failed"), ("fallbacks", "fallbacks"),
            ("caller process crashes", "caller_crashes"),
            ("worker crashes (isolated, recorded)", "worker_crashes"),
            ("worker timeouts (killed, recorded)", "worker_timeouts"),
            ("median s per mesh", "median_s"), ("max s per mesh", "max_s"),
            ("wall s for the folder", "wall_s"),
            ("1-min load average before / after (machine shared)", "load_before_after")]
    for label, key in rows:
        lines.append(f"| {label} | " + " | ".join(
            " / ".join(map(str, s[j][key])) if isinstance(s[j][key], list) else str(s[j][key])
            for j in jobs) + " |")
    for m in methods:
        kind = "first choice" if m in ("convex", "coacd") else \
            "fallback" if m in METHODS else "outcome"
        lines.append(f"| {kind}: `{m}` | " + " | ".join(str(s[j]["methods"].get(m, 0))
                                                     for j in jobs) + " |")
    if len(jobs) == 2 and s[jobs[1]]["wall_s"] > 0:
        lines += ["", f"Speed-up of jobs={jobs[1]} over jobs={jobs[0]} on the folder: "
                  f"{s[jobs[0]]['wall_s'] / s[jobs[1]]['wall_s']:.2f}x."]
    recs = {(r["jobs"], r["name"]): r for r in doc["records"]}
    first = jobs[0]
    checked = [r for r in doc["records"] if r["jobs"] == first and r["checks"]]
    rest_ok = sum(r["checks"]["rests_in_every_pose"] for r in checked)
    task_ok = sum(all(v == "ok" for v in r["checks"]["tasks"].values()) for r in checked)
    lines += ["", f"Checks on the jobs={first} import: {rest_ok} of {len(checked)} usable objects "
              f"rest in every stable pose; {task_ok} of {len(checked)} make, reset and step in "
              f"all four tasks.", "",
              "| mesh | kind | faces | parts | method | " + " | ".join(f"s (jobs={j})"
                                                                for j in jobs)
              + " | warnings / reason |", "|---|---|---:|---:|---|" + "---:|" * len(jobs) + "---|"]
    for r in (r for r in doc["records"] if r["jobs"] == first):
        method = r["method"] if r["status"] in ("imported", "cached") else r["status"].upper()
        secs = " | ".join(f"{recs[(j, r['name'])]['seconds']:.1f}" for j in jobs)
        note = r["reason"] or "; ".join(r["warnings"]) or "-"
        bad = [f"{t.split('/')[1]}: {v}" for t, v in (r["checks"] or {}).get("tasks", {}).items()
               if v != "ok"]
        note += "".join(f"; TASK {b}" for b in bad)
        lines.append(f"| {r['name']} | {r.get('kind', '?')} | {r['faces']} | {r['parts']} | "
                     f"{method} | {secs} | {note.replace('|', '/')[:220]} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    raise SystemExit(main())
