"""The vector environment as a Stable-Baselines3 ``VecEnv`` (``pip install usvtrack[sb3]``).

:class:`SB3VecEnv` steps its copies in one compiled call (:class:`TrackingVectorEnv`) and
speaks SB3's protocol: ``reset()`` returns the observations alone (seeded by ``seed()``),
``step_async``/``step_wait``, and a copy whose episode ends is reset in the same step, its last
observation in ``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]``
true when the horizon, not a failure, ended it — what SB3's ``DummyVecEnv`` of single
:class:`TrackingEnv` s gives, step for step (tested). ``usvtrack.envs`` imports this module on
first use of ``SB3VecEnv``; without SB3 it still imports, and the adapter's constructor raises
ImportError naming the extra.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config import Scenario
from ..core.status import Status
from .tracking import RL_DEFAULTS, TrackingEnv, TrackingVectorEnv

if TYPE_CHECKING:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices

#: what using the adapter without Stable-Baselines3 raises
NEEDS_SB3 = "usvtrack.envs.sb3 needs Stable-Baselines3: pip install 'usvtrack[sb3]'"

try:
    from stable_baselines3.common.vec_env import VecEnv
except ImportError:  # the module imports without SB3 (the registry's import checks do)
    _HAVE_SB3 = False

    class VecEnv:  # type: ignore[no-redef]
        """Stands in for SB3's ``VecEnv`` where Stable-Baselines3 is not installed: the
        adapter's constructor raises ImportError naming the extra."""
else:
    _HAVE_SB3 = True

__all__ = ["SB3VecEnv", "NEEDS_SB3"]


class SB3VecEnv(VecEnv):
    """``num_envs`` copies of a scenario's tracking task as an SB3 ``VecEnv``.

    Parameters
    ----------
    num_envs : int
        The copies.
    scenario : Scenario or str
        The world (:class:`TrackingEnv`).
    **kwargs
        :class:`TrackingEnv`'s arguments; ``frame_skip`` and ``observation`` default to
        :data:`usvtrack.envs.RL_DEFAULTS` (10, ``"normalised"``).

    Examples
    --------
    >>> from usvtrack.envs.sb3 import SB3VecEnv
    >>> venv = SB3VecEnv(4, "paper-I", level="easy")
    >>> venv.seed(0)
    [0, 1, 2, 3]
    >>> venv.reset().shape
    (4, 12)
    """

    def __init__(self, num_envs: int, scenario: Scenario | str = "paper-I", **kwargs) -> None:
        if not _HAVE_SB3:
            raise ImportError(NEEDS_SB3)
        self.venv = TrackingVectorEnv(num_envs, scenario, **{**RL_DEFAULTS, **kwargs})
        self._actions = np.zeros((self.venv.num_envs, 2), dtype=np.float32)
        super().__init__(self.venv.num_envs, self.venv.single_observation_space,
                         self.venv.single_action_space)

    # ------------------------------------------------------------------ SB3's protocol
    def reset(self) -> np.ndarray:
        """Start every copy's episode, with the seeds of the last :meth:`seed` (once)."""
        obs, _ = self.venv.reset(seed=list(self._seeds))
        self.reset_infos = [self._start_info(i) for i in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Take the copies' actions for :meth:`step_wait`."""
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Every copy's step with same-step autoreset: ``(obs, rewards, dones, infos)``."""
        v = self.venv
        obs, rew, term, trunc, status, trans = v._advance(self._actions)
        dones = term | trunc
        infos = []
        for i in range(self.num_envs):
            info = v.info(i, status[i], trans[i])
            info["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            if dones[i]:
                info["terminal_observation"] = obs[i].copy()
                obs[i] = v._reset_copy(i)
                self.reset_infos[i] = self._start_info(i)
            infos.append(info)
        return obs, rew.astype(np.float32), dones, infos

    def close(self) -> None:
        """Nothing to release (one process, no files)."""
        self.venv.close()

    # ------------------------------------------------------------------ the copies
    def _start_info(self, i: int) -> dict[str, Any]:
        return self.venv.info(i, int(Status.OK), (0, 0))

    def _copies(self, indices: VecEnvIndices) -> list[int]:
        return list(self._get_indices(indices))

    def _synced(self, i: int) -> TrackingEnv:
        """Copy ``i`` as a :class:`TrackingEnv` at the vector's current state."""
        env, v = self.venv.envs[i], self.venv
        if v._states is not None:
            env.machine.state, env.machine.k = v._states[i], int(v._ks[i])
        return env

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """An attribute of each copy (a :class:`TrackingEnv`, at its current state)."""
        return [getattr(self._synced(i), attr_name) for i in self._copies(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute of each copy."""
        for i in self._copies(indices):
            setattr(self.venv.envs[i], attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None,
                   **method_kwargs) -> list[Any]:
        """Call a method of each copy; what it does to the copy's state is kept."""
        out = []
        for i in self._copies(indices):
            out.append(getattr(self._synced(i), method_name)(*method_args, **method_kwargs))
            if self.venv._states is not None:
                self.venv._take(i)
        return out

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """The copies are bare :class:`TrackingEnv` s: never wrapped."""
        return [False for _ in self._copies(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """No rendering."""
        return [None for _ in range(self.num_envs)]
