"""`tactofind retrieve`: the whole TactoFind pipeline on one scene, with plots and a video.

Its flags are generated from ``RetrieveConfig`` (``tactofind_policies.options``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tactofind_envs.splits import SPLITS
from tactofind_policies.options import add_config_arguments, config_kwargs, option

PHASES = ("localize", "cluster", "identify", "grasp")
VIDEO_FPS = 25
VIDEO_SPEEDUP = 8  # the video runs this many times faster than simulated time
GRASP_HOLD = "10 cm up for 1 s (the success test: tactofind_envs.world.grasping)"


@dataclass
class RetrieveConfig:
    """``tactofind retrieve``: which scene, which policy, and where the pictures go."""

    num_objects: int = option(3, aliases=("--objects",), help="objects in the bin")
    seed: int = option(0, help="the scene's seed (the env reset's)")
    target: str | None = option(None, metavar="NAME",
                                help="name of the target object (default: the scene draws one)")
    object_split: str = option("val", choices=SPLITS, aliases=("--split",),
                               help="the object split the scene draws from (default val)")
    object_set: str | None = option(None, help="folder of your own meshes (default: the "
                                               "committed mesh set)")
    out: str = option("retrieve_out", metavar="DIR",
                      help="folder for occupancy.png, taps.png and retrieve.mp4")
    video: bool = option(False, help="also write retrieve.mp4 (slower)")
    policy: str = option("scripted", choices=("scripted", "learned"),
                         help="the paper's scripted pipeline or the shipped learned Retrieve "
                              "agent (default scripted)")


def add_subcommand(subparsers) -> None:
    """Add ``retrieve``, its flags generated from ``RetrieveConfig``."""
    parser = subparsers.add_parser("retrieve", help="run the full retrieval on a default scene")
    add_config_arguments(parser, RetrieveConfig)
    parser.set_defaults(func=run)


def make_policy(kind: str, env):
    """The scripted pipeline, or the shipped Retrieve-v1 agent after checking that it was
    trained for this bin (its observation has one slot set per candidate)."""
    from tactofind_policies import learned_policy, scripted_policy

    if kind == "scripted":
        return scripted_policy(env)
    policy = learned_policy("TactoFind/Retrieve-v1")
    trained = policy.model.observation_space["candidate_mask"].shape
    if env.observation_space["candidate_mask"].shape != trained:
        raise SystemExit(f"--policy learned: the shipped agent was trained with env kwargs "
                         f"{policy.info.get('env_kwargs')}; --num-objects must match")
    return policy


def _reset_options(env, target: str | None, seed: int) -> dict | None:
    if target is None:
        return None
    base = env.unwrapped
    names = [a.name for a in base.object_pool]
    if target not in names:
        raise SystemExit(f"--target {target!r} is not in the object set (e.g. {names[:5]})")
    rng = np.random.default_rng(seed)
    others = [n for n in names if n != target]
    picks = list(rng.choice(others, base.num_objects - 1, replace=False))
    slot = int(rng.integers(base.num_objects))
    picks.insert(slot, target)
    return {"objects": picks, "target_index": slot}


def _similarity(policy, obs, j: int) -> float:
    """Candidate j's touch similarity to the target, as the policy saw it."""
    scores = getattr(getattr(policy, "identify", None), "last_scores", None)
    if scores is None and getattr(policy, "features", None) is not None:
        scores = policy.features.similarity(obs)
    return float(scores[j]) if scores is not None else float("nan")


SEGMENT_PHASE = {"probe": "localize", "cluster": "cluster", "tap": "identify",
                 "relocalize": "identify", "grasp": "grasp"}


def _phase(base, action: int) -> str:
    return SEGMENT_PHASE[base.action_layout.decode(action)[0]]


def _snapshot(base) -> tuple[np.ndarray, np.ndarray]:
    """(candidate centers as the pipeline knows them, true object centers now), x-y in m."""
    live = base.taps.buffers[:base.num_candidates]
    return (np.array([b.center for b in live]).reshape(-1, 2),
            base.world.object_positions()[:, :2].copy())


def _candidate_lines(names, centers: np.ndarray, truth: np.ndarray, scores=None) -> list[str]:
    lines = []
    for j, c in enumerate(centers):
        distance = np.linalg.norm(truth - c, axis=1)
        nearest = int(np.argmin(distance))
        score = "" if scores is None else f", similarity {scores[j]:.3f}"
        lines.append(f"  candidate {j}: ({c[0]:+.3f}, {c[1]:+.3f}) m; nearest object "
                     f"{names[nearest]} at ({truth[nearest][0]:+.3f}, {truth[nearest][1]:+.3f}), "
                     f"{100 * distance[nearest]:.1f} cm away{score}")
    return lines


def _report(base, names, info: dict, seen: dict) -> None:
    """Each phase's figures, at the moment the phase ended (the same moments as ``info``'s)."""
    if "localized" in seen:
        centers, truth = seen["localized"]
        print(f"localization (K-means answer against the objects then): "
              f"{'ok' if info.get('localized') else 'failed'}, K = {len(centers)}, mean center "
              f"error {100 * info.get('center_error', float('nan')):.1f} cm")
        print("\n".join(_candidate_lines(names, centers, truth)))
    else:
        print("localization: no answer (the episode ended before clustering)")
    if "identified" in seen:
        centers, truth = seen["identified"]
        choice = seen["choice"]
        target = base.target_index
        print(f"identification (candidates as last relocalized, against the objects then): "
              f"chose candidate {choice}, {'right' if info.get('identified') else 'wrong'} "
              f"(the target {names[target]} is "
              f"{100 * np.linalg.norm(truth[target] - centers[choice]):.1f} cm from it)")
        print("\n".join(_candidate_lines(names, centers, truth, seen["scores"])))
    grasped = info.get("grasped_index", -1)
    if grasped >= 0:
        print(f"grasp: lifted {names[grasped]} and held it {GRASP_HOLD}"
              + ("" if grasped == base.target_index else ": not the target"))
    elif "identified" in seen:
        print(f"grasp: lifted nothing (no object held {GRASP_HOLD})")
    else:
        print("grasp: lifted nothing (the episode reached its time limit before a grasp)")


def _summary(names, target: int, info: dict) -> str:
    """One line: success, or the first phase that failed."""
    if info.get("is_success"):
        return f"SUCCESS: retrieved the target {names[target]}"
    if not info.get("localized"):
        phase = "localization"
    elif not info.get("identified"):
        phase = "identification"
    else:
        phase = "grasp"
    return f"FAILURE at {phase}: the target {names[target]} was not retrieved"


def run(args) -> int:
    import gymnasium as gym
    from tqdm import tqdm

    import tactofind_envs  # noqa: F401  (registers the ids)
    from tactofind_policies.retrieve_plots import plot_occupancy, plot_taps

    cfg = RetrieveConfig(**config_kwargs(RetrieveConfig, args))
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    env = gym.make("TactoFind/Retrieve-v1", num_objects=cfg.num_objects,
                   object_split=cfg.object_split, object_set=cfg.object_set,
                   render_mode="rgb_array" if cfg.video else None, width=640, height=480)
    if cfg.video:
        from tactofind_envs.video import SubstepVideo

        env = SubstepVideo(env, out, name_prefix="retrieve", fps=VIDEO_FPS,
                           speedup=VIDEO_SPEEDUP)
    base = env.unwrapped
    policy = make_policy(cfg.policy, env)
    masks = {"action_masks": base.action_masks} if cfg.policy == "learned" else {}
    start = time.perf_counter()
    obs, info = env.reset(seed=cfg.seed, options=_reset_options(env, cfg.target, cfg.seed))
    names = [a.name for a in base.world.objects]
    print(f"bin: {', '.join(names)}; target: {names[base.target_index]} "
          f"({len(base.taps.target.sequence()[0])} contacts at the known pose)")
    counts = dict.fromkeys(PHASES, 0)
    seen: dict = {}  # what the pipeline knew, and where the objects were, as phases ended
    with tqdm(unit="action", desc="retrieve") as bar:
        while True:
            action, _ = policy.predict(obs, **{k: f() for k, f in masks.items()})
            phase = _phase(base, int(action))
            if phase == "grasp":  # identification is over: the candidates as last known
                seen["identified"] = _snapshot(base)
                seen["choice"] = base.action_layout.decode(int(action))[1][0]
                seen["scores"] = [_similarity(policy, obs, j) for j in range(base.num_candidates)]
            counts[phase] += 1
            bar.set_postfix_str(f"phase: {phase}", refresh=False)
            bar.update()
            obs, reward, terminated, truncated, info = env.step(action)
            if phase == "cluster":  # the localization answer, at the moment it was given
                seen["localized"] = _snapshot(base)
            if terminated or truncated:
                break
    wall = time.perf_counter() - start
    print("actions per phase: " + ", ".join(f"{p} {n}" for p, n in counts.items()))
    _report(base, names, info, seen)
    print(f"{info.get('successful_taps')} contacts, {info.get('probes')} probes, mean "
          f"displacement {100 * info['displacement']:.2f} cm; {base.data.time:.0f} s "
          f"simulated in {wall:.1f} s")
    print(_summary(names, base.target_index, info))

    localized = seen.get("localized")
    predicted, truth = localized if localized else _snapshot(base)
    plot_occupancy(base, predicted, truth, out / "occupancy.png",
                   when=f"after {info.get('probes')} probes, at the K-means answer")
    plot_taps(base, out / "taps.png")
    written = ["occupancy.png", "taps.png"]
    env.close()
    if cfg.video:  # the wrapper names videos by episode; this command makes one
        env.last_path.replace(out / "retrieve.mp4")
        written.append("retrieve.mp4")
    print(f"wrote {', '.join(str(out / w) for w in written)}")
    return 0
