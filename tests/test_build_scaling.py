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
