"""scripts/export.py on a real humanoid run (default config, tiny networks, CPU): onnxruntime reproduces the
PyTorch policy's actions on observations recorded from the env, normaliser clipping included; the layout file
beside the model covers the observation and the action and labels them right; a bfloat16 run exports a float32
model; user errors are one line."""

import json
import subprocess
import sys

import onnx
import onnxruntime
import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from mimic import PROJECT_ROOT
from mimic.algos.checkpoint import CheckpointError, load_latest, save_checkpoint
from mimic.algos.networks import actor_normalizer
from mimic.algos.policy_io import load_policy, saved_config
from mimic.commands.export import export
from mimic.envs.factory import make_env
from tests.tiny_run import write_run

SCRIPT = PROJECT_ROOT / "scripts" / "export.py"
# One real iteration of the default humanoid walk: the warm-up and the update give the normaliser the env's
# statistics; a non-zero last actor layer (the default is zero) makes the actions depend on the observation.
RUN = ["env.num_envs=2", "train.steps_per_env=8", "train.max_iterations=1", "train.eval_every=0",
       "train.log_every=0", "train.checkpoint_every=1", "algo.actor_hidden=[64]", "algo.critic_hidden=[16]",
       "algo.num_epochs=1", "algo.num_minibatches=1", "algo.actor_out_init=0.3", "algo.hidden_precision=float32"]
TOLERANCE = 1e-5  # onnxruntime within 1e-5 of PyTorch


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A run directory as scripts/train.py writes it (Trainer on make_env of the composed config)."""
    return write_run(tmp_path_factory.mktemp("export") / "run", *RUN, train=True)


@pytest.fixture(scope="module")
def exported(run):
    return export([f"run={run}", f"out={run / 'deploy' / 'walk.onnx'}"])


@pytest.fixture(scope="module")
def recorded(run):
    """(policy, observations [S, D], actions [S, A]) of a deterministic rollout of the run's policy: 4 envs from
    random clip times (RSI), 30 steps, episodes restarted as they end."""
    env = make_env(saved_config(run), num_envs=4, seed=1)
    try:
        policy = load_policy(run, env)
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            td = env.rollout(30, policy.actor, break_when_any_done=False)
    finally:
        env.close()
    return policy, td["observation"].reshape(-1, td["observation"].shape[-1]), td["action"].reshape(
        -1, td["action"].shape[-1])


def onnx_run(path, observations):
    session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    return torch.from_numpy(session.run(["action"], {"observation": observations.numpy()})[0])


def actions_of(actor, observations):
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        return actor(TensorDict({"observation": observations}, batch_size=observations.shape[:1]))["action"]


def test_onnxruntime_reproduces_the_pytorch_actions(exported, recorded):
    policy, observations, actions = recorded
    normalizer = actor_normalizer(policy.actor)
    assert float(normalizer.count) >= 32 and float(normalizer.mean.abs().max()) > 0.1  # real statistics
    assert float(actions.std(0).min()) > 1e-3  # every action entry varies with the observation

    difference = float((onnx_run(exported["path"], observations) - actions).abs().max())
    print(f"max |onnxruntime - PyTorch| on {observations.shape[0]} recorded observations: {difference:.3g}")
    assert difference <= TOLERANCE
    assert exported["max_abs_diff"] <= TOLERANCE  # the script's own check on its probe observations

    # Far outside the recorded range, where the normaliser's clip decides what the MLP sees.
    far = observations[:8] * 30.0 + 10.0
    with torch.no_grad():
        unclipped = (far - normalizer.mean) / normalizer.std
        assert float(unclipped.abs().max()) > 2 * normalizer.clip
        _, mlp, _ = policy.actor.module[0].module  # normaliser, mean MLP, std
        far_actions = actions_of(policy.actor, far)
        assert float((far_actions - mlp(unclipped)).abs().max()) > 1e-2  # clipping matters here ...
    assert float((onnx_run(exported["path"], far) - far_actions).abs().max()) <= TOLERANCE  # ... and is inside

    single = onnx_run(exported["path"], observations[:1])
    assert single.shape == (1, actions.shape[-1])  # the batch axis is dynamic
    session = onnxruntime.InferenceSession(str(exported["path"]), providers=["CPUExecutionProvider"])
    (inp,), (out,) = session.get_inputs(), session.get_outputs()
    assert inp.shape == ["batch", observations.shape[-1]] and inp.type == "tensor(float)"
    assert out.shape == ["batch", actions.shape[-1]] and out.type == "tensor(float)"


def test_layout_beside_the_model_covers_and_labels_the_observation(exported, recorded):
    policy, observations, actions = recorded
    layout = json.loads(exported["layout_path"].read_text())
    assert exported["layout_path"] == exported["path"].with_suffix(".json") and layout["model"] == "walk.onnx"
    slices = {s["name"]: s for s in layout["observation"]["slices"]}
    assert list(slices) == ["phase", "root_height", "body_positions", "body_rotations", "body_linear_velocities",
                            "body_angular_velocities", "reference_action"]  # the default config's observation
    for what, dim in (("observation", observations.shape[-1]), ("action", actions.shape[-1])):
        parts = layout[what]["slices" if what == "observation" else "joints"]
        assert layout[what]["dim"] == dim and parts[0]["start"] == 0 and parts[-1]["stop"] == dim
        assert all(a["stop"] == b["start"] for a, b in zip(parts, parts[1:]))
        assert all(p["stop"] > p["start"] for p in parts)
    bodies = len(layout["bodies"])
    assert layout["bodies"][0] == "root" and slices["body_rotations"]["stop"] - slices["body_rotations"]["start"] \
        == 4 * bodies
    assert slices["reference_action"]["stop"] - slices["reference_action"]["start"] == actions.shape[-1]

    def block(name, width):
        s = slices[name]
        return observations[:, s["start"]:s["stop"]].reshape(len(observations), -1, width)

    phase = block("phase", 1)
    assert float(phase.min()) >= 0.0 and float(phase.max()) < 1.0 and float(phase.std()) > 0.05  # RSI spreads it
    assert 0.05 < float(block("root_height", 1).min()) and float(block("root_height", 1).max()) < 1.5  # metres
    assert float(block("body_positions", 3)[:, 0].abs().max()) == 0.0  # the root relative to itself
    assert float(block("body_positions", 3)[:, 1:].norm(dim=-1).min()) > 0.0  # the others are not
    torch.testing.assert_close(block("body_rotations", 4).norm(dim=-1), torch.ones(len(observations), bodies))
    assert float(block("body_rotations", 4)[..., 3].min()) >= 0.0  # w >= 0
    # What the env does with the model's output, in order: the residual first (env.residual_action, default on).
    applies = layout["action"]["env_applies"]
    assert "reference_action" in applies[0] and "[-1, 1]" in applies[1] and len(applies) == 3
    joints = layout["action"]["joints"]
    assert all(len(j["entries"]) == j["stop"] - j["start"] == {"ball": 4, "hinge": 1}[j["type"]] for j in joints)
    assert len({j["name"] for j in joints}) == len(joints) and all(lo < hi for lo, hi in (j["limits"] for j in joints))


def test_bf16_run_exports_a_float32_model(run, exported, recorded, tmp_path):
    """A run trained with bfloat16 hidden layers: the model is float32 and matches the float32 evaluation of the
    same weights; against the run's own bf16 policy it differs by bfloat16 rounding only."""
    policy, observations, _ = recorded
    _, state = load_latest(run)
    state["config"]["algo"]["hidden_precision"] = "bfloat16"
    save_checkpoint(tmp_path / "bf16_run", state)
    result = export([f"run={tmp_path / 'bf16_run'}"])
    model = onnx.load(str(result["path"]))
    assert {t.data_type for t in model.graph.initializer} == {onnx.TensorProto.FLOAT}
    assert "Cast" not in {n.op_type for n in model.graph.node}
    exported_actions = onnx_run(result["path"], observations)
    assert float((exported_actions - actions_of(policy.actor, observations)).abs().max()) <= TOLERANCE
    env = make_env(saved_config(run), num_envs=1)
    try:
        bf16_actor = load_policy(tmp_path / "bf16_run", env).actor
    finally:
        env.close()
    gap = float((exported_actions - actions_of(bf16_actor, observations)).abs().max())
    print(f"bf16 run: max |float32 model - bf16 PyTorch policy| on recorded observations: {gap:.3g}")
    assert 0.0 < gap < 0.05 and result["max_abs_diff_fp32"] <= TOLERANCE
    assert json.loads(result["layout_path"].read_text())["source"]["hidden_precision"] == "bfloat16"


def test_user_errors_are_one_line(tmp_path):
    out = subprocess.run([sys.executable, str(SCRIPT), f"run={tmp_path / 'missing'}"], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 1 and out.stderr.strip() == f"error: no run directory or checkpoint at " \
                                                         f"{tmp_path / 'missing'}"
    with pytest.raises(SystemExit, match="unknown argument 'outt=x.onnx'"):
        export([f"run={tmp_path}", "outt=x.onnx"])
    with pytest.raises(SystemExit, match="needs run=<dir>"):
        export([])
    with pytest.raises(CheckpointError, match="no checkpoint found"):
        export([f"run={tmp_path}"])
