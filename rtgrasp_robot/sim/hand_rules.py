"""What a real Franka Hand can do, as rules both simulated worlds and the training labels obey.

MuJoCo's joint limits and contacts are soft constraints: left at their defaults, an object pushed
between the pads drives the fingers past their 40 mm travel, and a 20 N grasp sinks the pads
millimetres into a rigid body. Both worlds therefore build the fingers and the objects with the
stiff parameters below, and measure, from the descent to the end of the hold, the widest the
fingers opened and the deepest a pad sank into the object. A grasp that broke a rule is not a
grasp a real hand could make, whatever the object did (:func:`impossible_grasp`).

The bounds, and why:

- **Stroke.** The fingers may open no wider than the hand's stroke, ``FRANKA_HAND.max_width_m``
  (80 mm), plus :data:`STROKE_TOLERANCE_M`: the stiffened limit still yields a little under the
  inertia of the approach (0.15 mm at most over the 362 successes of four predictors' 135-trial
  sessions, BENCHMARKS.md).
- **Sink.** The Franka Hand's fingers are rigid, and the objects are rigid primitives, so any
  interpenetration is the contact model's compliance. With :data:`CONTACT_SOLREF` and
  :data:`CONTACT_SOLIMP` and the finger's :data:`FINGER_ARMATURE_KG`, a grasp at the hand's
  *maximum* force, ``FRANKA_HAND.max_force_n`` (140 N), sinks 0.6 mm into a flat face (a can),
  0.9 mm at a box's edge and 1.0 mm at a ball's point (``tests/sim/test_hand_rules.py`` holds
  all three under two thirds of the bound). No force the hand can exert sinks an honest grasp
  deeper, whatever the contact's shape, so :data:`SINK_BOUND_M` is 2 mm: deeper than that, the
  pad is not pressing on the object's surface but was driven into it (a pad landing on a rim, a
  body wider than the opening squeezed), which a real hand would meet as a collision.
- **Closing.** A hand that closes by less than :data:`MIN_CLOSING_M` from its full opening never
  had room to come down around the object: the object filled the opening (a body as wide as the
  stroke), and the pads touched it on the way down.

Labels follow the same rules (:func:`fits_between_fingers`): ``dataset sim`` never names a
grasp whose object is wider than the opening less a clearance each side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

from franka_bridge.facts import FRANKA_HAND

STROKE_M = FRANKA_HAND.max_width_m
"""The widest the fingers open [m]."""
STROKE_TOLERANCE_M = 0.0005
"""How far past :data:`STROKE_M` the stiffened finger limit may yield [m]."""
SINK_BOUND_M = 0.002
"""The deepest a pad may sink into the object [m]."""
MIN_CLOSING_M = 0.001
"""How far the fingers must close from the full opening for the hand to have come down around the object [m]."""
LABEL_CLEARANCE_M = 0.003
"""Free space each side between an object and a fully open pad that a training label keeps [m]."""

CONTACT_SOLREF = (0.004, 1.0)
"""MuJoCo ``solref`` (time constant [s], damping ratio) of the pads', the fingers' limits and the
objects' contacts: the stiffest a 2 ms step resolves (MuJoCo clamps the time constant to twice
the step, so a coarser step is softer)."""
CONTACT_SOLIMP = (0.99, 0.999, 0.0005)
"""MuJoCo ``solimp`` (d0, d_width, width [m]) of the same contacts: full impedance within 0.5 mm."""
FINGER_ARMATURE_KG = 1.0
"""Reflected inertia of each finger's drive in the MuJoCo world's hand [kg]: the soft constraints'
stiffness scales with the effective mass they act on, so a heavier finger drive makes the contacts
and limits stiffer. franky-sim's FR3 fingers keep their own armature (0.195 kg), which its gripper
controller is tuned for; their pads sank at most 0.36 mm in the physics world's honest grasps."""


def solref_attr() -> str:
    """:data:`CONTACT_SOLREF` as an MJCF attribute value."""
    return " ".join(f"{v:g}" for v in CONTACT_SOLREF)


def solimp_attr() -> str:
    """:data:`CONTACT_SOLIMP` as an MJCF attribute value."""
    return " ".join(f"{v:g}" for v in CONTACT_SOLIMP)


@dataclass
class HandContact:
    """What the fingers did from the descent to the end of the hold.

    Attributes:
        max_width_m: The widest the fingers opened [m] (NaN: not measured).
        max_sink_m: The deepest a pad sank into the object [m] (0: never touched it).
        sink_where: Which pad sank into which part, and when, at :attr:`max_sink_m`.
    """

    max_width_m: float = math.nan
    max_sink_m: float = 0.0
    sink_where: str | None = None

    def observe_width(self, width_m: float) -> None:
        """Take one finger-width sample [m]."""
        if math.isnan(self.max_width_m) or width_m > self.max_width_m:
            self.max_width_m = width_m

    def observe_sink(self, depth_m: float, where: str) -> None:
        """Take one pad-object penetration sample [m] (``where`` says which pad, part and time)."""
        if depth_m > self.max_sink_m:
            self.max_sink_m, self.sink_where = depth_m, where


class HandRule(StrEnum):
    """The rule of a real Franka Hand that a grasp broke (:func:`broken_rule`)."""

    STROKE = "stroke"
    """The fingers opened past the stroke: the object was pushed between them."""
    SINK = "sink"
    """A pad sank into the object: it came down on it, or squeezed a body wider than the opening."""
    CLOSING = "closing"
    """The fingers hardly closed: the object filled the opening."""


def broken_rule(contact: HandContact, width_after_close_m: float) -> HandRule | None:
    """The first rule the grasp broke, in the order :func:`impossible_grasp` tells them, or ``None``.

    Args:
        contact: The fingers' widest opening and deepest sink up to the end of the hold.
        width_after_close_m: The finger width when the gripper stopped closing [m] (NaN: it never closed).
    """
    if not math.isnan(contact.max_width_m) and contact.max_width_m > STROKE_M + STROKE_TOLERANCE_M:
        return HandRule.STROKE
    if contact.max_sink_m > SINK_BOUND_M:
        return HandRule.SINK
    if not math.isnan(width_after_close_m) and width_after_close_m > STROKE_M - MIN_CLOSING_M:
        return HandRule.CLOSING
    return None


def impossible_grasp(contact: HandContact, width_after_close_m: float) -> str | None:
    """Why the grasp was not one a real Franka Hand could make, or ``None`` if it was.

    Args:
        contact: The fingers' widest opening and deepest sink up to the end of the hold.
        width_after_close_m: The finger width when the gripper stopped closing [m] (NaN: it never closed).

    Returns:
        One sentence naming the measured width or depth and the bound, or ``None``.
    """
    rule = broken_rule(contact, width_after_close_m)
    if rule is HandRule.STROKE:
        return (
            f"the fingers opened to {contact.max_width_m * 1000:.1f} mm, past the hand's {STROKE_M * 1000:.0f} mm stroke: "
            "the object was pushed between them"
        )
    if rule is HandRule.SINK:
        return (
            f"a pad sank {contact.max_sink_m * 1000:.1f} mm into the object ({contact.sink_where}), "
            f"deeper than the {SINK_BOUND_M * 1000:.0f} mm the contacts yield to any force the hand can exert"
        )
    if rule is HandRule.CLOSING:
        return (
            f"the fingers closed only to {width_after_close_m * 1000:.1f} mm of the {STROKE_M * 1000:.0f} mm opening: "
            "the object filled it, so the hand could not have come down around it"
        )
    return None


def fits_between_fingers(reach_m: float) -> bool:
    """Whether material reaching ``reach_m`` from the grasp centre along the closing axis leaves a
    fully open pad :data:`LABEL_CLEARANCE_M` of room (the labels' rule) [m]."""
    return reach_m <= STROKE_M / 2 - LABEL_CLEARANCE_M
