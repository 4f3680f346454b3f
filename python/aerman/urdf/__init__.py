"""URDF aerial manipulators: :func:`read_urdf` turns a URDF file into a
:class:`UrdfPlatform` (the UAV's rigid body and the arm as general joints, each
a fixed placement then a rotation about its local z) with a numpy forward
kinematics for checks; :func:`to_toml` writes the equivalent model file.
Conventions and accuracy: docs/platforms.md#urdf.
"""

from ._build import FLU_TO_FRD, axis_to_z, read_urdf
from ._xml import UrdfError
from .platform import UrdfLink, UrdfPlatform
from .toml import to_toml

__all__ = [
    "FLU_TO_FRD",
    "UrdfError",
    "UrdfLink",
    "UrdfPlatform",
    "axis_to_z",
    "read_urdf",
    "to_toml",
]
