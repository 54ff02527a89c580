"""adr: fit a joystick to the person who uses it.

Record how someone uses a 3-axis joystick, measure their reach (`bias_profile`), build a map that
stretches what they can reach onto the whole control space (`build_map`), and run it.

The submodules that need more than NumPy (``adr.reference``, ``adr.input``, ``adr.sim``,
``adr.analysis``, ``adr.task``, ``adr.live``) and the small helpers (``adr.example``,
``adr.recording``) load on first use, so ``import adr`` stays light for a control loop.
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


#: Submodules loaded on first use (adr.reference needs SciPy, adr.input pyglet, and so on).
_LAZY = frozenset({"analysis", "example", "input", "live", "recording", "reference", "sim", "task"})


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return importlib.import_module(f"adr.{name}")
    raise AttributeError(f"module 'adr' has no attribute {name!r}")
