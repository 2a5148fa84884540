"""Scenes: loading, fields read and set as attributes or by path, and the
library's validation of what is set."""

import pytest

import rainbough


def test_a_bad_value_raises_value_error_naming_the_field_and_leaves_the_scene():
    scene = rainbough.Scene.builtin("default")
    before = scene.to_toml()
    with pytest.raises(ValueError, match=r"rain\.peak_rain_rate_mm_h = -5: expected"):
        scene.set("rain.peak_rain_rate_mm_h", -5)
    with pytest.raises(ValueError, match=r"rain\.peak_rain_rate_mm_h"):
        scene.rain.peak_rain_rate_mm_h = -5
    with pytest.raises(ValueError, match=r"simulation\.duration.*expected a number"):
        scene.set("simulation.duration", "long")
    with pytest.raises(ValueError, match=r"leaves\[0\]\.count"):
        scene.set("leaves[0].count", -1)
    assert scene.to_toml() == before


def test_fields_set_by_path_or_attribute():
    scene = rainbough.Scene.builtin("default")
    scene.set("rain.peak_rain_rate_mm_h", 80)
    assert scene.get("rain.peak_rain_rate_mm_h") == 80.0
    scene.rain.peak_rain_rate_mm_h = 20.5
    assert scene.rain.peak_rain_rate_mm_h == 20.5
    scene.leaves[0].count = 4
    assert scene.get("leaves.0.count") == 4 == scene.leaves[0]["count"]
    assert len(scene.leaves) == 1
    scene.simulation.gravity = [0.0, 0.0, -9.0]
    assert scene.simulation.gravity == [0.0, 0.0, -9.0]
    scene.update({"simulation.duration": 0.5, "simulation.seed": 3})
    assert (scene.simulation.duration, scene.simulation.seed) == (0.5, 3)
    scene.name = "wet"
    assert scene.name == "wet"
    assert scene.validate()["leaves"] == 4


def test_unknown_fields_are_refused_with_the_fields_there_are():
    scene = rainbough.Scene.builtin("default")
    with pytest.raises(ValueError, match=r"no scene field rain\.peak_rate.*peak_rain_rate_mm_h"):
        scene.set("rain.peak_rate", 1)
    with pytest.raises(AttributeError, match="peak_rain_rate_mm_h"):
        scene.rain.peak_rate = 1
    assert not hasattr(scene.rain, "peak_rate")
    with pytest.raises(IndexError):
        scene.leaves[3]


def test_toml_round_trip_and_files(tmp_path):
    scene = rainbough.Scene.builtin("single-leaf")
    again = rainbough.Scene.from_toml(scene.to_toml())
    assert again == scene
    path = tmp_path / "scene.toml"
    path.write_text(scene.to_toml())
    # Equal but for where relative paths start (the file's folder).
    assert rainbough.Scene.load(path).to_toml() == again.to_toml()
    with pytest.raises(ValueError, match=r"scene text:1:"):
        rainbough.Scene.from_toml("nonsense = 1")
    with pytest.raises(OSError, match="nope.toml"):
        rainbough.Scene.load(tmp_path / "nope.toml")
    with pytest.raises(ValueError, match="forest"):
        rainbough.Scene.builtin("forest")


def test_a_copy_is_independent():
    scene = rainbough.Scene.builtin("default")
    copy = scene.copy()
    copy.rain.peak_rain_rate_mm_h = 5
    assert scene.rain.peak_rain_rate_mm_h == 40.0


def test_a_bare_mesh(repo):
    mesh = repo / "crates/rainbough/tests/data/meshes/quaternius-willow-y-fork-branch.obj"
    counts = rainbough.Scene.mesh(mesh, up="y", unit="m").validate()
    assert counts["scene"] == "quaternius-willow-y-fork-branch"
    assert counts["rods"] > 1
    with pytest.raises(ValueError, match="up"):
        rainbough.Scene.mesh(mesh, up="x")
    with pytest.raises(ValueError, match="nope.obj"):
        rainbough.Scene.mesh(repo / "nope.obj").validate()


def test_builtins_lists_the_scenes():
    names = rainbough.builtins()
    assert {"default", "single-leaf", "tree"} <= set(names)
