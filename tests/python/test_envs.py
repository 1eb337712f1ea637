"""The Gymnasium and PettingZoo environments: API checkers, spaces, seeding, rewards (the vector
environment: test_vector_env.py)."""

from __future__ import annotations

import inspect
import typing
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test  # type: ignore[import-untyped]

import cvasoccer
import cvasoccer.experiments
from cvasoccer.envs import (
    FLAG_LOST,
    FLAG_PREDICTED,
    FLAG_SEEN,
    OBJECTS,
    ENV_DEFAULTS,
    EnvOptions,
    PassEnv,
    ShootEnv,
    SoccerEnv,
    SoccerVectorEnv,
    StateBuilder,
    explore,
    identify_objects,
)
from cvasoccer.pipeline import ACTION_INPUTS, OBJECT_FLAGS, OBJECT_SLICES, default_measure_every
from cvasoccer.envs.parallel import AGENTS, SoccerParallelEnv

# Small exploration so that building a "state" environment stays fast.
SMALL: EnvOptions = {"explore_episodes": 8, "max_lag": 3}
IDS = {"shoot": "cvasoccer/Shoot-v0", "pass": "cvasoccer/Pass-v0"}


@pytest.fixture(scope="module")
def models() -> dict[str, dict[str, cvasoccer.Model]]:
    return {t: identify_objects(explore(t, episodes=8, seed=3), max_lag=3) for t in OBJECTS}


def actions(n: int, seed: int) -> list[int]:
    return [int(a) for a in np.random.default_rng(seed).integers(0, 7, size=n)]


def rollout(env: SoccerEnv, seed: int, acts: list[int]) -> list[npt.NDArray[Any]]:
    """Observations of an episode from ``reset(seed)``; a new episode starts when one ends."""
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in acts:
        obs, _, terminated, truncated, _ = env.step(a)
        out.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
            out.append(obs)
    return out


# Registration and the Gymnasium checker -----------------------------------------------------


@pytest.mark.parametrize("task", ["shoot", "pass"])
@pytest.mark.parametrize("mode", ["features", "image", "state"])
def test_check_env_passes(task: str, mode: str) -> None:
    kwargs: EnvOptions = SMALL if mode == "state" else {}
    env = gym.make(IDS[task], observation=mode, render_mode="rgb_array", **kwargs)
    # Warnings are errors here: the checker reports problems as warnings.
    check_env(env.unwrapped)
    assert isinstance(env.unwrapped, SoccerEnv)
    assert env.unwrapped.task == task
    assert env.action_space == gym.spaces.Discrete(7)


def test_check_env_with_given_models(models: dict[str, dict[str, cvasoccer.Model]]) -> None:
    env = gym.make(IDS["shoot"], observation="state", models=models["shoot"], max_state_dims=2)
    check_env(env.unwrapped)
    assert env.observation_space.shape == (9,)  # (2 states + 1 flag) per object: ball, goal, passer


def test_registered_ids() -> None:
    for task, env_id in IDS.items():
        spec = gym.spec(env_id)
        assert spec.kwargs["task"] == task
        assert spec.vector_entry_point is not None


# Spaces --------------------------------------------------------------------------------------


def test_feature_and_image_spaces() -> None:
    env = SoccerEnv("shoot", "features")
    assert env.observation_space.shape == (23,) and env.observation_space.dtype == np.float32
    obs, _ = env.reset(seed=0)
    assert obs.shape == (23,) and obs.dtype == np.float32
    img = SoccerEnv("shoot", "image")
    frame, _ = img.reset(seed=0)
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert img.observation_space.shape == (120, 160, 3)


def test_custom_camera_size_sets_spaces() -> None:
    cfg = {"camera": {"width": 80, "height": 60}}
    env = SoccerEnv("pass", "image", world_config=cfg)
    frame, _ = env.reset(seed=0)
    assert frame.shape == (60, 80, 3) == env.observation_space.shape
    exact = SoccerEnv(
        "pass", "features", world_config=cfg, task_config={"feature_noise": 0.0}
    ).observation_space
    assert isinstance(exact, gym.spaces.Box)
    assert exact.high[0] == 80 and exact.high[1] == 60 and exact.high[2] == 80 * 60
    assert exact.low[0] == 0.0
    # Measurement noise of 2 pixels widens positions by 10 sigma; areas stay non-negative.
    noisy = SoccerEnv(
        "pass", "features", world_config=cfg, task_config={"feature_noise": 2.0}
    ).observation_space
    assert isinstance(noisy, gym.spaces.Box)
    assert noisy.high[0] == 100 and noisy.low[0] == -20 and noisy.low[2] == 0.0


@pytest.mark.parametrize("noise", [0.0, 1.0])
@pytest.mark.parametrize("task", ["shoot", "pass"])
def test_features_stay_inside_their_box(task: str, noise: float) -> None:
    env = SoccerEnv(task, "features", task_config={"feature_noise": noise})
    space = env.observation_space
    n_visible = 0
    for seed in range(6):
        for obs in rollout(env, seed, actions(150, seed)):
            assert space.contains(obs), obs
            n_visible += int(obs[20] > 0.5)
    assert n_visible > 100  # the ball is in view for a good part of the time


# Seeding -------------------------------------------------------------------------------------


@pytest.mark.parametrize("mode", ["features", "image", "state"])
def test_same_seed_same_observations_over_50_steps(
    mode: str, models: dict[str, dict[str, cvasoccer.Model]]
) -> None:
    kw: dict[str, Any] = {"models": models["shoot"]} if mode == "state" else {}
    a, b = SoccerEnv("shoot", mode, **kw), SoccerEnv("shoot", mode, **kw)
    acts = actions(50, 7)
    ra, rb = rollout(a, 11, acts), rollout(b, 11, acts)
    assert len(ra) == len(rb) >= 51
    for x, y in zip(ra, rb, strict=True):
        assert x.dtype == y.dtype and np.array_equal(x, y)
    # The same environment again from the same seed repeats itself bit for bit.
    assert all(np.array_equal(x, y) for x, y in zip(ra, rollout(a, 11, acts), strict=True))
    rc = rollout(b, 12, acts)
    assert not all(np.array_equal(x, y) for x, y in zip(ra, rc, strict=False))


def test_unseeded_reset_continues_the_seeded_generator() -> None:
    env = SoccerEnv("pass")
    env.reset(seed=5)
    second, _ = env.reset()
    env.reset(seed=5)
    again, _ = env.reset()
    assert np.array_equal(second, again)


# Rewards and episode ends --------------------------------------------------------------------


def test_scripted_shot_scores_reward_one() -> None:
    # Waiting for the kicked ball and then driving at it by its image x scores in most starts
    # (the shooter faces the goal): 1 = forward-left, 2 = forward, 3 = forward-right, 0 = stop.
    env = SoccerEnv("shoot")
    ball_x, ball_seen = OBJECT_SLICES["ball"].start, OBJECT_FLAGS["ball"]
    centre = 80.0  # half the default camera width (160 pixels)

    def steer(f: npt.NDArray[Any]) -> int:
        if f[ball_seen] < 0.5:
            return 0
        x = float(f[ball_x])
        return 1 if x < centre - 15 else 3 if x > centre + 15 else 2

    successes = 0
    for seed in range(12):
        f, _ = env.reset(seed=seed)
        total, steps = 0.0, 0
        while True:
            f, reward, terminated, truncated, info = env.step(steer(f))
            steps += 1
            total += reward
            if terminated or truncated:
                break
            assert reward == 0.0
        assert info["steps"] == steps
        if info["outcome"] == "success":
            successes += 1
            assert reward == 1.0 and terminated and not truncated
        else:
            assert total == 0.0
            assert terminated == (info["outcome"] == "out_of_play")
            assert truncated == (info["outcome"] == "timeout")
    assert successes >= 6


def test_timeout_truncates_and_ended_episode_refuses_steps() -> None:
    env = SoccerEnv("pass", task_config={"max_steps": 5})
    assert env.max_steps == 5
    env.reset(seed=0)
    flags = [env.step(0)[2:4] for _ in range(5)]
    assert flags[:4] == [(False, False)] * 4
    assert flags[4] == (False, True)
    with pytest.raises(cvasoccer.InvalidInputError, match="reset"):
        env.step(0)


def test_render_returns_the_learner_frame() -> None:
    env = SoccerEnv("shoot", "image", render_mode="rgb_array")
    obs, _ = env.reset(seed=2)
    frame = env.render()
    assert frame is not None and np.array_equal(frame, obs)
    assert SoccerEnv("shoot").render() is None


def test_task_envs_take_every_keyword_setting_of_soccer_env() -> None:
    # EnvOptions is the one list of keyword settings: ENV_DEFAULTS gives each a default, and
    # every environment takes exactly those.
    assert set(typing.get_type_hints(EnvOptions)) == set(ENV_DEFAULTS)
    for env_class in (SoccerEnv, ShootEnv, PassEnv, SoccerVectorEnv):
        params = inspect.signature(env_class.__init__).parameters
        assert [p.kind for p in params.values()][-1] is inspect.Parameter.VAR_KEYWORD
    env = PassEnv(
        "state", coast_steps=4, explore_hold=(1, 3), explore_episodes=8, max_lag=3
    )
    assert (env.task, env.learner, env.observation_mode) == ("pass", 1, "state")
    assert env.models is not None and env.models["ball"].search_lag <= 3
    assert ShootEnv(task_config={"max_steps": 9}).max_steps == 9
    with pytest.raises(TypeError, match="ShootEnv.*'coast_step'"):
        ShootEnv(coast_step=4)  # type: ignore[call-arg]
    with pytest.raises(TypeError, match="SoccerVectorEnv.*'modles'"):
        SoccerVectorEnv(2, modles={})  # type: ignore[call-arg]


def test_bad_arguments_raise_clear_errors() -> None:
    with pytest.raises(cvasoccer.InvalidInputError, match="task"):
        SoccerEnv("dribble")
    with pytest.raises(cvasoccer.InvalidInputError, match="observation"):
        SoccerEnv("shoot", "pixels")
    with pytest.raises(cvasoccer.InvalidInputError, match="render_mode"):
        SoccerEnv("shoot", render_mode="human")
    with pytest.raises(cvasoccer.InvalidInputError, match="unknown setting"):
        SoccerEnv("shoot", world_config={"camera": {"colour": 3}})
    env = SoccerEnv("shoot")
    env.reset(seed=0)
    for bad in (7, -1, 2.5, "2"):
        with pytest.raises(cvasoccer.InvalidInputError, match="action"):
            env.step(bad)  # type: ignore[arg-type]


# The CVA state observation -------------------------------------------------------------------


@pytest.mark.parametrize("coast", [0, 6])
@pytest.mark.parametrize("task", ["shoot", "pass"])
def test_state_matches_estimators_fed_by_hand(
    task: str, coast: int, models: dict[str, dict[str, cvasoccer.Model]]
) -> None:
    m = models[task]
    state = SoccerEnv(task, "state", models=m, max_state_dims=3, coast_steps=coast)
    feats = SoccerEnv(task, "features")
    tracker = StateBuilder(OBJECTS[task], m, max_state_dims=3, coast_steps=coast)
    dims = [min(m[o].order, 3) for o in OBJECTS[task]]
    assert tracker.dims == tuple(dims)
    assert state.observation_space.shape == (sum(dims) + len(dims),)
    assert state.models is not None and set(state.models) == set(OBJECTS[task])

    # Hand-fed estimators with the input convention u(t) = previous action, (0, 0) at reset;
    # out of view, an estimator with a full past coasts for `coast` steps, then restarts.
    seen = {o: 0 for o in OBJECTS[task]}
    coasted = 0
    # Episodes from a few seeds, until an object has left the view after a full past.
    for seed in range(4, 12):
        if seen[OBJECTS[task][1]] > 10 and (coasted > 0) == (coast > 0):
            break
        ests = {o: m[o].estimator() for o in OBJECTS[task]}
        s, _ = state.reset(seed=seed)
        f, _ = feats.reset(seed=seed)
        prev = 0
        unseen = {o: 0 for o in OBJECTS[task]}
        for a in [*actions(120, 1), None]:
            at = 0
            for o, d in zip(OBJECTS[task], dims, strict=True):
                block, flag = s[at : at + d], s[at + d]
                u = ACTION_INPUTS[prev]
                if f[OBJECT_FLAGS[o]] > 0.5:
                    mu = ests[o].push(u, f[OBJECT_SLICES[o]])
                    assert flag == 1.0
                    np.testing.assert_array_equal(block, mu[:d].astype(np.float32))
                    seen[o] += 1
                    unseen[o] = 0
                else:
                    unseen[o] += 1
                    if unseen[o] <= coast and ests[o].is_ready:
                        mu = ests[o].coast(u)
                        assert flag == 0.5
                        np.testing.assert_array_equal(block, mu[:d].astype(np.float32))
                        coasted += 1
                    else:
                        ests[o].reset()
                        assert flag == 0.0 and not block.any()
                at += d + 1
            if a is None:
                break
            s, _, te, tr, _ = state.step(a)
            f, _, te2, tr2, _ = feats.step(a)
            assert (te, tr) == (te2, tr2)
            prev = a
            if te or tr:
                break
    assert seen[OBJECTS[task][1]] > 10  # the goal / the other robot was in view
    # The run has steps out of view after a full past, so coasting is exercised.
    assert (coasted > 0) == (coast > 0)


def test_tracker_takes_the_experiments_coasting_default_and_checks_it(
    models: dict[str, dict[str, cvasoccer.Model]],
) -> None:
    default = cvasoccer.experiments.default_run_config()["learn"]["coast_steps"]
    assert StateBuilder(OBJECTS["shoot"], models["shoot"]).coast_steps == default
    for bad in (-1, 2.5, True, "3", float("nan")):
        with pytest.raises(cvasoccer.InvalidInputError, match="coast_steps"):
            StateBuilder(OBJECTS["shoot"], models["shoot"], coast_steps=bad)  # type: ignore[arg-type]


def test_tracker_takes_the_experiments_measuring_rhythm_and_checks_it(
    models: dict[str, dict[str, cvasoccer.Model]],
) -> None:
    learn = cvasoccer.experiments.default_run_config()["learn"]
    assert learn["estimator_frames"] == "decisions"
    assert default_measure_every() == learn["action_repeat"]
    every = StateBuilder(OBJECTS["shoot"], models["shoot"])
    assert every.measure_every == 1 and not every.starting
    for bad in (0, -1, 2.5, True, "3", None):
        with pytest.raises(cvasoccer.InvalidInputError, match="measure_every"):
            StateBuilder(OBJECTS["shoot"], models["shoot"], measure_every=bad)  # type: ignore[arg-type]
    # A skipped frame moves a seen object's state on without changing the flags.
    log = explore("shoot", episodes=3, seed=1)
    rhythm = StateBuilder(OBJECTS["shoot"], models["shoot"], coast_steps=60, measure_every=3)
    flags = [a + n - 1 for a, n in rhythm._native.blocks]  # noqa: SLF001
    moved = 0
    for u, f in zip(log.u, log.features, strict=True):
        rhythm.reset()
        for t in range(len(u) - 1):
            x = rhythm.push(u[t], f[t])
            y = rhythm.skip(u[t + 1])
            np.testing.assert_array_equal(x[flags], y[flags])
            moved += int(x[flags[0]] == 1.0 and not np.array_equal(x, y))
    assert moved > 10
    with pytest.raises(cvasoccer.ShapeError, match="u must have 2 values"):
        rhythm.skip(np.zeros(3))


def test_tracker_holds_the_last_seen_state_and_checks_its_input(
    models: dict[str, dict[str, cvasoccer.Model]],
) -> None:
    m = models["shoot"]
    tracker = StateBuilder(OBJECTS["shoot"], m, max_state_dims=2, coast_steps=0, hold_steps=3)
    assert tracker.hold_steps == 3
    feats = SoccerEnv("shoot", "features")
    f, _ = feats.reset(seed=2)
    # Feed the goal in view for 10 steps, then out of view: held 3 steps, then lost.
    u = ACTION_INPUTS[0]
    goal_flag = OBJECT_FLAGS["goal"]
    assert f[goal_flag] == 1.0
    for _ in range(10):
        s = tracker.push(u, f)
    d_ball, d_goal = tracker.dims[:2]
    goal = slice(d_ball + 1, d_ball + 1 + d_goal)
    last_seen = s[goal].copy()
    assert s[goal.stop] == FLAG_SEEN and last_seen.any()
    hidden = f.copy()
    hidden[goal_flag] = 0.0
    for step in range(5):
        s = tracker.push(u, hidden)
        if step < 3:
            assert s[goal.stop] == FLAG_PREDICTED
            np.testing.assert_array_equal(s[goal], last_seen)
        else:
            assert s[goal.stop] == FLAG_LOST and not s[goal].any()
    for bad in (-1, 1.5, True):
        with pytest.raises(cvasoccer.InvalidInputError, match="hold_steps"):
            StateBuilder(OBJECTS["shoot"], m, hold_steps=bad)  # type: ignore[arg-type]
    with pytest.raises(cvasoccer.InvalidInputError, match="no model for \\['goal', 'robot'\\]"):
        StateBuilder(OBJECTS["shoot"], {"ball": m["ball"]})
    with pytest.raises(cvasoccer.InvalidInputError, match="goal model must have 2 inputs and 11"):
        StateBuilder(OBJECTS["shoot"], {"ball": m["ball"], "goal": m["ball"], "robot": m["robot"]})
    with pytest.raises(cvasoccer.ShapeError, match="features must have 23 values, got 22"):
        tracker.push(u, f[:22])
    with pytest.raises(cvasoccer.ShapeError, match="u must have 2 values, got 3"):
        tracker.push(np.zeros(3), f)
    bad_f = f.copy()
    bad_f[OBJECT_SLICES["goal"].start] = np.nan
    with pytest.raises(cvasoccer.NonFiniteError, match="NaN in y"):
        tracker.push(u, bad_f)


def test_current_tracker_is_the_baselines_vector() -> None:
    tracker = StateBuilder.current(OBJECTS["pass"], hold_steps=2)
    assert tracker.dims == (4, 5) and tracker.dim == 11
    feats = SoccerEnv("pass", "features")
    f, _ = feats.reset(seed=1)
    s = tracker.push(ACTION_INPUTS[0], f)
    for (o, d), at in zip(zip(OBJECTS["pass"], tracker.dims, strict=True), (0, 5), strict=True):
        seen = f[OBJECT_FLAGS[o]] > 0.5
        expected = f[OBJECT_SLICES[o]] if seen else np.zeros(d, dtype=np.float32)
        np.testing.assert_array_equal(s[at : at + d], expected)
        assert s[at + d] == (FLAG_SEEN if seen else FLAG_LOST)
    assert f[OBJECT_FLAGS["ball"]] == 1.0
    hidden = f.copy()
    hidden[OBJECT_FLAGS["ball"]] = 0.0
    flags = [tracker.push(ACTION_INPUTS[0], hidden)[4] for _ in range(3)]
    assert flags == [FLAG_PREDICTED, FLAG_PREDICTED, FLAG_LOST]
    goal = StateBuilder.current(OBJECTS["shoot"])
    assert goal.dims == (4, 3, 5)  # the goal's centre and area; the passer's five


def test_state_mode_identifies_its_own_models() -> None:
    env = SoccerEnv("pass", "state", **SMALL)
    assert env.models is not None
    for obj in ("ball", "robot"):
        assert env.models[obj].n_inputs == 2
        assert env.models[obj].search_lag <= 3
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.float32 and np.isfinite(obs).all()
    assert env.observation_space.contains(obs)


def test_bad_models_are_rejected(models: dict[str, dict[str, cvasoccer.Model]]) -> None:
    with pytest.raises(cvasoccer.InvalidInputError, match="keys"):
        SoccerEnv("shoot", "state", models=models["pass"])
    swapped = {
        "ball": models["shoot"]["goal"],
        "goal": models["shoot"]["ball"],
        "robot": models["shoot"]["robot"],
    }
    with pytest.raises(cvasoccer.ShapeError, match="outputs"):
        SoccerEnv("shoot", "state", models=swapped)
    with pytest.raises(cvasoccer.InvalidInputError, match="never in view"):
        # A camera pointed at the sky sees nothing: no segment to identify from.
        SoccerEnv(
            "shoot",
            "state",
            world_config={"world": {"robots": [{"camera_tilt_deg": 80.0}, {}]}},
            explore_episodes=1,
        )


def test_exploration_log_segments_are_in_view_runs() -> None:
    log = explore("shoot", episodes=3, seed=1)
    assert log.n_steps == sum(len(u) for u in log.u)
    for u in log.u:
        assert np.array_equal(u[0], [0.0, 0.0])
        assert {tuple(r) for r in u} <= {tuple(a) for a in cvasoccer.ACTIONS}
    for obj in ("ball", "goal"):
        segs = log.segments(obj)
        total = sum(len(y) for _, y in segs)
        visible = sum(int((f[:, OBJECT_FLAGS[obj]] > 0.5).sum()) for f in log.features)
        assert 0 < total <= visible
        for u, y in segs:
            assert len(u) == len(y) >= 12 and y.shape[1] == (4 if obj == "ball" else 11)
    with pytest.raises(cvasoccer.InvalidInputError):
        explore("shoot", episodes=0)
    with pytest.raises(cvasoccer.InvalidInputError):
        explore("shoot", hold=(3, 2))


# PettingZoo ----------------------------------------------------------------------------------


def test_parallel_api_test_passes() -> None:
    env = SoccerParallelEnv()
    parallel_api_test(env, num_cycles=200)
    assert env.max_cycles == 200


def parallel_rollout(env: SoccerParallelEnv, seed: int, steps: int) -> list[npt.NDArray[Any]]:
    obs, _ = env.reset(seed=seed)
    out = [np.stack([obs[a] for a in AGENTS])]
    acts = np.random.default_rng(100).integers(0, 7, size=(steps, 2))
    for sa, pa in acts:
        obs, *_ = env.step({"shooter": int(sa), "passer": int(pa)})
        out.append(np.stack([obs[a] for a in AGENTS]))
        if not env.agents:
            obs, _ = env.reset()
            out.append(np.stack([obs[a] for a in AGENTS]))
    return out


def test_parallel_env_multi_step_seed_determinism() -> None:
    a, b = SoccerParallelEnv(max_cycles=40), SoccerParallelEnv(max_cycles=40)
    ra, rb = parallel_rollout(a, 3, 100), parallel_rollout(b, 3, 100)
    assert len(ra) == len(rb) > 100  # crosses at least two episode ends
    assert all(np.array_equal(x, y) for x, y in zip(ra, rb, strict=True))
    assert all(np.array_equal(x, y) for x, y in zip(ra, parallel_rollout(a, 3, 100), strict=True))
    rc = parallel_rollout(b, 4, 100)
    assert sum(not np.array_equal(x, y) for x, y in zip(ra, rc, strict=False)) > 50


def test_parallel_env_goal_gives_shared_reward_and_ends() -> None:
    env = SoccerParallelEnv(max_cycles=100)
    env.reset(seed=0)
    half = cvasoccer.default_config()["world"]["field"]["length"] / 2
    env.world.place_ball(half - 0.3, 0.0, 1.5, 0.0)  # rolling into the goal mouth
    for _ in range(30):
        _, rewards, terminated, truncated, infos = env.step({"shooter": 0, "passer": 0})
        if not env.agents:
            break
        assert rewards == {"shooter": 0.0, "passer": 0.0}
    assert rewards == {"shooter": 1.0, "passer": 1.0}
    assert terminated == {"shooter": True, "passer": True}
    assert truncated == {"shooter": False, "passer": False}
    with pytest.raises(cvasoccer.InvalidInputError, match="reset"):
        env.step({"shooter": 0, "passer": 0})


def test_parallel_env_truncates_state_and_render() -> None:
    env = SoccerParallelEnv(max_cycles=3, render_mode="rgb_array")
    env.reset(seed=1)
    state = env.state()
    assert state.shape == (10,) and state.dtype == np.float32
    np.testing.assert_allclose(state[:6], env.world.poses.reshape(-1), rtol=1e-6)
    np.testing.assert_allclose(state[6:], env.world.ball, rtol=1e-6)
    frame = env.render()
    assert frame is not None and frame.shape == (120, 320, 3)
    assert np.array_equal(frame[:, :160], env.world.frame(0))
    for k in range(3):
        _, _, terminated, truncated, _ = env.step({"shooter": 1, "passer": 4})
        assert truncated == {a: k == 2 for a in AGENTS} and not any(terminated.values())
    assert env.agents == []
    env.reset(seed=1)
    with pytest.raises(cvasoccer.InvalidInputError, match="missing"):
        env.step({"shooter": 0})
    with pytest.raises(cvasoccer.InvalidInputError, match="unknown"):
        env.step({"shooter": 0, "passer": 0, "keeper": 0})
    with pytest.raises(cvasoccer.InvalidInputError):
        SoccerParallelEnv(max_cycles=0)


def test_no_warnings_from_checked_construction() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make("cvasoccer/Shoot-v0")
        env.reset(seed=0)
        env.step(env.action_space.sample())
