"""Which objects are for what: the object splits and the one role of each.

A leaf module (no MuJoCo, no meshes), so that command lines can offer the splits as choices
without loading the object set; :mod:`tactofind_envs.objects.catalog` re-exports both names.
"""

from __future__ import annotations

SPLITS = ("train", "val", "test")
# One role per split, so that a published figure holds on objects nobody tuned on.
SPLIT_ROLES = {
    "train": "trains: the touch encoder and the learned agents learn on it",
    "val": "selects: encoder checkpoints, the grasp squeeze, agent variants and every other "
           "tuning comparison score on it",
    "test": "publishes: every published table scores on it (novel objects, one family held "
            "out of train and val)",
}
