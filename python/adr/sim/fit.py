"""Fit a simulated participant to a real person's recorded data.

The input is what a clinician has: one study folder (its ``trials.csv`` and ``ticks.csv``) or a
recording (``t,x,y,z``). Nothing else in the folder is read by the fit: a simulated folder's
``session.json`` names the simulated person, and the fit must not see it.

What is estimated, and from what:

- **Reach**, from where each baseline trial's stick rested at its end (the median of its last
  second, which averages tremor out and outvotes a spasm). A trial that ended more than
  ``aim`` + 0.03 short of its target, in x–y or in twist, was stopped by the body: its rest is
  a point on the reach boundary. Any other trial says only that the reach goes at least that
  far. The ReachRegion's Fourier radius (r0, a1, b1, a2, b2), its twist shrink and the twist
  limits Z-, Z+ are the maximum a posteriori fit of this censored (Tobit) model, with the
  population's distributions as the prior: where every target was reached the data say "at
  least this far" and the prior says how much further. A notch is added in the direction
  whose blocked rests fall more than 15 % short of the fitted curve (its width is the
  population's median: the targets' directions are too far apart to measure it). The bias
  profile is not used for a study folder: its polygon follows every excursion of tremor and
  spasms, and its omission of unstable samples empties it for a strong tremor. For a
  recording, which has no targets, the profile (star model, no omission) is what there is:
  its radius per direction, less the tremor, censored where it comes within 0.1 of the gate.
- **Tremor**, from the ticks while the dot is held on a target (state ``holding``, runs of at
  least 1 s): the Welch power spectrum (scipy.signal.welch, 1 s windows, linear detrend),
  averaged over the runs. The rule: a tremor is there when the x–y spectrum's highest value in
  3–15 Hz is at least :data:`TREMOR_PEAK_RATIO` times the spectrum's mean on each of its
  flanks (1.5–3 Hz below and above it; the higher of the two, so a background that falls
  with frequency makes no peak). Its centre frequency is the power-weighted mean frequency
  within ±1.5 Hz of the peak, its amplitude the one a sine of that band power has (the mean
  square of a sine is A²/2; the amplitude modulation's sd of log 0.3, a population constant,
  adds the factor exp(0.3²)), per axis for x–y and for twist.
- **Speed, reaction time, aim noise**, from each baseline trial's first submovement: a
  minimum-jerk stroke (start time, duration, endpoint) fitted by least squares to the raw
  stick from the trial's start to just after the stroke ends. The reaction time is the
  median start less 1.5 ticks: the target is drawn from the tick after the trial's clock
  starts (that tick's screen was made before the trial saw the stick at neutral), and a
  stroke starts on the first tick after the target is seen, half a tick late on average.
  The stroke durations are fitted by the model's rule ``T = max(a + b·bits, 1.875·A/v,
  1.875·A_z/v_z)`` (``a`` fixed at the population's 0.15 s) for ``mt_slope`` = b,
  ``max_speed`` = v and ``max_twist_speed`` = v_z, with the population's log-normal priors
  (a limit that never bound is only bounded below, and the prior fills in). The endpoint
  noise comes from the first strokes' endpoint scatter *across* the movement (along it, a
  believed gain slightly off 1 adds an error that grows with the distance), by maximum
  likelihood with sd = ½·(1 + practice)·(endpoint_noise·mean speed + noise_floor) plus the
  population's sway.

Everything else (learning, fatigue, practice, spasms, the sway, ``aim``) keeps the
population's central value (:func:`adr.sim.population.central_participant`) and is listed as
"not fitted (population value)"; from a recording so do the reaction time and the aim noise
(it has no targets), and its peak speed is a high percentile of its low-passed speed. The
uncertainty is a seeded bootstrap over the baseline's trials (each with its holds), or over
a recording's 10 s blocks. It covers the sampling error only, not the small biases the
recovery bench measures (``benches/tune_recovery.py``, ``docs/simulation.md``).

:func:`baseline_match` plays the fitted participant through training and baseline in
simulation, headless, with the real study's trial rules (the only part of ``session.json`` it
reads), and sets its completion, time to first reach and raw reach path beside the real
baseline's.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from adr.sim.body import ReachRegion
from adr.sim.participant import ParticipantParams
from adr.sim.population import central_participant

__all__ = [
    "TREMOR_PEAK_RATIO",
    "BaselineMatch",
    "Estimate",
    "FittedParticipant",
    "baseline_match",
    "fit_participant",
]

_RATE = 60.0
#: A spectral peak this many times the background is a tremor (see the module docstring).
TREMOR_PEAK_RATIO = 8.0
_TREMOR_BAND = (3.0, 15.0)
_PEAK_HALF_WIDTH = 1.5
_MODULATION = 0.3  # the population's tremor amplitude modulation (sd of log)
_MIN_HOLD = 60  # ticks (1 s) of a hold run for the spectrum
_SETTLE = 60  # ticks (1 s) at a trial's end for where the stick rested
_FREQS: NDArray[np.float64] = np.fft.rfftfreq(_MIN_HOLD, 1.0 / _RATE).astype(np.float64)
# The fixed population values the fit relies on (adr.sim.population, docs/simulation.md).
_CENTRE = central_participant()
_MT_INTERCEPT = _CENTRE.mt_intercept
_AIM = _CENTRE.aim
_SWAY = _CENTRE.sway
_NOISE_FLOOR = _CENTRE.noise_floor
_TRAINING_DEFAULT = 25
# Reach: censoring margin (a recording's direction reached within this of the gate may reach
# further) and the radius noise of the Tobit model.
_CENSOR_MARGIN = 0.1
_REACH_SD = 0.04
_BLOCKED = _AIM + 0.03  # a rest this far short of its target was stopped by the body
_NOTCH_WIDTH = 17.5  # the population's median notch width (degrees), not fitted
# Too little data: fewer first strokes than this, or fewer baseline samples.
MIN_TRIALS = 10
MIN_SAMPLES = 600


@dataclass(frozen=True)
class Estimate:
    """One fitted parameter: its value, standard error, 95 % interval and where it came from."""

    value: float
    se: float
    lo: float
    hi: float
    how: str


@dataclass(frozen=True)
class FittedParticipant:
    """A simulated participant fitted to a person's data.

    Attributes:
        params: the simulated participant to use (``name`` is the person's ID).
        estimates: each fitted parameter's :class:`Estimate`, by the name of the parameter
            (``ParticipantParams`` fields; the reach's as ``r0``, ``a1`` …, ``twist_minus`` …).
        source: the folder or file that was read.
    """

    params: ParticipantParams
    estimates: dict[str, Estimate]
    source: str

    def rows(self) -> list[dict[str, Any]]:
        """A table for a report: every fitted parameter, then those left at the population's
        value (``se``, ``lo``, ``hi`` NaN, ``how`` "not fitted (population value)")."""
        out = [
            {"name": k, "value": e.value, "se": e.se, "lo": e.lo, "hi": e.hi, "how": e.how}
            for k, e in self.estimates.items()
        ]
        nan = math.nan
        for f in fields(ParticipantParams):
            if f.name in ("name", "reach", "rate") or f.name in self.estimates:
                continue
            out.append(
                {
                    "name": f.name,
                    "value": float(getattr(self.params, f.name)),
                    "se": nan,
                    "lo": nan,
                    "hi": nan,
                    "how": "not fitted (population value)",
                }
            )
        return out


# --------------------------------------------------------------------------------------------
# Reading the data


@dataclass(frozen=True)
class _Trial:
    """One baseline trial's ticks from the trial's start (t >= 0)."""

    index: int
    target: NDArray[np.float64]
    t: NDArray[np.float64]
    raw: NDArray[np.float64]
    holding: NDArray[np.bool_]
    completed: bool
    stroke: _Stroke | None = None  # its first submovement (set once read)
    hold_psd: NDArray[np.float64] | None = None  # its hold runs' spectra summed by length
    hold_ticks: int = 0  # the ticks in those runs

    @property
    def settled(self) -> NDArray[np.float64]:
        """Where the stick rested at the trial's end: the median of its last second (on the
        target for a completed trial, else as far as the person got)."""
        return np.asarray(np.median(self.raw[-_SETTLE:], axis=0), dtype=np.float64)


@dataclass(frozen=True)
class _Data:
    participant: str
    trials: list[_Trial]
    training: int  # trials done before the baseline (practice)
    ticks: dict[str, NDArray[Any]] | None  # the baseline ticks (None for a recording)
    recording: tuple[NDArray[np.float64], NDArray[np.float64]] | None


def _read_folder(folder: Path) -> _Data:
    from adr.task.logs import TICKS_FILE, TRIALS_FILE, read_ticks, read_trials

    for name in (TRIALS_FILE, TICKS_FILE):
        if not (folder / name).is_file():
            raise ValueError(f"{folder / name}: missing; a study folder needs {name} to be fitted")
    trials = read_trials(folder / TRIALS_FILE)
    ticks = read_ticks(folder / TICKS_FILE)
    base = ticks["phase"] == "baseline"
    if not base.any():
        raise ValueError(
            f"{folder / TICKS_FILE}: no baseline ticks; run the baseline phase before fitting"
        )
    n_training = int((trials["phase"] == "training").sum())
    sub = {k: v[base] for k, v in ticks.items()}
    raw = np.column_stack([sub["raw_x"], sub["raw_y"], sub["raw_z"]])
    out = []
    trial_ids = sub["trial"]
    bounds = np.flatnonzero(np.diff(trial_ids) != 0) + 1
    for a, b in zip([0, *bounds.tolist()], [*bounds.tolist(), len(trial_ids)]):
        keep = sub["t"][a:b] >= 0.0
        r = raw[a:b][keep]
        ok = np.isfinite(r).all(axis=1)
        tr = _Trial(
            index=int(trial_ids[a]),
            target=np.array([sub["target_x"][a], sub["target_y"][a], sub["target_z"][a]]),
            t=sub["t"][a:b][keep][ok],
            raw=np.clip(r[ok], -1.0, 1.0),
            holding=(sub["state"][a:b][keep] == "holding")[ok],
            completed=bool(sub["state"][b - 1] == "done"),
        )
        runs = _hold_runs([tr])
        psd = None
        if runs:
            _, spectra = _spectra(runs)
            psd = np.tensordot([len(r) for r in runs], spectra, axes=1)
        out.append(
            replace(
                tr,
                stroke=_first_stroke(tr),
                hold_psd=psd,
                hold_ticks=sum(len(r) for r in runs),
            )
        )
    participant = str(sub["participant"][0])
    return _Data(participant, out, n_training or _TRAINING_DEFAULT, sub, None)


def _read_source(source: Path) -> _Data:
    if not source.exists():
        raise ValueError(f"{source}: does not exist; give a study folder or a t,x,y,z recording")
    if source.is_dir():
        return _read_folder(source)
    from adr.recording import read_recording

    xyz, t = read_recording(source)
    if xyz.shape[1] != 3:
        raise ValueError(f"{source}: a t,x,y recording has no twist; the fit needs t,x,y,z")
    if not (np.isfinite(xyz).all() and np.isfinite(t).all()):
        row = int(np.flatnonzero(~(np.isfinite(xyz).all(axis=1) & np.isfinite(t)))[0])
        raise ValueError(
            f"{source}: line {row + 2}: a value is not finite (nan or inf); the fit needs "
            "every sample"
        )
    if len(t) < MIN_SAMPLES:
        raise ValueError(
            f"{source}: {len(t)} samples; the recording is too short to fit (at least "
            f"{MIN_SAMPLES}, 10 s at 60 Hz)"
        )
    if (np.diff(t) <= 0).any():
        row = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
        raise ValueError(f"{source}: line {row + 2}: t does not increase")
    return _Data(source.stem, [], 0, None, (np.clip(xyz, -1.0, 1.0), t))


# --------------------------------------------------------------------------------------------
# First submovements


def _minjerk(s: NDArray[np.float64]) -> NDArray[np.float64]:
    s = np.clip(s, 0.0, 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


@dataclass(frozen=True)
class _Stroke:
    """The first submovement of a trial, as a fitted minimum-jerk stroke."""

    t0: float
    duration: float
    start: NDArray[np.float64]
    end: NDArray[np.float64]
    target: NDArray[np.float64]
    trial: int


def _first_stroke(tr: _Trial) -> _Stroke | None:
    """The minimum-jerk stroke that best fits the start of the trial, or None."""
    from scipy.optimize import least_squares

    if len(tr.t) < 20:
        return None
    t, raw = tr.t, tr.raw
    p0 = raw[:3].mean(axis=0)
    dist = np.abs(tr.target - p0)
    if max(math.hypot(dist[0], dist[1]), dist[2]) < 0.2:
        return None
    d = np.linalg.norm(raw - p0, axis=1)
    far = np.linalg.norm(tr.target - p0)
    half = np.flatnonzero(d >= 0.5 * far)
    if len(half) == 0:
        return None
    t_half = t[half[0]]
    guess_T = 0.6
    x0 = np.array([max(t_half - guess_T / 2, 0.0), math.log(guess_T), *tr.target])

    def residuals(x: NDArray[np.float64], tt: NDArray[np.float64], pp: NDArray[np.float64]) -> Any:
        k = _minjerk((tt - x[0]) / math.exp(x[1]))
        return (p0 + np.outer(k, x[2:] - p0) - pp).ravel()

    x = x0
    for _ in range(2):  # the window follows the fitted stroke: to 0.15 s after its end
        end = x[0] + math.exp(x[1]) + 0.15
        w = t <= end
        if w.sum() < 10:
            return None
        res = least_squares(
            residuals,
            x,
            args=(t[w], raw[w]),
            bounds=([0.0, math.log(0.05), -1.5, -1.5, -1.5], [3.0, math.log(4.0), 1.5, 1.5, 1.5]),
        )
        x = res.x
    return _Stroke(float(x[0]), math.exp(x[1]), p0, x[2:].copy(), tr.target, tr.index)


@dataclass(frozen=True)
class _StrokeFit:
    reaction_time: float
    mt_slope: float
    max_speed: float
    max_twist_speed: float
    endpoint_noise: float
    sd: float  # the robust scale of the log-duration residuals


def _reach_limited(s: _Stroke, reach_at: Any) -> bool:
    """A stroke whose target is at or past the reach there: its end is the body's, not aimed."""
    r = math.hypot(s.target[0], s.target[1])
    if r > 0.05 and r > reach_at(math.atan2(s.target[1], s.target[0])) - 0.1:
        return True
    return False


def _fit_strokes(
    strokes: Sequence[_Stroke], training: int, warm: _StrokeFit | None = None
) -> _StrokeFit:
    """The speed, reaction time and noise; ``warm`` (the fit of all trials) starts a
    bootstrap resample's fit from its values and its residual scale."""
    from scipy.optimize import minimize, minimize_scalar

    t0 = np.array([s.t0 for s in strokes])
    reaction = float(np.median(t0)) - 1.5 / _RATE  # see the module docstring
    T = np.array([s.duration for s in strokes])
    a_xy = np.array([math.hypot(*(s.end[:2] - s.start[:2])) for s in strokes])
    a_z = np.array([abs(s.end[2] - s.start[2]) for s in strokes])
    e_xy = np.array([math.hypot(*(s.target[:2] - s.start[:2])) for s in strokes])
    e_z = np.array([abs(s.target[2] - s.start[2]) for s in strokes])
    d = np.maximum(np.where(e_xy > _AIM, e_xy, 0.0), np.where(e_z > _AIM, e_z, 0.0))
    bits = np.log2(1.0 + d / (2 * _AIM))
    logT = np.log(T)

    def model(x: NDArray[np.float64]) -> NDArray[np.float64]:
        b, v, vz = np.exp(x)
        return np.log(
            np.maximum.reduce([_MT_INTERCEPT + b * bits, 1.875 * a_xy / v, 1.875 * a_z / vz])
        )

    # Population priors (log-normal): b median 0.15, sd 0.25; v median 1.5, sd 0.25; v_z / v
    # median 1, sd 0.15.
    def objective(x: NDArray[np.float64], sd: float) -> float:
        r = logT - model(x)
        data = float(np.sum(np.log1p((r / sd) ** 2)))  # Cauchy: a spasm-hit stroke is an outlier
        prior = (
            ((x[0] - math.log(0.15)) / 0.25) ** 2
            + ((x[1] - math.log(1.5)) / 0.25) ** 2
            + ((x[2] - x[1]) / 0.15) ** 2
        )
        return data + 0.5 * prior

    if warm is not None:
        sd = warm.sd
        start = np.log([warm.mt_slope, warm.max_speed, warm.max_twist_speed])
        x = minimize(objective, start, args=(sd,), method="Nelder-Mead").x
    else:
        x, sd = np.log([0.15, 1.5, 1.5]), 0.1
        for _ in range(2):
            starts = (x, np.log([0.1, 2.2, 2.2]), np.log([0.25, 0.9, 0.9]))
            fits = [minimize(objective, x0, args=(sd,), method="Nelder-Mead") for x0 in starts]
            x = min(fits, key=lambda r: float(r.fun)).x
            resid = logT - model(x)
            sd = max(1.4826 * float(np.median(np.abs(resid - np.median(resid)))), 0.02)
    b, v, vz = np.exp(x)

    # Endpoint scatter across the movement, first strokes that moved in x-y.
    across, speed, practice = [], [], []
    for s, tt, ax in zip(strokes, T, a_xy):
        dxy = s.target[:2] - s.start[:2]
        n = math.hypot(*dxy)
        if n < 0.3:
            continue
        u = dxy / n
        err = s.end[:2] - s.target[:2]
        across.append(-err[0] * u[1] + err[1] * u[0])
        speed.append(ax / tt)
        practice.append(
            1.0 + _CENTRE.practice_boost * math.exp(-(training + s.trial) / _CENTRE.practice_trials)
        )
    c = np.array(across)
    m = np.array(speed)
    k = np.array(practice)

    def nll(en: float) -> float:
        var = (0.5 * k * (en * m + _NOISE_FLOOR)) ** 2 + _SWAY**2
        return float(np.sum(0.5 * c * c / var + 0.5 * np.log(var)))

    en = (
        float(minimize_scalar(nll, bounds=(0.0, 0.5), method="bounded").x)
        if len(c) >= 3
        else _CENTRE.endpoint_noise
    )
    return _StrokeFit(reaction, float(b), float(v), float(vz), en, sd)


# --------------------------------------------------------------------------------------------
# Tremor


@dataclass(frozen=True)
class _Tremor:
    hz: float
    amplitude: float
    twist: float
    ratio: float  # the peak over the background


def _hold_runs(trials: Sequence[_Trial]) -> list[NDArray[np.float64]]:
    runs = []
    for tr in trials:
        h = tr.holding.astype(np.int8)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], h, [0]])))
        for a, b in zip(edges[::2], edges[1::2]):
            if b - a >= _MIN_HOLD:
                runs.append(tr.raw[a:b])
    return runs


def _spectra(
    runs: Sequence[NDArray[np.float64]],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Frequencies and the per-run Welch spectra, shape (runs, 3, freqs)."""
    from scipy.signal import welch

    out = []
    f = np.array([])
    for r in runs:
        f, p = welch(r, fs=_RATE, nperseg=_MIN_HOLD, detrend="linear", axis=0)
        out.append(p.T)
    return f, np.array(out)


def _tremor(
    f: NDArray[np.float64], psd: NDArray[np.float64], weights: NDArray[np.float64]
) -> _Tremor:
    """Tremor from the mean spectrum (weighted by run length): the rule of the module docstring."""
    mean = np.average(psd, axis=0, weights=weights)  # (3, freqs)
    xy = mean[0] + mean[1]
    df = f[1] - f[0]
    band = np.flatnonzero((f >= _TREMOR_BAND[0]) & (f <= _TREMOR_BAND[1]))
    i = int(band[np.argmax(xy[band])])
    near = np.abs(f - f[i]) <= _PEAK_HALF_WIDTH
    flanks = ~near & (np.abs(f - f[i]) <= 2 * _PEAK_HALF_WIDTH)
    below, above = flanks & (f < f[i]), flanks & (f > f[i])
    # The higher flank: a falling background (sway, corrections) is not a peak.
    bg = max(float(np.mean(xy[below])), float(np.mean(xy[above])))
    ratio = float(xy[i] / bg) if bg > 0 else math.inf
    if ratio < TREMOR_PEAK_RATIO:
        return _Tremor(0.0, 0.0, 0.0, ratio)
    excess = np.clip(xy[near] - bg, 0.0, None)
    hz = float(np.sum(f[near] * excess) / np.sum(excess))
    bg_z = max(float(np.mean(mean[2][below])), float(np.mean(mean[2][above])))
    power_xy = float(np.sum(excess)) * df / 2.0  # per axis
    power_z = float(np.sum(np.clip(mean[2][near] - bg_z, 0.0, None))) * df
    scale = 2.0 / math.exp(_MODULATION**2)
    return _Tremor(hz, math.sqrt(scale * power_xy), math.sqrt(scale * power_z), ratio)


# --------------------------------------------------------------------------------------------
# Reach


def _profile(xyz: NDArray[np.float64], t: NDArray[np.float64], where: str) -> Any:
    import adr

    if len(xyz) < MIN_SAMPLES:
        raise ValueError(f"{where}: {len(xyz)} baseline samples; too few to measure the reach")
    try:
        return adr.bias_profile(xyz, t, reach="star", omit_unstable=False)
    except ValueError as e:
        raise ValueError(f"{where}: cannot measure the reach: {e}") from None


def _gate_radius(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    return 1.0 / np.maximum(np.abs(np.cos(theta)), np.abs(np.sin(theta)))


@dataclass(frozen=True)
class _ReachFit:
    radius: tuple[float, ...]
    twist_minus: float
    twist_plus: float
    twist_shrink: float
    notch: tuple[float, float, float]  # degrees, width degrees, depth (0 = none)
    censored: float  # fraction of the directions censored


def _polygon_radius(poly: NDArray[np.float64], theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance from the origin to a star polygon's boundary along each direction."""
    ang = np.arctan2(poly[:, 1], poly[:, 0])
    rad = np.hypot(poly[:, 0], poly[:, 1])
    order = np.argsort(ang)
    ang, rad = ang[order], rad[order]
    ang = np.concatenate([ang[-1:] - 2 * np.pi, ang, ang[:1] + 2 * np.pi])
    rad = np.concatenate([rad[-1:], rad, rad[:1]])
    th = np.mod(theta + np.pi, 2 * np.pi) - np.pi
    return np.interp(th, ang, rad)


def _fourier(x: NDArray[np.float64], theta: NDArray[np.float64]) -> NDArray[np.float64]:
    return (
        x[0]
        + x[1] * np.cos(theta)
        + x[2] * np.sin(theta)
        + x[3] * np.cos(2 * theta)
        + x[4] * np.sin(2 * theta)
    )


# The population's distributions as priors, (mean, sd): log r0, the harmonics, a twist
# limit (mean 0.88; sd widened from 0.06 to 0.08 for the weaker sides), the twist shrink
# (uniform 0.05-0.3: its mean and sd).
_RADIUS_PRIOR = ((math.log(1.3), 0.18), (0.0, 0.05), (0.0, 0.05), (0.0, 0.025), (0.0, 0.025))
_TWIST_PRIOR = (0.88, 0.08)
_SHRINK_PRIOR = (0.175, 0.072)


def _prior(x: NDArray[np.float64], spec: Sequence[tuple[float, float]]) -> float:
    """Sum of squared standard scores of ``x`` under independent normal priors."""
    return float(sum(((v - m) / sd) ** 2 for v, (m, sd) in zip(x, spec)))


def _tobit(
    model: NDArray[np.float64], seen: NDArray[np.float64], censored: NDArray[np.bool_]
) -> float:
    """Negative log likelihood: exact where seen, 'at least seen' where censored."""
    from scipy.special import log_ndtr

    z = (model - seen) / _REACH_SD
    return float(0.5 * np.sum(z[~censored] ** 2) - np.sum(log_ndtr(z[censored])))


def _fit_reach(profile: Any, tremor: _Tremor) -> _ReachFit:
    """A recording's reach from its star profile (see the module docstring)."""
    from scipy.optimize import minimize

    theta = np.radians(np.arange(0, 360, 5, dtype=np.float64))
    gate = _gate_radius(theta)
    push = tremor.amplitude + 2.0 * _SWAY  # how far tremor and sway carry the stick past reach
    edges = np.asarray(profile.bin_edges)
    zmid = 0.5 * (edges[:-1] + edges[1:])
    zr = np.asarray(profile.z_reach)  # (Z-, Z+), Z- as a positive reach
    z_minus, z_plus = abs(float(zr[0])), float(zr[1])
    zt = tremor.twist + 2.0 * _SWAY
    twist = []
    for seen in (z_minus, z_plus):
        value = max(seen - zt, 0.05)
        twist.append((value, seen >= 1.0 - _CENSOR_MARGIN))

    # Observations: the pooled polygon at z = 0 and each non-fallback twist bin at its centre.
    obs_r, obs_c, obs_th, obs_z = [], [], [], []
    polys = [(profile.hull, 0.0)] + [
        (h, float(z))
        for b, (h, z) in enumerate(zip(profile.bin_hulls, zmid))
        if b not in profile.fallback_bins
    ]
    for poly, z in polys:
        r = _polygon_radius(np.asarray(poly), theta)
        obs_r.append(np.maximum(r - push, 0.02))
        obs_c.append(r >= gate - _CENSOR_MARGIN)
        obs_th.append(theta)
        obs_z.append(np.full_like(theta, z))
    R = np.concatenate(obs_r)
    C = np.concatenate(obs_c)
    TH = np.concatenate(obs_th)
    Z = np.concatenate(obs_z)
    side = np.where(Z >= 0, twist[1][0], twist[0][0])
    frac = np.minimum(np.abs(Z) / side, 1.0) ** 2
    # A polygon's radius is the body's, cut by the gate: the gate cut is censoring too.
    G = np.tile(gate, len(polys))

    def model(x: NDArray[np.float64]) -> NDArray[np.float64]:
        body = _fourier(np.array([math.exp(x[0]), *x[1:5]]), TH) * (1.0 - x[5] * frac)
        return np.minimum(body, G + 1.0)  # beyond the gate the data cannot tell

    def objective(x: NDArray[np.float64]) -> float:
        if not 0.0 <= x[5] < 0.9:
            return 1e12
        prior = _prior(x[:5], _RADIUS_PRIOR) + _prior(x[5:6], (_SHRINK_PRIOR,))
        return _tobit(model(x), R, C) + 0.5 * prior

    x0 = np.array([math.log(1.3), 0.0, 0.0, 0.0, 0.0, 0.175])
    res = minimize(
        objective, x0, method="Nelder-Mead", options={"maxiter": 4000, "xatol": 1e-4, "fatol": 1e-6}
    )
    x = res.x
    radius = (math.exp(x[0]), *map(float, x[1:5]))

    # A bay: the pooled uncensored radii dip well below the fitted curve over >= 8 degrees.
    r0 = obs_r[0]
    fitted = _fourier(np.array(radius), theta)
    dip = np.where(obs_c[0], 0.0, 1.0 - r0 / fitted)
    notch = (0.0, 0.0, 0.0)
    j = int(np.argmax(dip))
    if dip[j] > 0.15:
        half = dip >= dip[j] / 2
        width_deg = 5.0 * float(_run_length(half, j))
        if width_deg >= 8.0:
            # A Gaussian of sd w has full width at half depth 2.355 w.
            notch = (
                float(np.degrees(theta[j])),
                max(width_deg / 2.355, 3.0),
                float(min(dip[j], 0.9)),
            )
    return _ReachFit(
        radius=tuple(float(v) for v in radius),
        twist_minus=_censored_twist(*twist[0]),
        twist_plus=_censored_twist(*twist[1]),
        twist_shrink=float(x[5]),
        notch=notch,
        censored=float(np.mean(obs_c[0])),
    )


def _fit_reach_trials(trials: Sequence[_Trial], warm: _ReachFit | None = None) -> _ReachFit:
    """The reach from where each trial's stick rested at its end (see the module docstring)."""
    from scipy.optimize import minimize

    settled = np.array([tr.settled for tr in trials])
    target = np.array([tr.target for tr in trials])
    r_seen = np.hypot(settled[:, 0], settled[:, 1])
    r_target = np.hypot(target[:, 0], target[:, 1])
    theta = np.arctan2(target[:, 1], target[:, 0])
    use_xy = r_target > 0.2
    # Short of the target by more than the aim (and its margin): the body stopped it there.
    xy_exact = r_seen < r_target - _BLOCKED
    z_seen = settled[:, 2]
    z_exact = np.abs(z_seen) < np.abs(target[:, 2]) - _BLOCKED
    plus = target[:, 2] > 0.2
    minus = target[:, 2] < -0.2
    gate = _gate_radius(theta)

    def model_xy(x: NDArray[np.float64], notch: tuple[float, float, float]) -> Any:
        zm, zp, shrink = x[5], x[6], x[7]
        side = np.where(z_seen >= 0, zp, zm)
        frac = np.minimum(np.abs(z_seen) / side, 1.0) ** 2
        r = _fourier(np.array([math.exp(x[0]), *x[1:5]]), theta) * (1.0 - shrink * frac)
        if notch[2] > 0:
            off = np.angle(np.exp(1j * (theta - math.radians(notch[0]))))
            r = r * (1.0 - notch[2] * np.exp(-0.5 * (off / math.radians(notch[1])) ** 2))
        return np.minimum(r, gate + 0.5)

    def objective(x: NDArray[np.float64], notch: tuple[float, float, float]) -> float:
        m = model_xy(x, notch)[use_xy]
        seen, exact = r_seen[use_xy], xy_exact[use_xy]
        # Past the gate nothing is seen: a gate-bound rest is a lower bound too.
        exact = exact & (seen < gate[use_xy] - 0.02)
        nll = _tobit(m, seen, ~exact)
        for sel, z in ((minus, x[5]), (plus, x[6])):
            seen_z = np.abs(z_seen[sel])
            nll += _tobit(np.full(seen_z.shape, z), seen_z, ~z_exact[sel] | (seen_z > 0.98))
        prior = _prior(x, (*_RADIUS_PRIOR, _TWIST_PRIOR, _TWIST_PRIOR, _SHRINK_PRIOR))
        return nll + 0.5 * prior

    bounds = [
        (math.log(0.3), math.log(2.5)),
        *[(-0.3, 0.3)] * 4,
        (0.3, 1.0),
        (0.3, 1.0),
        (0.0, 0.6),
    ]
    x = np.array([math.log(1.3), 0.0, 0.0, 0.0, 0.0, 0.88, 0.88, 0.175])
    if warm is not None:
        x = np.array(
            [
                math.log(warm.radius[0]),
                *warm.radius[1:],
                warm.twist_minus,
                warm.twist_plus,
                warm.twist_shrink,
            ]
        )
    notch = (0.0, 0.0, 0.0)
    x = minimize(objective, x, args=(notch,), method="L-BFGS-B", bounds=bounds).x
    # A bay: the blocked rests of one direction fall short of the fitted curve by > 15 %.
    exact = use_xy & xy_exact
    if exact.any():
        short = 1.0 - r_seen[exact] / model_xy(x, notch)[exact]
        dirs = np.round(np.degrees(theta[exact])).astype(int) % 360
        worst = max(set(dirs.tolist()), key=lambda d: float(np.mean(short[dirs == d])))
        depth = float(np.mean(short[dirs == worst]))
        if depth > 0.15:
            notch = (float(worst), _NOTCH_WIDTH, min(depth, 0.9))
            x = minimize(objective, x, args=(notch,), method="L-BFGS-B", bounds=bounds).x
    return _ReachFit(
        radius=(math.exp(x[0]), *(float(v) for v in x[1:5])),
        twist_minus=float(x[5]),
        twist_plus=float(x[6]),
        twist_shrink=float(x[7]),
        notch=notch,
        censored=float(np.mean(~xy_exact[use_xy])),
    )


def _run_length(mask: NDArray[np.bool_], j: int) -> int:
    """Length of the circular run of True in ``mask`` through index ``j``."""
    n = len(mask)
    if mask.all():
        return n
    length = 1
    k = (j + 1) % n
    while mask[k] and k != j:
        length, k = length + 1, (k + 1) % n
    k = (j - 1) % n
    while mask[k] and k != j:
        length, k = length + 1, (k - 1) % n
    return length


def _censored_twist(seen: float, censored: bool) -> float:
    """The twist limit: what was reached, or, when the farthest targets were reached, the
    prior's mean (normal 0.88, sd 0.06) truncated below at what was reached."""
    if not censored:
        return float(min(seen, 1.0))
    from scipy.stats import truncnorm

    a = (seen - 0.88) / 0.06
    b = (1.0 - 0.88) / 0.06
    if a >= b:
        return 1.0
    return float(truncnorm.mean(a, b, loc=0.88, scale=0.06))


# --------------------------------------------------------------------------------------------
# The fit


_Warm = tuple["_ReachFit", "_StrokeFit"]


def _point(
    data: _Data,
    where: str,
    trials: Sequence[_Trial] | None = None,
    warm: _Warm | None = None,
) -> tuple[dict[str, float], _Warm | None]:
    """Every fitted value from one (re)sample of the trials, and the fits that gave them
    (``warm``: the full data's fits, to start a resample's from)."""
    if data.recording is not None:
        return _point_recording(data, where), None
    trials = data.trials if trials is None else trials
    held = [tr for tr in trials if tr.hold_psd is not None]
    if not held:
        raise ValueError(f"{where}: the baseline has no hold of 1 s or more; cannot fit tremor")
    tremor = _tremor(
        _FREQS,
        np.array([tr.hold_psd for tr in held]) / np.array([[[tr.hold_ticks]] for tr in held]),
        np.array([tr.hold_ticks for tr in held], dtype=np.float64),
    )
    n_samples = sum(len(tr.t) for tr in trials)
    if n_samples < MIN_SAMPLES:
        raise ValueError(f"{where}: {n_samples} baseline samples; too few to fit")
    reach = _fit_reach_trials(trials, None if warm is None else warm[0])
    region = _region(reach)

    def reach_at(th: float) -> float:
        return region.limit(math.cos(th), math.sin(th), 0.0)

    strokes = [tr.stroke for tr in trials if tr.stroke is not None]
    aimed = [s for s in strokes if not _reach_limited(s, reach_at)]
    if len(aimed) < MIN_TRIALS:
        raise ValueError(
            f"{where}: {len(aimed)} baseline trials with a usable first movement to a target "
            f"within reach; at least {MIN_TRIALS} are needed"
        )
    sf = _fit_strokes(aimed, data.training, None if warm is None else warm[1])
    out = _reach_values(reach)
    out.update(
        tremor_hz=tremor.hz,
        tremor_amplitude=tremor.amplitude,
        tremor_twist=tremor.twist,
        reaction_time=sf.reaction_time,
        mt_slope=sf.mt_slope,
        max_speed=sf.max_speed,
        max_twist_speed=sf.max_twist_speed,
        endpoint_noise=sf.endpoint_noise,
    )
    return out, (reach, sf)


def _reach_values(reach: _ReachFit) -> dict[str, float]:
    r0, a1, b1, a2, b2 = reach.radius
    return dict(
        r0=r0,
        a1=a1,
        b1=b1,
        a2=a2,
        b2=b2,
        notch_deg=reach.notch[0],
        notch_width_deg=reach.notch[1],
        notch_depth=reach.notch[2],
        twist_minus=reach.twist_minus,
        twist_plus=reach.twist_plus,
        twist_shrink=reach.twist_shrink,
    )


def _region(reach: _ReachFit) -> ReachRegion:
    return ReachRegion(
        radius=reach.radius,
        notch_deg=reach.notch[0],
        notch_width_deg=reach.notch[1],
        notch_depth=reach.notch[2],
        twist_minus=reach.twist_minus,
        twist_plus=reach.twist_plus,
        twist_shrink=reach.twist_shrink,
    )


def _point_recording(data: _Data, where: str) -> dict[str, float]:
    """From a recording: reach, tremor from the still stretches, peak speed of movements."""
    from scipy.signal import butter, sosfiltfilt

    assert data.recording is not None
    xyz, t = data.recording
    rate = 1.0 / float(np.median(np.diff(t)))
    sos = butter(4, min(3.0, 0.4 * rate), fs=rate, output="sos")
    smooth = sosfiltfilt(sos, xyz, axis=0)
    speed = np.hypot(*np.gradient(smooth[:, :2], t, axis=0).T)
    still = (speed < 0.05).astype(np.int8)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], still, [0]])))
    runs = [xyz[a:b] for a, b in zip(edges[::2], edges[1::2]) if b - a >= _MIN_HOLD]
    if runs:
        f, psd = _spectra(runs)
        tremor = _tremor(f, psd, np.array([len(r) for r in runs], dtype=np.float64))
    else:
        tremor = _Tremor(0.0, 0.0, 0.0, 0.0)
    profile = _profile(xyz, t, where)
    reach = _fit_reach(profile, tremor)
    out = _reach_values(reach)
    out.update(
        tremor_hz=tremor.hz,
        tremor_amplitude=tremor.amplitude,
        tremor_twist=tremor.twist,
        max_speed=float(np.percentile(speed, 99.5)),
    )
    return out


_HOW = {
    "r0": "reach: mean radius of the censored Fourier fit to where the trials ended",
    "a1": "reach: 1st cosine harmonic of the censored fit to where the trials ended",
    "b1": "reach: 1st sine harmonic of the censored fit to where the trials ended",
    "a2": "reach: 2nd cosine harmonic of the censored fit to where the trials ended",
    "b2": "reach: 2nd sine harmonic of the censored fit to where the trials ended",
    "notch_deg": "reach: direction whose blocked rests fall > 15 % short of the fit (0 = none)",
    "notch_width_deg": "reach: the population's median width when there is a dip (0 = none)",
    "notch_depth": "reach: how far short they fall, fraction of the fitted radius (0 = none)",
    "twist_minus": "twist reached toward -z less tremor (the prior's mean past the last targets)",
    "twist_plus": "twist reached toward +z less tremor (the prior's mean past the last targets)",
    "twist_shrink": "reach: x-y radius lost at full twist, from the trials ending at a twist",
    "tremor_hz": "Welch spectrum of the holds: centre of the x-y peak (0 = no peak)",
    "tremor_amplitude": "Welch spectrum of the holds: x-y band power as a sine's amplitude",
    "tremor_twist": "Welch spectrum of the holds: twist band power as a sine's amplitude",
    "reaction_time": "median start of the first minimum-jerk stroke, less 1.5 ticks",
    "mt_slope": "first strokes' durations: Fitts slope of T = max(a + b bits, speed limits)",
    "max_speed": "first strokes' durations: the x-y speed limit of T = max(...)",
    "max_twist_speed": "first strokes' durations: the twist speed limit of T = max(...)",
    "endpoint_noise": "first strokes' endpoint scatter across the movement, per mean speed",
}
_RECORDING_HOW = {
    "tremor_hz": "Welch spectrum of the still stretches: centre of the x-y peak (0 = no peak)",
    "tremor_amplitude": "Welch spectrum of the still stretches: band power as an amplitude",
    "r0": "reach: mean radius of the censored Fourier fit to the star profile",
    "a1": "reach: 1st cosine harmonic of the censored fit to the star profile",
    "b1": "reach: 1st sine harmonic of the censored fit to the star profile",
    "a2": "reach: 2nd cosine harmonic of the censored fit to the star profile",
    "b2": "reach: 2nd sine harmonic of the censored fit to the star profile",
    "notch_deg": "reach: direction of the star profile's deepest dip below the fit (0 = none)",
    "notch_width_deg": "reach: that dip's width at half depth / 2.355 (0 = none)",
    "notch_depth": "reach: that dip's depth, fraction of the fitted radius (0 = none)",
    "twist_minus": "twist reached toward -z in the profile, less tremor",
    "twist_plus": "twist reached toward +z in the profile, less tremor",
    "twist_shrink": "reach: x-y radius lost at full twist, from the profile's twist bins",
    "tremor_twist": "Welch spectrum of the still stretches: twist band power as an amplitude",
    "max_speed": "99.5th percentile of the x-y speed, low-passed at 3 Hz",
}


def fit_participant(
    source: str | os.PathLike[str], *, seed: int = 0, bootstrap: int = 200
) -> FittedParticipant:
    """Fit a simulated participant to one study folder or one ``t,x,y,z`` recording.

    Args:
        source: a study folder (its baseline is fitted) or a recording CSV.
        seed: seeds the bootstrap.
        bootstrap: resamples for the standard errors and intervals: of the baseline's trials
            (with their holds), or of a recording's 10 s blocks; 0 gives NaN errors.

    Returns:
        the :class:`FittedParticipant`; its ``rows()`` are the report's table.

    Raises:
        ValueError: a missing folder or file, no baseline, too few trials, a recording too
            short or with NaNs, or a damaged log (the file and the problem named).
    """
    path = Path(source)
    data = _read_source(path)
    where = os.fspath(path)
    if isinstance(bootstrap, bool) or not isinstance(bootstrap, int) or bootstrap < 0:
        raise ValueError(f"bootstrap must be a whole number >= 0, got {bootstrap!r}")
    n_strokes = sum(tr.stroke is not None for tr in data.trials)
    if data.recording is None and n_strokes < MIN_TRIALS:
        raise ValueError(
            f"{where}: {len(data.trials)} baseline trials, {n_strokes} with a first movement "
            f"to fit; at least {MIN_TRIALS} are needed"
        )
    point, warm = _point(data, where)
    rng = np.random.default_rng(seed)
    boots: list[dict[str, float]] = []
    units = _boot_units(data)
    for _ in range(bootstrap):
        pick = rng.integers(0, len(units), len(units))
        try:
            resample = _resampled(data, units, pick)
            boots.append(_point(resample, where, _trials_of(data, units, pick), warm)[0])
        except ValueError:
            continue  # a resample with too little of something is left out
    how = _RECORDING_HOW if data.recording is not None else {}
    estimates = {}
    for name, value in point.items():
        b = np.array([d[name] for d in boots if name in d])
        if len(b) >= 2:
            se = float(np.std(b, ddof=1))
            lo, hi = (float(v) for v in np.percentile(b, [2.5, 97.5]))
        else:
            se, lo, hi = math.nan, math.nan, math.nan
        estimates[name] = Estimate(value, se, lo, hi, how.get(name, _HOW[name]))
    params = _params(data.participant, point)
    return FittedParticipant(params, estimates, where)


def _boot_units(data: _Data) -> list[Any]:
    if data.recording is not None:
        xyz, t = data.recording
        block = max(int(10.0 / float(np.median(np.diff(t)))), 60)
        return [slice(a, min(a + block, len(t))) for a in range(0, len(t), block)]
    return list(data.trials)


def _trials_of(data: _Data, units: list[Any], pick: NDArray[np.int64]) -> list[_Trial] | None:
    return None if data.recording is not None else [units[i] for i in pick]


def _resampled(data: _Data, units: list[Any], pick: NDArray[np.int64]) -> _Data:
    if data.recording is None:
        return data
    xyz, t = data.recording
    parts = [units[i] for i in pick]
    dt = float(np.median(np.diff(t)))
    xs: NDArray[np.float64] = np.concatenate([xyz[s] for s in parts])
    ts = np.arange(len(xs), dtype=np.float64) * dt
    return replace(data, recording=(xs, ts))


def _params(name: str, v: Mapping[str, float]) -> ParticipantParams:
    reach = ReachRegion(
        radius=(v["r0"], v["a1"], v["b1"], v["a2"], v["b2"]),
        notch_deg=v["notch_deg"],
        notch_width_deg=v["notch_width_deg"],
        notch_depth=v["notch_depth"],
        twist_minus=v["twist_minus"],
        twist_plus=v["twist_plus"],
        twist_shrink=v["twist_shrink"],
    )
    own = {f.name for f in fields(ParticipantParams)}
    changes = {k: float(x) for k, x in v.items() if k in own}
    return replace(_CENTRE, name=_safe_name(name), reach=reach, **changes)


def _safe_name(name: str) -> str:
    import re

    cleaned = re.sub(r"[^A-Za-z0-9_.-]", "_", name)[:64]
    return cleaned if cleaned and cleaned[0].isalnum() else f"P{cleaned}"[:64]


# --------------------------------------------------------------------------------------------
# Baseline match


@dataclass(frozen=True)
class BaselineMatch:
    """The real baseline beside the fitted participant's simulated ones.

    Attributes:
        measures: the measures' names, in order.
        real: each measure on the real baseline.
        fitted_mean, fitted_sd: the mean and standard deviation over the simulated seeds.
        fitted: each measure per seed.
        seeds: the seeds simulated.
    """

    measures: tuple[str, ...]
    real: dict[str, float]
    fitted_mean: dict[str, float]
    fitted_sd: dict[str, float]
    fitted: dict[str, tuple[float, ...]]
    seeds: tuple[int, ...]

    def rows(self) -> list[dict[str, Any]]:
        """One row per measure: measure, real, fitted (mean), fitted_sd, n_seeds."""
        return [
            {
                "measure": m,
                "real": self.real[m],
                "fitted": self.fitted_mean[m],
                "fitted_sd": self.fitted_sd[m],
                "n_seeds": len(self.seeds),
            }
            for m in self.measures
        ]


_MEASURES = (
    "completion",
    "median time to first reach (s)",
    "median raw reach path",
)


def _baseline_measures(folder: Path) -> dict[str, float]:
    """Completion, median time to first reach, median raw reach path of the baseline targets
    (:func:`adr.analysis.metrics.per_target`)."""
    from adr.analysis.load import load_study
    from adr.analysis.metrics import REFERENCE, per_target

    study = load_study(folder)
    targets = per_target(study.trials, REFERENCE)
    if not targets:
        raise ValueError(f"{folder}: no baseline trials to compare")
    res = list(targets.values())
    reach = np.array([r.time_to_first_reach for r in res])
    path = np.array([r.raw_reach_path_length for r in res])
    return {
        _MEASURES[0]: float(np.mean([r.success for r in res])),
        _MEASURES[1]: float(np.median(reach[np.isfinite(reach)]))
        if np.isfinite(reach).any()
        else math.nan,
        _MEASURES[2]: float(np.median(path[np.isfinite(path)]))
        if np.isfinite(path).any()
        else math.nan,
    }


def _task_options(folder: Path) -> dict[str, Any]:
    """The real study's task options that decide the trials (the clinician's settings)."""
    from adr.task.logs import read_json

    session = folder / "session.json"
    if not session.is_file():
        return {}
    record = read_json(session)
    opts = record.get("options", {}) if isinstance(record, dict) else {}
    from adr.task.trial import TrialConfig

    keep = (*(f.name for f in fields(TrialConfig)), "break_every", "training_targets", "targets")
    return {k: opts[k] for k in keep if k in opts}


def _simulate_baseline(
    args: tuple[ParticipantParams, int, str, dict[str, Any]],
) -> dict[str, float]:
    from adr.sim.study import Planned, simulate_one

    params, seed, folder, options = args
    planned = Planned(params.name, params.name, seed, Path(folder), params=params)
    result = simulate_one(planned, options, phases=("training", "baseline"))
    if result.error is not None:
        raise ValueError(f"simulating the fitted participant failed: {result.error}")
    return _baseline_measures(Path(folder))


def baseline_match(
    fit: FittedParticipant,
    source: str | os.PathLike[str],
    *,
    seeds: Sequence[int] = (1, 2, 3),
    workers: int = 1,
) -> BaselineMatch:
    """Play the fitted participant through training and baseline, once per seed, and set its
    measures beside the real baseline's.

    Args:
        fit: from :func:`fit_participant`.
        source: the real study folder (a recording has no baseline to compare).
        seeds: the simulation seeds (person model and target orders).
        workers: processes to run the seeds in.

    Raises:
        ValueError: ``source`` is not a study folder with a baseline, no seeds, bad ``workers``.
    """
    folder = Path(source)
    if not folder.is_dir():
        raise ValueError(
            f"{folder}: not a study folder; a baseline match needs the real baseline's trials"
        )
    if not seeds:
        raise ValueError("seeds must name at least one seed")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a whole number >= 1, got {workers!r}")
    real = _baseline_measures(folder)
    options = _task_options(folder)
    with tempfile.TemporaryDirectory(prefix="adr-fit-") as tmp:
        jobs = [(fit.params, int(s), os.path.join(tmp, f"seed{s}"), options) for s in seeds]
        if workers == 1:
            runs = [_simulate_baseline(j) for j in jobs]
        else:
            with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
                runs = list(pool.map(_simulate_baseline, jobs))
    fitted = {m: tuple(r[m] for r in runs) for m in _MEASURES}
    return BaselineMatch(
        measures=_MEASURES,
        real=real,
        fitted_mean={m: float(np.nanmean(v)) for m, v in fitted.items()},
        fitted_sd={
            m: float(np.nanstd(v, ddof=1)) if len(v) > 1 else math.nan for m, v in fitted.items()
        },
        fitted=fitted,
        seeds=tuple(int(s) for s in seeds),
    )
