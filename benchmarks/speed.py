"""Simulator speed, in one run: wrapper overhead, resets, vector envs, SB3 throughput, scripted
episodes. Writes benchmarks/results/speed.md.

    python benchmarks/speed.py [--object-set primitives] [--quick] [--out FILE]

Sections (each with its target):
1. raw ``mujoco.mj_step(nstep=frame_skip)`` on the task's compiled model vs ``env.step`` in joint
   control at the same frame skip; ratio = wrapper overhead (target <= 1.2). Two cases: the hand
   holding still in free air (zero action, no contact) and all fingertips pressing on an object
   (contacts active, so the touch, contact-area and sensing paths run). Each block prepares the
   same state (reset, then for the press a joint-control approach and press), then times one
   layer: raw ``mj_step(nstep)``, raw one-substep loop, ``world.joint_step``,
   ``env.unwrapped.step`` and ``env.step``; blocks of all layers are interleaved and medians
   reported, so a busy shared CPU hits every layer alike. The breakdown is the difference of
   consecutive layers.
2. reset time with the same objects (no recompile) and with new objects (seeded draws).
3. ``gym.make_vec`` sync and async with 1 and 2 workers (async-2 / async-1 target >= 1.7).
4. SB3 PPO frames/s (1 env in-process; 2 SubprocVecEnv workers).
5. wall time of one scripted localization of a 3-object scene (target < 10 s) and one full
   scripted retrieval, on one core.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

import tactofind_envs  # noqa: F401
from tactofind.bench.provenance import provenance
from tactofind_envs import constants as C
from tactofind_envs.atomic import atomic_write
from tactofind_envs.world import scene
from tactofind_envs.world.bin_scene import SETTLE_SECONDS
from tactofind_policies.base import run_episode

RESULTS = Path(__file__).resolve().parent / "results" / "speed.md"
TASK = "TactoFind/Localize-v1"
LAYERS = ("raw", "loop", "world", "unwrapped", "env")
CASES = ("free air", "pressing")
OVERHEAD_TARGET = 1.2
SCALING_TARGET = 1.7


def _kwargs(object_set):
    return {} if object_set is None else {"object_set": object_set}


def _zero(env) -> np.ndarray:
    return np.zeros(env.action_space.shape, np.float32)


def _touching(env) -> np.ndarray:
    """Ground truth for the benchmark's own setup: tips whose touch force exceeds the threshold."""
    world = env.unwrapped.world
    return world.hand.touch_forces(world.data) > C.CONTACT_THRESHOLD_N


def press_on_object(env, obs) -> int:
    """Joint-control actions only: hand over object 0, down until a tip touches it, 1 mm
    further; returns the env steps it took. The setpoints then hold the press."""
    target = env.unwrapped.world.object_positions()[0]  # ground truth, to aim the benchmark
    steps = 0
    for _ in range(200):  # the first four joint readings are the mount x, y, z, yaw
        error = target[:2] - obs["joints"][:2]
        if np.abs(error).max() < 0.002:
            break
        action = _zero(env)
        action[:2] = np.clip(error / 0.01, -1.0, 1.0)
        obs = env.step(action)[0]
        steps += 1
    for _ in range(300):
        action = _zero(env)
        action[2] = -0.3
        obs = env.step(action)[0]
        steps += 1
        if _touching(env).any():
            break
    for _ in range(2):
        action = _zero(env)
        action[2] = -0.1
        obs = env.step(action)[0]
        steps += 1
    for _ in range(20):  # let the press settle under the held setpoints
        obs = env.step(_zero(env))[0]
        steps += 1
    if not _touching(env).any():
        raise RuntimeError("the press setup reached no object")
    return steps


def _prepare(env, case: str) -> int:
    obs, _ = env.reset(seed=0)
    return press_on_object(env, obs) if case == "pressing" else 0


def _time_layer(env, layer: str, steps: int) -> float:
    base = env.unwrapped
    model, data, fs = base.model, base.data, base.frame_skip
    zero = _zero(env)
    t = time.perf_counter()
    if layer == "raw":
        for _ in range(steps):
            mujoco.mj_step(model, data, nstep=fs)
    elif layer == "loop":
        for _ in range(steps):
            for _ in range(fs):
                mujoco.mj_step(model, data)
    elif layer == "world":
        for _ in range(steps):
            base.world.joint_step(zero)
    else:
        step = base.step if layer == "unwrapped" else env.step
        for _ in range(steps):
            _, _, terminated, truncated, _ = step(zero)
            if terminated or truncated:
                raise RuntimeError(f"episode ended inside a timing block ({layer}); use fewer steps")
    return (time.perf_counter() - t) / steps


def raw_vs_env(object_set, case: str, blocks: int, steps: int) -> dict:
    """Median seconds per env step of every layer, from the same prepared state each block."""
    env = gym.make(TASK, control="joint", **_kwargs(object_set))
    base = env.unwrapped
    times = {layer: [] for layer in LAYERS}
    setup = 0
    for _ in range(blocks):
        for layer in LAYERS:
            setup = _prepare(env, case)
            times[layer].append(_time_layer(env, layer, steps))
    # The state the timed steps ran in: contacts and tips in touch, after a fresh preparation.
    _prepare(env, case)
    _time_layer(env, "env", steps)
    tips = int(_touching(env).sum())
    ncon = int(base.data.ncon)
    n, t = 20000, time.perf_counter()
    for _ in range(n):
        base.world.read_contacts(base.data)
    contacts = (time.perf_counter() - t) / n
    out = {"frame_skip": base.frame_skip, "ncon": ncon, "tips": tips, "setup": setup,
           "read_contacts": contacts}
    out.update({layer: float(np.median(v)) for layer, v in times.items()})
    env.close()
    return out


def reset_times(object_set, n: int) -> dict:
    env = gym.make(TASK, control="joint", **_kwargs(object_set))
    env.reset(seed=0)
    names = [o.name for o in env.unwrapped.world.objects]
    same, new = [], []
    for i in range(n):
        t = time.perf_counter()
        env.reset(seed=1000 + i, options={"objects": names})
        same.append(time.perf_counter() - t)
        t = time.perf_counter()
        env.reset(seed=2000 + i)
        new.append(time.perf_counter() - t)
    env.close()
    return {"same": float(np.median(same)), "new": float(np.median(new)),
            "new_max": float(np.max(new))}


def vector_rate(object_set, mode: str, workers: int, seconds: float) -> float:
    kwargs = dict(control="joint", **_kwargs(object_set))
    vector_kwargs = {"context": "forkserver"} if mode == "async" else {}
    envs = gym.make_vec(TASK, num_envs=workers, vectorization_mode=mode,
                        vector_kwargs=vector_kwargs, **kwargs)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    shape = envs.action_space.shape
    for _ in range(20):  # warm-up: workers started, first resets done
        envs.step(rng.uniform(-1, 1, shape).astype(np.float32))
    n, t = 0, time.perf_counter()
    while time.perf_counter() - t < seconds:
        envs.step(rng.uniform(-1, 1, shape).astype(np.float32))
        n += workers
    rate = n / (time.perf_counter() - t)
    envs.close()
    return rate


def ppo_rate(object_set, workers: int, steps: int) -> float:
    import torch
    from stable_baselines3 import PPO

    from tactofind_policies.rl.harness import RLConfig, make_vec

    torch.set_num_threads(1)
    cfg = RLConfig(task=TASK, algo="ppo", control="joint", n_envs=workers, object_set=object_set)
    env = make_vec(cfg)
    model = PPO("MultiInputPolicy", env, n_steps=512 // workers, batch_size=128, n_epochs=5,
                seed=0, device="cpu")
    model.learn(512)  # warm-up
    t = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    rate = steps / (time.perf_counter() - t)
    env.close()
    return rate


def scripted_episode(task: str, object_set, seed: int) -> tuple[float, int, bool]:
    from tactofind_policies import scripted_policy

    env = gym.make(task, **_kwargs(object_set))
    policy = scripted_policy(env)
    t = time.perf_counter()
    info, steps = run_episode(env, policy, seed)
    wall = time.perf_counter() - t
    env.close()
    return wall, steps, bool(info.get("is_success", False))


def hardware() -> str:
    cpu = platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} logical cores"


def overhead_section(sets, q: bool) -> tuple[list[str], dict]:
    lines = ["## 1. Wrapper overhead: raw `mj_step` vs `env.step` (joint control)", "",
             f"| objects | case | tips touching (> {C.CONTACT_THRESHOLD_N} N) / MuJoCo contacts | "
             "raw `mj_step(nstep)` ms | "
             f"raw 1-step loop ms | `env.step` ms | env / raw (target ≤ {OVERHEAD_TARGET}) | "
             "env / 1-step loop | env steps/s |",
             "|---|---|---|---|---|---|---|---|---|"]
    results = {}
    for oset in sets:
        for case in CASES:
            r = raw_vs_env(oset, case, 5 if q else 9, 50 if q else 200)
            results[(oset, case)] = r
            lines.append(
                f"| {oset or 'mesh set'} | {case} | {r['tips']} / {r['ncon']} | {1e3 * r['raw']:.3f} | "
                f"{1e3 * r['loop']:.3f} | {1e3 * r['env']:.3f} | **{r['env'] / r['raw']:.2f}** | "
                f"{r['env'] / r['loop']:.2f} | {1 / r['env']:.0f} |")
    press_setup = max(r["setup"] for (_, case), r in results.items() if case == "pressing")
    lines += ["", f"Medians of {5 if q else 9} interleaved blocks of {50 if q else 200} steps per "
              "layer, each block from a fresh `reset(seed=0)`; the pressing case first drives the "
              f"hand in joint control over object 0 and down onto it (up to {press_setup} env "
              "steps, not timed), then times zero actions that hold the press. Contacts are counted "
              "after a timed block.", "",
              "Breakdown of one `env.step`, µs (share of `env.step`), each the difference of the "
              "medians of two measured layers (so a part near zero can come out slightly "
              "negative):", "",
              "| objects | case | physics: raw `mj_step(nstep)` | `world.joint_step` beyond physics "
              "(setpoints, touch history, sensing) | `env.unwrapped.step` beyond `world.joint_step` "
              "(observation, contact area, task memory, reward) | Gymnasium wrappers | "
              "one `read_contacts` call |",
              "|---|---|---|---|---|---|---|"]
    for (oset, case), r in results.items():
        parts = [r["raw"], r["world"] - r["raw"], r["unwrapped"] - r["world"], r["env"] - r["unwrapped"]]
        cells = " | ".join(f"{1e6 * p:.0f} ({100 * p / r['env']:.0f} %)" for p in parts)
        lines.append(f"| {oset or 'mesh set'} | {case} | {cells} | {1e6 * r['read_contacts']:.1f} |")
    worst = max(results.items(), key=lambda kv: kv[1]["env"] / kv[1]["raw"])
    (oset, case), r = worst
    verdict = "met" if r["env"] / r["raw"] <= OVERHEAD_TARGET else "missed"
    lines += ["", f"Target env / raw ≤ {OVERHEAD_TARGET}: {verdict} (largest ratio "
              f"{r['env'] / r['raw']:.2f}: {oset or 'mesh set'}, {case}).", ""]
    return lines, results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--object-set", default=None, help="'primitives' or a folder; default mesh set")
    parser.add_argument("--quick", action="store_true", help="smaller samples (a smoke run)")
    parser.add_argument("--out", default=str(RESULTS))
    args = parser.parse_args()
    q = args.quick
    start = time.perf_counter()
    load0 = os.getloadavg()
    objects = args.object_set or "mesh set (train split)"
    lines = [f"# Simulator speed: {TASK.split('/')[1]} (3 objects), {objects}", "",
             f"Hardware: {hardware()}; load average at start {load0[0]:.1f} (the cores may be "
             "shared with other jobs: absolute rates are lower bounds, ratios are measured in one "
             "run).", ""]

    print("raw vs env.step ...", flush=True)
    sets = [args.object_set] if args.object_set else [None, "primitives"]
    section, overhead = overhead_section(sets, q)
    lines += section

    print("resets ...", flush=True)
    lines += ["## 2. Reset", "", "| objects | same objects ms | new objects ms (median / max) |",
              "|---|---|---|"]
    for oset in sets:
        r = reset_times(oset, 5 if q else 15)
        lines.append(f"| {oset or 'mesh set'} | {1e3 * r['same']:.0f} | {1e3 * r['new']:.0f} / "
                     f"{1e3 * r['new_max']:.0f} |")
    cache = scene._compile_cached.cache_info().maxsize
    lines += ["", f"A reset places the objects and lets them settle {SETTLE_SECONDS} s of sim time; "
              f"new objects compile a scene (cached per object set, up to {cache} sets).", ""]

    print("vector envs ...", flush=True)
    secs = 3.0 if q else 8.0
    load_before = os.getloadavg()[0]
    rates = {(m, w): vector_rate(args.object_set, m, w, secs) for m in ("sync", "async") for w in (1, 2)}
    load_after = os.getloadavg()[0]
    lines += ["## 3. `gym.make_vec` (joint control, random actions, autoreset)", "",
              "| mode | workers | steps/s | µs per step and env |", "|---|---|---|---|"]
    lines += [f"| {m} | {w} | {r:.0f} | {1e6 / r:.0f} |" for (m, w), r in rates.items()]
    ratio = rates[("async", 2)] / rates[("async", 1)]
    verdict = "met" if ratio >= SCALING_TARGET else "missed"
    pipe = 1e6 * (1 / rates[("async", 1)] - 1 / rates[("sync", 1)])
    lines += ["", f"async-2 / async-1 = **{ratio:.2f}** (target ≥ {SCALING_TARGET}: {verdict}); "
              f"async-2 / sync-1 = {rates[('async', 2)] / rates[('sync', 1)]:.2f}. Measured "
              f"alongside: one async-1 step costs {pipe:.0f} µs more than a sync-1 step; load "
              f"average {load_before:.1f} before and {load_after:.1f} after this section on "
              f"{os.cpu_count()} cores.", ""]

    print("PPO ...", flush=True)
    ppo_steps = 1024 if q else 4096
    ppo = {w: ppo_rate(args.object_set, w, ppo_steps) for w in (1, 2)}
    free = overhead[(sets[0], "free air")]["env"]
    lines += ["## 4. SB3 PPO throughput (joint control, MultiInputPolicy, n_steps 512 in all, "
              "5 epochs, batch 128, torch 1 thread)", "",
              "| vec env | frames/s |", "|---|---|",
              f"| DummyVecEnv, 1 env | {ppo[1]:.0f} |", f"| SubprocVecEnv, 2 workers | {ppo[2]:.0f} |",
              "", f"{ppo_steps} frames after a 512-frame warm-up, policy inference and gradient "
              f"updates included: a frame costs {1e3 / ppo[1]:.2f} ms in-process, against "
              f"{1e3 * free:.2f} ms for a free-air `env.step` in section 1 (the env step is "
              f"{100 * free * ppo[1]:.0f} % of a frame).", ""]

    print("scripted episodes ...", flush=True)
    loc = [scripted_episode(TASK, args.object_set, s) for s in range(1 if q else 3)]
    ret = scripted_episode("TactoFind/Retrieve-v1", args.object_set, 0)
    walls = [w for w, _, _ in loc]
    lines += ["## 5. Scripted episodes (one core)", "",
              "| episode | wall s | env steps | success |", "|---|---|---|---|"]
    lines += [f"| localization, 3 objects, seed {s} | {w:.2f} | {n} | {ok} |"
              for s, (w, n, ok) in enumerate(loc)]
    lines += [f"| full retrieval, 3 objects, seed 0 | {ret[0]:.2f} | {ret[1]} | {ret[2]} |", "",
              f"Localization median {np.median(walls):.2f} s (target < 10 s: "
              f"{'met' if np.median(walls) < 10 else 'missed'}).", ""]

    load1 = os.getloadavg()
    lines += [f"Load average at end: {load1[0]:.1f}.", "", "## Provenance", "",
              *provenance("env seed 0 (reset seeds 1000+i / 2000+i; scripted seeds 0.."
                          f"{len(loc) - 1}, retrieval seed 0)", time.perf_counter() - start,
                          "sections 1, 2, 4 (DummyVecEnv) and 5: the main process alone; "
                          "section 3: 1 or 2 env processes (async) besides the main process; "
                          "section 4: 2 SubprocVecEnv processes besides the main process",
                          ("stable-baselines3",))]
    out = atomic_write(Path(args.out), "\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
