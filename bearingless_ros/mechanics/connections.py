"""Connections between beam points, by the names the model files and the
analyses use: each lives in its own module with its packed arrays and its
residual and Jacobian (``assembly.py``)::

    PointRef         a beam point                          beam.py
    Joint, Clevis    rigid joints (T21), (T22)             joints.py
    Snubber          6-DOF spring-damper (T26), (T27)      snubbers.py
    Damper           axial spring-damper (T28)             dampers.py
    Hinge            revolute joint, spring (T23) - (T25)  hinges.py
    PitchLink        horn to swashplate (T30), (T31)       pitch_links.py

A connection is described once, in terms of the kinematics of the points it
joins, and turned into rows and columns of the sparse system by
``system.StructuralSystem``.  The rotor's clevis, its hub, a pitch link or
an extra flexbeam are all instances of these (docs/theory.md (T20); the
paper: "simply adding individual energy equations").
"""
from __future__ import annotations

from .beam import PointRef
from .dampers import Damper, damper_equations
from .hinges import Hinge, hinge_equations, hinge_frame
from .joints import Clevis, Joint, joint_equations
from .pitch_links import PITCH_LINK_WORK, PitchLink, pitch_link_equations
from .snubbers import Snubber, snubber_equations, snubber_relative_motion

__all__ = ["PointRef", "Joint", "Snubber", "Clevis", "Damper", "Hinge", "PitchLink", "joint_equations",
           "snubber_equations", "snubber_relative_motion", "damper_equations", "hinge_equations",
           "pitch_link_equations", "hinge_frame", "PITCH_LINK_WORK"]
