"""A build stays linear in samples when most of them lie on the hull.

Regression test: 100,000 samples on a circle took 4.8 s and 400,000 (this test) took 38 s, because every
sample was counted against every hull vertex near it. The bound here is ten times what the build
needs now on a loaded machine, and a fraction of what the quadratic count needed: it catches the
quadratic behaviour, it does not measure speed (benches/ does).
"""

import subprocess
import sys

SCRIPT = """
import numpy as np, adr
n = 400_000
a = np.linspace(0.0, 2 * np.pi * 5, n)                    # five slow sweeps around the edge
xyz = np.column_stack([0.6 * np.cos(a), 0.6 * np.sin(a), 0.3 * np.sin(a / 7)])
m = adr.build_map(xyz, np.arange(n) / 1000.0)
print(len(m.profile.hull), int(np.sum(m.profile.hull_weights)))
"""


def test_samples_on_the_hull_build_in_linear_time():
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=25
    )
    assert done.returncode == 0, done.stderr
    vertices, support = map(int, done.stdout.split())
    # Nearly every sample is a hull vertex, and each is supported by thousands of samples.
    assert vertices > 50_000
    assert support > vertices * 1000


# Regression test: a star build stored every crossing of every segment with every ray. A
# recording of jumps across the stick (omission off) crosses about a quarter of the 360 rays a
# sample, so 1,000,000 samples took 1.1 GB and 2.2 s (5,000,000: 9.4 s). The star's radii need
# only each ray's count and its largest 1%.
STAR_JUMPS = """
import resource, numpy as np, adr
n = 1_000_000
xyz = np.random.default_rng(7).uniform(-0.6, 0.6, (n, 3))
t = np.arange(n) / 1000.0
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
m = adr.build_map(xyz, t, omit_unstable=False, reach="star")
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print((after - before) // 1024, m.profile.n_kept, len(m.profile.hull))
"""


def test_a_star_build_of_long_jumps_does_not_store_every_crossing():
    done = subprocess.run(
        [sys.executable, "-c", STAR_JUMPS], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    grown_mb, kept, vertices = map(int, done.stdout.split())
    assert kept == 1_000_000 and vertices > 100
    # The samples' own copies and tracks need about 100 MB; every crossing was 900 MB more.
    assert grown_mb < 350, grown_mb
