"""``adr tune``: choose a person's map options from their own recorded data, in simulation.

- :mod:`adr.tune.space`: the options searched and their encoding to the unit cube.
- :mod:`adr.tune.block`: one candidate tried in a short block of the task by a simulated person.
- :mod:`adr.tune.objective`: the block's score.
"""

from adr.tune.block import BlockResult, BlockSettings, evaluate, read_baseline
from adr.tune.objective import Measures
from adr.tune.space import DIMS, Candidate, decode, defaults_point, encode

__all__ = [
    "DIMS",
    "BlockResult",
    "BlockSettings",
    "Candidate",
    "Measures",
    "decode",
    "defaults_point",
    "encode",
    "evaluate",
    "read_baseline",
]
