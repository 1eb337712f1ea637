"""Learning runs from Python: structure, determinism, bad input and Ctrl-C."""

from __future__ import annotations

import _thread
import signal
import threading
import time
import typing
from typing import Any

import numpy as np
import pytest

import cvasoccer
import cvasoccer.experiments as ex


def tiny(episodes: int = 30) -> ex.RunConfig:
    return {
        "explore": {"episodes": 15},
        "learn": {
            "episodes": episodes,
            "eval_trials": 10,
            "quantizer": {"KMeans": {"k": 16, "max_iter": 10, "leading_dims": None}},
        },
    }


def test_run_returns_result_and_is_deterministic() -> None:
    a = ex.run("shoot", "cva", seed=3, config=tiny())
    b = ex.run("shoot", "cva", seed=3, config=tiny())
    assert a == b
    assert 0.0 <= a["success_rate"] <= 1.0
    assert a["task"] == "Shoot" and a["state"] == "cva"
    objects = [m[0] for m in a["models"]]
    assert objects == ["Ball", "Goal", "Robot"]
    assert all(lag >= 1 and order >= 1 for _, lag, order, _ in a["models"])
    assert a["train"]["episodes"] == 30
    # Every evaluation trial is counted once, and the successes are the success rate.
    outcomes = a["outcomes"]
    assert sum(typing.cast(dict[str, int], outcomes).values()) == 10
    assert outcomes["success"] / 10 == a["success_rate"]


def test_the_true_state_learns_from_the_world_and_not_from_a_state_builder() -> None:
    r = ex.run("shoot", "truth", seed=3, config=tiny())
    assert r["state"] == "truth" and r["models"] == []
    # The ball (4 + flag), the goal (3 + flag), the passer (5 + flag).
    assert r["input_dim"] == 5 + 4 + 6
    cfg = tiny()
    cfg["learn"]["truth_view"] = {"ball": "in_view", "robot": "held"}
    assert ex.run("shoot", "truth", seed=3, config=cfg)["input_dim"] == r["input_dim"]
    with pytest.raises(cvasoccer.InvalidInputError, match="'truth' state"):
        cvasoccer._cvasoccer.StateBuilder("truth", ["ball"], [], None, 0, 0)


def test_policy_selection_reports_its_checks() -> None:
    plain = ex.run("shoot", "current", seed=4, config=tiny())
    assert plain["train"]["checks"] == [] and plain["train"]["kept"] == 30
    cfg = tiny()
    cfg["learn"].update({"select_every": 10, "select_from": 10, "select_trials": 8})
    r = ex.run("shoot", "current", seed=4, config=cfg)
    checks = r["train"]["checks"]
    assert [c[0] for c in checks] == [10, 20, 30]
    assert all(0.0 <= c[1] <= 1.0 for c in checks)
    best = max(c[1] for c in checks)
    assert r["train"]["kept"] == max(c[0] for c in checks if c[1] == best)
    # Selection scores the policy; it does not change the training.
    assert r["train"]["curve"] == plain["train"]["curve"]
    cfg["learn"]["select_trials"] = 0
    with pytest.raises(cvasoccer.ConfigError, match="select_trials"):
        ex.run("shoot", "current", seed=4, config=cfg)


def test_baseline_has_no_models() -> None:
    r = ex.run("pass", "current", seed=1, config=tiny())
    assert r["models"] == [] and r["input_dim"] == 4 + 1 + 5 + 1


def test_bad_arguments() -> None:
    with pytest.raises(cvasoccer.InvalidInputError, match="task"):
        ex.run("dribble", "cva")  # type: ignore[arg-type]
    with pytest.raises(cvasoccer.InvalidInputError, match="unknown setting"):
        ex.run("shoot", "cva", config={"learn": {"episodez": 1}})  # type: ignore[arg-type]
    with pytest.raises(cvasoccer.ConfigError, match="eval_trials"):
        ex.run("shoot", "cva", config={"learn": {"eval_trials": 0}})


def test_with_episodes_scales_the_schedules_and_keeps_the_rest() -> None:
    default = ex.default_run_config()["learn"]
    cfg = ex.with_episodes({"learn": {"eval_trials": 7, "q": {"epsilon_decay_episodes": 1500}}}, 9000)
    q = cfg["learn"]["q"]
    assert cfg["learn"]["episodes"] == 9000 and cfg["learn"]["eval_trials"] == 7
    # Twice the default 4500 episodes: the schedules, the user's ε one included, double.
    assert q["epsilon_decay_episodes"] == 3000
    assert q["alpha_decay_episodes"] == 2 * default["q"]["alpha_decay_episodes"]
    assert q["temperature_decay_episodes"] == 2 * default["q"]["temperature_decay_episodes"]
    assert cfg["explore"] == ex.default_run_config()["explore"]
    for bad in (0, -5, 2.5, True):
        with pytest.raises(cvasoccer.InvalidInputError, match="episodes must be an integer >= 1"):
            ex.with_episodes(None, bad)  # type: ignore[arg-type]
    with pytest.raises(cvasoccer.InvalidInputError, match="unknown setting"):
        ex.with_episodes({"learn": {"episodez": 1}}, 10)  # type: ignore[arg-type]


def test_enum_settings_switch_variant_and_bad_ones_are_rejected() -> None:
    # The default quantiser is per task; another scheme replaces it whole, and its fields are
    # then checked like any other.
    default = ex.default_run_config()["learn"]["quantizer"]
    assert set(default) == {"ByTask"}
    assert default["ByTask"]["shoot"]["Tiles"]["tiles_per_dim"] == 6
    cfg = tiny()
    cfg["learn"]["quantizer"] = {"Bins": {"bins_per_dim": 3, "leading_dims": 2}}
    r = ex.run("shoot", "current", seed=2, config=cfg)
    assert 0.0 <= r["success_rate"] <= 1.0
    cfg["learn"]["quantizer"] = {"Bins": {"bins_per_dim": 0, "leading_dims": None}}
    with pytest.raises(cvasoccer.InvalidInputError, match="bins_per_dim"):
        ex.run("shoot", "current", seed=2, config=cfg)
    cfg["learn"]["quantizer"] = {"Octree": {}}
    with pytest.raises(cvasoccer.CvaSoccerError, match="Octree"):
        ex.run("shoot", "current", seed=2, config=cfg)


def test_ctrl_c_cancels_a_long_run() -> None:
    # Ctrl-C is pressed once a second until the call returns; the first press must cancel the
    # run, and the handler ignores any press after it, so none can escape the test. The run is
    # long (about 150 s uncancelled in a debug build) but finite, so a lost interrupt fails the
    # test instead of hanging it.
    pressed: list[float] = []

    def handler(signum: int, frame: object) -> None:
        if not pressed:
            pressed.append(time.monotonic())
            raise KeyboardInterrupt

    done = threading.Event()

    def press_ctrl_c() -> None:
        while not done.wait(1.0):
            _thread.interrupt_main()

    previous = signal.signal(signal.SIGINT, handler)
    presser = threading.Thread(target=press_ctrl_c, daemon=True)
    start = time.monotonic()
    presser.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            ex.run("shoot", "current", seed=0, config=tiny(episodes=20_000))
    finally:
        done.set()
        presser.join()
        signal.signal(signal.SIGINT, previous)
    assert time.monotonic() - start < 30.0
    # Cancelled within a few seconds of the first press.
    assert time.monotonic() - pressed[0] < 10.0


def test_table1_rows_and_search_curves() -> None:
    cfg: ex.Table1Config = {
        "run": {"explore": {"episodes": 12}, "search": {"max_lag": 3}},
        "agents": {"episodes": 6, "steps": 80},
    }
    t = ex.table1(seed=2, config=cfg)
    assert set(t) == set(typing.get_type_hints(ex.Table1Result))
    agents = [r["agent"] for r in t["rows"]]
    assert len(agents) == 4 == len(t["paper"])
    for row in t["rows"]:
        assert 1 <= row["lag"] <= 3 and row["order"] >= 1
        assert row["n_eff"] > 0
    assert [name for name, _ in t["search"]] == agents
    assert all(len(curve) > 0 for _, curve in t["search"])
    # The same agents from explorations with actions held 1-3 steps; none with short_hold None.
    assert t["short_hold"] == [1, 3]
    assert [r["agent"] for r in t["short_hold_rows"]] == agents
    t = ex.table1(seed=2, config={**cfg, "short_hold": None})
    assert t["short_hold_rows"] == [] and t["short_hold"] is None


def test_fig5_traces() -> None:
    f = ex.fig5(seed=1, config={"run": {"explore": {"episodes": 12}, "search": {"max_lag": 3}}, "steps": 60})
    assert f["ball_y"].shape == (60,) and f["goal_corner_y"].shape == (60,)
    rms = np.sqrt(np.mean(f["ball_y"] ** 2))
    assert rms == pytest.approx(f["rms"][0], rel=1e-9)
    # one-step errors are a few pixels, not the size of the image
    assert 0.0 < rms < 20.0


def test_diagnostic_from_python_tells_the_settings_apart() -> None:
    gaps = [[[0, 0], [0, 0]], [[10, 20], [30, 50]]]
    d = ex.diagnostic({"trials": 30, "speeds": [0.675], "gaps": gaps})
    assert d["policies"] == ["reactive", "memory", "oracle"]
    no_gap, gap = d["points"]
    assert no_gap["gap"] == gaps[0] and gap["gap"] == gaps[1]
    # The oracle does not look at the image: a gap leaves it alone; the reactive shooter drops.
    assert gap["success"][2] == no_gap["success"][2]
    assert gap["success"][0] + 25 <= no_gap["success"][0]


def test_fig6_from_python() -> None:
    run: ex.RunConfig = {"explore": {"episodes": 60}, "learn": {"episodes": 60, "eval_trials": 10}}
    f = ex.fig6({"run": run, "trials": 8, "frame_every": 5})
    assert set(f) == set(typing.get_type_hints(ex.Fig6Result))
    assert f["trials"] == 8 and f["state"] == "cva"
    assert 0.0 <= f["success"] <= f["received"] <= f["passed"] <= 100.0
    assert [p["seed"] for p in f["pairs"]] == [1] and f["pairs"][0]["success"] == f["success"]
    two = ex.fig6({"run": run, "trials": 8, "frame_every": 5, "seeds": 2})
    assert [p["seed"] for p in two["pairs"]] == [1, 2] and two["pairs"][0] == f["pairs"][0]
    with pytest.raises(cvasoccer.ConfigError, match="fig6.seeds"):
        ex.fig6({"run": run, "trials": 8, "seeds": 0})
    with pytest.raises(cvasoccer.ConfigError, match="fig6.animated_trial"):
        ex.fig6({"run": run, "trials": 8, "animated_trial": 8})


def test_unknown_table() -> None:
    with pytest.raises(cvasoccer.InvalidInputError, match="table"):
        ex.default_table_config("table9")  # type: ignore[call-overload]
