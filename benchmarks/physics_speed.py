"""Physics speed side by side across commits: primitive and joint steps/s and where a step's time goes.

Each code tree (the checkout, and git worktrees of earlier commits) runs the same scripted
episodes on development seeds in its own process, one after the other on one core, so every
figure of one results file comes from one run on one machine:

    git worktree add /tmp/wt_0313bd4 0313bd4
    python benchmarks/physics_speed.py --tree 0313bd4=/tmp/wt_0313bd4 --tree HEAD=.

Per tree and task: primitive env steps per second of the scripted policy (the paper's method,
default world, resets not timed), the share of a step spent in ``mujoco.mj_step``, in the
sensing model and in Python around them (a second, instrumented pass), physics substeps per
primitive step, and the step's cost in raw ``mj_step`` substep-equivalents (step time over the
raw substep time of the same scene after reset). Joint control: Localize-v0 with seeded random
actions. Only public interfaces of 0313bd4 are used, so old trees run the same code.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "physics_speed.md"
TASKS = ("Localize", "Identify", "Grasp", "Retrieve")  # each tree runs its newest version
JOINT_STEPS = 1000  # per seed: a few hundred steps last a fraction of a second, too short to time


class Clock:
    """Wall time spent inside wrapped callables (``mujoco.mj_step``, the sensing model)."""

    def __init__(self):
        self.seconds = {"mujoco": 0.0, "sensing": 0.0, "free_air": 0.0}
        self.substeps = 0
        self.phases: dict[str, float] = {}  # substeps simulated per controller move

    def pause(self) -> None:
        """Stop counting (what runs until ``resume`` is left out: resets, the policy)."""
        self._paused = (dict(self.seconds), self.substeps, dict(self.phases))

    def resume(self) -> None:
        seconds, self.substeps, phases = self._paused
        self.seconds = seconds
        self.phases.clear()
        self.phases.update(phases)

    def wrap(self, owner, name: str, bucket: str, counts_substeps: bool = False):
        inner = getattr(owner, name)

        def timed(*args, **kwargs):
            start = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self.seconds[bucket] += time.perf_counter() - start
                if counts_substeps:
                    self.substeps += kwargs.get("nstep", args[2] if len(args) > 2 else 1)

        setattr(owner, name, timed)


def _task_id(task: str) -> str:
    """The newest registered version of ``task`` in this tree (-v1, else -v0)."""
    import gymnasium as gym

    import tactofind_envs  # noqa: F401

    for version in ("v1", "v0"):
        name = f"TactoFind/{task}-{version}"
        if name in gym.registry:
            try:
                gym.spec(name)
                return name
            except gym.error.Error:  # a retired id kept only to say which replaced it
                continue
    raise SystemExit(f"no TactoFind/{task} id in this tree")


def _episode(task: str, seed: int, max_steps: int, clock: Clock | None = None):
    """(primitive steps, seconds in env.step, world, substeps jumped) of one scripted episode;
    with a ``clock``, its buckets count only what runs inside ``env.step`` (not the reset)."""
    import gymnasium as gym

    from tactofind_policies import scripted_policy

    if clock is not None:
        clock.pause()
    env = gym.make(_task_id(task))
    policy = scripted_policy(env)
    obs, _ = env.reset(seed=seed)
    steps, seconds = 0, 0.0
    while steps < max_steps:
        action, _ = policy.predict(obs)
        if clock is not None:
            clock.resume()
        start = time.perf_counter()
        obs, _, terminated, truncated, _ = env.step(action)
        seconds += time.perf_counter() - start
        if clock is not None:
            clock.pause()
        steps += 1
        if terminated or truncated:
            break
    if clock is not None:
        clock.resume()
    world = env.unwrapped.world
    controller = getattr(getattr(world, "motion", None), "controller", None)
    jumped = getattr(controller, "jumped_substeps", 0)  # trees before free-air jumps: none
    env.close()
    return steps, seconds, world, jumped


def _raw_substep_seconds(task: str, seed: int, substeps: int = 2000) -> float:
    """Seconds per bare ``mj_step`` of the task's scene just after reset, hand at rest."""
    import gymnasium as gym
    import mujoco

    env = gym.make(_task_id(task))
    env.reset(seed=seed)
    world = env.unwrapped.world
    start = time.perf_counter()
    mujoco.mj_step(world.model, world.data, nstep=substeps)
    seconds = (time.perf_counter() - start) / substeps
    env.close()
    return seconds


def _joint_rate(seeds: list[int]) -> float:
    """Joint-control steps per second: seeded random actions, ``JOINT_STEPS`` per seed, resets
    not timed (as for primitive steps)."""
    import gymnasium as gym
    import numpy as np

    env = gym.make(_task_id("Localize"), control="joint")
    steps, seconds = 0, 0.0
    for seed in seeds:
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        actions = rng.uniform(-1, 1, (JOINT_STEPS, *env.action_space.shape)).astype(np.float32)
        for action in actions:
            start = time.perf_counter()
            _, _, terminated, truncated, _ = env.step(action)
            seconds += time.perf_counter() - start
            steps += 1
            if terminated or truncated:
                env.reset()
    env.close()
    return steps / seconds


def _count_phases(counts: dict) -> None:
    """Count the substeps simulated (stepped, not jumped) per controller move into ``counts``,
    by wrapping the moves (outermost calls only; a tree whose controller keeps no substep
    counter counts zeros)."""
    try:
        from tactofind_envs.world.controllers import Controller
    except ImportError:
        from tactofind_envs.controllers import Controller
    depth = [0]

    def wrap(name: str):
        inner = getattr(Controller, name)

        def counted(self, *args, **kwargs):
            guard = kwargs.get("guard", len(args) > 3 and args[3])
            label = f"{name} (guarded)" if name == "move_mount" and guard else name
            before = (getattr(self, "substeps", 0) + getattr(self, "_unseen", 0)
                      - getattr(self, "jumped_substeps", 0))
            depth[0] += 1
            try:
                return inner(self, *args, **kwargs)
            finally:
                depth[0] -= 1
                if depth[0] == 0:
                    after = (getattr(self, "substeps", 0) + getattr(self, "_unseen", 0)
                             - getattr(self, "jumped_substeps", 0))
                    counts[label] = counts.get(label, 0) + after - before

        setattr(Controller, name, counted)

    for name in ("move_mount", "move_fingers", "close_fingers", "hold", "step_setpoints"):
        if hasattr(Controller, name):
            wrap(name)


def measure(seeds: list[int], max_steps: int) -> dict:
    """This process's tree: the figures of every task (run with PYTHONPATH set to the tree)."""
    import mujoco

    import tactofind_envs  # noqa: F401
    from tactofind_envs.world import sensing

    out = {"tree": str(Path(tactofind_envs.__file__).resolve().parents[1]), "tasks": {}}
    for task in TASKS:
        steps = seconds = 0.0
        jumped = 0
        for seed in seeds:
            n, s, _, j = _episode(task, seed, max_steps)
            steps, seconds, jumped = steps + n, seconds + s, jumped + j
        out["tasks"][task] = {"id": _task_id(task), "steps": steps, "rate": steps / seconds,
                              "jumped_per_step": jumped / steps,
                              "raw_substep": _raw_substep_seconds(task, seeds[0])}
    out["joint_rate"] = _joint_rate(seeds)
    # Instrumented pass: where the time of a primitive step goes.
    clock = Clock()
    clock.wrap(mujoco, "mj_step", "mujoco", counts_substeps=True)
    # the outermost sensing calls of each tree (read: before readings at the camera rate;
    # advance and known: since), so nothing is counted twice
    for name in ("read", "advance", "known", "noisy_tips", "begin"):
        if hasattr(sensing.SensingModel, name):
            clock.wrap(sensing.SensingModel, name, "sensing")
    try:  # the free-air jumps' checks (steadiness, clearance), in trees that have them
        from tactofind_envs.world.free_air import FreeAir
    except ImportError:
        FreeAir = None
    if FreeAir is not None:
        for name in ("steady", "clearance"):
            clock.wrap(FreeAir, name, "free_air")
    _count_phases(clock.phases)
    for task in TASKS:
        clock.seconds = {"mujoco": 0.0, "sensing": 0.0, "free_air": 0.0}
        clock.substeps, steps, seconds = 0, 0, 0.0
        clock.phases.clear()
        for seed in seeds:
            n, s, *_ = _episode(task, seed, max_steps, clock)
            steps, seconds = steps + n, seconds + s
        figures = out["tasks"][task]
        figures["phases"] = {name: count / steps for name, count in clock.phases.items()}
        figures["substeps_per_step"] = clock.substeps / steps
        figures["share"] = {k: v / seconds for k, v in clock.seconds.items()}
        figures["share"]["python"] = 1 - sum(figures["share"].values())
    return out


def _run_tree(path: Path, seeds: list[int], max_steps: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(path), MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"),
               OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    done = subprocess.run(
        [sys.executable, str(Path(__file__).resolve()), "--measure", "--seeds", ",".join(map(str, seeds)),
         "--max-steps", str(max_steps)], env=env, cwd=path, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"tree {path}: measurement failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def _tree_commit(path: Path) -> str:
    done = subprocess.run(["git", "-C", str(path), "describe", "--always", "--dirty"],
                          capture_output=True, text=True)
    return done.stdout.strip() or "unknown"


def _median_run(runs: list[dict]) -> dict:
    """One tree's figures over its rounds: the median of every number (one round: itself)."""
    import numpy as np

    def median(values):
        first = values[0]
        if isinstance(first, dict):
            return {key: median([v[key] for v in values]) for key in first}
        if isinstance(first, (int, float)) and not isinstance(first, bool):
            return float(np.median(values))
        return first

    merged = median(runs)
    merged["rounds"] = len(runs)
    merged["rates_per_round"] = {task: [run["tasks"][task]["rate"] for run in runs]
                                 for task in runs[0]["tasks"]}
    merged["joint_rates_per_round"] = [run["joint_rate"] for run in runs]
    return merged


def render(results: dict[str, dict], seeds: list[int], max_steps: int, wall: float) -> list[str]:
    from tactofind.bench.provenance import provenance

    names = list(results)
    base = names[0]
    lines = ["# Physics speed, side by side", "",
             f"Scripted policy (the paper's method), default world, development seeds "
             f"{', '.join(map(str, seeds))}, at most {max_steps} primitive steps per episode; "
             "each tree in its own process on one core, one after the other in this run. "
             f"Ratios against `{base}`. Scenes keep their drawn object order since 06ad4fb, so "
             "a tree before it runs other scenes of the same seeds; the trees after it run the "
             "same scenes. Since readings at the camera rate (fc4c9f7, the trust issue) guarded "
             "moves are slower (the speed cap covers a frame's wait: probes 2.8 cm/s instead of "
             "4.8), so a step of a tree since then simulates more substeps: the substeps per "
             "step below. Joint control: Localize with seeded random actions, "
             f"{JOINT_STEPS} steps per seed, resets not timed (runs of this file before "
             "2026-12-23: 300 steps of one seed, reset included, which varied 1.5x between "
             "runs). Three seeds of at most 60 steps: two runs of this benchmark differ by up "
             "to about 15 % per cell on a quiet machine, more on a shared one; with "
             "`--rounds N` every tree "
             f"runs N times, in turn, and each figure is the median (this run: "
             f"{next(iter(results.values())).get('rounds', 1)}).", "",
             "## Primitive steps per second", "",
             "| task | " + " | ".join(f"`{n}`" for n in names) + " | "
             + " | ".join(f"`{n}` / `{base}`" for n in names[1:]) + " |",
             "|---|" + "---|" * (2 * len(names) - 1)]
    for task in TASKS:
        rates = [results[n]["tasks"][task]["rate"] for n in names]
        lines.append(f"| {task} | " + " | ".join(f"{r:.2f}" for r in rates) + " | "
                     + " | ".join(f"{r / rates[0]:.2f}x" for r in rates[1:]) + " |")
    joints = [results[n]["joint_rate"] for n in names]
    lines.append("| Localize, joint control (random actions) | "
                 + " | ".join(f"{r:.1f}" for r in joints) + " | "
                 + " | ".join(f"{r / joints[0]:.2f}x" for r in joints[1:]) + " |")
    if any(results[n].get("rounds", 1) > 1 for n in names):
        lines += ["", "Steps per second of each round (the medians above are of these):", "",
                  "| tree | " + " | ".join(TASKS) + " | joint |", "|---|" + "---|" * (len(TASKS) + 1)]
        for n in names:
            per = results[n]["rates_per_round"]
            lines.append(f"| `{n}` | " + " | ".join(
                ", ".join(f"{r:.2f}" for r in per[task]) for task in TASKS) + " | "
                + ", ".join(f"{r:.0f}" for r in results[n]["joint_rates_per_round"]) + " |")
    lines += ["", "## Where a primitive step's time goes", "",
              "Instrumented pass (the timers add about 1 µs per call): share of `env.step` "
              "time inside `mujoco.mj_step`, inside the sensing model, in the free-air jumps' "
              "checks (steadiness and clearance queries; trees since the fast-forward), and in "
              "Python around them; substeps simulated per primitive step (`mj_step` calls) and "
              "substeps advanced by free-air jumps instead; the step's cost in raw "
              "substep-equivalents (step time / raw `mj_step` time of the scene after reset, the "
              "bound the env approaches when Python costs nothing and every substep costs what a "
              "resting scene's does).", "",
              "| tree | task | MuJoCo | sensing | free-air checks | Python | substeps simulated "
              "/ step | substeps jumped / step | raw µs / substep | step in raw substeps |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for n in names:
        for task in TASKS:
            f = results[n]["tasks"][task]
            share = f["share"]
            equivalents = (1 / f["rate"]) / f["raw_substep"]
            lines.append(f"| `{n}` | {f.get('id', task)} | {share['mujoco']:.0%} | "
                         f"{share['sensing']:.0%} | {share.get('free_air', 0.0):.0%} | "
                         f"{share['python']:.0%} | {f['substeps_per_step']:.0f} | "
                         f"{f.get('jumped_per_step', 0.0):.0f} | "
                         f"{f['raw_substep'] * 1e6:.1f} | {equivalents:.0f} |")
    lines += _target_lines(results, names)
    lines += ["", *provenance(", ".join(map(str, seeds)), wall, "1 process per tree, in turn")]
    lines += ["- trees: " + "; ".join(f"`{n}` = {results[n]['commit']}" for n in names)]
    return lines


TARGETS = {"Localize": 5.0, "Identify": 3.0, "Retrieve": 5.0}  # x the first tree
JOINT_TARGET = 1.0  # x the second tree (the commit before the fast-forward): no slower


def _target_lines(results: dict, names: list[str]) -> list[str]:
    """The speed targets: the last tree's primitive steps against the first tree's, its joint
    steps against the second's; for a missed target, where the step's time goes."""
    base, last = results[names[0]], results[names[-1]]
    before = results[names[1]] if len(names) > 2 else base
    lines = ["", f"## Targets: `{names[-1]}` against `{names[0]}` (joint: against "
             f"`{names[1] if len(names) > 2 else names[0]}`)", "",
             "Bound: the ratio if the step cost only its time inside `mj_step` (no Python, no "
             "sensing), from the instrumented pass: what the same substeps allow at best.", "",
             "| target | measured | bound | met |", "|---|---|---|---|"]
    missed = []
    for task, goal in TARGETS.items():
        figures, was = last["tasks"][task], base["tasks"][task]
        ratio = figures["rate"] / was["rate"]
        bound = figures["rate"] / figures["share"]["mujoco"] / was["rate"]
        lines.append(f"| {task} primitive steps ≥ {goal:.0f}x | {ratio:.2f}x | {bound:.2f}x | "
                     f"{'yes' if ratio >= goal else 'no'} |")
        if ratio < goal:
            missed.append(task)
    ratio = last["joint_rate"] / before["joint_rate"]
    lines.append(f"| joint steps ≥ {JOINT_TARGET:.0f}x | {ratio:.2f}x | - | "
                 f"{'yes' if ratio >= JOINT_TARGET else 'no'} |")
    for task in missed:
        f = last["tasks"][task]
        share = f["share"]
        simulated, jumped = f["substeps_per_step"], f.get("jumped_per_step", 0.0)
        lines += ["", f"{task} misses its target: a step of `{names[-1]}` still simulates "
                  f"{simulated:.0f} substeps ({jumped:.0f} more are jumped), and spends "
                  f"{share['mujoco']:.0%} of its time in `mj_step`, {share['sensing']:.0%} in "
                  f"the sensing model, {share.get('free_air', 0.0):.0%} in the free-air checks "
                  f"and {share['python']:.0%} in Python around them."]
        phases = sorted(f.get("phases", {}).items(), key=lambda item: -item[1])
        if phases:
            total = sum(count for _, count in phases) or 1.0
            lines += ["Its simulated substeps by move: " + ", ".join(
                f"`{name}` {count / total:.0%}" for name, count in phases if count) + "."]
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", default=[], metavar="NAME=PATH",
                        help="a code tree to measure (the first is the baseline); default: HEAD=.")
    parser.add_argument("--seeds", default="100,101,102")
    parser.add_argument("--max-steps", type=int, default=60)
    parser.add_argument("--rounds", type=int, default=1,
                        help="run every tree this many times, in turn, and report each "
                             "figure's median: a shared machine's speed drifts over minutes")
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--measure", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--render", action="store_true",
                        help="rewrite the .md from the .json of the last run (no measuring)")
    args = parser.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    if args.measure:
        print(json.dumps(measure(seeds, args.max_steps)))
        return
    if args.render:
        from tactofind_envs.atomic import atomic_write

        saved = json.loads(args.out.with_suffix(".json").read_text())
        lines = render(saved["results"], saved["seeds"], saved["max_steps"], saved["wall"])
        lines = [saved["command"] if line.startswith("- command:") else line for line in lines]
        atomic_write(args.out, "\n".join(lines) + "\n")
        return
    start = time.perf_counter()
    runs: dict[str, list[dict]] = {}
    for _ in range(args.rounds):
        for spec in args.tree or ["HEAD=."]:
            name, _, path = spec.partition("=")
            path = Path(path).resolve()
            run = _run_tree(path, seeds, args.max_steps)
            run["commit"] = _tree_commit(path)
            runs.setdefault(name, []).append(run)
            print(name, {t: round(v["rate"], 2) for t, v in run["tasks"].items()},
                  file=sys.stderr)
    results = {name: _median_run(tree_runs) for name, tree_runs in runs.items()}
    from tactofind_envs.atomic import atomic_write

    wall = time.perf_counter() - start
    lines = render(results, seeds, args.max_steps, wall)
    atomic_write(args.out, "\n".join(lines) + "\n")
    command = next(line for line in lines if line.startswith("- command:"))
    args.out.with_suffix(".json").write_text(json.dumps(
        {"command": command, "seeds": seeds, "max_steps": args.max_steps, "wall": wall,
         "results": results}, indent=1) + "\n")
    print(args.out)


if __name__ == "__main__":
    main()
