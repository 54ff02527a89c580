"""What a simulated participant believes the display does: an internal model of the gain.

A person does not know the map. They learn how far the dot moves for a movement of their hand,
and they learn it imperfectly:

- **From their own voluntary motion only.** An observation is the displayed dot, settled, set
  against where the person meant the stick to be (the efference copy), not against the stick
  itself: tremor and spasms are not commands, so their echo on screen teaches nothing.
  When to observe is the participant's business (:mod:`adr.sim.participant`): while engaged with
  a target, after a movement has ended and the dot has come to rest.
- **Per direction, at a limited rate and accuracy.** The log gain is a global part, learned
  fast and applied everywhere (a change of gain transfers across directions: Krakauer et al.
  2000, J Neurosci 20:8916), plus a direction- and twist-specific part on a grid, learned more
  slowly and spread over neighbouring directions and twists by a Gaussian kernel (the local
  generalisation of direction-specific visuomotor learning, same source). Each observation is
  seen with a multiplicative perceptual error. A map whose gain changes sharply between
  neighbouring directions, or between twist bins, is therefore learned blurred: the person
  overshoots on one side of the change and undershoots on the other.

Twist has the same structure over the twist position alone.
"""

from __future__ import annotations

import math

__all__ = ["GainModel"]

# Grid of the direction-specific part: 16 directions (22.5°) by 5 twist levels, and 9 twist
# levels for the twist gain. Finer than any kernel below, so the grid does not show.
_N_DIR = 16
_XY_TWIST = (-1.0, -0.5, 0.0, 0.5, 1.0)
_TWIST = tuple(-1.0 + 0.25 * i for i in range(9))
# Gains outside this range are not believed (a display that does not move at all, or one
# that races off): the learner clips its estimate.
_LOG_LIMIT = math.log(8.0)


class GainModel:
    """An internal model of the display gain, x–y per direction and twist, and twist per side.

    Args:
        rate: fraction of the log-gain error the global part corrects per observation.
        local_rate: the same for the direction- and twist-specific part.
        width_deg: standard deviation (degrees) of the spread of one observation over
            neighbouring directions.
        twist_width: the same over twist positions (stick units).

    A new model believes the display shows the stick as it is (gain 1 everywhere).
    """

    def __init__(
        self, rate: float, local_rate: float, width_deg: float, twist_width: float
    ) -> None:
        self.rate = rate
        self.local_rate = local_rate
        self._width = math.radians(width_deg)
        self._twist_width = twist_width
        self.xy_global = 0.0
        self.xy_local = [[0.0] * len(_XY_TWIST) for _ in range(_N_DIR)]
        self.z_global = 0.0
        self.z_local = [0.0] * len(_TWIST)

    # -- what the person believes ------------------------------------------------------

    def xy(self, theta: float, z: float) -> float:
        """Believed x–y gain (display per stick) in direction ``theta`` (radians) at twist z."""
        return math.exp(_clip(self.xy_global + self._xy_local(theta, z)))

    def twist(self, z: float) -> float:
        """Believed twist gain at twist ``z``."""
        return math.exp(_clip(self.z_global + _interp(self.z_local, _TWIST, z)))

    def _xy_local(self, theta: float, z: float) -> float:
        pos = (theta % (2.0 * math.pi)) / (2.0 * math.pi) * _N_DIR
        i0 = int(pos) % _N_DIR
        i1 = (i0 + 1) % _N_DIR
        f = pos - math.floor(pos)
        return (1.0 - f) * _interp(self.xy_local[i0], _XY_TWIST, z) + f * _interp(
            self.xy_local[i1], _XY_TWIST, z
        )

    # -- learning -----------------------------------------------------------------------

    def learn_xy(self, theta: float, z: float, observed: float) -> None:
        """One observation: in direction ``theta`` at twist ``z`` the dot moved ``observed``
        times as far as the hand (as perceived)."""
        if not observed > 0.0:
            return
        err = math.log(observed) - (self.xy_global + self._xy_local(theta, z))
        self.xy_global = _clip(self.xy_global + self.rate * err)
        if self.local_rate == 0.0:
            return
        w2, tw2 = 2.0 * self._width**2, 2.0 * self._twist_width**2
        for i, row in enumerate(self.xy_local):
            d = _angle(theta - 2.0 * math.pi * i / _N_DIR)
            wd = math.exp(-d * d / w2)
            if wd < 1e-4:
                continue
            for j, level in enumerate(_XY_TWIST):
                dz = z - level
                row[j] = _clip(row[j] + self.local_rate * wd * math.exp(-dz * dz / tw2) * err)

    def learn_twist(self, z: float, observed: float) -> None:
        """One observation of the twist gain at twist ``z``."""
        if not observed > 0.0:
            return
        err = math.log(observed) - (self.z_global + _interp(self.z_local, _TWIST, z))
        self.z_global = _clip(self.z_global + self.rate * err)
        if self.local_rate == 0.0:
            return
        tw2 = 2.0 * self._twist_width**2
        for j, level in enumerate(_TWIST):
            dz = z - level
            self.z_local[j] = _clip(
                self.z_local[j] + self.local_rate * math.exp(-dz * dz / tw2) * err
            )


def _clip(v: float) -> float:
    return min(max(v, -_LOG_LIMIT), _LOG_LIMIT)


def _angle(a: float) -> float:
    """``a`` wrapped to [-π, π)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _interp(values: list[float], levels: tuple[float, ...], z: float) -> float:
    """Linear interpolation over evenly spaced ``levels`` (held constant beyond the ends)."""
    lo, hi = levels[0], levels[-1]
    if z <= lo:
        return values[0]
    if z >= hi:
        return values[-1]
    pos = (z - lo) / (hi - lo) * (len(levels) - 1)
    i = min(int(pos), len(levels) - 2)
    f = pos - i
    return (1.0 - f) * values[i] + f * values[i + 1]
