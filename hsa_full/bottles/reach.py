"""Which e.e. poses a simulated UR5-like arm can reach: the stand-in for the paper's IK and motion-plan checks.

In simulation the hand floats and reaches every pose (docs/bottles.md, Top-n sampling and reach).  The paper's robot
did not: "a pose can still sometimes be unreachable due to obstacles, motion planning failure, or
IK failure" (Section Top-n Sampling), so on the UR5 the top ``n = 200`` poses of top-n sampling
were "checked for IK and motion plan solution in descending order of p_L", and the coasters were
placed "in the back half of the robot's workspace (too close resulted in unreachable places)"
(Section Robot Experiments).  :class:`Reach` models such an arm with a few rules, so that top-n
sampling can be studied in simulation (:func:`analysis.bottles.topn_study`).

World frame as in :mod:`hsa_full.bottles.world`: the table top is the plane ``z = 0``, the object
workspace is ``[-0.18, 0.18]^2`` m around the origin.  A hand pose is ``(R, c)``: rotation (columns
hand x, y, z, with the approach direction ``-z``) and hand centre ``c``; grasps approach top-down
(``R = Rz(theta)``), places use :data:`~hsa_full.bottles.world.PLACE_ROTATIONS` (one top-down, two
approaching along world ``+x``).

A pose is reachable iff all of these hold (:meth:`Reach.rule` names the first that fails):

1. **near / far**: the hand centre's horizontal distance from the base axis lies in
   ``[r_min, r_max]``.  ``r_max = 0.715`` m is the UR5's 0.85 m reach minus the 0.135 m from the
   tool flange to the hand centre (the authors' ``GetUr5Pose``: flange = centre - 0.135 approach),
   so the flange stays within reach whatever the approach.  ``r_min = 0.30`` m is a modelling
   choice, not a measured number (the paper gives none): nearer than that, a hand at table height
   needs the elbow folded until the forearm meets the base.  With the base at its default
   ``(0, -0.45)`` it clips only the front edge of the workspace (3 cm deep on the line ``x = 0``,
   nothing at the corners), so top-down grasps reach nearly everywhere, as the paper's 60 grasp
   attempts in 30 episodes of 4 stages (about one executed grasp per grasp stage) suggest.  The far
   limit does not bind with the default base (the far corners are 0.66 m away).
2. **height**: ``z_min <= c_z <= z_max``: not below the table plane the base stands on, and at most
   the shoulder height (0.089 m, the UR5's first link offset) plus ``r_max``: 0.804 m (does not bind:
   the bottles levels' e.e. heights lie between 0.01 and 0.23 m).
3. **approach**: a top-down approach (``-R[:, 2]`` straight down) is always allowed; an approach
   from below the horizontal is never; any other approach only if its horizontal direction lies
   within ``side_angle_deg`` of the radial direction from the base to the hand centre: the wrist
   cannot turn the hand back toward the base.  105 degrees (up to 15 degrees "back") is a modelling
   choice: with the default base the side places along ``+x`` then fail where
   ``x < -tan(15 deg) (y + 0.45)``, a band on the ``-x`` side, widest nearest the base: ``x < -0.07``
   m at the front edge, ``x < -0.17`` m at the back edge; top-down grasps and places are not
   affected.  (The paper's coasters stood in the back half; the simulated scenes put them anywhere
   in the workspace, so more side places fall in this band than on the robot.)
4. **motion planning**: a geometrically reachable pose still fails with probability ``p_fail``
   (default 0.1, a modelling choice; the paper gives no rate), drawn independently per check
   from the caller's ``numpy.random.Generator`` (nothing is drawn when ``p_fail`` is 0 or 1).

>>> import numpy as np
>>> r = Reach(p_fail=0.0)
>>> rng = np.random.default_rng(0)
>>> r.reachable([0.0, 0.1, 0.1], np.eye(3), rng), r.reachable([0.0, -0.16, 0.1], np.eye(3), rng)
(True, False)
>>> r.rule([0.0, -0.16, 0.1], np.eye(3))
'near'
>>> Reach(r_min=0.8)
Traceback (most recent call last):
...
ValueError: reach distances need 0 <= r_min < r_max (finite, m), got r_min=0.8, r_max=0.715
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

RULES = ("near", "far", "height", "approach", "planning")
"""Why a pose is unreachable, in the order the rules are checked (:meth:`Reach.rule`)."""

UR5_REACH = 0.85
"""UR5 reach (m), base axis to tool flange."""
TOOL_OFFSET = 0.135
"""Tool flange to hand centre along the approach (m): the authors' ``HandDescriptor.GetUr5Pose``."""
UR5_SHOULDER = 0.089
"""UR5 shoulder height above its base (m; the first link offset d1 = 0.089159)."""
_TOP_DOWN_TOL = 1e-9


@dataclass(frozen=True)
class Reach:
    """Reachability of hand poses by a UR5-like arm standing on the table (rules in the module doc)."""

    base_xy: tuple[float, float] = (0.0, -0.45)
    """Base axis position on the table plane (m), behind the workspace (its front edge is y = -0.18)."""
    r_min: float = 0.30
    """Least horizontal distance of the hand centre from the base axis (m); a modelling choice."""
    r_max: float = UR5_REACH - TOOL_OFFSET
    """Largest horizontal distance (m): the UR5's reach minus the tool offset, 0.715."""
    z_min: float = 0.0
    """Lowest hand-centre height (m): the table plane."""
    z_max: float = round(UR5_SHOULDER + UR5_REACH - TOOL_OFFSET, 3)
    """Highest hand-centre height (m): shoulder height plus ``r_max``, 0.804."""
    side_angle_deg: float = 105.0
    """Largest angle (degrees) between a non-top-down approach's horizontal direction and the radial direction."""
    p_fail: float = 0.1
    """Probability that planning fails for a geometrically reachable pose."""

    def __post_init__(self) -> None:
        b = tuple(float(v) for v in np.ravel(self.base_xy))
        if len(b) != 2 or not all(math.isfinite(v) for v in b):
            raise ValueError(f"base_xy must be 2 finite numbers (m), got {self.base_xy!r}")
        object.__setattr__(self, "base_xy", b)
        lo, hi = self.r_min, self.r_max
        if not (_number(lo) and _number(hi) and 0.0 <= lo < hi):
            raise ValueError(f"reach distances need 0 <= r_min < r_max (finite, m), got r_min={lo}, r_max={hi}")
        if not (_number(self.z_min) and _number(self.z_max) and self.z_min < self.z_max):
            raise ValueError(f"heights need z_min < z_max (finite, m), got z_min={self.z_min}, z_max={self.z_max}")
        if not (_number(self.side_angle_deg) and 0.0 <= self.side_angle_deg <= 180.0):
            raise ValueError(f"side_angle_deg must lie in [0, 180], got {self.side_angle_deg}")
        if not (_number(self.p_fail) and 0.0 <= self.p_fail <= 1.0):
            raise ValueError(f"p_fail must lie in [0, 1], got {self.p_fail}")

    def rule(self, position, rotation) -> str:
        """The first geometric rule the pose breaks (``near``, ``far``, ``height``, ``approach``), or ``""``."""
        c, R = _pose(position, rotation)
        radial = c[:2] - np.array(self.base_xy)
        r = float(np.hypot(radial[0], radial[1]))
        if r < self.r_min:
            return "near"
        if r > self.r_max:
            return "far"
        if not self.z_min <= c[2] <= self.z_max:
            return "height"
        a = -R[:, 2]
        if np.abs(a - (0.0, 0.0, -1.0)).max() <= _TOP_DOWN_TOL:
            return ""                                   # top-down: always allowed
        h = float(np.hypot(a[0], a[1]))
        if a[2] > _TOP_DOWN_TOL or h == 0.0 or r == 0.0:
            return "approach"                           # from below the horizontal, or no radial direction
        cos = float(a[0] * radial[0] + a[1] * radial[1]) / (h * r)
        angle = math.degrees(math.acos(min(1.0, max(-1.0, cos))))
        return "" if angle <= self.side_angle_deg else "approach"

    def check(self, position, rotation, rng: np.random.Generator) -> str:
        """:meth:`rule`, then the motion-planning draw: ``""`` when reachable, else the rule that failed."""
        why = self.rule(position, rotation)
        if why:
            return why
        if self.p_fail == 0.0:
            return ""
        if self.p_fail == 1.0:
            return "planning"
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy Generator (np.random.default_rng(seed)), got {type(rng).__name__}")
        return "planning" if rng.random() < self.p_fail else ""

    def reachable(self, position, rotation, rng: np.random.Generator) -> bool:
        """Whether the arm reaches hand pose ``(rotation (3, 3), position (3,))`` this time (module doc)."""
        return not self.check(position, rotation, rng)


def _number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and math.isfinite(v)


def _pose(position, rotation) -> tuple[np.ndarray, np.ndarray]:
    c = np.asarray(position, np.float64)
    R = np.asarray(rotation, np.float64)
    if c.shape != (3,) or R.shape != (3, 3) or not (np.isfinite(c).all() and np.isfinite(R).all()):
        raise ValueError(f"a pose is a position (3,) and a rotation (3, 3) of finite numbers, "
                         f"got shapes {c.shape} and {R.shape}")
    return c, R
