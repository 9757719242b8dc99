"""Actor and critic of the PPO learner (DeepMimic: two 1024-512 ReLU MLPs, Gaussian policy).

One ``RunningNormalizer`` instance is the first layer of both networks, so the statistics are saved with the
policy and applied identically in collection, in the loss, in evaluation and in replay.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from tensordict.nn import AddStateIndependentNormalScale, TensorDictModule
from torch import nn
from torchrl.modules import MLP, IndependentNormal, ProbabilisticActor, ValueOperator

from mimic.algos.normalizer import RunningNormalizer

OBS_KEY = "observation"


def make_normalizer(obs_dim: int, algo_cfg) -> RunningNormalizer:
    return RunningNormalizer(
        obs_dim,
        clip=algo_cfg.obs_norm_clip,
        min_std=algo_cfg.obs_norm_min_std,
        freeze_after=algo_cfg.obs_norm_freeze_samples,
    )


def _mlp(in_dim: int, out_dim: int, hidden: Sequence[int]) -> MLP:
    return MLP(in_features=in_dim, out_features=out_dim, num_cells=list(hidden), activation_class=nn.ReLU)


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
) -> ProbabilisticActor:
    """Gaussian policy ``N(mlp(norm(obs)), std)`` with a state-independent std (a buffer when fixed).

    Actions are not squashed or clipped here: the log-probabilities stay those of the sampled values, and the
    env clamps to its bounds.
    """
    mlp = _mlp(normalizer.size, action_dim, hidden)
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


def make_critic(normalizer: RunningNormalizer, hidden: Sequence[int]) -> ValueOperator:
    """State value ``V(norm(obs))`` written to ``"state_value"``."""
    return ValueOperator(nn.Sequential(normalizer, _mlp(normalizer.size, 1, hidden)), in_keys=[OBS_KEY])


def actor_normalizer(actor: ProbabilisticActor) -> RunningNormalizer:
    return next(m for m in actor.modules() if isinstance(m, RunningNormalizer))


def action_std(actor: ProbabilisticActor) -> torch.Tensor:
    """Current per-dimension std of the policy (detached)."""
    scale = next(m for m in actor.modules() if isinstance(m, AddStateIndependentNormalScale))
    return scale.state_independent_scale.detach().exp().clamp_min(scale.scale_lb)


def build_actor_critic(obs_dim: int, action_dim: int, algo_cfg, action_spec=None, device=None):
    """(actor, critic, normalizer) from the ``algo`` config section, on ``device``."""
    normalizer = make_normalizer(obs_dim, algo_cfg)
    actor = make_actor(
        normalizer,
        action_dim,
        algo_cfg.actor_hidden,
        algo_cfg.action_std,
        algo_cfg.learn_std,
        algo_cfg.actor_out_init,
        action_spec=action_spec,
    )
    critic = make_critic(normalizer, algo_cfg.critic_hidden)
    if device is not None:
        actor.to(device)
        critic.to(device)
    return actor, critic, normalizer
