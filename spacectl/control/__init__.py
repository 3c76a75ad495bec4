"""The decoupling controllers of Section 3: CTC (Eq. 25), CTC-based SMC (Eqs. 29-35), TDE-based SMC (Eqs. 36-40)."""

from .base import Controller, ControllerConfig, ControllerType, FieldError
from .registry import ENTRY_POINT_GROUP, controller_types, get_type

__all__ = [
    "ENTRY_POINT_GROUP",
    "Controller",
    "ControllerConfig",
    "ControllerType",
    "FieldError",
    "controller_types",
    "get_type",
]
