"""Where Identify's and Grasp's candidate centers start: where a real localization leaves them.

The paper identifies and grasps after its localization, so the centers an agent starts from
carry that localization's errors, outliers (merged or split clusters) included. With the world
setting ``candidate_start="localization"`` (the default) each true center gets an error vector
drawn from the scripted localization's measured errors for the scene's object count
(``localization_errors.json`` beside this file, measured on development seeds; the summary and
the command that wrote it are in ``benchmarks/results/localization_errors.md``); ``"noise"``
adds isotropic Gaussian noise of mean distance ``candidate_center_noise`` instead (the ideal
scenario's start).
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np

from tactofind_envs.metrics import noisy_centers

ERRORS_FILE = Path(__file__).with_name("localization_errors.json")
_REMEDY = ("it ships with the package: reinstall it, or in a source checkout rerun the command "
           "that benchmarks/results/localization_errors.md names")


@lru_cache(maxsize=1)
def measured_errors() -> dict[int, np.ndarray]:
    """Object count -> (n, 2) error vectors, m (predicted minus true center)."""
    try:
        errors = json.loads(ERRORS_FILE.read_text())["errors"]
        table = {int(k): np.asarray(v, float).reshape(-1, 2) for k, v in errors.items()}
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise RuntimeError(f"{ERRORS_FILE} cannot be read ({error}); {_REMEDY}") from error
    table = {k: v for k, v in table.items() if len(v)}
    if not table:
        raise RuntimeError(f"{ERRORS_FILE} holds no error vectors; {_REMEDY}")
    return table


def errors_for(num_objects: int) -> np.ndarray:
    """The measured error vectors of the object count nearest ``num_objects`` (the larger on a
    tie: more objects, more merged clusters)."""
    table = measured_errors()
    nearest = min(table, key=lambda k: (abs(k - num_objects), -k))
    return table[nearest]


def candidate_centers(rng: np.random.Generator, truth: np.ndarray, start: str,
                      noise: float, num_objects: int | None = None) -> np.ndarray:
    """(n, 2) starting centers for the true centers ``truth`` (n, >= 2) of a scene of
    ``num_objects`` objects (default n), as the world setting ``start`` says."""
    if start == "noise":
        return noisy_centers(rng, truth, noise)
    if start != "localization":
        raise ValueError(f"candidate_start={start!r} is not valid; choose 'localization' or "
                         "'noise'")
    errors = errors_for(num_objects or len(truth))
    return truth[:, :2] + errors[rng.integers(len(errors), size=len(truth))]
