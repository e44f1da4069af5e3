"""Every MJCF element name of the omnisnake model, formed in one place.

Index convention (stated once here and in ``docs/model.md``): the code index ``i`` of a unit is 0-based,
``i = 0 .. n-1``; the paper numbers the same unit ``i + 1`` (units 1..n, joint ``i + 1`` is the proximal joint
of unit ``i + 1``). The head link has no index. Roller index ``j = 0 .. N-1`` runs round the ring, ``j = 0``
at the bottom of an upright unit. Drive index ``k = 0, 1, 2`` is the row of the coupling matrix (tendon/motor
``k``).

Read MuJoCo data by these names (``model.joint(roll_joint(i))``, ``data.bind``), never by hard-coded index.
"""

from __future__ import annotations

__all__ = [
    "ROBOT_MODEL",
    "WHEELED_MODEL",
    "SCENE_MODEL",
    "HEAD_BODY",
    "HEAD_JOINT",
    "HEAD_GEOM",
    "HEAD_POINT_SITE",
    "HEAD_TIP_SITE",
    "head_support_geom",
    "head_leg_geom",
    "unit_body",
    "unit_geom",
    "unit_centre_site",
    "shell_body",
    "shell_geom",
    "roll_joint",
    "pitch_joint",
    "yaw_joint",
    "unit_joints",
    "roller_body",
    "roller_joint",
    "roller_geom",
    "drive_tendon",
    "actuator",
    "yaw_motor",
    "wheel_body",
    "wheel_joint",
    "wheel_geom",
    "WHEEL_SIDES",
    "FLOOR_GEOM",
    "TERRAIN_HFIELD",
    "TERRAIN_GEOM",
    "TERRAIN_TEXT",
    "terrain_part",
    "BEND_RANGE_NUMERIC",
    "TOP_LIGHT",
    "FILL_LIGHT",
    "TRACK_CAMERA",
    "TOP_CAMERA",
    "SIDE_CAMERA",
    "LOW_CAMERA",
    "RIG_BODY",
    "rig_slide",
    "RIG_ROLL_JOINT",
    "rig_actuator",
]

#: MuJoCo model name of the robot file for ``n`` units is ``f"{ROBOT_MODEL}{n + 1}"`` (links = head + n).
ROBOT_MODEL = "omnisnake"
#: MuJoCo model name of the passive-wheel snake (ModelParams.robot = "wheeled"), ``f"{WHEELED_MODEL}{n + 1}"``.
WHEELED_MODEL = "wheeled"
#: Scene model name prefix, ``f"{SCENE_MODEL}{n + 1}"``.
SCENE_MODEL = "scene"

# --- head link (freejoint body; its origin is the head point (x_h, y_h) at axis height R) ---
HEAD_BODY = "head"
HEAD_JOINT = "head_free"
HEAD_GEOM = "head_link"
#: Site at the head point (x_h, y_h): the free end of the head link, the body origin.
HEAD_POINT_SITE = "head_point"
#: Site at joint 1, the distal end of the head link.
HEAD_TIP_SITE = "head_tip"


def head_support_geom(k: int) -> str:
    """Passive omni support (frictionless sphere) ``k`` under the head."""
    return f"head_support{k}"


def head_leg_geom(k: int) -> str:
    """Visual strut from the head link to support ``k``."""
    return f"head_leg{k}"


# --- units ---
def unit_body(i: int) -> str:
    """Link body of unit ``i`` (paper unit i+1). Chain layout: carries the roll-pitch-yaw hinges and the ring.
    Shell layout: the upright spine with the pitch-yaw hinges."""
    return f"unit{i}"


def unit_geom(i: int) -> str:
    """Visual body cylinder of unit ``i``."""
    return f"unit{i}_body"


def unit_centre_site(i: int) -> str:
    """Site at the centre of unit ``i`` (local (0, l, 0)), the point of eq. (4)."""
    return f"unit{i}_centre"


def shell_body(i: int) -> str:
    """Shell layout only: the ring carrier of unit ``i`` on its own roll bearing."""
    return f"unit{i}_shell"


def shell_geom(i: int) -> str:
    """Shell layout only: visual hub of the ring carrier."""
    return f"unit{i}_hub"


def roll_joint(i: int) -> str:
    """Roll hinge of unit ``i`` (about the unit axis, local y)."""
    return f"unit{i}_roll"


def pitch_joint(i: int) -> str:
    """Pitch hinge of unit ``i`` (about local x)."""
    return f"unit{i}_pitch"


def yaw_joint(i: int) -> str:
    """Yaw hinge of unit ``i`` (about local z)."""
    return f"unit{i}_yaw"


def unit_joints(i: int) -> tuple[str, str, str]:
    """(roll, pitch, yaw) joint names of unit ``i``: the column order of the coupling matrix."""
    return roll_joint(i), pitch_joint(i), yaw_joint(i)


def roller_body(i: int, j: int) -> str:
    """Roller ``j`` of the ring of unit ``i``."""
    return f"unit{i}_roller{j}"


def roller_joint(i: int, j: int) -> str:
    """Free-spinning hinge of roller ``j`` of unit ``i`` (tangent to the ring)."""
    return f"unit{i}_roller{j}_spin"


def roller_geom(i: int, j: int) -> str:
    """Contact ellipsoid of roller ``j`` of unit ``i``."""
    return f"unit{i}_roller{j}_geom"


# --- drive ---
def drive_tendon(i: int, k: int) -> str:
    """Fixed tendon ``k`` of unit ``i``: length = row k of the coupling matrix @ (roll, pitch, yaw)."""
    return f"unit{i}_drive{k}"


def actuator(i: int, k: int) -> str:
    """Motor ``k`` of unit ``i``, acting on :func:`drive_tendon` (coupled) or on joint k (direct)."""
    return f"unit{i}_motor{k}"


# --- the passive-wheel snake (ModelParams.robot = "wheeled", snake.model.wheeled) ---
#: Wheel side index ``s``: 0 at the unit's local -x, 1 at +x (x = y cross z: to the right of the link axis).
WHEEL_SIDES = (0, 1)


def yaw_motor(i: int) -> str:
    """Wheeled robot: the velocity motor on :func:`yaw_joint` ``i`` (its only motor in unit ``i``)."""
    return f"unit{i}_yaw_motor"


def wheel_body(i: int, s: int) -> str:
    """Wheeled robot: passive wheel on side ``s`` (:data:`WHEEL_SIDES`) of unit ``i``."""
    return f"unit{i}_wheel{s}"


def wheel_joint(i: int, s: int) -> str:
    """Wheeled robot: free-spinning axle hinge (local x) of wheel ``s`` of unit ``i``."""
    return f"unit{i}_wheel{s}_axle"


def wheel_geom(i: int, s: int) -> str:
    """Wheeled robot: contact cylinder of wheel ``s`` of unit ``i``."""
    return f"unit{i}_wheel{s}_geom"


# --- data stored with the robot ---
#: ``<custom><numeric>`` of the robot file: the collision-free bend range of a joint between two units,
#: (yaw_lo, yaw_hi, pitch_lo, pitch_hi, touch) [rad] (snake.model.bend_range.BendRange).
BEND_RANGE_NUMERIC = "collision_free_bend_range"

# --- scene ---
FLOOR_GEOM = "floor"
#: Terrain (snake.model.terrain): the rough kind's height field asset and geom, the steps' and posts' geoms.
TERRAIN_HFIELD = "terrain_hfield"
TERRAIN_GEOM = "terrain"
#: ``<custom><text>`` of a model built on a terrain other than flat: its canonical spec string
#: (snake.model.terrain.terrain_of_model reads the ground frame back from the compiled model; absent: flat).
TERRAIN_TEXT = "terrain_spec"
TOP_LIGHT = "top_light"
FILL_LIGHT = "fill_light"
#: Camera that follows the snake's centre of mass (trackcom on the world body = whole-model COM).
TRACK_CAMERA = "track"
#: Camera looking straight down, following the centre of mass.
TOP_CAMERA = "top"
SIDE_CAMERA = "side"
#: Camera low at the robot's right, nearly level with the ground: lifted units show against the floor line.
LOW_CAMERA = "low"

def terrain_part(i: int) -> str:
    """Geom ``i`` (0-based, along +x) of a terrain built of parts: a step's box or a post's cylinder."""
    return f"terrain{i}"


# --- single-unit test rig (see snake.model.builder.build_rig_spec) ---
RIG_BODY = "rig_unit"
RIG_ROLL_JOINT = "rig_roll"


def rig_slide(axis: str) -> str:
    """Slide of the rig along world ``axis`` in {"x", "y", "z"}."""
    return f"rig_slide_{axis}"


def rig_actuator(joint: str) -> str:
    """Velocity servo on a rig joint."""
    return f"{joint}_servo"
