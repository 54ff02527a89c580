"""Load ``adr.reference`` whether or not the compiled package is importable yet.

The reference imports nothing from ``adr``, so when the package itself cannot be imported
(for example before the extension is built) it is loaded straight from its source file.
"""

import importlib.util
import pathlib

try:
    from adr import reference
except ImportError:
    _path = pathlib.Path(__file__).resolve().parents[1] / "python" / "adr" / "reference.py"
    _spec = importlib.util.spec_from_file_location("adr_reference_standalone", _path)
    reference = importlib.util.module_from_spec(_spec)
    _spec.loader.exec_module(reference)

__all__ = ["reference"]
