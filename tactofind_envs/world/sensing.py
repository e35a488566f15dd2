"""The sensing model: what the controller learns from the fingertip sensors, and when.

A GelSight 360 is a camera with a contact classifier, so the robot's touch reading is slow and
fallible. Per physics substep the touch force of each tip is classified:

- **Threshold and force noise.** Contact is a touch force above CONTACT_THRESHOLD_N (0.02 N).
  With ``sensor_noise`` = sigma > 0 the force carries Gaussian noise of sigma newtons and the
  detector must clear the threshold by NOISE_MARGIN_SIGMAS sigma (false alarms stay rare,
  light touches are missed, contact is detected late).
- **Misses and false contacts**, per reading: the classifier gives one reading per camera
  frame (SENSOR_RATE_HZ); in each frame and for each tip, with probability
  ``contact_miss_rate`` a real contact goes unreported for that frame, and with probability
  ``false_contact_rate`` a contact is reported that is not there.
- **Debounce** (the controller's filter, ``contact_debounce`` readings, default 1 = none): a
  tip's contact counts only once it has been reported without a break over that many
  consecutive readings, i.e. for (n - 1) camera frames after its first report. A lone false
  frame then never stops a move (two in a row do, at the rate squared); every real stop comes
  (n - 1) frames later, and a missed frame inside the run restarts it.
- **Latency.** A reading reaches the controller ``contact_latency`` seconds after the moment
  it describes; the arm keeps moving meanwhile. The reported fingertip positions are those the
  robot logged at that moment (its encoders are timestamped), plus Gaussian
  ``tip_position_noise`` (m) per axis.

The model draws only from the episode's generator ``rng`` (set at reset), so a seed fixes every
miss, false contact and noise sample.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from tactofind_envs import constants as C

NOISE_MARGIN_SIGMAS = 4.0  # a noisy detector's threshold sits this many sigmas higher
SENSOR_RATE_HZ = 30.0  # classifier readings per second (camera frames)


class SensingModel:
    """Binary contact readings with noise, misses, false contacts and latency (see module)."""

    def __init__(self, settings, dt: float):
        self.sensor_noise = float(settings.sensor_noise)
        self.miss_rate = float(settings.contact_miss_rate)
        self.false_rate = float(settings.false_contact_rate)
        self.tip_noise = float(settings.tip_position_noise)
        self.delay = int(round(settings.contact_latency / dt))
        self.frame = max(1, int(round(1.0 / (SENSOR_RATE_HZ * dt))))
        # substeps a reported contact must hold: the first report plus (n - 1) whole frames
        self.confirm = (int(settings.contact_debounce) - 1) * self.frame + 1
        self.fallible = self.miss_rate > 0 or self.false_rate > 0
        self.rng: np.random.Generator | None = None
        self.begin()

    def classify(self, force: np.ndarray) -> np.ndarray:
        """Binary contact from touch forces (any shape), N: threshold and force noise only."""
        if self.sensor_noise > 0:
            noisy = force + self.rng.normal(0.0, self.sensor_noise, force.shape)
            return noisy > C.CONTACT_THRESHOLD_N + NOISE_MARGIN_SIGMAS * self.sensor_noise
        return force > C.CONTACT_THRESHOLD_N

    def noisy_tips(self, tips: np.ndarray) -> np.ndarray:
        """Fingertip positions as the robot reports them (tip_position_noise per axis)."""
        if self.tip_noise > 0:
            return tips + self.rng.normal(0.0, self.tip_noise, tips.shape)
        return tips

    def begin(self) -> None:
        """Start a guarded move: nothing is in flight, a new frame begins."""
        self._pending: deque = deque()
        self._substep = 0
        self._missed = np.zeros(C.NUM_FINGERS, bool)
        self._false = np.zeros(C.NUM_FINGERS, bool)
        self._held = np.zeros(C.NUM_FINGERS, int)  # substeps each tip's report has held

    def read(self, force: np.ndarray, tips):
        """One substep of a guarded move: classify now, deliver the reading made ``delay``
        substeps ago. ``tips()`` gives the tip positions now (called only when they must be
        logged). Returns (contact (3,) bool, tip positions (3, 3) of that reading's moment, or
        None for "now" when there is no latency or the reading has no contact)."""
        reading = self.classify(force)
        if self.fallible:
            if self._substep % self.frame == 0:
                self._missed = self.rng.random(C.NUM_FINGERS) < self.miss_rate
                self._false = self.rng.random(C.NUM_FINGERS) < self.false_rate
            reading = (reading & ~self._missed) | self._false
        if self.confirm > 1:
            self._held = np.where(reading, self._held + 1, 0)
            reading = self._held >= self.confirm
        self._substep += 1
        if self.delay == 0:
            return reading, None
        # Tips are logged only with a contact: every caller reads them only then.
        self._pending.append((reading, tips() if reading[0] or reading[1] or reading[2] else None))
        if len(self._pending) <= self.delay:
            return np.zeros(C.NUM_FINGERS, bool), None
        return self._pending.popleft()


def stop_delay(settings) -> float:
    """Seconds from a touch to the controller knowing it (no misses): the latency plus the
    debounce's whole frames. Guarded speeds are capped with it (StopRule.capped)."""
    return settings.contact_latency + (settings.contact_debounce - 1) / SENSOR_RATE_HZ
