"""The arrays a world hands out: their documented shapes and dtypes, and
that they are copies."""

import numpy as np
import pytest

import rainbough


@pytest.fixture(scope="module")
def world():
    w = rainbough.World(rainbough.Scene.builtin("default"))
    w.step(20)  # rain has landed by now
    return w


def test_node_arrays_are_n_by_3_float64(world):
    n = world.counts()["nodes"]
    for name in ["node_positions", "node_velocities", "rest_positions"]:
        a = getattr(world, name)()
        assert a.shape == (n, 3), name
        assert a.dtype == np.float64, name
        assert a.flags.c_contiguous, name
    masses = world.node_masses()
    assert masses.shape == (n,) and masses.dtype == np.float64
    assert np.all(masses > 0)


def test_leaf_arrays_have_one_row_per_leaf(world):
    leaves = world.counts()["leaves"]
    tips = world.leaf_tip_displacement()
    assert tips.shape == (leaves,) and tips.dtype == np.float64
    assert np.all(np.isfinite(tips)) and np.all(tips >= 0)
    apices = world.leaf_apices()
    assert apices.shape == (leaves, 3) and apices.dtype == np.float64


def test_drops_on_leaves_and_in_the_air(world):
    on = world.drops_on_leaves()
    m = len(on["leaf"])
    assert m > 0, "20 frames of the default rain put water on the leaves"
    assert on["leaf"].shape == (m,) and on["leaf"].dtype == np.int64
    assert on["position"].shape == (m, 3) and on["position"].dtype == np.float64
    assert on["volume"].shape == (m,) and on["volume"].dtype == np.float64
    assert on["state"].shape == (m,) and on["state"].dtype.kind == "U"
    assert set(on["state"]) <= {"resting", "moving", "hanging"}
    assert on["leaf"].min() >= 0 and on["leaf"].max() < world.counts()["leaves"]
    # The water on the leaves is what the ledger says (hanging included).
    ledger = world.ledger()
    assert np.isclose(on["volume"].sum(), ledger["on_leaves"] + ledger["hanging"], rtol=1e-12)
    air = world.drops_in_air()
    k = len(air["diameter"])
    assert air["position"].shape == (k, 3) and air["velocity"].shape == (k, 3)
    assert air["diameter"].shape == (k,) and air["volume"].shape == (k,)
    assert np.isclose(air["volume"].sum(), ledger["in_air"], rtol=1e-12)
    assert np.allclose(air["volume"], np.pi / 6 * air["diameter"] ** 3)


def test_arrays_are_copies(world):
    a = world.node_positions()
    a[:] = 0.0
    assert not np.all(world.node_positions() == 0.0)


def test_dicts_have_the_summary_keys(world):
    assert set(world.ledger()) == {"spawned", "in_air", "on_leaves", "hanging", "splashed", "fallen"}
    assert set(world.events()) == {
        "spawned", "impacts", "landed", "splashed", "fallen", "merges", "drips", "shed",
    }
    timings = world.stage_timings()
    assert {"rain", "collide", "impacts", "water", "forces", "integrate", "refit", "maps"} <= set(timings)
    assert all(t >= 0 for t in timings.values())
    summary = world.summary()
    assert summary["frames"] == world.frame == len(summary["history"]) == 20
