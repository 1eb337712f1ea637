"""The native vector environment: equal to Gymnasium's SyncVectorEnv over SoccerEnv in each
autoreset and observation mode, reset masks, Gymnasium's wrappers, the native TaskBatch and its
errors, and results that do not depend on the number of threads."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.wrappers.vector import RecordEpisodeStatistics

import cvasoccer
from cvasoccer import _cvasoccer
from cvasoccer.envs import OBJECTS, SoccerEnv, SoccerVectorEnv, EnvOptions, explore, identify_objects
from cvasoccer.pipeline import native_batch, native_task

MODES = [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED]
OBSERVATIONS = ["features", "image", "state"]
# Small cameras keep the image mode fast; short episodes make every test see several ends.
SMALL_CAMERA: dict[str, Any] = {"camera": {"width": 32, "height": 24}}
SHORT: dict[str, Any] = {"max_steps": 9}


@pytest.fixture(scope="module")
def models() -> dict[str, dict[str, cvasoccer.Model]]:
    return {t: identify_objects(explore(t, episodes=8, seed=3), max_lag=3) for t in OBJECTS}


def options(observation: str, models: dict[str, dict[str, cvasoccer.Model]], task: str) -> EnvOptions:
    """The settings of both environments in one observation mode."""
    kw: EnvOptions = {"task_config": SHORT}
    if observation == "image":
        kw["world_config"] = SMALL_CAMERA
    if observation == "state":
        kw["models"] = models[task]
    return kw


def pair(
    n: int, task: str, observation: str, mode: AutoresetMode, kw: EnvOptions
) -> tuple[SoccerVectorEnv, SyncVectorEnv]:
    ours = SoccerVectorEnv(n, task, observation, autoreset_mode=mode, **kw)
    ref = SyncVectorEnv(
        [lambda: SoccerEnv(task, observation, **kw) for _ in range(n)], autoreset_mode=mode
    )
    return ours, ref


def assert_same(a: Any, b: Any, what: str) -> None:
    assert data_equivalence(a, b, exact=True), f"{what} differ:\n{a}\n{b}"


# Equality with SyncVectorEnv -------------------------------------------------------------------


@pytest.mark.parametrize("observation", OBSERVATIONS)
@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
def test_matches_sync_vector_env(
    mode: AutoresetMode, observation: str, models: dict[str, dict[str, cvasoccer.Model]]
) -> None:
    n, task = 3, "pass" if observation == "state" else "shoot"
    ours, ref = pair(n, task, observation, mode, options(observation, models, task))
    assert ours.metadata["autoreset_mode"] == ref.metadata["autoreset_mode"] == mode
    assert ours.single_observation_space == ref.single_observation_space
    assert ours.observation_space == ref.observation_space
    for o, r in (ours.reset(seed=11), ref.reset(seed=11)), (
        ours.reset(seed=[4, None, 6]),
        ref.reset(seed=[4, None, 6]),
    ):
        assert_same(o, r, "reset observations and infos")
    rng = np.random.default_rng(0)
    ended = 0
    for t in range(30):
        a = rng.integers(0, 7, size=n)
        s1, s2 = ours.step(a), ref.step(a)
        assert_same(s1, s2, f"step {t}")
        done = s1[2] | s1[3]
        ended += int(done.sum())
        if mode == AutoresetMode.DISABLED and done.any():
            assert_same(
                ours.reset(options={"reset_mask": done.copy()}),
                ref.reset(options={"reset_mask": done.copy()}),
                f"masked reset after step {t}",
            )
    assert ended >= n * 2  # several autoresets
    ref.close()


def test_same_step_returns_the_final_observation_in_infos() -> None:
    n, steps = 2, SHORT["max_steps"]
    envs = SoccerVectorEnv(n, autoreset_mode=AutoresetMode.SAME_STEP, task_config=SHORT)
    single = SoccerEnv(task_config=SHORT)
    envs.reset(seed=5)
    first = single.reset(seed=6)[0]  # copy 1
    a = np.zeros(n, dtype=np.int64)  # standing still: both time out
    for t in range(steps):
        obs, _, terminated, truncated, infos = envs.step(a)
        s_obs, _, _, s_trunc, _ = single.step(0)
        if t < steps - 1:
            assert "final_obs" not in infos and not truncated.any()
    assert s_trunc and truncated.all() and not terminated.any()
    assert infos["_final_obs"].all() and infos["_final_info"].all()
    np.testing.assert_array_equal(infos["final_obs"][1], s_obs)
    assert infos["final_info"]["outcome"].tolist() == ["timeout"] * n
    assert infos["final_info"]["steps"].tolist() == [steps] * n
    # The returned observation and info are the new episode's first (its seed continues copy 1's).
    assert infos["steps"].tolist() == [0] * n and infos["outcome"].tolist() == [None] * n
    np.testing.assert_array_equal(obs[1], single.reset()[0])
    assert not np.array_equal(obs[1], first)
    obs, *_ = envs.step(a)  # and it goes on at once: no step is lost to the reset
    np.testing.assert_array_equal(obs[1], single.step(0)[0])


def test_disabled_reset_mask_resets_only_the_masked_copies() -> None:
    n = 3
    envs = SoccerVectorEnv(n, autoreset_mode=AutoresetMode.DISABLED, task_config=SHORT)
    envs.reset(seed=0)
    a = np.zeros(n, dtype=np.int64)
    for _ in range(4):
        obs, *_ = envs.step(a)
    # Mid-episode: copy 1 restarts, the others go on.
    mask = np.array([False, True, False])
    new, infos = envs.reset(options={"reset_mask": mask})
    np.testing.assert_array_equal(new[[0, 2]], obs[[0, 2]])
    assert not np.array_equal(new[1], obs[1])
    assert infos["_steps"].tolist() == mask.tolist() and infos["_outcome"].tolist() == mask.tolist()
    _, _, _, _, infos = envs.step(a)
    assert infos["steps"].tolist() == [5, 1, 5]
    for _ in range(4):
        obs, _, _, truncated, infos = envs.step(a)
    assert truncated.tolist() == [True, False, True]
    # A finished copy refuses to step, and nothing moves.
    with pytest.raises(cvasoccer.InvalidInputError, match="tasks 0, 2.*reset"):
        envs.step(a)
    assert envs._batch.steps.tolist() == [9, 5, 9]
    new, _ = envs.reset(options={"reset_mask": truncated.copy()})
    np.testing.assert_array_equal(new[1], obs[1])
    _, _, _, _, infos = envs.step(a)
    assert infos["steps"].tolist() == [1, 6, 1]


def test_unseeded_resets_continue_each_copys_generator() -> None:
    ours, ref = pair(2, "shoot", "features", AutoresetMode.NEXT_STEP, {"task_config": SHORT})
    assert_same(ours.reset(seed=3), ref.reset(seed=3), "seeded reset")
    for _ in range(3):
        assert_same(ours.reset(), ref.reset(), "unseeded reset")
    a, b = SoccerVectorEnv(2), SoccerVectorEnv(2)
    assert not np.array_equal(a.reset()[0], b.reset()[0])  # unseeded: fresh entropy


# Gymnasium's machinery ---------------------------------------------------------------------------
#
# Gymnasium 1.4 has no checker for vector environments (gymnasium.utils.env_checker.check_env takes
# a single Env); what depends on the autoreset declaration are make_vec and the vector wrappers.


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
def test_make_vec_and_episode_statistics_follow_the_autoreset_mode(mode: AutoresetMode) -> None:
    envs = gym.make_vec(
        "cvasoccer/Shoot-v0", num_envs=2, autoreset_mode=mode, task_config=SHORT
    )
    assert isinstance(envs.unwrapped, SoccerVectorEnv)
    assert envs.metadata["autoreset_mode"] == mode
    assert SoccerVectorEnv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP  # class untouched
    stats = RecordEpisodeStatistics(envs)
    stats.reset(seed=0)
    rng = np.random.default_rng(1)
    episodes = 0
    for _ in range(25):
        _, _, terminated, truncated, infos = stats.step(rng.integers(0, 7, size=2))
        done = terminated | truncated
        if done.any():
            info = infos["final_info"] if mode == AutoresetMode.SAME_STEP else infos
            np.testing.assert_array_equal(infos["episode"]["l"][done], info["steps"][done])
            episodes += int(done.sum())
            if mode == AutoresetMode.DISABLED:
                stats.reset(options={"reset_mask": done})
    assert episodes >= 2 and stats.episode_count == episodes


def test_vector_env_through_make_vec_and_state_mode(
    models: dict[str, dict[str, cvasoccer.Model]],
) -> None:
    envs = gym.make_vec("cvasoccer/Pass-v0", num_envs=2)
    assert isinstance(envs.unwrapped, SoccerVectorEnv)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, 23)
    st = SoccerVectorEnv(4, "pass", "state", models=models["pass"])
    single = SoccerEnv("pass", "state", models=models["pass"])
    assert single.observation_space.shape is not None
    o, _ = st.reset(seed=[5, 6, 7, 8])
    assert o.shape == (4, single.observation_space.shape[0]) and o.dtype == np.float32
    np.testing.assert_array_equal(o[2], single.reset(seed=7)[0])
    a = np.full(4, 2)
    for _ in range(10):
        o, *_ = st.step(a)
        s, *_ = single.step(2)
        np.testing.assert_array_equal(o[2], s)


def test_image_mode_is_deterministic_and_renders() -> None:
    kw: EnvOptions = {"world_config": SMALL_CAMERA, "render_mode": "rgb_array"}
    a, b = SoccerVectorEnv(2, "shoot", "image", **kw), SoccerVectorEnv(2, "shoot", "image", **kw)
    oa, _ = a.reset(seed=1)
    ob, _ = b.reset(seed=1)
    assert oa.shape == (2, 24, 32, 3) and oa.dtype == np.uint8
    assert np.array_equal(oa, ob) and not np.array_equal(oa[0], oa[1])
    for k in range(10):
        act = np.array([k % 7, (3 * k) % 7])
        obs = a.step(act)[0]
        assert np.array_equal(obs, b.step(act)[0])
    frames = a.render()
    assert frames is not None and len(frames) == 2
    np.testing.assert_array_equal(np.stack(frames), obs)
    assert SoccerVectorEnv(1).render() is None


# Bad input -------------------------------------------------------------------------------------


def test_vector_env_bad_input_raises_clear_errors() -> None:
    with pytest.raises(cvasoccer.InvalidInputError, match="num_envs"):
        SoccerVectorEnv(0)
    with pytest.raises(cvasoccer.InvalidInputError, match="num_envs"):
        SoccerVectorEnv(2.5)  # type: ignore[arg-type]
    with pytest.raises(cvasoccer.InvalidInputError, match="autoreset_mode"):
        SoccerVectorEnv(1, autoreset_mode="sometimes")
    assert SoccerVectorEnv(1, autoreset_mode="SameStep").autoreset_mode == AutoresetMode.SAME_STEP
    with pytest.raises(cvasoccer.InvalidInputError, match="reset"):
        SoccerVectorEnv(1).step(np.zeros(1, dtype=np.int64))
    envs = SoccerVectorEnv(2)
    envs.reset(seed=0)
    with pytest.raises(cvasoccer.ShapeError):
        envs.step(np.zeros(3, dtype=np.int64))
    with pytest.raises(cvasoccer.ShapeError):
        envs.step(np.zeros((2, 1), dtype=np.int64))
    with pytest.raises(cvasoccer.InvalidInputError, match="0..7"):
        envs.step(np.array([0, 7]))
    with pytest.raises(cvasoccer.InvalidInputError, match="0..7"):
        envs.step(np.array([-1, 0]))
    with pytest.raises(cvasoccer.InvalidInputError, match="integers"):
        envs.step(np.array([0.0, 1.0]))
    with pytest.raises(cvasoccer.ShapeError, match="seeds"):
        envs.reset(seed=[1, 2, 3])
    with pytest.raises(cvasoccer.InvalidInputError, match="seed"):
        envs.reset(seed=True)
    for bad, err in (
        ([True, False], cvasoccer.InvalidInputError),
        (np.array([1, 0]), cvasoccer.InvalidInputError),
        (np.array([True]), cvasoccer.ShapeError),
        (np.zeros(2, dtype=bool), cvasoccer.InvalidInputError),
    ):
        with pytest.raises(err, match="reset_mask"):
            envs.reset(options={"reset_mask": bad})
    assert envs._batch.steps.tolist() == [0, 0]  # nothing moved


# The native batch ------------------------------------------------------------------------------


def seeds(n: int, start: int) -> npt.NDArray[np.uint64]:
    return np.arange(start, start + n, dtype=np.uint64)


@pytest.mark.parametrize("kind", ["shoot", "pass"])
def test_task_batch_steps_like_task_envs(kind: str) -> None:
    n, cfg = 3, {"max_steps": 7}
    batch = native_batch(n, kind, None, cfg, autoreset="next_step")
    tasks = [native_task(kind, None, cfg, 0) for _ in range(n)]
    out = batch.reset(seeds(n, 100))
    for i, t in enumerate(tasks):
        t.reset(100 + i)
    np.testing.assert_array_equal(out["features"], np.stack([t.features() for t in tasks]))
    rng = np.random.default_rng(2)
    for step in range(20):
        a = rng.integers(0, 7, size=n)
        out = batch.step(a, seeds(n, 1000 * step))
        for i, t in enumerate(tasks):
            if out["autoreset"][i]:
                t.reset(1000 * step + i)
                reward: float = 0.0
            else:
                reward, _ = t.step(int(a[i]))
            assert out["rewards"][i] == reward and out["steps"][i] == t.steps
            np.testing.assert_array_equal(out["features"][i], t.features())
    assert batch.learner == tasks[0].learner and batch.max_steps == 7


@pytest.mark.parametrize("autoreset", ["next_step", "same_step"])
def test_task_batch_rollout_equals_repeated_steps(autoreset: str) -> None:
    n, steps = 4, 25
    rng = np.random.default_rng(3)
    acts = rng.integers(0, 7, size=(steps, n))
    reset_seeds = rng.integers(0, 2**63 - 1, size=(steps, n)).astype(np.uint64)
    a = native_batch(n, "shoot", None, SHORT, autoreset=autoreset)
    b = native_batch(n, "shoot", None, SHORT, autoreset=autoreset)
    a.reset(seeds(n, 0))
    b.reset(seeds(n, 0))
    rolled = a.rollout(np.asfortranarray(acts), reset_seeds)  # read through the strides
    stepped = [b.step(acts[t], reset_seeds[t]) for t in range(steps)]
    assert set(rolled) == set(stepped[0])
    for key, value in rolled.items():
        np.testing.assert_array_equal(value, np.stack([s[key] for s in stepped]), err_msg=key)
    assert rolled["autoreset"].sum() >= n
    np.testing.assert_array_equal(a.features(), b.features())


def test_task_batch_frames_are_the_learners() -> None:
    cfg = json.dumps(SMALL_CAMERA)
    batch = _cvasoccer.TaskBatch(2, "pass", cfg, None, 0, "same_step", True)
    task = _cvasoccer.TaskEnv("pass", cfg, None, 0)
    out = batch.reset(seeds(2, 8))
    task.reset(9)
    assert out["frames"].shape == (2, 24, 32, 3) and batch.returns_frames
    np.testing.assert_array_equal(out["frames"][1], task.frame())
    out = batch.step(np.array([3, 3]), seeds(2, 0))
    task.step(3)
    np.testing.assert_array_equal(out["frames"][1], task.frame())
    np.testing.assert_array_equal(batch.frames(), out["frames"])
    assert out["final_frames"].shape == out["frames"].shape


def test_task_batch_bad_input_raises_clear_errors() -> None:
    with pytest.raises(cvasoccer.InvalidInputError, match="at least one"):
        _cvasoccer.TaskBatch(0, "shoot")
    with pytest.raises(cvasoccer.InvalidInputError, match="task must be"):
        _cvasoccer.TaskBatch(1, "dribble")  # type: ignore[arg-type]
    with pytest.raises(cvasoccer.InvalidInputError, match="autoreset must be"):
        _cvasoccer.TaskBatch(1, "shoot", autoreset="never")  # type: ignore[arg-type]
    with pytest.raises(cvasoccer.ConfigError, match="limit of 8192 MB"):
        _cvasoccer.TaskBatch(10**6, "shoot", json.dumps({"camera": {"width": 640, "height": 480}}))
    with pytest.raises(cvasoccer.ConfigError):
        _cvasoccer.TaskBatch(1, "shoot", None, json.dumps({"max_stepz": 3}))
    batch = _cvasoccer.TaskBatch(2, "shoot", autoreset="next_step")
    ok = seeds(2, 0)
    for bad in (np.zeros(3, dtype=np.int64), np.zeros((2, 1), dtype=np.int64)):
        with pytest.raises(cvasoccer.ShapeError, match="actions"):
            batch.step(bad, ok)
    for bad_dtype in (np.zeros(2), [0, 0], "00", np.int64(0)):
        with pytest.raises(cvasoccer.InvalidInputError, match="int64"):
            batch.step(bad_dtype, ok)  # type: ignore[arg-type]
    for out_of_range in (7, -1, 2**40):
        with pytest.raises(cvasoccer.InvalidInputError, match="0..7"):
            batch.step(np.array([0, out_of_range], dtype=np.int64), ok)
    with pytest.raises(cvasoccer.InvalidInputError, match="reset_seeds"):
        batch.step(np.zeros(2, dtype=np.int64))
    assert batch.steps.tolist() == [0, 0]  # nothing moved
    batch.step(np.array([1, 0, 1, 0], dtype=np.int64)[::2], ok)  # a strided view
    assert batch.steps.tolist() == [1, 1]
    batch.reset(ok)
    with pytest.raises(cvasoccer.InvalidInputError, match="uint64"):
        batch.step(np.zeros(2, dtype=np.int64), np.zeros(2, dtype=np.int64))
    with pytest.raises(cvasoccer.ShapeError, match="reset_seeds"):
        batch.step(np.zeros(2, dtype=np.int64), seeds(3, 0))
    with pytest.raises(cvasoccer.ShapeError, match="mask"):
        batch.reset(ok, np.ones(3, dtype=bool))
    with pytest.raises(cvasoccer.InvalidInputError, match="bool"):
        batch.reset(ok, np.ones(2, dtype=np.int64))
    with pytest.raises(cvasoccer.ShapeError, match=r"\(T, 2\)"):
        batch.rollout(np.zeros(2, dtype=np.int64), ok)
    assert batch.steps.tolist() == [0, 0]  # nothing moved
    # Autoreset disabled: a finished episode is refused until a masked reset.
    off = _cvasoccer.TaskBatch(2, "shoot", None, json.dumps({"max_steps": 2}), autoreset="disabled")
    off.rollout(np.zeros((2, 2), dtype=np.int64))
    assert off.done.tolist() == [True, True]
    with pytest.raises(cvasoccer.InvalidInputError, match="tasks 0, 1 have ended"):
        off.step(np.zeros(2, dtype=np.int64))
    off.reset(ok, np.array([True, False]))
    with pytest.raises(cvasoccer.InvalidInputError, match="task 1 has ended"):
        off.step(np.zeros(2, dtype=np.int64))
    off.reset(ok, np.array([False, True]))
    with pytest.raises(cvasoccer.InvalidInputError, match="have ended at step 2 of 3"):
        off.rollout(np.zeros((3, 2), dtype=np.int64))
    assert off.steps.tolist() == [2, 2] and off.autoreset == "disabled" and len(off) == 2


# Threads ---------------------------------------------------------------------------------------

_DIGEST = """
import hashlib, numpy as np
from cvasoccer.pipeline import native_batch
n, steps = 6, 40
rng = np.random.default_rng(4)
acts = rng.integers(0, 7, size=(steps, n))
reset_seeds = rng.integers(0, 2**63 - 1, size=(steps, n)).astype(np.uint64)
b = native_batch(n, "pass", None, {"max_steps": 15}, autoreset="same_step")
b.reset(np.arange(n, dtype=np.uint64))
h = hashlib.sha256()
for t in range(steps // 2):
    out = b.step(acts[t], reset_seeds[t])
    for k in sorted(out):
        h.update(out[k].tobytes())
out = b.rollout(acts[steps // 2 :], reset_seeds[steps // 2 :])
for k in sorted(out):
    h.update(out[k].tobytes())
print(h.hexdigest())
"""


def test_task_batch_is_bit_identical_across_thread_counts() -> None:
    digests = set()
    for threads in ("1", "2", "3"):
        env = {**os.environ, "RAYON_NUM_THREADS": threads}
        run = subprocess.run(
            [sys.executable, "-c", _DIGEST], env=env, capture_output=True, text=True, check=True
        )
        digests.add(run.stdout.strip())
    assert len(digests) == 1, digests
    assert len(hashlib.sha256().hexdigest()) == len(digests.pop())
