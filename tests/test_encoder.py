"""Touch encoder: invariance, determinism, losses, training steps and weight-file errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from test_encoder_synth import make_dataset

from tactofind_policies.encoder import EncoderWeightsError, load_encoder
from tactofind_policies.encoder.losses import info_nce, triplet
from tactofind_policies.encoder.models import (
    TouchEncoder,
    build_model,
    collate,
    full_config,
    sequence_features,
)
from tactofind_policies.encoder.train import PairSampler
from tactofind_policies.encoder.weights import save_weights

torch.set_num_threads(1)
SMALL = {"transformer": {"dim": 32, "layers": 2, "heads": 4, "ff": 64, "out_dim": 32},
         "lstm": {"dim": 32, "layers": 1, "out_dim": 32}}


def _encoder(arch: str = "transformer", seed: int = 0, n_rot: int = 3) -> TouchEncoder:
    torch.manual_seed(seed)
    return TouchEncoder(build_model(arch, **SMALL[arch]), arch, SMALL[arch], n_rot=n_rot)


def _sequence(i: int = 0):
    ds = make_dataset(4, 2, seed=1)
    return ds.by_object[ds.objects[i]][0].as_tuple()


def _rotate(points, angle, pivot=(0.3, -0.2)):
    c, s = math.cos(angle), math.sin(angle)
    out = np.array(points, dtype=np.float64)
    xy = out[:, :2] - pivot
    out[:, 0], out[:, 1] = c * xy[:, 0] - s * xy[:, 1], s * xy[:, 0] + c * xy[:, 1]
    return out.astype(np.float32)


@pytest.mark.parametrize("arch,n_rot", [("transformer", 3), ("lstm", 3), ("transformer", 2)])
def test_embedding_is_unit_norm_and_invariant_to_rotation_about_z(arch, n_rot):
    enc = _encoder(arch, n_rot=n_rot)
    pts, fin, tap = _sequence()
    z0 = enc.embed(pts, fin, tap)
    assert z0.shape == (32,) and abs(np.linalg.norm(z0) - 1) < 1e-5
    worst = 0.0
    for angle in np.random.default_rng(0).uniform(0, 2 * np.pi, 6):
        z = enc.embed(_rotate(pts, angle), fin, tap)
        worst = max(worst, 1.0 - float(z @ z0))
    assert worst < 1e-5
    other = enc.embed(*_sequence(1))
    assert 1.0 - float(other @ z0) > 10 * max(worst, 1e-6)  # the encoder is not constant


def test_features_are_translation_invariant_and_keep_height():
    pts, fin, tap = _sequence()
    shifted = pts + np.array([0.2, -0.1, 0.0], np.float32)
    a, b = sequence_features(pts, fin, tap), sequence_features(shifted, fin, tap)
    np.testing.assert_allclose(a, b, atol=1e-4)
    raised = sequence_features(pts + np.array([0, 0, 0.05], np.float32), fin, tap)
    assert not np.allclose(a[:, 2], raised[:, 2])


def test_same_seed_gives_same_embeddings_and_eval_is_deterministic():
    seqs = [_sequence(i) for i in range(3)]
    a, b = _encoder(seed=3), _encoder(seed=3)
    np.testing.assert_array_equal(a.embed_batch(seqs), b.embed_batch(seqs))
    np.testing.assert_array_equal(a.embed_batch(seqs), a.embed_batch(seqs))
    batch = a.embed_batch(seqs)
    np.testing.assert_allclose(batch[1], a.embed(*seqs[1]), atol=1e-5)


def test_empty_and_tiny_sequences():
    enc = _encoder()
    empty = enc.embed(np.zeros((0, 3)), np.zeros(0, int), np.zeros(0, int))
    assert empty.shape == (32,) and empty[0] == 1.0 and abs(np.linalg.norm(empty) - 1) < 1e-6
    one = enc.embed(np.array([[0.1, 0.2, 0.03]]), np.array([1]), np.array([0]))
    assert abs(np.linalg.norm(one) - 1) < 1e-5
    Z = enc.embed_batch([(np.zeros((0, 3)), [], []), _sequence()])
    assert Z.shape == (2, 32) and np.all(np.isfinite(Z))
    with pytest.raises(ValueError, match="same length"):
        enc.embed(np.zeros((3, 3)), np.zeros(2, int), np.zeros(3, int))


def test_losses_prefer_matching_embeddings():
    labels = torch.tensor([0, 0, 1, 1, 2, 2])
    good = torch.nn.functional.normalize(torch.eye(3).repeat_interleave(2, 0), dim=1)
    bad = torch.nn.functional.normalize(torch.eye(3).repeat(2, 1), dim=1)
    assert info_nce(good, labels) < info_nce(bad, labels)
    assert float(triplet(good, labels)) == 0.0 and float(triplet(bad, labels)) > 0.0
    with pytest.raises(ValueError):
        info_nce(good[:3:2], torch.tensor([0, 1]))


@pytest.mark.parametrize("loss_fn", [info_nce, triplet])
def test_few_optimisation_steps_reduce_the_loss(loss_fn):
    torch.manual_seed(0)
    ds = make_dataset(12, 4, seed=2)
    model = build_model("transformer", **SMALL["transformer"])
    sampler = PairSampler(ds, batch_objects=12, max_len=64, n_rot=2, seed=0)
    fixed = PairSampler(ds, batch_objects=12, max_len=64, n_rot=2, seed=99).batch()
    # lr 1e-3: at 3e-3 the triplet loss plateaus or climbs back on some CPUs (0.86 -> 0.98 of
    # its start between steps 25 and 40 on an AMD EPYC), at 1e-3 both losses fall steadily.
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)

    def fixed_loss():
        with torch.no_grad():
            return float(loss_fn(model(fixed[0], fixed[1]), fixed[2]))

    before = fixed_loss()
    for _ in range(40):
        x, lengths, labels = sampler.batch()
        loss = loss_fn(model(x, lengths), labels)
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert fixed_loss() < before * 0.8


def test_collate_pads_and_keeps_lengths():
    feats = [sequence_features(*_sequence(i)) for i in range(2)]
    x, lengths = collate(feats + [np.zeros((0, 8), np.float32)])
    assert x.shape[0] == 3 and lengths.tolist()[:2] == [len(f) for f in feats]
    assert lengths[2] == 0


def test_weights_round_trip(tmp_path):
    enc = _encoder("lstm", seed=5)
    path = save_weights(tmp_path / "w.pt", enc.model, "lstm", full_config("lstm", SMALL["lstm"]),
                        meta={"note": "test"})
    assert path.with_suffix(".json").is_file()
    loaded = load_encoder(path)
    assert loaded.arch == "lstm" and loaded.meta["note"] == "test"
    seqs = [_sequence(i) for i in range(2)]
    np.testing.assert_allclose(loaded.embed_batch(seqs), enc.embed_batch(seqs), atol=1e-6)
    assert not list(tmp_path.glob(".tmp-*"))


def test_bad_weight_files_give_clear_errors(tmp_path):
    enc = _encoder()
    good = save_weights(tmp_path / "good.pt", enc.model, "transformer",
                        full_config("transformer", SMALL["transformer"]))
    data = good.read_bytes()
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(EncoderWeightsError, match="truncated.pt.*truncated or corrupt"):
        load_encoder(truncated)
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"not a zip at all")
    with pytest.raises(EncoderWeightsError, match="garbage.pt"):
        load_encoder(garbage)
    with pytest.raises(EncoderWeightsError, match="not found: .*missing.pt"):
        load_encoder(tmp_path / "missing.pt")
    foreign = tmp_path / "foreign.pt"
    torch.save({"hello": 1}, foreign)
    with pytest.raises(EncoderWeightsError, match="not a TactoFind"):
        load_encoder(foreign)
    payload = torch.load(good, weights_only=True)
    for key, value, pattern in [("version", 99, "version 99"), ("arch", "gru", "unknown arch"),
                                ("config", {**payload["config"], "dim": 48}, "do not match")]:
        bad = tmp_path / f"bad_{key}.pt"
        torch.save({**payload, key: value}, bad)
        with pytest.raises(EncoderWeightsError, match=pattern):
            load_encoder(bad)
    assert issubclass(EncoderWeightsError, ValueError)


def test_dataset_sample_round_trip(tmp_path):
    from tactofind_policies.encoder.dataset import load_sample, save_sample

    ds = make_dataset(5, 3)
    back = load_sample(save_sample(ds, tmp_path / "s.json", objects=4, poses=2))
    assert back.objects == ds.objects[:4] and len(back) == 8
    np.testing.assert_allclose(back.by_object["shape_000"][1].points,
                               ds.by_object["shape_000"][1].points, atol=1e-4)


def test_shipped_weights_load_and_beat_chance():
    """The packaged encoder scores well above chance on its packaged val excerpt."""
    from tactofind_policies.encoder.dataset import load_sample
    from tactofind_policies.encoder.evaluate import evaluate
    from tactofind_policies.encoder.weights import DEFAULT_WEIGHTS, WEIGHTS_DIR

    sample = WEIGHTS_DIR / "val_sample.json"
    assert DEFAULT_WEIGHTS.is_file() and sample.is_file(), "the shipped encoder weights are missing"
    enc = load_encoder()
    assert enc.arch == "transformer" and enc.meta.get("train_sequences", 0) > 0
    res = evaluate(enc, load_sample(sample), candidates=5, trials=200, seed=0)
    # chance is 0.2; this excerpt scored 0.80 (0.835 with 846f8fc's weights, 0.74 with 2c48453's)
    assert res["accuracy"] > 0.45, res
