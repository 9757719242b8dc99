"""A trained policy as an ONNX model: the raw observation in, the deterministic action (the Gaussian's mean) out,
with the observation normaliser, clipping included, inside the graph.

The graph is the actor's own modules (its ``RunningNormalizer`` and its mean MLP, the same parameter tensors),
traced by PyTorch's TorchScript-based exporter (``dynamo=False``, in torch 2.11 to 2.13): it gives the same
graph as the newer ``torch.export`` one (Sub, Div, Clip, then Gemm / Relu) with only ``onnx`` installed, without
that one's ``onnxscript`` dependency and its seconds of tracing. The model computes in float32 whatever the run's
``algo.hidden_precision``: bfloat16 hidden layers are a CPU speed-up of training (autocast), not a property of
the weights, which are float32.
"""

from __future__ import annotations

import copy
import importlib
import warnings
from pathlib import Path

import torch
from tensordict import TensorDict
from tensordict.nn import AddStateIndependentNormalScale, TensorDictModule
from torch import nn
from torchrl.envs.utils import ExplorationType, set_exploration_type

from mimic.algos.encoders import HeightmapNet
from mimic.algos.networks import OBS_KEY, MixedPrecisionMLP
from mimic.algos.normalizer import RunningNormalizer
from mimic.errors import UserError

INPUT_NAME = "observation"  # [batch, obs_dim] float32, raw (unnormalised)
OUTPUT_NAME = "action"  # [batch, action_dim] float32, what the env receives as its "action"
BATCH_AXIS = "batch"


def _require(module: str, why: str):
    try:
        return importlib.import_module(module)
    except ImportError:
        raise UserError(f"{why} needs the {module} package: pip install -e \".[export]\"") from None


def deterministic_policy(actor) -> nn.Sequential:
    """``obs -> action mean`` of a Gaussian actor built by ``mimic.algos.networks.make_actor``, in float32: its
    normaliser and mean MLP (shared, not copied), without the std head; a bfloat16 ``MixedPrecisionMLP`` becomes
    a plain ``Sequential`` of the same layers."""
    mean_nets = [m.module for m in actor.modules() if isinstance(m, TensorDictModule)
                 and list(m.out_keys) == ["loc", "scale"]]
    parts = list(mean_nets[0]) if len(mean_nets) == 1 and isinstance(mean_nets[0], nn.Sequential) else []
    if len(parts) != 3 or not isinstance(parts[0], RunningNormalizer) \
            or not isinstance(parts[2], AddStateIndependentNormalScale):
        raise TypeError("export needs the actor of mimic.algos.networks.make_actor "
                        "(normaliser -> MLP -> state-independent std)")
    normalizer, mlp, _ = parts
    if isinstance(mlp, MixedPrecisionMLP):
        mlp = nn.Sequential(*mlp)  # Sequential.forward: every layer in float32
    elif isinstance(mlp, HeightmapNet) and isinstance(mlp.mlp, MixedPrecisionMLP):
        mlp = mlp.with_mlp(nn.Sequential(*mlp.mlp))
    return nn.Sequential(normalizer, mlp)


def computes_in_bf16(actor) -> bool:
    """Whether the actor runs its hidden layers under bfloat16 autocast (``algo.hidden_precision``)."""
    return any(isinstance(m, MixedPrecisionMLP) for m in actor.modules())


def export_onnx(actor, obs_dim: int, path: str | Path, opset: int = 17) -> Path:
    """Write ``actor``'s deterministic policy (:func:`deterministic_policy`) to ``path`` as ONNX with a dynamic
    batch axis. The actor itself is left as it was (a CPU copy is traced)."""
    _require("onnx", "writing an ONNX model")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    net = copy.deepcopy(deterministic_policy(actor)).cpu().float().eval()
    example = torch.zeros(2, obs_dim)
    with warnings.catch_warnings():
        # The exporter's notice that torch.export is the new default: this choice is explained above.
        warnings.filterwarnings("ignore", message=".*legacy TorchScript-based ONNX export")
        warnings.filterwarnings("ignore", message="The feature will be removed")
        torch.onnx.export(
            net,
            (example,),
            str(path),
            dynamo=False,
            input_names=[INPUT_NAME],
            output_names=[OUTPUT_NAME],
            dynamic_axes={INPUT_NAME: {0: BATCH_AXIS}, OUTPUT_NAME: {0: BATCH_AXIS}},
            opset_version=opset,
        )
    return path


def onnx_actions(path: str | Path, observations: torch.Tensor) -> torch.Tensor:
    """The exported model's actions for ``observations`` [B, obs_dim], computed by onnxruntime on the CPU."""
    onnxruntime = _require("onnxruntime", "checking an ONNX model")
    session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    batch = observations.detach().to("cpu", torch.float32).numpy()
    return torch.from_numpy(session.run([OUTPUT_NAME], {INPUT_NAME: batch})[0])


@torch.no_grad()
def deterministic_actions(actor, observations: torch.Tensor) -> torch.Tensor:
    """What ``actor`` hands the env in a deterministic rollout (replay, evaluation) for ``observations``."""
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        td = TensorDict({OBS_KEY: observations}, batch_size=observations.shape[:1], device=observations.device)
        return actor(td)["action"]


def probe_observations(normalizer: RunningNormalizer, count: int, seed: int = 0) -> torch.Tensor:
    """[count, D] observations spread as the normaliser has seen them, the first quarter of the rows 4 clips out
    so that the graph's clipping is exercised too."""
    generator = torch.Generator().manual_seed(seed)
    z = torch.randn(count, normalizer.size, generator=generator)
    z[: count // 4] *= 4.0 * normalizer.clip
    return normalizer.mean.cpu() + normalizer.std.cpu() * z
