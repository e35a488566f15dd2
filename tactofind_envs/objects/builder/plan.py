"""The committed object set's plan (names, seeds, splits), the build of one entry, the catalog.

The plan is pure data derived from :data:`SET_SEED`: for every family a number of objects per
split, each with its own seed. ``val`` and ``test`` objects come from held-out bands of each
family's primary parameter (see :mod:`tactofind_envs.objects.builder.generators`), and the
``ring`` family (rings, tori, washers, nuts) appears only in ``test``: a whole family never seen
in training, as the paper tests identification on novel objects. Building an object is a pure
function of its plan entry, so ``tactofind objects build`` reproduces ``meshes/`` byte for byte.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from tactofind_envs.atomic import atomic_write
from tactofind_envs.objects.catalog import CATALOG_VERSION, SPLITS
from tactofind_envs.objects.errors import MeshError

SET_SEED = 20240501
HELD_OUT_FAMILY = "ring"
# family -> objects in (train, val, test); 150 / 32 / 32.
COUNTS = {
    "bottle": (19, 4, 2), "cup": (19, 4, 2), "mug": (19, 4, 2), "prism": (19, 4, 2),
    "superquadric": (19, 4, 2), "box": (19, 4, 2), "composite": (18, 4, 2), "cone": (18, 4, 2),
    HELD_OUT_FAMILY: (0, 0, 16),
}
MAX_ATTEMPTS = 5  # a draw that rests in no pose is redrawn with the next sub-seed


@dataclasses.dataclass(frozen=True)
class PlanEntry:
    """What to generate for one committed object."""

    name: str
    family: str
    split: str
    seed: int


def plan() -> list[PlanEntry]:
    """Every object of the committed set, in catalog order."""
    entries = []
    for f_idx, (family, counts) in enumerate(COUNTS.items()):
        for s_idx, (split, n) in enumerate(zip(SPLITS, counts, strict=True)):
            for k in range(n):
                seed = SET_SEED + 10000 * f_idx + 1000 * s_idx + 10 * k
                entries.append(PlanEntry(f"{family}_{split}_{k:02d}", family, split, seed))
    return entries


def build_entry(item: PlanEntry, root: Path) -> dict:
    """Generate, process and write one object under ``root/<name>/``; return its entry."""
    # Imported here: the plan is data, and reading it needs neither coacd nor manifold3d.
    from tactofind_envs.objects.builder.generators import generate
    from tactofind_envs.objects.builder.process import process_solid

    last_error = None
    for attempt in range(MAX_ATTEMPTS):
        seed = item.seed + attempt
        solid, params = generate(item.family, seed, item.split)
        try:
            processed = process_solid(solid, Path(root) / item.name, item.name, seed)
        except MeshError as err:
            last_error = err
            continue
        return {"name": item.name, "family": item.family, "split": item.split, "seed": seed,
                "source": "generated", "params": params, **processed}
    raise RuntimeError(f"{item.name}: no valid object in {MAX_ATTEMPTS} draws ({last_error})")


def write_catalog(root: Path, entries: list[dict]) -> Path:
    """Write ``catalog.json`` (sorted keys, fixed indent: deterministic) atomically."""
    order = {e.name: i for i, e in enumerate(plan())}
    entries = sorted(entries, key=lambda e: (order.get(e["name"], len(order)), e["name"]))
    doc = {"version": CATALOG_VERSION, "set_seed": SET_SEED, "splits": list(SPLITS),
           "held_out_family": HELD_OUT_FAMILY, "objects": entries}
    path = Path(root) / "catalog.json"
    atomic_write(path, (json.dumps(doc, indent=1, sort_keys=True) + "\n").encode())
    return path
