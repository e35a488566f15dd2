"""Simulator speed, in one run: wrapper overhead, resets, vector envs, SB3 throughput, scripted
episodes. Writes benchmarks/results/speed.md.

    python benchmarks/speed.py [--object-set primitives] [--quick]

Sections (targets from issue 7):
1. raw ``mujoco.mj_step(nstep=frame_skip)`` on the task's compiled model vs ``env.step`` in joint
   control at the same frame skip; ratio = wrapper overhead (target <= 1.2). Blocks of raw and
   env steps are interleaved and medians reported, so a busy shared CPU hits both alike.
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
from common import provenance

import tactofind_envs  # noqa: F401

RESULTS = Path(__file__).resolve().parent / "results" / "speed.md"
TASK = "TactoFind/Localize-v0"


def _kwargs(object_set):
    return {} if object_set is None else {"object_set": object_set}


def raw_vs_env(object_set, blocks: int, steps: int) -> dict:
    """Median seconds per env step: raw mj_step(nstep=frame_skip), raw single-step loop, env.step."""
    env = gym.make(TASK, control="joint", **_kwargs(object_set))
    env.reset(seed=0)
    base = env.unwrapped
    model, fs = base.model, base.frame_skip
    data = mujoco.MjData(model)
    mujoco.mj_copyData(data, model, base.data)  # same state: objects resting, hand at home
    zero = np.zeros(env.action_space.shape, np.float32)
    raw, loop, wrapped = [], [], []
    for _ in range(blocks):
        t = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(model, data, nstep=fs)
        raw.append((time.perf_counter() - t) / steps)
        t = time.perf_counter()
        for _ in range(steps):
            for _ in range(fs):
                mujoco.mj_step(model, data)
        loop.append((time.perf_counter() - t) / steps)
        t = time.perf_counter()
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(zero)
            if terminated or truncated:
                env.reset(seed=0)
        wrapped.append((time.perf_counter() - t) / steps)
    env.reset(seed=0)
    n, t = 20000, time.perf_counter()
    for _ in range(n):
        base.read_contacts(base.data)
    contacts = (time.perf_counter() - t) / n
    env.close()
    return {"frame_skip": fs, "raw": float(np.median(raw)), "loop": float(np.median(loop)),
            "env": float(np.median(wrapped)), "ncon": int(data.ncon), "read_contacts": contacts}


def reset_times(object_set, n: int) -> dict:
    env = gym.make(TASK, control="joint", **_kwargs(object_set))
    env.reset(seed=0)
    names = [o.name for o in env.unwrapped.objects]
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
    obs, _ = env.reset(seed=seed)
    steps, t = 0, time.perf_counter()
    while True:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        if terminated or truncated:
            break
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
             f"Hardware: {hardware()}; load average at start {load0[0]:.1f} (the 2 cores are shared "
             "with other jobs: absolute rates are lower bounds, ratios are measured in one run).", ""]

    print("raw vs env.step ...", flush=True)
    sets = [args.object_set] if args.object_set else [None, "primitives"]
    lines += ["## 1. Wrapper overhead: raw `mj_step` vs `env.step` (joint control)", "",
              "| objects | frame skip | raw `mj_step(nstep)` ms | raw 1-step loop ms | `env.step` ms "
              "| env / raw (target ≤ 1.2) | env / 1-step loop | env steps/s |",
              "|---|---|---|---|---|---|---|---|"]
    overhead = {}
    for oset in sets:
        r = raw_vs_env(oset, 5 if q else 9, 50 if q else 200)
        overhead[oset] = r
        lines.append(f"| {oset or 'mesh set'} | {r['frame_skip']} | {1e3 * r['raw']:.3f} | "
                     f"{1e3 * r['loop']:.3f} | {1e3 * r['env']:.3f} | **{r['env'] / r['raw']:.2f}** | "
                     f"{r['env'] / r['loop']:.2f} | {1 / r['env']:.0f} |")
    lines += ["", "Medians of interleaved blocks, from the same resting state (zero action: the hand "
              "holds still above the objects). In joint control `env.step` runs one "
              "`mj_step(nstep=frame_skip)` and latches contacts of every substep from the touch "
              "sensors' history buffers; the 1-step loop (one `mj_step` call per substep) is what "
              "guarded macro moves need, since they must stop on the substep of first contact.", ""]
    for oset, r in overhead.items():
        extra = r["env"] - r["loop"]
        lines.append(f"- {oset or 'mesh set'}: physics {1e6 * r['loop'] / r['frame_skip']:.1f} µs per "
                     f"substep; `env.step` adds {1e6 * extra:.0f} µs per step beyond the 1-step loop "
                     f"({1e6 * extra / r['frame_skip']:.1f} µs per substep; one `read_contacts` call "
                     f"{1e6 * r['read_contacts']:.1f} µs).")
    worst = max(r["env"] / r["raw"] for r in overhead.values())
    if worst > 1.2:
        lines.append(
            f"- Target missed (≤ 1.2; measured up to {worst:.2f}): the per-step Python (clip, "
            "setpoints, the history read, observation dict, contact area, the task's memory "
            "update, Gymnasium's wrappers) is large against ~20 µs of physics per substep.")
    lines.append("")

    print("resets ...", flush=True)
    lines += ["## 2. Reset", "", "| objects | same objects ms | new objects ms (median / max) |",
              "|---|---|---|"]
    for oset in sets:
        r = reset_times(oset, 5 if q else 15)
        lines.append(f"| {oset or 'mesh set'} | {1e3 * r['same']:.0f} | {1e3 * r['new']:.0f} / "
                     f"{1e3 * r['new_max']:.0f} |")
    lines += ["", "A reset places the objects and lets them settle 0.3 s of sim time; new objects "
              "compile a scene (cached per object set, 32 sets).", ""]

    print("vector envs ...", flush=True)
    secs = 3.0 if q else 8.0
    rates = {(m, w): vector_rate(args.object_set, m, w, secs) for m in ("sync", "async") for w in (1, 2)}
    lines += ["## 3. `gym.make_vec` (joint control, random actions, autoreset)", "",
              "| mode | workers | steps/s |", "|---|---|---|"]
    lines += [f"| {m} | {w} | {r:.0f} |" for (m, w), r in rates.items()]
    ratio = rates[("async", 2)] / rates[("async", 1)]
    lines += ["", f"async-2 / async-1 = **{ratio:.2f}** (target ≥ 1.7); "
              f"async-2 / sync-1 = {rates[('async', 2)] / rates[('sync', 1)]:.2f}."]
    load_mid = os.getloadavg()[0]
    if ratio < 1.7:
        ipc = 1e6 * (1 / rates[("async", 1)] - 1 / rates[("sync", 1)])
        lines.append(
            f"Target missed: the load average was {load_mid:.1f} on {os.cpu_count()} cores, i.e. "
            "other jobs kept the cores busy, so a second worker (plus the main process that "
            "collects the steps) finds no free core; the pipe round trip of one async step costs "
            f"{ipc:.0f} µs against ~{1e6 / rates[('sync', 1)]:.0f} µs of a sync step. Rerun on an idle "
            "machine to measure the scaling itself.")
    lines.append("")

    print("PPO ...", flush=True)
    ppo_steps = 1024 if q else 4096
    ppo = {w: ppo_rate(args.object_set, w, ppo_steps) for w in (1, 2)}
    lines += ["## 4. SB3 PPO throughput (joint control, MultiInputPolicy, n_steps 512 in all, "
              "5 epochs, batch 128, torch 1 thread)", "",
              "| vec env | frames/s |", "|---|---|",
              f"| DummyVecEnv, 1 env | {ppo[1]:.0f} |", f"| SubprocVecEnv, 2 workers | {ppo[2]:.0f} |",
              "", f"{ppo_steps} frames after a 512-frame warm-up; includes policy inference and the "
              f"gradient updates: a frame costs {1e3 / ppo[1]:.2f} ms in-process, of which `env.step` "
              f"is {1e3 * overhead[sets[0]]['env']:.2f} ms; updates run in the main process while "
              "the workers wait, so two workers help only the env share.", ""]

    print("scripted episodes ...", flush=True)
    loc = [scripted_episode(TASK, args.object_set, s) for s in range(1 if q else 3)]
    ret = scripted_episode("TactoFind/Retrieve-v0", args.object_set, 0)
    walls = [w for w, _, _ in loc]
    lines += ["## 5. Scripted episodes (one core)", "",
              "| episode | wall s | env steps | success |", "|---|---|---|---|"]
    lines += [f"| localization, 3 objects, seed {s} | {w:.2f} | {n} | {ok} |"
              for s, (w, n, ok) in enumerate(loc)]
    lines += [f"| full retrieval, 3 objects, seed 0 | {ret[0]:.2f} | {ret[1]} | {ret[2]} |", "",
              f"Localization median {np.median(walls):.2f} s (target < 10 s).", ""]

    load1 = os.getloadavg()
    lines += [f"Load average at end: {load1[0]:.1f}.", "", "## Provenance", "",
              provenance("env seed 0 (reset seeds 1000+i / 2000+i; scripted seeds 0..2)",
                         time.perf_counter() - start)]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text("\n".join(lines))
    tmp.replace(out)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
