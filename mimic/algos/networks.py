"""Actor and critic of the PPO learner (DeepMimic: two 1024-512 ReLU MLPs, Gaussian policy).

One ``RunningNormalizer`` instance is the first layer of both networks, so the statistics are saved with the
policy and applied identically in collection, in the loss, in evaluation and in replay.

When the observation ends with a heightmap (``mimic.algos.encoders.HeightmapInput``, read off the env), both
networks encode it with their own convolutional encoder before the MLP (paper, fig. 4), and the normaliser
passes it through unchanged: the heights are metres relative to the root, already of order one, and per-entry
statistics would give every cell of the image its own offset and scale (the convolution shares its filters over
cells) and clip a rare obstacle on mostly flat ground at ``obs_norm_clip`` standard deviations of flat ground.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import torch
from tensordict.nn import AddStateIndependentNormalScale, TensorDictModule
from torch import nn
from torchrl.modules import MLP, IndependentNormal, ProbabilisticActor, ValueOperator

from mimic.algos.encoders import HeightmapEncoder, HeightmapInput, HeightmapNet
from mimic.algos.normalizer import RunningNormalizer
from mimic.config import HiddenPrecision, as_member

OBS_KEY = "observation"


def make_normalizer(obs_dim: int, algo_cfg, passthrough_from: int | None = None) -> RunningNormalizer:
    return RunningNormalizer(
        obs_dim,
        clip=algo_cfg.obs_norm_clip,
        min_std=algo_cfg.obs_norm_min_std,
        freeze_after=algo_cfg.obs_norm_freeze_samples,
        passthrough_from=passthrough_from,
    )


class MixedPrecisionMLP(nn.Sequential):
    """An MLP whose hidden layers run under bfloat16 autocast while the output layer stays float32.

    The output stays float32 because the policy mean is read at the scale of a small std (0.01): bfloat16's 8-bit
    mantissa would put its rounding error in the log-probabilities. Children and parameter names are those of the
    MLP it is made from, so a checkpoint loads into either form.
    """

    def __init__(self, mlp: nn.Sequential):
        super().__init__(*mlp)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        *hidden, out = self
        with torch.autocast(device_type=x.device.type, dtype=torch.bfloat16):
            for layer in hidden:
                x = layer(x)
        return out(x.float())


def cpu_has_native_bf16() -> bool:
    """AMX or AVX512-BF16 in /proc/cpuinfo (Linux); anything else counts as emulated."""
    try:
        flags = set(Path("/proc/cpuinfo").read_text().split())
    except OSError:
        return False
    return bool(flags & {"amx_bf16", "avx512_bf16"})


def hidden_layers_in_bf16(precision, device) -> bool:
    """Resolve ``algo.hidden_precision`` for ``device``."""
    precision = as_member(HiddenPrecision, precision)
    if precision is not HiddenPrecision.auto:
        return precision is HiddenPrecision.bfloat16
    # CUDA stays float32 under auto until a GPU run has compared the two.
    device = torch.device("cpu" if device is None else device)
    return device.type == "cpu" and cpu_has_native_bf16()


def _mlp(in_dim: int, out_dim: int, hidden: Sequence[int], bf16: bool = False) -> nn.Sequential:
    mlp = MLP(in_features=in_dim, out_features=out_dim, num_cells=list(hidden), activation_class=nn.ReLU)
    return MixedPrecisionMLP(mlp) if bf16 else mlp


def _body(in_dim: int, out_dim: int, hidden: Sequence[int], bf16: bool, heightmap: HeightmapInput | None,
          algo_cfg) -> nn.Module:
    """The MLP, behind a heightmap encoder when the observation carries a heightmap."""
    if heightmap is None:
        return _mlp(in_dim, out_dim, hidden, bf16)
    if heightmap.start + heightmap.shape[0] * heightmap.shape[1] != in_dim:
        raise ValueError(f"the heightmap {heightmap} does not end the {in_dim}-entry observation")
    encoder = HeightmapEncoder(heightmap.shape, algo_cfg.heightmap_channels, algo_cfg.heightmap_kernels,
                               algo_cfg.heightmap_strides, algo_cfg.heightmap_features)
    return HeightmapNet(heightmap, encoder, _mlp(heightmap.start + encoder.features, out_dim, hidden, bf16))


def _last_linear(module: nn.Module) -> nn.Linear:
    return [m for m in module.modules() if isinstance(m, nn.Linear)][-1]


def make_actor(
    normalizer: RunningNormalizer,
    action_dim: int,
    hidden: Sequence[int],
    action_std: float,
    learn_std: bool,
    out_init: float,
    action_spec=None,
    bf16: bool = False,
    heightmap: HeightmapInput | None = None,
    algo_cfg=None,
) -> ProbabilisticActor:
    """Gaussian policy ``N(mlp(norm(obs)), std)`` with a state-independent std (a buffer when fixed); with a
    ``heightmap`` the MLP sits behind its encoder (``algo_cfg``'s ``heightmap_*`` sizes).

    Actions are not squashed or clipped here: the log-probabilities stay those of the sampled values, and the
    env clamps to its bounds.
    """
    mlp = _body(normalizer.size, action_dim, hidden, bf16, heightmap, algo_cfg)
    last = _last_linear(mlp)
    nn.init.uniform_(last.weight, -out_init, out_init)
    nn.init.zeros_(last.bias)
    scale = AddStateIndependentNormalScale(
        action_dim, scale_mapping="exp", init_value=math.log(action_std), make_param=learn_std
    )
    net = nn.Sequential(normalizer, mlp, scale)
    module = TensorDictModule(net, in_keys=[OBS_KEY], out_keys=["loc", "scale"])
    return ProbabilisticActor(
        module,
        in_keys=["loc", "scale"],
        distribution_class=IndependentNormal,
        return_log_prob=True,
        spec=action_spec,
    )


def make_critic(normalizer: RunningNormalizer, hidden: Sequence[int], bf16: bool = False,
                heightmap: HeightmapInput | None = None, algo_cfg=None) -> ValueOperator:
    """State value ``V(norm(obs))`` written to ``"state_value"`` (behind its own heightmap encoder, if any)."""
    body = _body(normalizer.size, 1, hidden, bf16, heightmap, algo_cfg)
    return ValueOperator(nn.Sequential(normalizer, body), in_keys=[OBS_KEY])


def actor_normalizer(actor: ProbabilisticActor) -> RunningNormalizer:
    return next(m for m in actor.modules() if isinstance(m, RunningNormalizer))


def action_std(actor: ProbabilisticActor) -> torch.Tensor:
    """Current per-dimension std of the policy (detached)."""
    scale = next(m for m in actor.modules() if isinstance(m, AddStateIndependentNormalScale))
    return scale.state_independent_scale.detach().exp().clamp_min(scale.scale_lb)


def build_actor_critic(obs_dim: int, action_dim: int, algo_cfg, action_spec=None, device=None,
                       heightmap: HeightmapInput | None = None):
    """(actor, critic, normalizer) from the ``algo`` config section, on ``device``; ``heightmap``: where the
    observation's heightmap is (``mimic.algos.encoders.heightmap_input(env)``), None if it has none."""
    normalizer = make_normalizer(obs_dim, algo_cfg, None if heightmap is None else heightmap.start)
    bf16 = hidden_layers_in_bf16(algo_cfg.hidden_precision, device)
    actor = make_actor(
        normalizer,
        action_dim,
        algo_cfg.actor_hidden,
        algo_cfg.action_std,
        algo_cfg.learn_std,
        algo_cfg.actor_out_init,
        action_spec=action_spec,
        bf16=bf16,
        heightmap=heightmap,
        algo_cfg=algo_cfg,
    )
    critic = make_critic(normalizer, algo_cfg.critic_hidden, bf16, heightmap, algo_cfg)
    if device is not None:
        actor.to(device)
        critic.to(device)
    return actor, critic, normalizer
