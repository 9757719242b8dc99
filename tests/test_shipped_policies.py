"""The policies that ship with mimic (assets/policies): each loads on the CPU and stays up for a few seconds of its
clip; a name that is not shipped is a clear error."""

import pytest
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from mimic.algos.policy_io import load_policy, saved_config, shipped_policies, shipped_policy
from mimic.envs.factory import make_env

SECONDS = 3.0


@pytest.mark.parametrize("name", shipped_policies())
def test_a_shipped_policy_plays_without_falling(name):
    path = shipped_policy(name)
    cfg = saved_config(path)
    cfg.env.device = "cpu"
    env = make_env(cfg, num_envs=1, eval_mode=True, seed=0)
    policy = load_policy(path, env)
    steps = int(SECONDS * env.settings.policy_hz)
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.reset()
        for step in range(steps):
            td = env.step(policy.actor(td))
            assert not bool(td["next", "terminated"]), f"{name} fell after {step + 1} steps"
            td = td["next"].clone()
    env.close()


def test_an_unknown_policy_name_lists_the_shipped_ones():
    with pytest.raises(FileNotFoundError, match="no shipped policy 'humanoid/moonwalk'"):
        shipped_policy("humanoid/moonwalk")
    with pytest.raises(FileNotFoundError, match="character/skill"):
        shipped_policy("backflip")


def test_a_run_shipped_as_a_policy_replays_by_name(tmp_path, monkeypatch):
    """ship_policy.py slims a run into the shipped-policy folder; replay.py policy=<name> plays it."""
    import functools

    import mimic.algos.policy_io as policy_io
    from mimic.algos.trainer import Trainer
    from mimic.commands.replay import replay
    from mimic.commands.ship_policy import ship
    from mimic.config import compose_config

    cfg = compose_config("env.num_envs=2", "algo.actor_hidden=[16,16]", "algo.critic_hidden=[16,16]",
                         "train.max_iterations=1", "train.steps_per_env=4", "train.eval_every=0",
                         f"run_dir={tmp_path / 'run'}")
    trainer = Trainer(cfg, functools.partial(make_env, cfg), run_dir=tmp_path / "run", progress=False)
    trainer.run()
    trainer.close()
    monkeypatch.setattr(policy_io, "SHIPPED_POLICIES", tmp_path / "policies")
    shipped = ship([f"run={tmp_path / 'run'}", "name=humanoid/tiny_walk"])
    assert shipped == tmp_path / "policies" / "humanoid" / "tiny_walk.pt"
    assert policy_io.shipped_policies() == ["humanoid/tiny_walk"]
    result = replay(["policy=humanoid/tiny_walk", "seconds=0.3", "backend=matplotlib",
                     f"out={tmp_path / 'r.mp4'}"])
    assert result["frames"] == result["episode_length"] + 1 and (tmp_path / "r.mp4").stat().st_size > 0
