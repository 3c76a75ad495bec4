"""spacectl: decoupling control of multi-arm free-flying space robots (Zhang et al.).

Public API: ``load_robot``, ``Robot``.
"""

from . import _jitcache  # noqa: F401  (before any kernel module)
from .robot import Kinematics, Robot, load_robot

__all__ = ["Kinematics", "Robot", "__version__", "load_robot"]
__version__ = "0.1.0"
