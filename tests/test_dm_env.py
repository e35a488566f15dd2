"""tactofind_envs.dm_env: every task id passes dm_env's EnvironmentTestMixin."""

from __future__ import annotations

import dm_env
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import specs, test_utils

import tactofind_envs
from tactofind_envs import dm_env as tf_dm_env

FAST = dict(object_set="primitives")


def _case(task_id: str, control: str, episode_steps: int):
    class Case(test_utils.EnvironmentTestMixin, absltest.TestCase):
        def make_object_under_test(self):
            return tf_dm_env.load(task_id, seed=0, control=control,
                                  max_episode_steps=episode_steps, **FAST)

        def make_action_sequence(self):
            # Long enough to pass the short time limit twice: LAST, then FIRST again.
            spec = self.environment.action_spec()
            rng = np.random.default_rng(0)
            for _ in range(2 * episode_steps + 3):
                if isinstance(spec, specs.DiscreteArray):
                    yield np.int64(rng.integers(spec.num_values))
                else:
                    yield rng.uniform(spec.minimum, spec.maximum).astype(spec.dtype)

    Case.__name__ = f"Test_{task_id.split('/')[1].replace('-', '_')}_{control}"
    return Case


for _task in tactofind_envs.TASK_IDS:
    _cls = _case(_task, "primitive", 3)
    globals()[_cls.__name__] = _cls
_cls = _case(tactofind_envs.TASK_IDS[0], "joint", 10)
globals()[_cls.__name__] = _cls
del _cls


@pytest.mark.parametrize("control", ["primitive", "joint"])
def test_specs_and_step_types(control):
    env = tf_dm_env.load(tactofind_envs.TASK_IDS[0], seed=0, control=control,
                         max_episode_steps=4, **FAST)
    obs_spec = env.observation_spec()
    assert isinstance(obs_spec, dict)
    assert all(isinstance(s, specs.BoundedArray) for s in obs_spec.values())
    gym_space = env.gym_env.observation_space
    for key, spec in obs_spec.items():
        assert spec.shape == gym_space[key].shape
        np.testing.assert_array_equal(spec.minimum, gym_space[key].low)
    action_spec = env.action_spec()
    if control == "primitive":
        assert isinstance(action_spec, specs.DiscreteArray)
        assert action_spec.num_values == env.gym_env.action_space.n
    else:
        assert isinstance(action_spec, specs.BoundedArray)
        assert action_spec.shape == env.gym_env.action_space.shape
    first = env.reset()
    assert first.first() and first.reward is None
    action = action_spec.generate_value()
    steps = [env.step(action) for _ in range(4)]
    assert all(s.mid() and s.discount == 1.0 for s in steps[:3])
    last = steps[-1]
    assert last.last() and last.discount == 1.0  # time limit: truncation, bootstrap
    assert env.step(action).first()  # auto-reset after the last step
    env.close()


def test_termination_has_zero_discount():
    task = "TactoFind/Localize-v1"
    env = tf_dm_env.load(task, seed=0, **FAST)
    env.reset()
    done = env.action_spec().num_values - 1  # Localize's "done" action ends the episode
    step = env.step(done)
    assert step.last() and step.discount == 0.0 and step.step_type == dm_env.StepType.LAST
    assert "is_success" in env.last_info
    env.close()
