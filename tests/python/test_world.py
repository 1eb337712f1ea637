"""Soccer, SoccerBatch and snapshots from Python."""

from __future__ import annotations

import json
from collections.abc import Callable
import pickle
from typing import Any

import numpy as np
import pytest

import cvasoccer

#: The ``reseal`` fixture of conftest.py.
Reseal = Callable[[str, Callable[[dict[str, Any]], None]], str]


def run(world: cvasoccer.Soccer, n: int) -> np.ndarray:
    out = []
    for t in range(n):
        world.step(2 if t % 20 < 12 else 1, 3)
        out.append(np.concatenate([world.features(0), world.features(1)]))
    return np.array(out)


def test_frame_and_features() -> None:
    world = cvasoccer.Soccer(seed=0)
    frame = world.frame(0)
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    f = world.features(0)
    assert f.shape == (23,) and f.dtype == np.float32
    assert len(cvasoccer.FEATURE_NAMES) == 23
    # the default start has the shooter facing the goal: the goal is in view
    assert f[cvasoccer.FEATURE_NAMES.index("goal_visible")] == 1.0
    assert world.poses.shape == (2, 3)


def test_driving_forward_moves_the_robot() -> None:
    world = cvasoccer.Soccer(seed=0)
    x0 = world.poses[0, 0]
    for _ in range(30):
        world.step(2, 0)
    speed = cvasoccer.default_config()["world"]["robots"][0]["speed"]
    assert world.poses[0, 0] - x0 == pytest.approx(speed, rel=0.1)
    assert world.steps == 30 and world.time == pytest.approx(1.0)


def test_each_robot_has_its_own_body() -> None:
    shooter, passer = cvasoccer.default_config()["world"]["robots"]
    assert passer["speed"] < shooter["speed"]
    assert passer["max_steer"] != shooter["max_steer"]
    assert passer["camera_tilt_deg"] != shooter["camera_tilt_deg"]
    # Each drives at its own speed: one second forward covers `speed` metres.
    world = cvasoccer.Soccer(seed=0)
    world.place_robot(0, -1.5, -1.0, 0.0)
    world.place_robot(1, -1.5, 1.0, 0.0)
    x0 = world.poses[:, 0].copy()
    for _ in range(30):
        world.step(2, 2)
    covered = world.poses[:, 0] - x0
    assert covered[0] == pytest.approx(shooter["speed"], rel=0.01)
    assert covered[1] == pytest.approx(passer["speed"], rel=0.01)
    # An entry is merged into that robot's own defaults.
    w = cvasoccer.Soccer({"world": {"robots": [{}, {"speed": 0.3}]}})
    robots = w.config["world"]["robots"]
    assert robots[0] == shooter
    assert robots[1] == {**passer, "speed": 0.3}


def test_bad_robot_settings_name_the_robot_and_the_field() -> None:
    with pytest.raises(cvasoccer.ConfigError, match=r"robots\[1\]\.camera_tilt_deg"):
        cvasoccer.Soccer({"world": {"robots": [{}, {"camera_tilt_deg": 95.0}]}})
    with pytest.raises(cvasoccer.ConfigError, match=r"robots\[0\]\.max_steer"):
        cvasoccer.Soccer({"world": {"robots": [{"max_steer": 2.0}, {}]}})
    with pytest.raises(cvasoccer.ConfigError, match="exactly 2 robots"):
        cvasoccer.Soccer({"world": {"robots": [{}]}})


def test_determinism_and_snapshot_restore() -> None:
    a, b = cvasoccer.Soccer(seed=5), cvasoccer.Soccer(seed=5)
    np.testing.assert_array_equal(run(a, 40), run(b, 40))
    snap = pickle.loads(pickle.dumps(a.snapshot()))
    first = run(a, 40)
    a.restore(snap)
    np.testing.assert_array_equal(first, run(a, 40))


def test_config_overrides_and_errors() -> None:
    world = cvasoccer.Soccer({"camera": {"width": 80, "height": 60}})
    assert world.frame(1).shape == (60, 80, 3)
    with pytest.raises(cvasoccer.ConfigError, match="width"):
        cvasoccer.Soccer({"camera": {"width": 0}})
    with pytest.raises(cvasoccer.InvalidInputError, match="unknown setting"):
        cvasoccer.Soccer({"camera": {"widht": 80}})
    # The native constructors name an unknown key too (they used to ignore it).
    with pytest.raises(cvasoccer.ConfigError, match="unknown setting `camera.widht`"):
        cvasoccer._cvasoccer.Soccer('{"camera": {"widht": 80}}', 0)
    with pytest.raises(cvasoccer.ConfigError, match="unknown setting `max_stepz`"):
        cvasoccer._cvasoccer.TaskEnv("shoot", None, '{"max_stepz": 3}', 0)
    # A step after the end of an episode names that, not a config problem.
    env = cvasoccer._cvasoccer.TaskEnv("shoot", None, '{"max_steps": 1}', 0)
    env.reset(0)
    env.step(0)
    with pytest.raises(cvasoccer.InvalidInputError, match="episode has ended") as caught:
        env.step(0)
    assert not isinstance(caught.value, cvasoccer.ConfigError)
    world = cvasoccer.Soccer()
    with pytest.raises(cvasoccer.InvalidInputError, match="action"):
        world.step(7, 0)
    with pytest.raises(cvasoccer.ConfigError):
        world.place_ball(100.0, 0.0)


def test_batch_matches_single_worlds() -> None:
    batch = cvasoccer.SoccerBatch(3, seed=10)
    singles = [cvasoccer.Soccer(seed=10 + i) for i in range(3)]
    actions = np.array([[2, 1], [1, 0], [3, 5]])
    for _ in range(10):
        out = batch.step(actions)
        for i, w in enumerate(singles):
            w.step(int(actions[i, 0]), int(actions[i, 1]))
            np.testing.assert_array_equal(out[i, 0], w.features(0))
            np.testing.assert_array_equal(out[i, 1], w.features(1))
    with pytest.raises(cvasoccer.ShapeError):
        batch.step(np.zeros((2, 2), dtype=np.int64))


def test_snapshot_json_is_checked_before_use(reseal: Reseal) -> None:
    world = cvasoccer.Soccer(seed=4)
    for _ in range(10):
        world.step(2, 1)
    text = world.snapshot().to_json()
    back = cvasoccer._cvasoccer.Snapshot.from_json(text)
    world.restore(back)
    # One edited character: the checksum catches it, nothing reaches the physics.
    i = text.index('\\"actions\\":\\"') + 15
    edited = text[:i] + ("2" if text[i] == "1" else "1") + text[i + 1 :]
    with pytest.raises(cvasoccer.ConfigError, match="checksum"):
        cvasoccer._cvasoccer.Snapshot.from_json(edited)
    # The state is a journal that is replayed: an edit with a matching checksum ends elsewhere.
    def flip_first_action(state: dict[str, Any]) -> None:
        actions = state["world"]["actions"]
        state["world"]["actions"] = ("3" if actions[0] == "2" else "2") + actions[1:]

    with pytest.raises(cvasoccer.ConfigError, match="does not reproduce"):
        cvasoccer._cvasoccer.Snapshot.from_json(reseal(text, flip_first_action))
    # A snapshot restores only into a world of the same configuration (camera included).
    small = cvasoccer.Soccer({"camera": {"width": 80, "height": 60}})
    with pytest.raises(cvasoccer.ConfigError, match="camera"):
        small.restore(back)


def test_a_batch_too_large_for_memory_is_refused_before_allocating() -> None:
    with pytest.raises(cvasoccer.ConfigError, match="limit of 8192 MB"):
        cvasoccer.SoccerBatch(10**5)
    with pytest.raises(cvasoccer.ConfigError, match="n at most"):
        cvasoccer.SoccerBatch(400, {"camera": {"width": 1024, "height": 1024}})


def test_a_task_renders_when_its_features_are_asked_for() -> None:
    # Read at every step or at every third: the same features and frames at the steps read.
    every = cvasoccer._cvasoccer.TaskEnv("shoot", None, None, 5)
    some = cvasoccer._cvasoccer.TaskEnv("shoot", None, None, 5)
    every.reset(8)
    some.reset(8)
    seen = 0
    for k in range(45):
        a = (k // 5) % 7
        t = every.step(a)
        assert some.step(a) == t
        f = every.features()
        if k % 3 == 2 or t[1] is not None:
            # The frame first: it too is this step's, not the last look's.
            np.testing.assert_array_equal(some.frame(), every.frame())
            np.testing.assert_array_equal(some.features(), f)
            seen += int(np.any(f != 0))
        if t[1] is not None:
            break
    assert seen >= 5
