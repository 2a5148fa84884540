"""A world stepped from Python: pokes, frames written, errors."""

import numpy as np
import pytest

import rainbough


def test_a_poke_moves_the_leaf_and_a_bad_leaf_is_an_index_error():
    scene = rainbough.Scene.builtin("single-leaf")
    scene.rain.enabled = False
    still = rainbough.World(scene)
    poked = rainbough.World(scene)
    poked.poke(0, [0.0, 0.0, 1e-4])
    assert not np.array_equal(poked.node_velocities(), still.node_velocities())
    still.step(1)
    poked.step(1)
    # Pushed up, the leaf's apex is higher than the unpushed one's a frame
    # later (33 ms: under a quarter of the period of a leaf below 7 Hz).
    assert poked.leaf_apices()[0, 2] > still.leaf_apices()[0, 2]
    with pytest.raises(IndexError, match="1 leaves"):
        poked.poke(1, [0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="finite"):
        poked.poke(0, [0.0, 0.0, float("nan")])


def test_time_frames_and_a_frame_as_obj(tmp_path):
    world = rainbough.World(rainbough.Scene.builtin("single-leaf"), seed=3)
    assert (world.frame, world.time, world.seed) == (0, 0.0, 3)
    world.step(2)
    assert world.frame == 2
    assert world.time == pytest.approx(2 * world.frame_dt)
    path = tmp_path / "frame.obj"
    world.write_frame_obj(path)
    text = path.read_text()
    assert text.startswith("# rainbough frame 2") and "\nf " in text


def test_errors_map_to_python_exceptions():
    assert issubclass(rainbough.SimulationError, RuntimeError)
    with pytest.raises(ValueError, match="threads"):
        rainbough.World(rainbough.Scene.builtin("single-leaf"), threads=0)
    with pytest.raises(ValueError, match="render"):
        rainbough.run(rainbough.Scene.builtin("single-leaf"), "out", render="gpu")
