"""adr: fit a joystick to the person who uses it.

Record how someone uses a 3-axis joystick, measure their reach (`bias_profile`), build a map that
stretches what they can reach onto the whole control space (`build_map`), and run it.
"""

from typing import Any

from adr.profile import BiasProfile, bias_profile
from adr.remap import REACH_MODELS, RemapSet, build_map
from adr.runtime import Remapper, RemapperState, Saturation

__version__ = "0.1.0"

__all__ = [
    "REACH_MODELS",
    "BiasProfile",
    "RemapSet",
    "Remapper",
    "RemapperState",
    "Saturation",
    "bias_profile",
    "build_map",
    "reference",
    "__version__",
]


def __getattr__(name: str) -> Any:
    # adr.reference needs SciPy; load it on first use so a control loop need not.
    if name == "reference":
        import importlib

        return importlib.import_module("adr.reference")
    raise AttributeError(f"module 'adr' has no attribute {name!r}")
