"""The heightmap policy: the conv encoder's shapes (paper sizes), the actor and critic built around it, the
normaliser passing the heightmap through, and a real terrain run end to end (train an iteration, reload the
policy, export it to ONNX)."""

from __future__ import annotations

import functools
import json

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from mimic.algos.encoders import HeightmapEncoder, HeightmapInput, HeightmapNet, heightmap_input
from mimic.algos.networks import actor_normalizer, build_actor_critic
from mimic.config import compose_config
from mimic.errors import ConfigError

STATE, SHAPE, ACTIONS = 20, (32, 32), 6
OBS = STATE + SHAPE[0] * SHAPE[1]


def paper_encoder() -> HeightmapEncoder:
    algo = compose_config().algo
    return HeightmapEncoder(SHAPE, algo.heightmap_channels, algo.heightmap_kernels, algo.heightmap_strides,
                            algo.heightmap_features)


def observations(n: int, seed: int = 0) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return torch.cat([torch.randn(n, STATE, generator=g), -0.9 + 0.2 * torch.rand(n, OBS - STATE, generator=g)], -1)


def small_algo(**changes):
    cfg = compose_config("algo.actor_hidden=[32]", "algo.critic_hidden=[16]", "algo.actor_out_init=0.1",
                         "algo.hidden_precision=float32", *(f"algo.{k}={v}" for k, v in changes.items()))
    return cfg.algo


def test_the_paper_encoder_maps_a_32x32_heightmap_to_64_features():
    encoder = paper_encoder()
    convs = [m for m in encoder if isinstance(m, torch.nn.Conv2d)]
    assert [(c.out_channels, c.kernel_size) for c in convs] == [(16, (8, 8)), (32, (4, 4)), (32, (4, 4))]
    assert encoder(torch.zeros(5, 1024)).shape == (5, 64)
    assert encoder(torch.zeros(3, 7, 1024)).shape == (3, 7, 64)  # any leading batch dims ([N, T] rollouts)


def test_kernels_that_do_not_fit_the_heightmap_are_a_config_error():
    with pytest.raises(ConfigError, match="convolution 3 .* leaves nothing of the \\[8, 8\\] heightmap"):
        HeightmapEncoder((8, 8), [16, 32, 32], [4, 2, 4], [1, 2, 1], 64)
    with pytest.raises(ConfigError, match="one entry per convolution"):
        HeightmapEncoder((32, 32), [16, 32], [8, 4, 4], [2, 2, 1], 64)


def test_actor_and_critic_encode_the_heightmap_with_their_own_encoders():
    algo = small_algo()
    heightmap = HeightmapInput(STATE, SHAPE)
    actor, critic, normalizer = build_actor_critic(OBS, ACTIONS, algo, heightmap=heightmap)
    nets = [m for m in (*actor.modules(), *critic.modules()) if isinstance(m, HeightmapNet)]
    assert len(nets) == 2 and nets[0].encoder is not nets[1].encoder
    obs = observations(4)
    td = actor(TensorDict({"observation": obs}, batch_size=[4]))
    assert td["action"].shape == (4, ACTIONS) and td["loc"].shape == (4, ACTIONS)
    assert critic(TensorDict({"observation": obs}, batch_size=[4]))["state_value"].shape == (4, 1)
    # A step in the heightmap alone changes the action: the policy sees the terrain.
    stepped = obs.clone()
    stepped[:, STATE + 16 * 32:] += 0.3
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        a = actor(TensorDict({"observation": obs}, batch_size=[4]))["action"]
        b = actor(TensorDict({"observation": stepped}, batch_size=[4]))["action"]
    assert float((a - b).abs().max()) > 1e-4
    # Gradients reach the encoders' filters.
    value = critic(TensorDict({"observation": obs}, batch_size=[4]))["state_value"].sum()
    value.backward()
    assert float(nets[1].encoder[0].weight.grad.abs().sum()) > 0


def test_the_normaliser_passes_the_heightmap_through():
    actor, _, normalizer = build_actor_critic(OBS, ACTIONS, small_algo(), heightmap=HeightmapInput(STATE, SHAPE))
    normalizer.update(observations(64, seed=1) * 3.0 + 1.0)
    obs = observations(8, seed=2)
    out = normalizer(obs)
    assert torch.equal(out[:, STATE:], obs[:, STATE:])
    torch.testing.assert_close(out[:, :STATE], ((obs - normalizer.mean) / normalizer.std)[:, :STATE].clamp(-5, 5))
    # Without a heightmap nothing changes: every entry is normalised and the body is a plain MLP.
    plain_actor, _, plain = build_actor_critic(OBS, ACTIONS, small_algo())
    assert plain.passthrough_from is None and not any(isinstance(m, HeightmapNet) for m in plain_actor.modules())


def test_heightmap_input_reads_the_env_layout():
    class Env:
        heightmap_layout = {"start": 236, "shape": (32, 32)}

    assert heightmap_input(Env()) == HeightmapInput(236, (32, 32))
    assert heightmap_input(object()) is None


def test_a_terrain_run_trains_reloads_and_exports(tmp_path):
    """One iteration of a traverse run on gaps (tiny MLPs, the paper's encoder): the trainer builds heightmap
    networks from the env, the checkpoint reloads into them, and the ONNX export reproduces the actions."""
    from mimic.algos.policy_io import load_policy, saved_config
    from mimic.algos.trainer import Trainer
    from mimic.envs.factory import make_env

    run_dir = tmp_path / "run"
    cfg = compose_config("terrain=gaps", "task=traverse", "terrain.cell=0.1", "terrain.strips=2",
                         "terrain.strip_length=14.0", "terrain.strip_width=2.0", "env.num_envs=2",
                         "train.steps_per_env=8", "train.max_iterations=1", "train.eval_every=0", "train.log_every=0",
                         "train.checkpoint_every=1", "algo.actor_hidden=[32]", "algo.critic_hidden=[16]",
                         "algo.num_epochs=1", "algo.num_minibatches=1", "algo.actor_out_init=0.3",
                         "algo.hidden_precision=float32", f"run_dir={run_dir}")
    trainer = Trainer(cfg, functools.partial(make_env, cfg), run_dir=run_dir, progress=False)
    try:
        assert any(isinstance(m, HeightmapNet) for m in trainer.actor.modules())
        assert actor_normalizer(trainer.actor).passthrough_from == trainer.env.heightmap_layout["start"]
        trainer.run()
    finally:
        trainer.close()
    env = make_env(saved_config(run_dir), num_envs=2, seed=1)
    policy = load_policy(run_dir, env)
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.rollout(6, policy.actor, break_when_any_done=False)
    env.close()
    obs, actions = td["observation"].reshape(-1, td["observation"].shape[-1]), td["action"].reshape(12, -1)
    from mimic.commands.export import export

    exported = export([f"run={run_dir}", f"out={tmp_path / 'gaps.onnx'}"])
    import onnxruntime
    session = onnxruntime.InferenceSession(str(exported["path"]), providers=["CPUExecutionProvider"])
    onnx_actions = torch.from_numpy(session.run(["action"], {"observation": obs.numpy()})[0])
    assert float((onnx_actions - actions).abs().max()) <= 1e-5
    slices = {s["name"]: s for s in json.loads(exported["layout_path"].read_text())["observation"]["slices"]}
    assert list(slices)[-2:] == ["task_goal", "heightmap"] and slices["heightmap"]["shape"] == [32, 32]
    assert slices["heightmap"]["stop"] == obs.shape[-1]
