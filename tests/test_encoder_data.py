"""Touch dataset generation (atomic, resumable, seeded), evaluation protocol, training and CLI."""

from __future__ import annotations

import argparse

import numpy as np
import pytest
import torch
from test_encoder_synth import fake_tap, make_assets, make_dataset

from tactofind_policies.encoder import RadialHistogramMatcher, load_encoder
from tactofind_policies.encoder.cli import add_subcommand
from tactofind_policies.encoder.data import generate, job_seed
from tactofind_policies.encoder.dataset import (
    TouchSequence,
    load_split,
    read_shard,
    shard_complete,
    shard_name,
    write_shard,
)
from tactofind_policies.encoder.evaluate import evaluate, flatten, make_trials
from tactofind_policies.encoder.train import TrainConfig, train

torch.set_num_threads(1)


def _read_all(root, split="train"):
    ds = load_split(root, split)
    return {n: [(s.points.tobytes(), s.seed) for s in v] for n, v in ds.by_object.items()}


def test_shard_round_trip_and_bad_shard(tmp_path):
    seqs = make_dataset(1, 3).by_object["shape_000"]
    path = write_shard(tmp_path / "a.npz", seqs, family="synthetic")
    back = read_shard(path)
    assert [s.pose for s in back] == [s.pose for s in seqs]
    np.testing.assert_array_equal(back[1].points, seqs[1].points)
    assert back[0].finger.dtype == np.int64 and back[0].points.dtype == np.float32
    assert shard_complete(path, 3) and not shard_complete(path, 4)
    (tmp_path / "bad.npz").write_bytes(b"PK\x03\x04 truncated")
    assert not shard_complete(tmp_path / "bad.npz", 1)
    with pytest.raises(ValueError, match="bad.npz"):
        read_shard(tmp_path / "bad.npz")
    with pytest.raises(ValueError, match="one object per shard"):
        write_shard(tmp_path / "c.npz", [seqs[0], TouchSequence(seqs[0].points, seqs[0].finger,
                                                                 seqs[0].tap, "other")])
    assert not list(tmp_path.glob(".tmp-*"))


def test_job_seed_is_stable_and_distinct():
    assert job_seed(0, "mug", 3) == job_seed(0, "mug", 3)
    assert len({job_seed(0, "mug", p) for p in range(50)}) == 50
    assert job_seed(1, "mug", 3) != job_seed(0, "mug", 3)
    assert job_seed(0, "mug", 0) == 1817139185  # fixed across processes and runs


def test_generate_is_deterministic_resumable_and_parallel(tmp_path):
    assets = make_assets(4)
    calls = []

    def counting_tap(asset, seed, **kw):
        calls.append((asset.name, seed))
        return fake_tap(asset, seed, **kw)

    s1 = generate(tmp_path / "a", poses=3, jobs=1, seed=7, objects=assets, tap_fn=counting_tap,
                  progress=False)
    assert s1["rollouts"] == 12 and len(calls) == 12 and s1["failed_rollouts"] == 0
    (tmp_path / "a" / "train" / "shape_002.npz").unlink()  # as if killed before this shard
    calls.clear()
    s2 = generate(tmp_path / "a", poses=3, jobs=1, seed=7, objects=assets, tap_fn=counting_tap,
                  progress=False)
    assert s2["generated_objects"] == 1 and {c[0] for c in calls} == {"shape_002"}
    generate(tmp_path / "b", poses=3, jobs=2, seed=7, objects=assets, tap_fn=fake_tap,
             progress=False)
    assert _read_all(tmp_path / "a") == _read_all(tmp_path / "b")
    generate(tmp_path / "c", poses=3, jobs=1, seed=8, objects=assets, tap_fn=fake_tap,
             progress=False)
    assert _read_all(tmp_path / "a") != _read_all(tmp_path / "c")
    assert load_split(tmp_path / "a", "train").manifest["poses"] == 3


@pytest.mark.parametrize("backend", ["local", pytest.param("ray", marks=pytest.mark.slow)])
def test_generate_on_a_jobs_pool_matches_the_default(tmp_path, backend):
    """The same shards from the library's own loop and from tactofind.jobs' pools (the map is
    a parameter: the library never imports the application)."""
    from tactofind.jobs import make_pool

    if backend == "ray":
        pytest.importorskip("ray")
        import sys

        import ray.cloudpickle

        ray.cloudpickle.register_pickle_by_value(sys.modules[fake_tap.__module__])
    assets = make_assets(3)
    generate(tmp_path / "a", poses=3, jobs=1, seed=7, objects=assets, tap_fn=fake_tap,
             progress=False)
    with make_pool(backend, 2) as pool:
        s = generate(tmp_path / "b", poses=3, seed=7, objects=assets, tap_fn=fake_tap,
                     progress=False, map_fn=pool.imap_unordered, workers=pool.workers)
    assert s["jobs"] == 2 and s["rollouts"] == 9
    assert _read_all(tmp_path / "a") == _read_all(tmp_path / "b")


def test_failed_rollouts_are_recorded_not_fatal(tmp_path):
    def flaky(asset, seed, **kw):
        if asset.name == "shape_001":
            raise RuntimeError("simulator exploded")
        return fake_tap(asset, seed)

    s = generate(tmp_path, poses=2, jobs=1, objects=make_assets(2), tap_fn=flaky,
                 progress=False)
    assert s["failed_rollouts"] == 2 and "simulator exploded" in s["errors"][0]
    ds = load_split(tmp_path, "train")
    assert len(ds.by_object["shape_001"][0].points) == 0
    assert ds.filtered(min_points=1).objects == ["shape_000"]


def test_trials_follow_the_protocol():
    ds = make_dataset(8, 3)
    flat, index = flatten(ds)
    owner = {i: n for n, idx in index.items() for i in idx}
    for tr in make_trials(index, 5, 50, seed=1):
        names = [owner[c] for c in tr.candidates]
        assert len(set(names)) == 5 and names[tr.answer] == owner[tr.query]
        assert tr.candidates[tr.answer] != tr.query  # the target at another pose
    assert make_trials(index, 3, 20, 4) == make_trials(index, 3, 20, 4)
    with pytest.raises(ValueError, match="candidates"):
        make_trials(index, 9, 10)


def test_baseline_and_oracle_on_synthetic_shapes():
    ds = make_dataset(20, 4)
    res = evaluate(RadialHistogramMatcher(), ds, candidates=5, trials=200)
    assert res["accuracy"] > 0.6 and 0 < res["stderr"] < 0.05

    assert RadialHistogramMatcher().embed(np.zeros((0, 3))).tolist()[0] == 1.0


def test_train_end_to_end_with_resume(tmp_path):
    ds_root = tmp_path / "data"
    assets = make_assets(10)
    generate(ds_root, poses=4, jobs=1, objects=assets, tap_fn=fake_tap, progress=False)
    generate(ds_root, split="val", poses=3, jobs=1, objects=make_assets(6, seed=5),
             tap_fn=fake_tap, progress=False)
    small = {"dim": 32, "layers": 1, "heads": 2, "ff": 64, "out_dim": 32}
    cfg = TrainConfig(max_steps=6, batch_objects=8, threads=1, model=small, warmup_steps=2)
    out = train(ds_root, cfg, logdir=tmp_path / "log", progress=False)
    assert out["steps"] == 6 and out["val_accuracy_5"] is not None
    assert (tmp_path / "log" / "checkpoint.pt").is_file()
    assert list((tmp_path / "log").glob("events.out.tfevents.*"))
    enc = load_encoder(out["weights"])
    assert enc.arch == "transformer" and enc.meta["steps"] == 6
    cfg2 = TrainConfig(max_steps=9, batch_objects=8, threads=1, model=small, warmup_steps=2)
    again = train(ds_root, cfg2, logdir=tmp_path / "log", resume=True, progress=False)
    assert again["steps"] == 9
    with pytest.raises(ValueError, match="checkpoint"):
        train(ds_root, TrainConfig(arch="lstm", max_steps=1, threads=1), logdir=tmp_path / "log",
              resume=True, progress=False)


def test_cli_parses_the_documented_commands():
    parser = argparse.ArgumentParser()
    add_subcommand(parser.add_subparsers(dest="command", required=True))
    a = parser.parse_args(["encoder", "data", "--out", "d", "--split", "val", "--poses", "5"])
    assert (a.out, a.object_split, a.poses, a.workers, a.seed) == ("d", "val", 5, 2, 0)
    assert callable(a.func)
    a = parser.parse_args(["encoder", "train", "--data", "d", "--arch", "lstm", "--loss",
                           "triplet", "--minutes", "1.5", "--resume"])
    assert (a.arch, a.loss, a.budget_minutes, a.resume) == ("lstm", "triplet", 1.5, True)
    a = parser.parse_args(["encoder", "eval", "--split", "test", "--candidates", "5", "3"])
    assert a.candidates == [5, 3] and a.trials == 500


def test_cli_eval_runs_baseline(tmp_path, capsys):
    generate(tmp_path, split="val", poses=3, jobs=1, objects=make_assets(6), tap_fn=fake_tap,
             progress=False)
    parser = argparse.ArgumentParser()
    add_subcommand(parser.add_subparsers(dest="command", required=True))
    a = parser.parse_args(["encoder", "eval", "--data", str(tmp_path), "--baseline",
                           "--candidates", "3", "--trials", "40"])
    assert a.func(a) == 0
    assert "3 candidates" in capsys.readouterr().out


def test_multi_object_rollouts_tap_among_distractors_drawn_by_the_rollout_seed(tmp_path):
    """num_objects=3: each rollout's tap function gets 2 distractors of the split, never the
    tapped object itself, the same ones for the same rollout seed."""
    from tactofind_policies.encoder.data import distractors_for

    assets = make_assets(5)
    seen = []

    def tap_among(asset, seed, distractors=(), **kw):
        seen.append((asset.name, seed, tuple(d.name for d in distractors)))
        return fake_tap(asset, seed, **kw)

    tapping = {"num_objects": 3}
    generate(tmp_path / "a", poses=2, jobs=1, objects=assets, tap_fn=tap_among,
             tapping=tapping, progress=False)
    assert len(seen) == 10
    for name, _, others in seen:
        assert len(others) == 2 and name not in others and len(set(others)) == 2
    first = list(seen)
    seen.clear()
    generate(tmp_path / "b", poses=2, jobs=1, objects=assets, tap_fn=tap_among,
             tapping=tapping, progress=False)
    assert sorted(seen) == sorted(first)
    by_name = {a.name: a for a in assets}
    with pytest.raises(ValueError, match="num_objects=6 needs 5 distractors"):
        distractors_for(by_name, "shape_000", 5)
    with pytest.raises(ValueError, match="num_objects must be an integer >= 1"):
        generate(tmp_path / "c", poses=1, objects=assets, tap_fn=tap_among,
                 tapping={"num_objects": 0}, progress=False)


def test_tapping_an_object_among_distractors_in_physics():
    """A real rollout: the tapped object shares the paper world's bin with two others."""
    from tactofind_envs.world.primitives import default_primitives
    from tactofind_policies.tapping import tap_object

    target, *others = default_primitives()[:3]
    record = tap_object(target, seed=3, distractors=tuple(others))
    assert record.object_name == target.name and len(record.points) > 5
    assert np.isfinite(record.displacement)


def test_distractors_that_do_not_fit_are_drawn_again():
    """Dataset rollouts and the crowded encoder row: when the drawn distractors cannot be placed
    around the tapped object, the same seeded generator draws others (the first draw is kept
    otherwise)."""
    import numpy as np

    from tactofind_envs.world.scene import PlacementError
    from tactofind_policies.encoder.data import tap_among

    calls = []

    def tap_object(asset, seed, distractors, **options):
        calls.append(distractors)
        if len(calls) == 1:
            raise PlacementError("could not place")
        return "tapped"

    others = list("abcdefgh")
    assert tap_among(tap_object, "x", 7, others, 2, {}) == "tapped"
    first = tuple(others[i] for i in np.random.default_rng(7).choice(len(others), 2, replace=False))
    assert len(calls) == 2 and calls[0] == first and calls[1] != calls[0]

    def never_fits(asset, seed, distractors, **options):
        raise PlacementError("could not place")

    with pytest.raises(PlacementError):  # after DISTRACTOR_DRAWS draws, the error stands
        tap_among(never_fits, "x", 7, others, 2, {})


def test_a_rerun_retries_the_failed_rollouts_and_keeps_the_others(tmp_path):
    """A rollout that raised is stored empty (NaN displacement); the next run of the same split
    redoes only those poses, with the same seeds, and the shard then holds every pose."""
    from tactofind_policies.encoder.data import failed

    assets = make_assets(3)
    calls, broken = [], {"shape_001"}

    def flaky(asset, seed, **kw):
        calls.append((asset.name, seed))
        if asset.name in broken:
            raise RuntimeError("a transient failure")
        return fake_tap(asset, seed, **kw)

    first = generate(tmp_path, poses=2, jobs=1, objects=assets, tap_fn=flaky, progress=False)
    assert first["failed_rollouts"] == 2
    shard = tmp_path / "train" / shard_name("shape_001")
    assert [failed(s) for s in read_shard(shard)] == [True, True]
    seeds = sorted(seed for name, seed in calls if name == "shape_001")
    calls.clear()
    broken.clear()
    second = generate(tmp_path, poses=2, jobs=1, objects=assets, tap_fn=flaky, progress=False)
    assert second["rollouts"] == 2 and second["failed_rollouts"] == 0
    assert second["total_seconds"] == pytest.approx(first["total_seconds"] + second["seconds"],
                                                    abs=0.02)  # a resumed run adds up
    assert sorted(seed for _, seed in calls) == seeds  # only the failed ones, same seeds
    assert not any(failed(s) for s in read_shard(shard)) and len(read_shard(shard)) == 2
    assert generate(tmp_path, poses=2, jobs=1, objects=assets, tap_fn=flaky,
                    progress=False)["rollouts"] == 0  # nothing left to do
    broken.add("shape_002")  # a shard of 2 poses, failed, retried by a run asking for 1 pose
    generate(tmp_path / "b", poses=2, jobs=1, objects=assets, tap_fn=flaky, progress=False)
    broken.clear()
    again = generate(tmp_path / "b", poses=1, jobs=1, objects=assets, tap_fn=flaky,
                     progress=False)
    shard = tmp_path / "b" / "train" / shard_name("shape_002")
    assert again["rollouts"] == 2 and len(read_shard(shard)) == 2
    assert not any(failed(s) for s in read_shard(shard))


def _two_roots(tmp_path, assets, alone_poses: int, crowd_poses: int):
    """Train splits under tmp_path/alone and tmp_path/crowd (fake taps), pooled."""
    from tactofind_policies.encoder.train import resolve_split

    for name, poses, seed in (("alone", alone_poses, 1), ("crowd", crowd_poses, 2)):
        generate(tmp_path / name, poses=poses, jobs=1, seed=seed, objects=assets,
                 tap_fn=fake_tap, progress=False)
    return resolve_split([tmp_path / "alone", tmp_path / "crowd"], "train")


def test_several_dataset_roots_pool_each_objects_sequences(tmp_path):
    """Training data from two roots (tapping alone, tapping among distractors): every object's
    sequences of both, so a positive pair may span the two conditions; val pooled alike."""
    from tactofind_policies.encoder.train import resolve_split

    assets = make_assets(3)
    pooled = _two_roots(tmp_path, assets, alone_poses=2, crowd_poses=3)
    assert pooled.objects == sorted(a.name for a in assets)
    assert all(len(seqs) == 5 for seqs in pooled.by_object.values())
    assert len(pooled.manifest["pooled"]) == 2
    assert all(sorted(q.source for q in seqs) == [0, 0, 1, 1, 1]
               for seqs in pooled.by_object.values())
    assert resolve_split([tmp_path / "alone", tmp_path / "crowd"], "val") is None  # none had one
    generate(tmp_path / "crowd", split="val", poses=2, jobs=1, objects=assets, tap_fn=fake_tap,
             progress=False)
    assert len(resolve_split([tmp_path / "alone", tmp_path / "crowd"], "val")) == 6


def test_across_pairs_take_one_pose_from_each_pooled_root(tmp_path):
    """pairs="across": each positive pair is one sequence tapped alone and one tapped among
    distractors; "any" draws pairs within one root too; a bad mode names the valid ones."""
    from tactofind_policies.encoder.train import PairSampler

    pooled = _two_roots(tmp_path, make_assets(4), alone_poses=3, crowd_poses=3)

    def pair_sources(pairs):
        sampler = PairSampler(pooled, batch_objects=4, max_len=32, n_rot=3, seed=0, pairs=pairs)
        spans = []
        for _ in range(20):
            for obj in range(len(sampler.names)):
                first, second = sampler._two_poses(sampler.seqs[obj])
                spans.append(first.source != second.source)
        return spans

    assert all(pair_sources("across"))
    assert not all(pair_sources("any"))  # same-root pairs happen (0.6 of pairs span roots)
    with pytest.raises(ValueError, match=r"pairs='both'.*'any', 'across'"):
        PairSampler(pooled, batch_objects=4, max_len=32, n_rot=3, seed=0, pairs="both")
