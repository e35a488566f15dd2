"""Tables II and IV of the paper: interaction strategies for identification, in the env.

Each row runs Identify-v0 episodes (5 candidates from the novel ``val`` split, seeds 0..N-1)
with a scripted tapping variant and reports identification accuracy (the default matcher: the
shipped touch encoder, else the radial-histogram baseline), successful taps (contact points
recorded over all five candidates) and the mean object displacement.

    python benchmarks/interaction_tables.py --episodes 100
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from common import mean_se, parallel, provenance, write_markdown

RESULTS = Path(__file__).resolve().parent / "results" / "interaction.md"
NOISY_SIGMA = 1.0  # N, sensor_noise of the noisy-contact row
ROWS = {  # name -> (variant, env kwargs)
    "ours (moving objects)": ("tactofind", {}),
    "no relocalization": ("no_relocalization", {}),
    "noisy sensors": ("tactofind", {"sensor_noise": NOISY_SIGMA}),
    "ours (static objects)": ("tactofind", {"static_objects": True}),
}
PAPER = {  # accuracy (5 objects, val), successful taps
    "ours (moving objects)": "69.8 ± 1.2 % | 228.4 ± 0.7",
    "no relocalization": "58.5 ± 1.4 % | 157.1 ± 0.8",
    "noisy sensors": "54.4 ± 1.4 % | 183.8 ± 0.7",
    "ours (static objects)": "86.2 ± 0.9 % | 235.4 ± 1.2",
}


def run_identify(job):
    row, seed, split = job
    import gymnasium as gym

    import tactofind_envs  # noqa: F401
    from tactofind_policies import scripted_policy
    from tactofind_policies.base import run_episode

    variant, kwargs = ROWS[row]
    env = gym.make("TactoFind/Identify-v0", object_split=split, **kwargs)
    policy = scripted_policy(env, variant)
    start = time.perf_counter()
    info, _ = run_episode(env, policy, seed)
    env.close()
    matcher = type(policy.matcher).__name__
    return (row, bool(info["is_success"]), info["successful_taps"], info["displacement"],
            time.perf_counter() - start, matcher)


def write_table(results: dict, episodes: int, split: str, wall: float) -> None:
    matcher = next(iter(results.values()))[0][5] if results else "?"
    lines = [f"# Interaction strategies (paper Tables II and IV), Identify-v0, `{split}` split",
             "", f"Identification by `{matcher}`; 5 candidates per episode.", "",
             "| method | accuracy | successful taps | displacement | episodes | wall s/episode "
             "| paper (accuracy, taps) |", "|---|---|---|---|---|---|---|"]
    for row in ROWS:
        got = results.get(row, [])
        if not got:
            continue
        a, t, d, w = (mean_se([g[i] for g in got]) for i in (1, 2, 3, 4))
        lines.append(f"| {row} | {100 * a[0]:.1f} ± {100 * a[1]:.1f} % | {t[0]:.1f} ± {t[1]:.1f} "
                     f"| {100 * d[0]:.2f} ± {100 * d[1]:.2f} cm | {len(got)} | {w[0]:.1f} "
                     f"| {PAPER[row]} |")
    lines += ["", "Mean ± standard error over episodes. Successful taps: fingertip contacts "
              "recorded on the five candidates (the paper's count is over its own tap schedule, "
              f"so compare trends, not absolute values). Noisy sensors: sensor_noise={NOISY_SIGMA} N.",
              "", provenance(f"0..{episodes - 1} per row", wall)]
    write_markdown(RESULTS, lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--split", default="val", choices=("train", "val", "test"))
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    jobs = [(row, seed, args.split) for seed in range(args.episodes) for row in ROWS]
    results: dict = {}
    start = time.perf_counter()
    for n, out in enumerate(parallel(run_identify, jobs, args.jobs), 1):
        results.setdefault(out[0], []).append(out)
        if n % len(ROWS) == 0:
            write_table(results, args.episodes, args.split, time.perf_counter() - start)
            print(f"{n}/{len(jobs)} episodes", flush=True)


if __name__ == "__main__":
    main()
