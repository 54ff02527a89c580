"""Targets: the grid and its ids, seeded orders, the training draw, counterbalancing."""

import itertools
import os
import subprocess
import sys

import numpy as np
import pytest

from adr.task import targets as tg


def test_grid_has_125_targets_at_the_five_levels():
    g = tg.grid()
    assert g.shape == (125, 3)
    assert {tuple(r) for r in g} == set(itertools.product(tg.LEVELS, repeat=3))


def test_target_id_follows_the_contract_formula():
    levels = [-0.8, -0.4, 0.0, 0.4, 0.8]
    for ix, iy, iz in itertools.product(range(5), repeat=3):
        np.testing.assert_array_equal(
            tg.target(25 * iz + 5 * iy + ix), [levels[ix], levels[iy], levels[iz]]
        )


def test_centre_target_is_id_62():
    np.testing.assert_array_equal(tg.target(62), [0.0, 0.0, 0.0])


@pytest.mark.parametrize("bad", [-1, 125, 3.0, True])
def test_target_refuses_ids_outside_the_grid(bad):
    with pytest.raises((ValueError, TypeError)):
        tg.target(bad)


def test_presentation_order_is_a_seeded_permutation():
    a = tg.presentation_order(7)
    assert sorted(a) == list(range(125))
    assert a == tg.presentation_order(7)
    assert a != tg.presentation_order(8)
    assert tg.presentation_order(7, 10) == a[:10]


def test_training_draw_is_25_distinct_targets_and_seeded():
    a = tg.training_draw(3)
    assert len(a) == 25 and len(set(a)) == 25 and all(0 <= i < 125 for i in a)
    assert a == tg.training_draw(3)
    assert a != tg.training_draw(4)


def test_derive_seed_is_stable_across_processes():
    # Recorded seeds must not depend on Python's per-process hash salt: other processes with
    # other salts give the same value, and the value is pinned (a change would re-seed every
    # study that derives its seeds from participant IDs).
    code = "from adr.task import targets as tg; print(tg.derive_seed('seed', 'P01'))"
    for salt in ("0", "1", "12345"):
        done = subprocess.run(
            [sys.executable, "-c", code],
            env={**os.environ, "PYTHONHASHSEED": salt},
            capture_output=True,
            text=True,
            check=True,
        )
        assert int(done.stdout) == tg.derive_seed("seed", "P01") == 8416252256488001484
    assert tg.derive_seed("seed", "P01") != tg.derive_seed("seed", "P02")
    assert tg.derive_seed("x") == 1637211439935739938 and 0 <= tg.derive_seed("x") < 2**63
