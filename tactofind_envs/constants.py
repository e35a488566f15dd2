"""Names of model elements and the fixed figures of the hardware, in one place.

tests/test_model.py checks the compiled model against this module, so code elsewhere can index
by these names without looking anything up in the XML.
"""

from __future__ import annotations

NUM_FINGERS = 3
FINGERS = tuple(f"f{i}" for i in range(NUM_FINGERS))

MOUNT_JOINTS = ("dclaw_mount_x", "dclaw_mount_y", "dclaw_mount_z", "dclaw_mount_yaw")
FINGER_JOINTS = tuple(f"{f}_j{j}" for f in FINGERS for j in range(3))
ROBOT_JOINTS = MOUNT_JOINTS + FINGER_JOINTS
# Actuators carry the names of the joints they drive.
MOUNT_ACTUATORS = MOUNT_JOINTS
FINGER_ACTUATORS = FINGER_JOINTS
ROBOT_ACTUATORS = MOUNT_ACTUATORS + FINGER_ACTUATORS

# Joint ranges (rad for hinges, m for the mount slides: the plate's world position).
JOINT_RANGES = {
    "dclaw_mount_x": (-0.35, 0.35),
    "dclaw_mount_y": (-0.35, 0.35),
    "dclaw_mount_z": (0.08, 0.65),
    "dclaw_mount_yaw": (-3.1416, 3.1416),
    **{f"{f}_j0": (-0.45, 1.35) for f in FINGERS},
    **{f"{f}_j{j}": (-2.0, 2.0) for f in FINGERS for j in (1, 2)},
}

TOUCH_SITES = tuple(f"{f}_touch" for f in FINGERS)
TIP_SITES = tuple(f"{f}_tip_center" for f in FINGERS)
TIP_GEOMS = tuple(f"{f}_tip" for f in FINGERS)
TOUCH_SENSORS = tuple(f"{f}_touch" for f in FINGERS)
TIP_POS_SENSORS = tuple(f"{f}_tip_pos" for f in FINGERS)
PALM_BODY = "dclaw_palm"
MOUNT_Z_BODY = "mount_z"

TABLE_GEOM = "table"
BIN_WALL_GEOMS = ("bin_wall_px", "bin_wall_nx", "bin_wall_py", "bin_wall_ny")
CAMERAS = ("bin_view", "top_down")

# Bin: inner half size (m) and wall height, as in xml/scene.xml.
BIN_HALF_SIZE = 0.25
BIN_WALL_HEIGHT = 0.05
# Fingertips this high above the table clear every object (the set is at most 0.20 m tall).
SAFE_TIP_HEIGHT = 0.23
# The probing grid keeps the hand this far inside the walls (fingertips clear the wall tops).
GRID_WALL_MARGIN = 0.025

# Touch: a finger is in contact when its touch sensor reads more than this normal force (N).
# Measured on this model: first contact at 1 cm/s reads ~0.7 N, light held contacts
# 0.05-0.35 N, numerical noise stays below 5e-4 N and free air reads exactly 0 (tests/test_touch.py).
CONTACT_THRESHOLD_N = 0.02
TIP_RADIUS = 0.011
MAX_CONTACT_AREA = 50.0  # cm^2, upper bound of the contact-area observation
MAX_FRAME_SKIP = 64  # physics substeps per joint-control step, at most

# Sliding, torsional and rolling friction of objects as built (xml/scene.xml's default class
# for static scenery says the same); the sliding value is set per episode from ``friction``.
OBJECT_FRICTION = (0.5, 0.005, 0.0001)

# Hand collision geoms carry this contype (xml/dclaw.xml); their sliding friction is a floor.
HAND_CONTYPE = 2
HAND_FRICTION_FLOOR = 0.01

# Object geoms: collision bits shared with xml/ (world contype 1 / conaffinity 3).
OBJECT_PREFIX = "obj"

# The hand's pose for probing (fingertips together under the palm) and for tapping (open).
PROBE_FINGER_POSE = (0.0, 0.18, 0.34)  # tips 15.5 mm from the center line, 27 mm apart
OPEN_FINGER_POSE = (0.0, -0.7, 0.6)
HOME_MOUNT = (0.0, 0.0, 0.45, 0.0)
