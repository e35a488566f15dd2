"""The sensing model: what the robot learns from its fingertip sensors, and when.

A GelSight 360 is a camera with a contact classifier, so the robot's touch reading is slow and
fallible. One model makes every touch reading an agent or a controller receives (binary
contact, the contact-area proxy, the fingertip positions logged with a contact), in both
control modes:

- **Camera frames.** A reading is taken once per camera frame (``sensor_rate``, 30 Hz by
  default; frame n at the first physics substep at or after n / rate, the camera running
  continuously from the episode's start) from the state at that substep, and held until the
  next one arrives. With ``sensor_rate`` None a reading is taken at every substep (an ideal
  sensor). A contact that begins between frames is seen at the next frame.
- **Threshold and force noise.** Contact is a touch force above CONTACT_THRESHOLD_N (0.02 N).
  With ``sensor_noise`` = sigma > 0 the force carries Gaussian noise of sigma newtons and the
  detector must clear the threshold by NOISE_MARGIN_SIGMAS sigma (false alarms stay rare,
  light touches are missed, contact is detected late).
- **Misses and false contacts**, per frame and tip: with probability ``contact_miss_rate`` a
  real contact goes unreported for that frame, and with probability ``false_contact_rate`` a
  contact is reported that is not there. A false contact reports a contact area drawn from
  the distribution of real touches (FALSE_AREA_MEDIAN, FALSE_AREA_SIGMA), so no observation
  tells it from a real one; an unreported tip reports no area.
- **Debounce** (the controller's filter, ``contact_debounce`` readings, default 1 = none): a
  tip's contact counts only once it has been reported in that many consecutive frames. A lone
  false frame then never stops a move (two in a row do, at the rate squared); every real stop
  comes (n - 1) frames later, and a missed frame inside the run restarts it.
- **Latency.** A reading reaches the robot ``contact_latency`` seconds after its frame; the arm
  keeps moving meanwhile. The fingertip positions a reading reports are those the robot
  logged at the frame's moment (its encoders are timestamped), plus Gaussian
  ``tip_position_noise`` (m) per axis.

So a touch is known between ``contact_latency`` and ``contact_latency`` + one frame after it
begins (``stop_delay`` is the worst case, which caps guarded speeds). A guarded move stops only
on readings of frames taken after it began. The model draws only from the episode's generator
``rng`` (set at reset), so a seed fixes every miss, false contact and noise sample.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from tactofind_envs import constants as C

NOISE_MARGIN_SIGMAS = 4.0  # a noisy detector's threshold sits this many sigmas higher
# Contact area (cm^2) a false contact reports: log-normal, fitted to the areas real touches
# report at the end of a guarded move in the default world (scripted Localize and Identify,
# development seeds 500 and 501: 63 probe contacts, median 0.039, log sd 1.56; 142 tap
# contacts, median 0.064, log sd 0.68)
FALSE_AREA_MEDIAN = 0.055
FALSE_AREA_SIGMA = 1.0
_NO_CONTACT = np.zeros(C.NUM_FINGERS, bool)


@dataclass(frozen=True)
class Reading:
    """One camera frame's report, as the robot receives it."""

    frame_substep: int  # the substep (counted from the episode's start) the frame was taken at
    contact: np.ndarray  # (3,) bool, after misses, false contacts and the debounce
    area: np.ndarray  # (3,) cm^2 contact-area proxy, 0 where no contact is reported
    tips: np.ndarray | None  # (3, 3) m, tip positions logged at the frame (None: no contact)


_NOTHING = Reading(-1, _NO_CONTACT, np.zeros(C.NUM_FINGERS), None)


def frame_period(settings, dt: float) -> float:
    """Physics substeps per camera frame (1 for an ideal, every-substep sensor)."""
    rate = settings.sensor_rate
    return 1.0 if rate is None else max(1.0, 1.0 / (rate * dt))


def stop_delay(settings) -> float:
    """Seconds from a touch to the robot knowing it at worst (no misses): the latency, the
    wait for the next frame and the debounce's further frames. Guarded speeds are capped
    with it (StopRule.capped)."""
    frames = 0 if settings.sensor_rate is None else settings.contact_debounce
    return settings.contact_latency + frames / (settings.sensor_rate or math.inf)


class SensingModel:
    """Readings per camera frame with noise, misses, false contacts, debounce and latency
    (see the module). ``advance`` after physics substeps; ``latest`` is what the robot holds."""

    def __init__(self, settings, dt: float):
        self.sensor_noise = float(settings.sensor_noise)
        self.miss_rate = float(settings.contact_miss_rate)
        self.false_rate = float(settings.false_contact_rate)
        self.tip_noise = float(settings.tip_position_noise)
        self.joint_noise = float(settings.joint_encoder_noise)
        self.delay = int(round(settings.contact_latency / dt))
        self.period = frame_period(settings, dt)
        self.debounce = int(settings.contact_debounce)
        self.fallible = self.miss_rate > 0 or self.false_rate > 0
        self.rng: np.random.Generator | None = None
        self.reset()

    def reset(self) -> None:
        """A new episode: the clock at 0, nothing in flight, nothing known."""
        self.clock = 0  # substeps since the episode began
        self._frame = 0  # index of the next frame
        self._next_frame = 0  # substep the next frame is taken at
        self._pending: deque = deque()
        self._held = np.zeros(C.NUM_FINGERS, int)  # consecutive frames each tip was reported
        self.latest = _NOTHING
        # per tip, the area of the latest reading that reported that tip's contact: an
        # observation's area comes from the reading its contact came from
        self.touch_area = np.zeros(C.NUM_FINGERS)
        self._since = -1
        self.latched = _NO_CONTACT.copy()

    # -- the classifier ---------------------------------------------------------------------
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

    def noisy_joints(self, qpos: np.ndarray) -> np.ndarray:
        """The 13 joint readings (mount x, y, z, yaw, nine finger joints) as the encoders report
        them: Gaussian ``joint_encoder_noise`` on the ten revolute joints (rad); the mount's
        linear axes read exactly."""
        if self.joint_noise > 0:
            readings = qpos.copy()
            readings[3:] += self.rng.normal(0.0, self.joint_noise, len(qpos) - 3)
            return readings
        return qpos

    # -- the camera ---------------------------------------------------------------------------
    def substeps_to_frame(self) -> int:
        """Substeps until the next frame is taken (at least 1): how far physics may run in
        one call without the model missing a frame."""
        return max(1, self._next_frame - self.clock)

    def substeps_to_event(self) -> int:
        """Substeps until the model next changes what the robot holds or sees (at least 1):
        the next frame, or the next delivery of a reading. Between events ``latest`` and
        ``known()`` stay as they are, so a controller need not look at them."""
        until = self._next_frame - self.clock
        if self._pending:
            until = min(until, self._pending[0].frame_substep + self.delay - self.clock)
        return max(1, until)

    def advance(self, substeps: int, readout) -> None:
        """``substeps`` physics substeps have run; take the frame due now, if one is, from
        ``readout`` (``forces()`` (3,) N, ``area()`` (3,) cm^2, ``tips()`` (3, 3) m, read only
        when needed) and deliver the readings whose latency has passed."""
        self.clock += substeps
        if self.clock >= self._next_frame:
            self._take_frame(readout)
        pending = self._pending
        while pending and pending[0].frame_substep + self.delay <= self.clock:
            reading = pending.popleft()
            self.latest = reading
            if reading.contact[0] or reading.contact[1] or reading.contact[2]:
                self.latched = self.latched | reading.contact
                self.touch_area = np.where(reading.contact, reading.area, self.touch_area)

    def _take_frame(self, readout) -> None:
        if getattr(readout, "untouched", False) and not self.fallible and not self.sensor_noise:
            # a free-air jump's frame with nothing to draw: no force, so no contact
            self._held = np.zeros(C.NUM_FINGERS, int)
            self._queue(Reading(self.clock, _NO_CONTACT, np.zeros(C.NUM_FINGERS), None))
            return
        touching = self.classify(readout.forces())
        reported = touching
        if self.fallible:
            missed = self.rng.random(C.NUM_FINGERS) < self.miss_rate
            false = self.rng.random(C.NUM_FINGERS) < self.false_rate
            touching = touching & ~missed
            reported = touching | false
        if self.debounce > 1:
            self._held = np.where(reported, self._held + 1, 0)
            reported = self._held >= self.debounce
        if reported[0] or reported[1] or reported[2]:
            area = np.where(reported & touching, readout.area(), 0.0)
            imagined = reported & ~touching
            if imagined.any():  # false contacts report areas as real touches do
                draws = self.rng.lognormal(math.log(FALSE_AREA_MEDIAN), FALSE_AREA_SIGMA,
                                           C.NUM_FINGERS)
                area = np.where(imagined, draws, area)
            reading = Reading(self.clock, reported, area, readout.tips())
        else:
            reading = Reading(self.clock, _NO_CONTACT, np.zeros(C.NUM_FINGERS), None)
        self._queue(reading)

    def _queue(self, reading: Reading) -> None:
        """Send a frame's reading on its way (delivered ``delay`` substeps later)."""
        self._pending.append(reading)
        self._frame += 1
        self._next_frame = math.ceil(self._frame * self.period - 1e-9)

    # -- what the robot knows -----------------------------------------------------------------
    def begin(self) -> None:
        """Start a guarded move: only frames taken from now on can stop it."""
        self._since = self.clock

    def known(self) -> tuple[np.ndarray, np.ndarray | None]:
        """(contact (3,), tip positions of that reading or None) of the latest reading, if its
        frame was taken during the current guarded move; else no contact."""
        reading = self.latest
        if reading.frame_substep <= self._since:
            return _NO_CONTACT, None
        return reading.contact, reading.tips

    def contact_area(self, contact: np.ndarray) -> np.ndarray:
        """(3,) cm^2: for each tip in ``contact``, the area of the latest reading that reported
        it (so contact and area come from one reading, a false contact's area included); 0
        elsewhere."""
        return np.where(contact, self.touch_area, 0.0)

    def start_latch(self) -> None:
        """Joint control: collect every contact delivered from now on (``latched``)."""
        self.latched = _NO_CONTACT.copy()
