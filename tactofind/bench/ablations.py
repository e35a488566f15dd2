"""The settings of the tables' ablation rows, chosen on development seeds (below
``tactofind_envs.seeds.EVAL_SEED_START``) and shared by every table that has such a row."""

from __future__ import annotations

# rad, the deflection guard of the ablation rows ("..., deflection guard"): a probe also stops
# when a finger joint leaves its start by this much (an unsensed servo box presses on an
# object). Chosen on development seeds 100..119 of Localize-v0 (3 objects): free descents
# deflect 0.017 rad, servo-box presses 0.08-1.2 rad.
DEFLECTION_GUARD = 0.04

# rad, the squeeze of the ablation rows ("..., firm squeeze"): every J1 squeezed this far past
# first contact (1.8 N m) instead of the adaptive 0.12..0.24 rad. Chosen on development seeds
# 600,000..600,199 of Grasp-v0 (val split): lifted 76.0 % adaptive, 84.0 % adaptive up to
# 0.36 rad, 89.5 % at 0.36 fixed, 88.5 % at 0.36 up to 0.48.
GRASP_SQUEEZE = 0.36
