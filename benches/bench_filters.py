"""The runtime's filters side by side: tremor cut, lag and step time, at 60 Hz and 1000 Hz.

Run with ``python benches/bench_filters.py``. Each filter runs alone (alpha = 1) through
`adr.Remapper` on a map that is the identity (built from a recording that reaches all of U), so
the numbers are the filter's, not the map's or the α gate's. Signals:

- tremor: a slow voluntary movement (0.3 sin 2π·0.2 t) plus a 0.02 tremor at 5 or 8 Hz;
  attenuation = the tremor's amplitude out over in (least-squares fit at its frequency), in dB;
- lag: a 0.5 Hz sweep of amplitude 0.5; the phase delay of the output at 0.5 Hz, in ms;
- step: 0 to 0.5; the time from 10 % to 90 % of the step.

The second table compares the filters at equal lag: each filter's main setting is solved for a
lag of 50, 75 and 100 ms on the sweep, and the 5 Hz cut is compared with the moving average's.
"""

from __future__ import annotations

import math

import numpy as np

import adr

RATES = (60.0, 1000.0)


def identity_map() -> adr.RemapSet:
    rng = np.random.default_rng(0)
    xy = np.concatenate([rng.uniform(-1, 1, (4000, 2)), [[1, 1], [1, -1], [-1, 1], [-1, -1]]])
    return adr.build_map(xy, lookup="exact", max_gain=None, omit_unstable=False, z_bins=1)


MAP = identity_map()


def run(options: dict, x: np.ndarray, t: np.ndarray) -> np.ndarray:
    r = adr.Remapper(MAP, guard=False, alpha=1.0, **options)
    return r.run(np.column_stack([x, np.zeros_like(x)]), t)[:, 0]


def fit(x: np.ndarray, t: np.ndarray, f: float) -> complex:
    """The f Hz component of x (amplitude and phase), beside a slow cubic trend."""
    w = 2 * np.pi * f * t
    a = np.column_stack([np.sin(w), np.cos(w), np.ones_like(t), t, t**2, t**3])
    c, *_ = np.linalg.lstsq(a, x, rcond=None)
    return complex(c[0], c[1])


def attenuation(options: dict, rate: float, f: float) -> float:
    t = np.arange(int(12 * rate)) / rate
    slow = 0.3 * np.sin(2 * np.pi * 0.2 * t)
    x = slow + 0.02 * np.sin(2 * np.pi * f * t)
    y = run(options, x, t) - slow
    late = t >= 2.0
    return 20 * math.log10(abs(fit(y[late], t[late], f)) / 0.02)


def lag_ms(options: dict, rate: float) -> float:
    t = np.arange(int(10 * rate)) / rate
    x = 0.5 * np.sin(2 * np.pi * 0.5 * t)
    y = run(options, x, t)
    late = t >= 2.0
    z_in, z_out = fit(x[late], t[late], 0.5), fit(y[late], t[late], 0.5)
    # sin + i cos: a delay d turns the phase by -2π f d.
    phase = np.angle(z_in) - np.angle(z_out)
    return 1000 * phase / (2 * np.pi * 0.5)


def step_ms(options: dict, rate: float) -> float:
    t = np.arange(int(3 * rate)) / rate
    x = np.where(t >= 1.0, 0.5, 0.0)
    y = run(options, x, t)
    after = t >= 1.0
    ta, ya = t[after], y[after]
    t10 = ta[np.argmax(ya >= 0.05)]
    t90 = ta[np.argmax(ya >= 0.45)]
    return 1000 * (t90 - t10)


FILTERS = {
    "moving_average (1/3 s)": dict(smoothing="moving_average"),
    "one_euro (1 Hz, β 1)": dict(smoothing="one_euro"),
    "lowpass (2.5 Hz)": dict(smoothing="lowpass"),
}


def at_lag(name: str, lag: float, rate: float) -> dict:
    """The filter's main setting for a lag of `lag` ms on the sweep."""
    if name == "moving_average":
        return dict(smoothing="moving_average", smooth_window=2 * lag / 1000)
    if name == "lowpass":
        return dict(smoothing="lowpass", cutoff=math.sqrt(2) / (2 * math.pi * lag / 1000))
    # one_euro: min_cutoff low (hard smoothing at rest), beta bisected for the lag.
    lo, hi = 0.0, 200.0
    for _ in range(25):
        mid = 0.5 * (lo + hi)
        if lag_ms(dict(smoothing="one_euro", min_cutoff=ONE_EURO_REST, beta=mid), rate) > lag:
            lo = mid
        else:
            hi = mid
    return dict(smoothing="one_euro", min_cutoff=ONE_EURO_REST, beta=0.5 * (lo + hi))


#: The 1€ cutoff at rest in the equal-lag comparison (Hz).
ONE_EURO_REST = 0.3


def main() -> None:
    print("Each filter alone (alpha = 1), defaults:")
    print()
    print(
        "| filter | rate | 5 Hz tremor (dB) | 8 Hz tremor (dB) | lag, 0.5 Hz sweep (ms) "
        "| step 10–90 % (ms) |"
    )
    print("|---|---:|---:|---:|---:|---:|")
    for name, options in FILTERS.items():
        for rate in RATES:
            print(
                f"| {name} | {rate:.0f} Hz | {attenuation(options, rate, 5.0):.1f} "
                f"| {attenuation(options, rate, 8.0):.1f} | {lag_ms(options, rate):.0f} "
                f"| {step_ms(options, rate):.0f} |"
            )
    print()
    print("At equal lag on the sweep (each filter's main setting solved for the lag):")
    print()
    print(
        "| lag (ms) | rate | filter | setting | 5 Hz (dB) | 8 Hz (dB) | 5 Hz vs moving average (dB) |"
    )
    print("|---:|---:|---|---|---:|---:|---:|")
    for lag in (50.0, 75.0, 100.0):
        for rate in RATES:
            base = None
            for name in ("moving_average", "one_euro", "lowpass"):
                options = at_lag(name, lag, rate)
                a5, a8 = attenuation(options, rate, 5.0), attenuation(options, rate, 8.0)
                base = a5 if base is None else base
                setting = ", ".join(f"{k}={v:.3g}" for k, v in options.items() if k != "smoothing")
                print(
                    f"| {lag:.0f} | {rate:.0f} Hz | {name} | {setting} | {a5:.1f} | {a8:.1f} "
                    f"| {a5 - base:+.1f} |"
                )


if __name__ == "__main__":
    main()
