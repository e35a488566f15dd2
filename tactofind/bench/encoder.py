"""The touch encoder's identification accuracy, trial by trial, under our offline protocol.

A scene is one trial, run in the simulator: five distinct objects of the novel ``test`` split
(the published one); the target is tapped alone in the bin at one random pose (the touch
"outside the bin") and every candidate at another random pose, by the radial-tapping policy from
the object's true center, with the row's tapping options. Rows with distractors tap each object
among other ``test`` objects, never candidates of the trial; rows naming a scenario tap in that
scenario's world. The trial succeeds for an embedder when the target's candidate has the highest
cosine similarity to the query; the 3-candidate trial keeps the target and the first two other
candidates. Every embedder (the shipped encoder, the radial-histogram baseline and any
``weights`` given as ``NAME=PATH``) scores the same rollouts.

The protocol is ours: the paper's identification figures (its Tables II and III) are measured in
the bin, from localized centers, which is the interaction table (tactofind.bench.interaction);
no paper figure is set against these rows.
"""

from __future__ import annotations

import time

import numpy as np

from tactofind.bench.records import scene_count
from tactofind.bench.runner import select_rows
from tactofind.bench.stats import INTERVALS, family_table, fmt_mean_se, table_head, table_row
from tactofind.bench.threads import single_threaded

NAME = "encoder"
CANDIDATES = 5
CONFIG = {"object_split": "test", "candidates": CANDIDATES}
ROWS = {  # tapping options of tactofind_policies.tapping.tap_object ("distractors": a count)
    "ours": {},
    "no relocalization": {"relocalize": False},
    "noisy sensors": {"sensor_noise": 1.0},
    "ours, each tapped among 2 distractors": {"distractors": 2},
    # Scenarios (tactofind_envs.world.scenarios): the world's sensing and scene settings; in
    # clutter and hard each object is tapped in a touching group of 4 (6, as in their bins,
    # often do not fit around a lying bottle with the target and its pose fixed).
    "ours, ideal": {"scenario": "ideal"},
    "ours, clutter (among 3 touching distractors)": {"scenario": "clutter", "distractors": 3},
    "ours, hard (among 3 touching distractors)": {"scenario": "hard", "distractors": 3},
}
MAIN_ROW = "ours"
_CACHE: dict = {}  # per worker process: the object set and the embedders


def family_of(name: str) -> str:
    """The family of a committed object from its name, ``FAMILY_SPLIT_NN``."""
    return name.rsplit("_", 2)[0]


def units(scenes: int, seed_start: int, weights: dict | None = None,
          rows: tuple | None = None) -> list[dict]:
    return [{"row": row, "seed": seed, "weights": dict(weights or {})}
            for seed in range(seed_start, seed_start + scenes) for row in select_rows(ROWS, rows)]


def _embedders(weights: dict) -> dict:
    from tactofind_policies.encoder import DEFAULT_WEIGHTS, RadialHistogramMatcher, load_encoder

    key = tuple(sorted(weights.items()))
    if key not in _CACHE:
        found = {"encoder": load_encoder()} if DEFAULT_WEIGHTS.exists() else {}
        found["baseline"] = RadialHistogramMatcher()
        found.update({name: load_encoder(path) for name, path in weights.items()})
        _CACHE[key] = found
    return _CACHE[key]


def _objects(split: str) -> list:
    if split not in _CACHE:
        from tactofind_envs.objects import load_object_set

        _CACHE[split] = list(load_object_set(split=split))
    return _CACHE[split]


def run_unit(unit: dict) -> dict:
    from tactofind_policies.encoder.data import tap_among
    from tactofind_policies.tapping import tap_object

    single_threaded()
    objects = _objects(CONFIG["object_split"])
    rng = np.random.default_rng(unit["seed"])
    chosen = [objects[i] for i in rng.choice(len(objects), CANDIDATES, replace=False)]
    seeds = rng.integers(0, 2**31, size=CANDIDATES + 1)  # query, then one per candidate
    order = rng.permutation(CANDIDATES)  # candidate slot -> object; chosen[0] is the target
    answer = int(np.flatnonzero(order == 0)[0])
    options = dict(ROWS[unit["row"]])
    crowd = int(options.pop("distractors", 0))
    others = [o for o in objects if o not in chosen]  # distractors are never candidates

    def tap(asset, seed: int):
        return tap_among(tap_object, asset, seed, others, crowd, options)

    start = time.perf_counter()
    query = tap(chosen[0], int(seeds[0]))
    cands = [tap(chosen[o], int(seeds[1 + o])) for o in order]
    three = sorted([answer] + [j for j in range(CANDIDATES) if j != answer][:2])
    record = {"row": unit["row"], "seed": unit["seed"], "target": chosen[0].name,
              "candidates": [c.object_name for c in cands], "answer": answer,
              "contacts": float(np.mean([len(c.points) for c in [query, *cands]])),
              "displacement": float(np.mean([c.displacement for c in [query, *cands]]))}
    rollouts = [query, *cands]
    touched = [i for i, r in enumerate(rollouts) if len(r.points)]
    for name, embedder in _embedders(unit["weights"]).items():
        # A rollout without a contact has nothing to embed: it cannot be named (score -inf),
        # and a query without one names nobody.
        scores = np.full(CANDIDATES, -np.inf)
        if 0 in touched:
            z = np.asarray(embedder.embed_batch([(rollouts[i].points, rollouts[i].finger,
                                                  rollouts[i].tap) for i in touched]))
            for row, i in zip(z[1:], touched[1:], strict=True):
                scores[i - 1] = float(row @ z[0])
        prefix = "" if name == "encoder" else f"{name}_"
        named, named_3 = int(np.argmax(scores)), three[int(np.argmax(scores[three]))]
        record[f"{prefix}is_success"] = bool(np.isfinite(scores[named]) and named == answer)
        record[f"{prefix}is_success_3"] = bool(np.isfinite(scores[named_3]) and named_3 == answer)
    record["wall"] = time.perf_counter() - start
    return record


def render(records: list[dict], units_: list[dict]) -> list[str]:
    # Embedders in order of first appearance; a row may lack one (measured before it existed,
    # or with other shipped weights, kept under their commit's name): its cells read "-".
    names = list(dict.fromkeys(k[: -len("_is_success")] for r in records for k in r
                               if k.endswith("_is_success")))
    has_encoder = any("is_success" in r for r in records)
    columns = (["encoder"] if has_encoder else []) + names
    label = {"encoder": "shipped encoder", "baseline": "radial-histogram baseline"}
    head = ["tapping", *[f"{label.get(c, c)}, {k} objects" for c in columns for k in (5, 3)],
            "contacts per rollout", "displacement", "trials"]
    lines = [f"# Touch encoder: identification accuracy under our offline protocol, "
             f"`{CONFIG['object_split']}` objects", "",
             "Each object tapped from its true center, the target alone in the bin. The protocol "
             "is ours, and no paper figure shares it: the paper's identification figures (Tables "
             "II and III) are in-bin, from localized centers, and are set against the "
             "interaction table (`interaction.md`).", "",
             *table_head(*head)]
    for row in ROWS:
        got = [r for r in records if r["row"] == row]
        if not got:
            continue
        cells = [row]
        for c in columns:
            prefix = "" if c == "encoder" else f"{c}_"
            if not all(f"{prefix}is_success" in r for r in got):
                cells += ["-", "-"]
                continue
            cells += [fmt_mean_se([r[f"{prefix}is_success"] for r in got], 100, 1, "%"),
                      fmt_mean_se([r[f"{prefix}is_success_3"] for r in got], 100, 1, "%")]
        cells += [fmt_mean_se([r["contacts"] for r in got], 1, 1),
                  fmt_mean_se([r["displacement"] for r in got], 100, 2, "cm"), scene_count(got)]
        lines.append(table_row(*cells))
    lines += ["", INTERVALS.replace("scenes", "trials") + " Each trial taps the target once and each "
              f"of its {CANDIDATES} candidates once (`tactofind_policies.tapping.tap_object`). "
              "Rows naming a scenario tap in that scenario's world "
              "(`tactofind_envs.world.scenarios`); the others in the paper's."]
    main = [{**r, "family": family_of(r["target"])} for r in records if r["row"] == MAIN_ROW]
    if main and has_encoder:
        lines += ["", f"Shipped encoder, 5 candidates, per target family, row \"{MAIN_ROW}\":", "",
                  *family_table(main, "accuracy", "trials")]
    extra = [c for c in columns if c not in label]
    if extra:
        lines.append(f"Columns {', '.join(extra)}: the weights given as NAME=PATH (`--weights`) "
                     "scored on the same rollouts; a commit's name stands for the encoder shipped "
                     "at that commit (`git show COMMIT:tactofind_policies/encoder/weights/"
                     "encoder.pt`).")
    return lines
