"""The sensing model: what the robot learns from the fingertip touch sensors.

Exact sensing reads a contact when the touch force exceeds CONTACT_THRESHOLD_N (0.02 N). With
``sensor_noise`` = sigma > 0 (the paper's "noisy contact" ablation) the force carries Gaussian
noise of sigma newtons, drawn from the episode's generator, and the detector must clear the
threshold by NOISE_MARGIN_SIGMAS sigma to keep false alarms rare (3e-5 per reading), so light
touches are missed and contact is detected late, at a higher force.
"""

from __future__ import annotations

import numpy as np

from tactofind_envs import constants as C

NOISE_MARGIN_SIGMAS = 4.0  # a noisy detector's threshold sits this many sigmas higher


class SensingModel:
    """Binary contact from touch forces; ``rng`` is the episode's generator (set at reset)."""

    def __init__(self, sensor_noise: float = 0.0):
        self.sensor_noise = float(sensor_noise)
        self.rng: np.random.Generator | None = None

    def classify(self, force: np.ndarray) -> np.ndarray:
        """Binary contact from touch forces (any shape), N."""
        if self.sensor_noise > 0:
            noisy = force + self.rng.normal(0.0, self.sensor_noise, force.shape)
            return noisy > C.CONTACT_THRESHOLD_N + NOISE_MARGIN_SIGMAS * self.sensor_noise
        return force > C.CONTACT_THRESHOLD_N
