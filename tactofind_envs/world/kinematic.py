"""KinematicWorld: the kinematic twin of PhysicsWorld, for fast training (``fidelity="kinematic"``).

The same BinScene and macro-action algorithms as PhysicsWorld over another motion
(GeometricMotion: rays and swept fingers, no dynamics) and lift judge (TiltRule). The class
docstring says exactly what it models and what it ignores; ``benchmarks/twin.py`` measures
how well it agrees with physics (``benchmarks/results/twin.md``).
"""

from __future__ import annotations

from tactofind_envs.world.base import World
from tactofind_envs.world.bin_scene import BinScene
from tactofind_envs.world.geometric import GeometricMotion
from tactofind_envs.world.judges import TiltRule
from tactofind_envs.world.settings import WorldSettings


class KinematicWorld(World):
    """The kinematic twin: PhysicsWorld's scenes, answered by geometry instead of dynamics.

    Shared with PhysicsWorld: the BinScene (the object draw, placements, per-episode friction
    and mass, the 0.3 s physics settle at reset, so a seed gives the same settled scene in
    both fidelities, island sleeping included; ground truth; the robot readings,
    ``robot_observation`` and ``tip_positions`` with the sensing model's tip-position noise
    where set) and every macro-action algorithm (probe, tap, ``go_to``, grasp, in
    tactofind_envs.world.base, .tapping and .grasping). Its motion (GeometricMotion) never
    calls ``mj_step``: each move writes the hand's end state (mount x, y, z, yaw and the
    nine finger joints into ``qpos`` and the actuator targets) and runs ``mj_kinematics``.

    How each macro action is approximated:

    - **probe(xy)**: the hand in PROBE_FINGER_POSE, yaw 0, at the physics probe's safe
      height. Each fingertip capsule is sampled as CAPSULE_SPHERES spheres along its axis,
      13 near-vertical rays under each (center, rings at 0.55 and 0.9 tip radius): 156 rays,
      one ``mj_multiRay`` call against the objects' collision geoms (table and bin walls
      from their model boxes). A ray gives the height at which that bit of tip surface
      would touch; the hand descends until the first tip touches, or until the tips are
      TABLE_MARGIN above the table. Contact: tips within CONTACT_TOL (1 mm) of the first
      touch; tips are reported at that stop and the hand ends lifted back, as in physics.
      With a force guard (``settings.force_guard`` set, the ideal scenario's 2 N) or a
      deflection guard (``settings.deflection_guard``) the rest of the hand (servo boxes,
      distal links, palm; sample points of their lower halves in the same ray call) stops
      the descent too when it meets a surface first (GUARD_SLACK, 2 mm, after it: the load
      builds up): a force stop with no tip contact. Without a guard those parts are ignored.
    - **tap(center, level)**: Tapper.go_to's approach (lift clear, wall-safe yaw, descent to
      the level with open fingers; an open tip landing on an object blocks it: 1 cm lift,
      BLOCKED_SHIFT re-centering and retries), the descent answered by the same rays. With
      either guard, a descent that starts clear of everything (the lowest tip at
      SAFE_TIP_HEIGHT: the first onto a center, coming from a lift) also stops where
      another hand part meets a surface (a force stop: the tap happens at that height, as
      in physics); later descents at the same center check the tips only (in physics the
      object, pressed by a servo, has given way by then; without a guard it is always
      pushed aside, and the twin lets the hand pass). The closing sweeps
      each finger's J1 from the open pose towards CLOSED_J1 as a rigid rotation about its
      J1 axis (forward kinematics, tabled every SWEEP_STEP = 1 mrad), with conservative
      advancement on ``mj_geomDistance`` between the tip capsule and the object geoms near
      its path; each finger stops at its own first contact (0.1 mm), its tip position there
      is reported, and the fingers end open.
    - **grasp(center, level)**: the same approach and closing, with the physics grasp's
      re-centering on the contact centroid (RECENTRE_TRIES) and squeeze (which moves
      nothing). *Caged* as in physics (every tip touches, with the nominal area); the lift
      judge (TiltRule): *lifted* when all three tips touch one object and no contact's
      surface faces upwards more than friction allows: the z component of the object's
      outward normal at every
      contact (``mj_geomDistance``'s nearest-point segment) at most sin(atan(mu)) - 0.4
      (``TiltRule.tilt_limit``; mu the tip-object friction). A cone gripped low slips out, a
      cylinder's side or an overhang holds. The object is not moved; the hand ends
      LIFT_HEIGHT up with the fingers where they touched.
    - **present_alone / restore_placements**: the poses are written exactly (resting height,
      no drop, no settle); restore writes back the settled poses of reset.
    - **hover, lift_clear**: the end pose of the physics move, written directly.
    - ``data.time`` advances by an estimate of each move's duration (path lengths over the
      controllers' speeds, moves one after another as the physics controllers run them;
      holds and squeezes by their length), so ``reward_time`` and ``sim_time`` stay
      meaningful.

    What it ignores: object motion of every kind (objects never move, tip, slide or fall;
    displacement 0, nothing tipped), so the paper's problem (touch moves objects) is absent;
    the hand's parts other than the tips, except as a force-guard stop in a probe; contact
    latency, stop deceleration and overtravel (stops are geometric, at first contact); the
    force guard's noise and the deflection guard's threshold (either stops where a part
    meets a surface, GUARD_SLACK later); contact misses, false contacts and touch-force noise
    (``sensor_noise``, ``contact_miss_rate``, ``false_contact_rate``, so ``contact_debounce``
    changes nothing; the shared robot readings keep ``tip_position_noise``); friction,
    mass, squeeze force (``grasp_squeeze``) and contact area (areas read NOMINAL_CONTACT_AREA
    on touching tips, 0 elsewhere); collisions during unguarded moves (lateral moves, lifts,
    finger opening pass through objects); a guarded approach that also moves sideways is
    checked at its end point only.
    ``joint_step`` raises: the twin serves primitive control only.
    """

    def __init__(self, settings: WorldSettings, pool: tuple):
        super().__init__(BinScene(settings, pool), GeometricMotion(settings), TiltRule(settings))
