"""Localization: the paper's grid probing, and a particle-filter baseline (Murali et al. 2018)."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from tactofind_envs.actions import ActionLayout
from tactofind_envs.metrics import fast_kmeans_centers, kmeans_centers
from tactofind_envs.world.settings import MAX_NUM_OBJECTS
from tactofind_policies.base import ScriptedPolicy

# One object's footprint in the probe map: 7.5 occupied 5 cm cells (0.019 m^2) on average,
# measured on development clutter scenes (seeds from 700,000): 7.56 ± 0.80 cells per object
# over 200 twin maps, 7.57 ± 0.96 over 30 physics maps. The probes' fingertip spread dilates
# each object, so this is larger than the objects' own footprints.
OBJECT_MAP_AREA = 7.5 * 0.05 ** 2  # m^2


# The price of one more cluster when K is chosen by the map's spread (K_RULES "spread"): the
# drop in the occupied area's second moment about its cluster centers that one more object must
# buy, that of twelve 5 cm cells lying 5 cm from their center (12 x 0.05^2 m^2 x 0.05^2 m^2,
# in m^4, so the same on any cell size). Chosen on development twin
# clutter maps (seeds 710,000..710,299 with K = 6, 723,000.. to 728,000.. with K = 3, 4, 5, 7, 8,
# 100 maps each): K-means success averaged over the six K is 51 %, against 43 % for the area
# rule and 44 % / 47 % for 10 / 14 cells. On 42 development physics maps (K = 6, deflection
# guard, seeds 700,000.. and 700,100..): 50 % against 40.5 %. Above 7 objects it answers too
# few (K = 8: 27 % against 39 %).
SPLIT_COST = 12 * 0.05 ** 4  # m^4

K_RULES = ("area", "groups", "spread")


def check_k_rule(k_rule: str) -> str:
    """``k_rule`` if it is one of K_RULES, else a ValueError naming the valid ones."""
    if k_rule not in K_RULES:
        raise ValueError(f"k_rule={k_rule!r} is not one of {K_RULES}")
    return k_rule


def estimate_num_objects(occupied: np.ndarray, cell_size: float = 0.05, rule: str = "area",
                         max_objects: int = MAX_NUM_OBJECTS) -> int:
    """K from an occupancy map when it is not given, at most ``max_objects``.

    - ``"area"`` (the default): each 8-connected group of occupied cells counts
      max(1, round(its area / OBJECT_MAP_AREA)) objects. Separated objects are one group
      each; touching objects (clutter) merge into one group, which its area splits. On the
      development clutter maps it gets K exactly in 52 % of 200 twin scenes (K-means then
      localizes 43 %; 77 % with the true K) and in 33 % of 30 physics scenes (20 %
      localized): the map's area varies with the objects' sizes.
    - ``"groups"``: one object per group (the ``k_by_groups`` variant).
      It answered 1 for 6 touching objects (0 % clutter localization).
    - ``"spread"`` (the ``k_by_spread`` variant): the k that minimises the occupied area's
      second moment about its k K-means centers plus k x SPLIT_COST. It reads the map's
      shape, not its area: two touching objects leave a long or pinched group whose spread
      a second center halves, while one object's compact group gains less than a cluster's
      price from splitting.
    """
    if rule not in K_RULES:
        raise ValueError(f"rule={rule!r} is not one of {K_RULES}")
    side = int(round(np.sqrt(len(occupied))))
    occupied = np.asarray(occupied).reshape(side, side) > 0.5
    if rule == "spread":
        return _k_by_spread(occupied, cell_size, max_objects)
    labels, count = ndimage.label(occupied, structure=np.ones((3, 3), int))
    if rule == "groups":
        return min(max_objects, max(1, int(count)))
    cells = np.bincount(labels.ravel())[1:]
    per_object = OBJECT_MAP_AREA / cell_size ** 2
    return min(max_objects, max(1, int(sum(max(1, round(n / per_object)) for n in cells))))


def _k_by_spread(occupied: np.ndarray, cell_size: float, max_objects: int) -> int:
    """The ``"spread"`` rule on a (side, side) boolean map of ``cell_size`` m cells."""
    rows, cols = np.nonzero(occupied)
    points = np.c_[cols, rows] * cell_size  # any fixed frame: spread ignores translation
    if len(points) <= 1:
        return 1
    best_k, best_score = 1, np.inf
    for k in range(1, min(max_objects, len(points)) + 1):
        centers = fast_kmeans_centers(points, k)
        squared = ((points[:, None, :] - centers[None]) ** 2).sum(axis=2).min(axis=1)
        score = squared.sum() * cell_size ** 2 + k * SPLIT_COST  # m^4
        if score < best_score:
            best_k, best_score = k, score
    return best_k


def answer_k(layout: ActionLayout, segment: str, obs, cell_size: float = 0.05,
             rule: str = "area") -> tuple:
    """The index tuple of a done/cluster action: () when K is given, else (k - 1,) with k
    from estimate_num_objects, capped at the layout's range."""
    if not layout.shapes[segment]:
        return ()
    k = estimate_num_objects(obs["occupied"], cell_size, rule, layout.shapes[segment][0])
    return (k - 1,)


class GridProbePolicy(ScriptedPolicy):
    """Probe every cell of the grid once, in order, then end (the env clusters with K-means;
    with K hidden the answer names estimate_num_objects of the map by ``k_rule``, whose cells
    are ``cell_size`` m wide: the robot's own probing grid)."""

    def __init__(self, layout: ActionLayout, cell_size: float = 0.05, k_rule: str = "area"):
        super().__init__()
        self.layout = layout
        self.cell_size = cell_size
        self.k_rule = check_k_rule(k_rule)

    def act(self, obs, state) -> int:
        unprobed = np.flatnonzero(obs["probed"] < 0.5)
        if len(unprobed):
            return self.layout.encode("probe", int(unprobed[0]))
        return self.layout.encode("done", *answer_k(self.layout, "done", obs, self.cell_size,
                                                       self.k_rule))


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
