"""Figures of the simulated hardware: touch, mount tracking, guarded probes, speed.

- touch: the binary threshold, and the force read at first contact of a guarded descent;
- mount: tracking error while moving at the speed limit and on arrival, over seeded targets;
- guarded probe: overtravel after first contact and object displacement, primitive objects;
- physics steps per second of the full scene (hand + 3 mesh objects) on one core;
- reset time with the same objects and with a new set (compile).

    python benchmarks/world_figures.py
"""

from __future__ import annotations

import time
from pathlib import Path

import mujoco
import numpy as np

from tactofind.bench.provenance import provenance
from tactofind_envs import constants as C
from tactofind_envs.atomic import atomic_write
from tactofind_envs.tasks.localize import LocalizeEnv
from tactofind_envs.world.controllers import MOUNT_SPEED, PROBE_SPEED
from tactofind_envs.world.primitives import default_primitives

RESULTS = Path(__file__).resolve().parent / "results" / "world.md"


def mount_tracking(env, rng, targets=20):
    """Largest lag during moves (setpoint vs measured) and error on arrival, m."""
    ctl, hand = env.controller, env.hand
    lag, arrival = [], []

    def watch():
        lag.append(np.linalg.norm(ctl.mount_setpoint[:3] - hand.mount_position(env.data)[:3]))

    ctl.on_substep = watch
    for _ in range(targets):
        target = (*rng.uniform(-0.2, 0.2, 2), rng.uniform(0.3, 0.55))
        ctl.move_mount(target)
        arrival.append(np.linalg.norm(hand.mount_position(env.data)[:3] - target))
    ctl.on_substep = None
    return max(lag), float(np.median(arrival)), max(arrival)


def guarded_probes(seeds=10):
    """Force at first contact, overtravel and object displacement for probes on primitives."""
    forces, overtravel, moved = [], [], []
    for seed in range(seeds):
        env = LocalizeEnv(num_objects=1, object_set=default_primitives())
        env.reset(seed=seed)
        ctl, hand = env.controller, env.hand
        start = env.object_positions()[0].copy()
        ctl.move_mount((*start[:2], 0.45))
        result = ctl.descend()
        z_contact = hand.mount_position(env.data)[2]
        forces.append(hand.touch_forces(env.data).max())
        lowest = [z_contact]
        def record(lowest=lowest, hand=hand, data=env.data):
            lowest.append(hand.mount_position(data)[2])

        ctl.on_substep = record
        ctl.hold(0.1)
        overtravel.append(z_contact - min(lowest))
        moved.append(np.linalg.norm(env.object_positions()[0, :2] - start[:2]))
        assert result.stopped_on_contact
        env.close()
    return np.array(forces), np.array(overtravel), np.array(moved)


def physics_speed(seconds=5.0):
    env = LocalizeEnv(num_objects=3, object_split="train")
    env.reset(seed=0)
    model, data = env.model, env.data
    steps = int(seconds / model.opt.timestep)
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return steps / (time.perf_counter() - start)


def reset_times(n=10):
    env = LocalizeEnv(num_objects=3, object_split="train")
    env.reset(seed=0)
    names = [a.name for a in env.objects]
    same, new = [], []
    for seed in range(1, n + 1):
        t = time.perf_counter()
        env.reset(seed=seed, options={"objects": names})
        same.append(time.perf_counter() - t)
        t = time.perf_counter()
        env.reset(seed=1000 + seed)  # a new draw of objects: a compile
        new.append(time.perf_counter() - t)
    return float(np.median(same)), float(np.median(new))


def main() -> None:
    start = time.perf_counter()
    rng = np.random.default_rng(0)
    env = LocalizeEnv(num_objects=1, object_set=default_primitives())
    env.reset(seed=0)
    lag, arrival_median, arrival_max = mount_tracking(env, rng)
    forces, overtravel, moved = guarded_probes()
    sps = physics_speed()
    same, new = reset_times()
    lines = [
        "# The simulated hardware: touch, mount, guarded probes, speed", "",
        "| figure | value |", "|---|---|",
        f"| binary contact threshold | {C.CONTACT_THRESHOLD_N} N (touch-sensor normal force) |",
        f"| touch force when the descent at {PROBE_SPEED} m/s stops | median {np.median(forces):.2f} N,"
        f" max {forces.max():.2f} N |",
        f"| mount lag while moving at {MOUNT_SPEED} m/s (20 moves) | max {lag * 1e3:.2f} mm |",
        f"| mount error on arrival | median {arrival_median * 1e3:.2f} mm, max "
        f"{arrival_max * 1e3:.2f} mm |",
        f"| overtravel after the guarded stop | median {np.median(overtravel) * 1e3:.2f} mm, "
        f"max {overtravel.max() * 1e3:.2f} mm |",
        f"| horizontal object displacement by a guarded probe (10 primitives) | median "
        f"{np.median(moved) * 1e3:.3f} mm, max {moved.max() * 1e3:.3f} mm |",
        f"| physics steps/s, hand + 3 mesh objects, one core | {sps:.0f} ({sps * 0.0025:.0f}x real time) |",
        f"| reset, same objects | {same * 1e3:.1f} ms (median of 10) |",
        f"| reset, new objects (MjSpec compile) | {new * 1e3:.1f} ms (median of 10) |",
        "", "Reset includes placing the objects and 0.3 s of settling physics.", "",
        *provenance("mount targets: numpy default_rng(0); probe scenes 0..9; speed scene 0; "
                    "resets 1..10 and 1001..1010", time.perf_counter() - start, "1 process"),
    ]
    atomic_write(RESULTS, "\n".join(lines) + "\n")
    print("\n".join(lines[:14]))


if __name__ == "__main__":
    main()
