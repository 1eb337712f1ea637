"""Many task environments stepped as one Gymnasium vector environment.

:class:`SoccerVectorEnv` holds ``num_envs`` copies of a task in one native batch
(:class:`cvasoccer._cvasoccer.TaskBatch`): a step is one call into Rust that steps every copy
with the GIL released, with no Python work per copy in the ``"features"`` and ``"image"`` modes
(the ``"state"`` mode runs each copy's :class:`~cvasoccer.envs.StateBuilder` on the features the
batch returns). Seeding, autoreset and infos follow :class:`gymnasium.vector.SyncVectorEnv` over
:class:`~cvasoccer.envs.SoccerEnv` in the same autoreset mode (seed ``s`` gives copy ``i`` the
seed ``s + i``), so both give the same observations, rewards, flags and infos for the same seeds
and actions.

The three autoreset modes of Gymnasium 1.x (``autoreset_mode=``, declared in
``metadata["autoreset_mode"]``):

- ``AutoresetMode.NEXT_STEP`` (the default): the step after the one that ends an episode resets
  that copy instead of stepping it (reward 0, neither terminated nor truncated);
- ``AutoresetMode.SAME_STEP``: the step that ends an episode resets the copy and returns the new
  episode's first observation; the last one is in ``infos["final_obs"]`` and its info in
  ``infos["final_info"]`` (masked by ``infos["_final_obs"]``);
- ``AutoresetMode.DISABLED``: nothing resets by itself; ``reset(options={"reset_mask": done})``
  resets the masked copies, and stepping a copy whose episode has ended is an
  :class:`~cvasoccer.InvalidInputError`.

>>> import numpy as np, cvasoccer.envs
>>> envs = cvasoccer.envs.SoccerVectorEnv(4, task="shoot")
>>> obs, infos = envs.reset(seed=0)
>>> obs.shape, obs.dtype.name
((4, 23), 'float32')
>>> obs, rewards, terminated, truncated, infos = envs.step(np.full(4, 2))
>>> rewards.shape, terminated.dtype.name
((4,), 'bool')

With autoreset disabled, the caller resets the copies whose episodes ended:

>>> from gymnasium.vector import AutoresetMode
>>> envs = cvasoccer.envs.SoccerVectorEnv(
...     2, task_config={"max_steps": 3}, autoreset_mode=AutoresetMode.DISABLED
... )
>>> _ = envs.reset(seed=0)
>>> for _ in range(3):
...     obs, rewards, terminated, truncated, infos = envs.step(np.zeros(2, dtype=np.int64))
>>> done = terminated | truncated
>>> done.tolist(), infos["outcome"].tolist()
([True, True], ['timeout', 'timeout'])
>>> obs, infos = envs.reset(options={"reset_mask": done})
>>> infos["steps"].tolist()
[0, 0]
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from cvasoccer.pipeline import ACTION_INPUTS, StateBuilder, native_batch
from cvasoccer.envs.single import EnvOptions, ObservationSetup, env_options
from cvasoccer.errors import InvalidInputError, ShapeError

if TYPE_CHECKING:
    from typing_extensions import Unpack

__all__ = ["SoccerVectorEnv"]

#: The native batch's name of each autoreset mode.
_NATIVE_AUTORESET: dict[AutoresetMode, str] = {
    AutoresetMode.NEXT_STEP: "next_step",
    AutoresetMode.SAME_STEP: "same_step",
    AutoresetMode.DISABLED: "disabled",
}

#: The info "outcome" of each native outcome code (0: the episode goes on).
_OUTCOMES: npt.NDArray[np.object_] = np.array([None, "success", "out_of_play", "timeout"], dtype=object)

#: The native seeds are drawn as :class:`~cvasoccer.envs.SoccerEnv` draws them.
_SEED_BOUND = 2**63 - 1


def parse_autoreset_mode(mode: AutoresetMode | str) -> AutoresetMode:
    """``mode`` as an :class:`~gymnasium.vector.AutoresetMode` (the enum or its value, e.g.
    ``"SameStep"``), or :class:`InvalidInputError`."""
    if isinstance(mode, AutoresetMode):
        return mode
    try:
        return AutoresetMode(mode)
    except ValueError:
        values = [m.value for m in AutoresetMode]
        raise InvalidInputError(
            f"autoreset_mode must be a gymnasium.vector.AutoresetMode or one of {values}, got {mode!r}"
        ) from None


class SoccerVectorEnv(VectorEnv[npt.NDArray[Any], npt.NDArray[np.int64], npt.NDArray[Any]]):
    """``num_envs`` copies of a task as one vector environment (actions: one index per copy).

    The arguments are those of :class:`~cvasoccer.envs.SoccerEnv`, and ``autoreset_mode`` (an
    :class:`~gymnasium.vector.AutoresetMode` or its value; default ``NEXT_STEP``); in the
    ``"state"`` mode the models (given or identified once) are shared by every copy, each with
    its own estimators. Infos hold per copy ``"outcome"`` (``None`` while the episode goes on,
    else ``"success"``, ``"out_of_play"`` or ``"timeout"``) and ``"steps"``, each with its
    ``"_"`` mask, as :class:`gymnasium.vector.SyncVectorEnv` gathers them.

    Like the native batch, the environment belongs to one thread at a time.
    """

    metadata: dict[str, Any] = {
        "render_modes": ["rgb_array"],
        "render_fps": 30,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int,
        task: str = "shoot",
        observation: str = "features",
        *,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **options: Unpack[EnvOptions],
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise InvalidInputError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        mode = parse_autoreset_mode(autoreset_mode)
        opts = env_options(type(self).__name__, options)
        setup = ObservationSetup(task, observation, opts)
        render_mode, world_config, task_config = (
            opts["render_mode"],
            opts["world_config"],
            opts["task_config"],
        )
        self.task = setup.task
        self.num_envs = n = int(num_envs)
        self.observation_mode = observation
        self.render_mode = render_mode
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self._batch = native_batch(
            n,
            task,
            world_config,
            task_config,
            autoreset=_NATIVE_AUTORESET[mode],
            frames=observation == "image",
        )
        trackers = [setup.tracker() for _ in range(n)]
        self._trackers: list[StateBuilder] | None = (
            None if observation != "state" else [t for t in trackers if t is not None]
        )
        single = setup.space
        self.single_observation_space = single
        self.single_action_space = spaces.Discrete(7)
        self.observation_space = batch_space(single, n)
        self.action_space = batch_space(self.single_action_space, n)
        # Copy i's seed generator, as SoccerEnv's np_random, and the next seed it gives.
        self._rngs: list[np.random.Generator] = [seeding.np_random()[0] for _ in range(n)]
        self._next_seeds = np.array([self._draw(i) for i in range(n)], dtype=np.uint64)
        # The last observation of every copy (the "state" mode keeps what the trackers gave).
        self._state: npt.NDArray[np.float32] | None = None
        self._ready = np.zeros(n, dtype=bool)
        self._all_ready = False
        self._ones = np.ones(n, dtype=bool)

    # Seeds ---------------------------------------------------------------------------------
    def _draw(self, i: int) -> int:
        return int(self._rngs[i].integers(0, _SEED_BOUND))

    def _take_seed(self, i: int) -> int:
        """The seed of copy i's next episode; the generator moves on."""
        s = int(self._next_seeds[i])
        self._next_seeds[i] = self._draw(i)
        return s

    # Observations ---------------------------------------------------------------------------
    def _push(self, i: int, action: int, features: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]:
        assert self._trackers is not None
        return self._trackers[i].push(ACTION_INPUTS[action], features)

    def _restart(self, i: int, features: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]:
        assert self._trackers is not None
        self._trackers[i].reset()
        return self._trackers[i].push(ACTION_INPUTS[0], features)

    def _observation(self, out: dict[str, npt.NDArray[Any]]) -> npt.NDArray[Any]:
        if self.observation_mode == "image":
            return out["frames"]
        if self.observation_mode == "features":
            return out["features"]
        assert self._state is not None
        return self._state.copy()

    # Gymnasium API -------------------------------------------------------------------------
    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[npt.NDArray[Any], dict[str, Any]]:
        """Resets every copy, or with ``options={"reset_mask": mask}`` (``(num_envs,)`` bool,
        at least one true) those where the mask is true; ``seed`` is ``None``, an int ``s`` (copy
        i gets ``s + i``) or a list of per-copy seeds (``None`` entries continue their copy's
        generator). Copies left out of the mask keep their last observation."""
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, bool):
            raise InvalidInputError(f"seed must be None, an integer or a list, got {seed!r}")
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
            self._np_random, self._np_random_seed = seeding.np_random(int(seed))
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ShapeError(f"give {n} seeds, got {len(seeds)}")
        mask = self._reset_mask(options)
        native_seeds = np.zeros(n, dtype=np.uint64)
        masked = np.flatnonzero(mask).tolist()
        for i in masked:
            s = seeds[i]
            if s is not None:
                self._rngs[i] = seeding.np_random(int(s))[0]
                self._next_seeds[i] = self._draw(i)
            native_seeds[i] = self._take_seed(i)
        out = self._batch.reset(native_seeds, mask)
        self._ready |= mask
        self._all_ready = bool(self._ready.all())
        if self._trackers is not None:
            f = out["features"]
            if self._state is None:
                assert self.single_observation_space.shape is not None
                self._state = np.zeros((n, *self.single_observation_space.shape), dtype=np.float32)
            for i in masked:
                self._state[i] = self._restart(i, f[i])
        infos = {
            "outcome": np.full(n, None, dtype=object),
            "_outcome": mask.copy(),
            "steps": np.zeros(n, dtype=np.int64),
            "_steps": mask.copy(),
        }
        return self._observation(out), infos

    def _reset_mask(self, options: dict[str, Any] | None) -> npt.NDArray[np.bool_]:
        n = self.num_envs
        if options is None or "reset_mask" not in options:
            return np.ones(n, dtype=bool)
        mask = options["reset_mask"]
        if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_:
            got = mask.dtype if isinstance(mask, np.ndarray) else type(mask).__name__
            raise InvalidInputError(f"options['reset_mask'] must be a numpy bool array, got {got}")
        if mask.shape != (n,):
            raise ShapeError(f"options['reset_mask'] must have shape ({n},), got {mask.shape}")
        if not mask.any():
            raise InvalidInputError("options['reset_mask'] must be true for at least one copy")
        return mask.copy()

    def step(
        self, actions: npt.NDArray[np.int64]
    ) -> tuple[
        npt.NDArray[Any],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        dict[str, Any],
    ]:
        """Steps every copy (one native call), autoresetting as ``autoreset_mode`` says."""
        if not self._all_ready:
            raise InvalidInputError("call reset() before step()")
        n = self.num_envs
        a = np.asarray(actions)
        if a.dtype != np.int64:
            if a.dtype.kind not in "iu":
                raise InvalidInputError(f"actions must be integers, got dtype {a.dtype}")
            a = a.astype(np.int64)
        if a.shape != (n,):
            raise ShapeError(f"actions must have shape ({n},), got {a.shape}")
        out = self._batch.step(a, self._next_seeds)
        reset = out["autoreset"]
        outcome = _OUTCOMES[out["outcome"]]
        infos: dict[str, Any] = {}
        if reset.any():
            restarted = np.flatnonzero(reset).tolist()
            for i in restarted:
                self._next_seeds[i] = self._draw(i)
            if self.autoreset_mode == AutoresetMode.SAME_STEP:
                infos = self._final_infos(out, restarted, a, outcome)
                outcome[restarted] = None
        if self._trackers is not None:
            assert self._state is not None
            f = out["features"]
            for i in range(n):
                if reset[i]:
                    self._state[i] = self._restart(i, f[i])
                else:
                    self._state[i] = self._push(i, int(a[i]), f[i])
        infos["outcome"], infos["_outcome"] = outcome, self._ones.copy()
        infos["steps"], infos["_steps"] = out["steps"], self._ones.copy()
        return self._observation(out), out["rewards"], out["terminated"], out["truncated"], infos

    def _final_infos(
        self,
        out: dict[str, npt.NDArray[Any]],
        restarted: list[int],
        actions: npt.NDArray[np.int64],
        outcome: npt.NDArray[np.object_],
    ) -> dict[str, Any]:
        """SAME_STEP: the last observations and infos of the episodes that ended in this step,
        gathered as SyncVectorEnv gathers them."""
        n = self.num_envs
        final_obs = np.full(n, None, dtype=object)
        final_outcome = np.full(n, None, dtype=object)
        final_steps = np.zeros(n, dtype=np.int64)
        for i in restarted:
            final_obs[i] = self._final_observation(out, i, int(actions[i]))
            final_outcome[i] = outcome[i]
            final_steps[i] = out["final_steps"][i]
        reset = out["autoreset"]
        return {
            "final_obs": final_obs,
            "_final_obs": reset.copy(),
            "final_info": {
                "outcome": final_outcome,
                "_outcome": reset.copy(),
                "steps": final_steps,
                "_steps": reset.copy(),
            },
            "_final_info": reset.copy(),
        }

    def _final_observation(self, out: dict[str, npt.NDArray[Any]], i: int, action: int) -> npt.NDArray[Any]:
        """Copy i's last observation of the episode that ended in this step (SAME_STEP)."""
        if self.observation_mode == "image":
            return np.asarray(out["final_frames"][i])
        if self.observation_mode == "features":
            return np.asarray(out["final_features"][i])
        return self._push(i, action, out["final_features"][i])

    def render(self) -> tuple[npt.NDArray[np.uint8], ...] | None:
        """Every copy's learner frame (``render_mode="rgb_array"``), else ``None``."""
        if self.render_mode == "rgb_array":
            return tuple(self._batch.frames())
        return None
