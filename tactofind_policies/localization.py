"""Localization: the paper's grid probing, and a particle-filter baseline (Murali et al. 2018)."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from tactofind_envs.actions import ActionLayout
from tactofind_envs.metrics import kmeans_centers
from tactofind_policies.base import ScriptedPolicy

# One object's footprint in the probe map: 7.5 occupied 5 cm cells (0.019 m^2) on average,
# measured on development clutter scenes (seeds from 700,000): 7.56 ± 0.80 cells per object
# over 200 twin maps, 7.57 ± 0.96 over 30 physics maps. The probes' fingertip spread dilates
# each object, so this is larger than the objects' own footprints.
OBJECT_MAP_AREA = 7.5 * 0.05 ** 2  # m^2


def estimate_num_objects(occupied: np.ndarray, cell_size: float = 0.05,
                         split_groups: bool = True) -> int:
    """K from an occupancy map when it is not given: each 8-connected group of occupied
    cells counts max(1, round(its area / OBJECT_MAP_AREA)) objects (``split_groups=False``:
    one each, release 0.2's rule and the ``k_by_groups`` variant).

    Separated objects are one group each; touching objects (clutter) merge into one group,
    which its area splits. Counting groups answered 1 for 6 touching objects (0 % clutter
    localization). On the development clutter maps the area rule gets K exactly in 52 % of
    200 twin scenes (K-means then localizes 43 %; 77 % with the true K) and in 33 % of 30
    physics scenes (20 % localized): the map's area varies with the objects' sizes."""
    side = int(round(np.sqrt(len(occupied))))
    labels, count = ndimage.label(np.asarray(occupied).reshape(side, side) > 0.5,
                                  structure=np.ones((3, 3), int))
    if not split_groups:
        return max(1, int(count))
    cells = np.bincount(labels.ravel())[1:]
    per_object = OBJECT_MAP_AREA / cell_size ** 2
    return max(1, int(sum(max(1, round(n / per_object)) for n in cells)))


def answer_k(layout: ActionLayout, segment: str, obs, cell_size: float = 0.05,
             split_groups: bool = True) -> tuple:
    """The index tuple of a done/cluster action: () when K is given, else (k - 1,) with k
    from estimate_num_objects, capped at the layout's range."""
    if not layout.shapes[segment]:
        return ()
    k = min(estimate_num_objects(obs["occupied"], cell_size, split_groups),
            layout.shapes[segment][0])
    return (k - 1,)


class GridProbePolicy(ScriptedPolicy):
    """Probe every cell of the grid once, in order, then end (the env clusters with K-means;
    with K hidden the answer names estimate_num_objects of the map, whose cells are
    ``cell_size`` m wide: the robot's own probing grid)."""

    def __init__(self, layout: ActionLayout, cell_size: float = 0.05, split_groups: bool = True):
        super().__init__()
        self.layout = layout
        self.cell_size = cell_size
        self.split_groups = split_groups

    def act(self, obs, state) -> int:
        unprobed = np.flatnonzero(obs["probed"] < 0.5)
        if len(unprobed):
            return self.layout.encode("probe", int(unprobed[0]))
        return self.layout.encode("done", *answer_k(self.layout, "done", obs, self.cell_size,
                                                       self.split_groups))


class ParticleFilterPolicy(ScriptedPolicy):
    """Particle-filter localization in the spirit of Murali et al. (2018).

    Each particle is a joint hypothesis of the K object centers (discs of a nominal radius).
    A probe's outcome (touch or not) reweights particles by a likelihood with a miss/false-alarm
    rate; particles are resampled with jitter. The next probe is the unprobed cell where the
    particles disagree most (predicted occupancy nearest 0.5); after ``budget`` probes the
    policy declares. The env still scores by clustering the occupancy map, so the answer is the
    filter's: its probes are where the map gets its cells.
    """

    def __init__(self, layout: ActionLayout, centers: np.ndarray, num_objects: int,
                 budget: int | None = None, particles: int = 2000, radius: float = 0.05,
                 seed: int = 0):
        super().__init__()
        self.layout = layout
        self.centers = np.asarray(centers)
        self.k = num_objects
        self.budget = budget or len(self.centers) // 2
        self.n = particles
        self.radius = radius
        self.half = float(np.abs(self.centers).max()) + 0.02
        self.seed = seed

    def new_state(self):
        rng = np.random.default_rng(self.seed)
        return {"rng": rng, "p": rng.uniform(-self.half, self.half, (self.n, self.k, 2)),
                "seen": np.zeros(len(self.centers), bool)}

    def _occupancy(self, particles: np.ndarray, cells: np.ndarray) -> np.ndarray:
        d = np.linalg.norm(particles[:, None, :, :] - cells[None, :, None, :], axis=-1)
        return (d.min(axis=2) < self.radius).astype(float)  # (n, cells)

    def act(self, obs, state) -> int:
        probed = obs["probed"] > 0.5
        rng, particles = state["rng"], state["p"]
        new = probed & ~state["seen"]
        if new.any():
            occ = self._occupancy(particles, self.centers[new])
            hit = obs["occupied"][new] > 0.5
            like = np.where(occ == hit[None, :], 0.9, 0.1).prod(axis=1)
            weights = like / like.sum()
            idx = rng.choice(self.n, self.n, p=weights)
            particles = particles[idx] + rng.normal(0, 0.01, particles.shape)
            state["p"] = np.clip(particles, -self.half, self.half)
            state["seen"] = probed.copy()
        if probed.sum() >= self.budget or probed.all():
            return self.layout.encode("done", *answer_k(self.layout, "done", obs))
        occ = self._occupancy(state["p"][:500], self.centers).mean(axis=0)
        occ[probed] = np.inf
        return self.layout.encode("probe", int(np.argmin(np.abs(occ - 0.5))))

    def estimate(self, row: int = 0) -> np.ndarray:
        """(K, 2) centers: K-means over the particles' object hypotheses."""

        particles = self._states[row]["p"].reshape(-1, 2)
        return kmeans_centers(particles[:: max(1, len(particles) // 3000)], self.k)
