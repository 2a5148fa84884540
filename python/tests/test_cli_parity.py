"""The Python package against the command line, live: the same scene and
seed give the same bits. Nothing here is a stored number, so the tests
hold whatever the physics is today.
"""

import json
import subprocess

import numpy as np
import pytest

import rainbough

SEED = 7  # not the scene's own seed (1), so the override is exercised


def bits(x):
    """A float's exact bits, for comparisons that must be bit for bit."""
    return float(x).hex()


@pytest.fixture(scope="module")
def cli_run(cli, tmp_path_factory):
    """`rainbough run --builtin default --duration 1` with the seed: its
    summary.json."""
    out = tmp_path_factory.mktemp("cli")
    subprocess.run(
        [
            str(cli), "run", "--builtin", "default", "--duration", "1",
            "--seed", str(SEED), "--out", str(out), "--quiet",
        ],
        check=True,
    )
    return json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def stepped():
    """The built-in default stepped 30 frames from Python, its duration the
    command line's (the summary's estimates count the frames)."""
    scene = rainbough.Scene.builtin("default")
    scene.set("simulation.duration", 1.0)
    world = rainbough.World(scene, seed=SEED)
    world.step(30)
    return world


def test_thirty_frames_give_the_command_lines_ledger_and_tips_bit_for_bit(cli_run, stepped):
    assert cli_run["frames"] == 30 == stepped.frame
    ledger = stepped.ledger()
    assert set(ledger) == set(cli_run["ledger"])
    assert {k: bits(v) for k, v in ledger.items()} == {
        k: bits(v) for k, v in cli_run["ledger"].items()
    }
    tips = stepped.leaf_tip_displacement()
    expected = np.array(cli_run["history"][-1]["leaf_tip_displacement"], dtype=np.float64)
    assert tips.shape == expected.shape == (6,)
    assert tips.tobytes() == expected.tobytes()
    # Something happened: rain fell and the leaves moved.
    assert ledger["spawned"] > 0 and tips.max() > 0


def test_every_frame_and_the_whole_summary_match(cli_run, stepped):
    summary = stepped.summary()
    # A stepped world writes no interchange files; the command line names
    # the two it wrote.
    assert summary.pop("interchange") == []
    assert cli_run["interchange"] == ["anim.glb", "anim.usda"]
    assert summary == {k: v for k, v in cli_run.items() if k != "interchange"}
    for ours, theirs in zip(summary["history"], cli_run["history"]):
        assert [bits(x) for x in ours["leaf_tip_displacement"]] == [
            bits(x) for x in theirs["leaf_tip_displacement"]
        ]
        assert bits(ours["kinetic_energy"]) == bits(theirs["kinetic_energy"])


def test_stepping_frame_by_frame_or_in_one_call_and_any_thread_count_agree(stepped):
    world = rainbough.World(rainbough.Scene.builtin("default"), seed=SEED, threads=1)
    for _ in range(30):
        world.step_frame()
    assert world.leaf_tip_displacement().tobytes() == stepped.leaf_tip_displacement().tobytes()
    assert world.node_positions().tobytes() == stepped.node_positions().tobytes()


def test_run_from_python_writes_what_the_command_line_writes(cli_run, tmp_path):
    summary = rainbough.run(
        rainbough.Scene.builtin("default"), tmp_path, duration=1, seed=SEED,
        render="none", video=False,
    )
    assert summary == cli_run
    assert json.loads((tmp_path / "summary.json").read_text()) == cli_run
    for name in ["timings.json", "anim.glb", "plots/tip_displacement.svg"]:
        assert (tmp_path / name).stat().st_size > 0, name


def test_validate_gives_the_dict_of_validate_json(cli):
    out = subprocess.run(
        [str(cli), "validate", "--builtin", "table1-1", "--json"],
        check=True, capture_output=True, text=True,
    ).stdout
    expected = json.loads(out.strip().splitlines()[-1])
    assert rainbough.Scene.builtin("table1-1").validate() == expected
