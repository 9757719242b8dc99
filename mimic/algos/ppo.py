"""PPO update: ClipPPOLoss, GAE / TD(lambda) on [N, T] batches, minibatch epochs, per-iteration metrics."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from torchrl.objectives import ClipPPOLoss, ValueEstimators

from mimic.algos.distributed import SingleProcess, mean_over_ranks, standardize, unique_params
from mimic.algos.networks import action_std
from mimic.config import Estimator, as_member
from mimic.errors import NonFiniteError

_ESTIMATORS = {Estimator.gae: ValueEstimators.GAE, Estimator.td_lambda: ValueEstimators.TDLambda}


def make_loss(actor, critic, algo_cfg) -> ClipPPOLoss:
    """ClipPPOLoss with the estimator named by ``algo.estimator`` (γ, λ from the config)."""
    loss = ClipPPOLoss(
        actor,
        critic,
        clip_epsilon=algo_cfg.clip_epsilon,
        entropy_bonus=algo_cfg.entropy_coeff > 0,
        entropy_coeff=algo_cfg.entropy_coeff,
        critic_coeff=algo_cfg.critic_coeff,
        loss_critic_type=algo_cfg.loss_critic_type,
        normalize_advantage=algo_cfg.normalize_advantage,
    )
    # deactivate_vmap: two plain critic calls measured faster than the vmapped one.
    loss.make_value_estimator(
        _ESTIMATORS[as_member(Estimator, algo_cfg.estimator)],
        gamma=algo_cfg.gamma,
        lmbda=algo_cfg.lmbda,
        deactivate_vmap=True,
    )
    return loss


def make_optimizer(actor, critic, algo_cfg) -> torch.optim.Adam:
    """Adam with one parameter group per network (separate learning rates, as in the paper)."""
    return torch.optim.Adam(
        [
            {"params": list(actor.parameters()), "lr": algo_cfg.actor_lr, "name": "actor"},
            {"params": list(critic.parameters()), "lr": algo_cfg.critic_lr, "name": "critic"},
        ],
        eps=algo_cfg.adam_eps,
        # One fused kernel per step instead of ~10 foreach passes over the parameters.
        fused=True,
    )


def explained_variance(target: torch.Tensor, prediction: torch.Tensor) -> torch.Tensor:
    """1 - Var[target - prediction] / Var[target] over all elements."""
    var = target.var(correction=0)
    return 1.0 - (target - prediction).var(correction=0) / var.clamp_min(torch.finfo(var.dtype).eps)


@torch.no_grad()
def refresh_log_prob(actor, loss: ClipPPOLoss, data: TensorDictBase) -> None:
    """Recompute the behaviour log-probabilities after a normaliser update, so the ratio is 1 at the start of the
    update (π_old is the policy under the current statistics)."""
    dist = actor.get_dist(data)
    data.set(loss.tensor_keys.sample_log_prob, dist.log_prob(data["action"]))


@torch.no_grad()
def compute_advantages(loss: ClipPPOLoss, data: TensorDictBase) -> TensorDictBase:
    """Advantages and value targets on an [N, T] batch (time is the dimension named "time", else the last)."""
    return loss.value_estimator(data)


def clipped_advantages(advantage: torch.Tensor, clip: float, ctx: SingleProcess) -> torch.Tensor:
    """Advantages standardised over the whole batch (of every rank) and clipped at +- ``clip`` (DeepMimic's
    released PPO: 4), so a few outliers cannot dominate an update."""
    return standardize(advantage, ctx).clamp(-clip, clip)


def kl_estimate(loss_out) -> torch.Tensor:
    """KL(behaviour || current) per sample averaged, by the non-negative low-variance estimator
    E[(r - 1) - log r] with r = π/π_old, from the loss outputs (mean_ratio = E[r], kl_approx = E[-log r])."""
    return loss_out["mean_ratio"] - 1.0 + loss_out["kl_approx"]


@dataclass
class AdaptiveKL:
    """rsl_rl-style actor learning-rate schedule, applied after every minibatch step: divide the lr by ``factor``
    when the KL exceeds twice the target, multiply it when the KL is below half of it, within [min_lr, max_lr].

    The target and the bounds have no defaults here: they are ``algo.desired_kl``, ``algo.actor_lr_min`` and
    ``algo.actor_lr_max`` (:meth:`of`)."""

    desired_kl: float
    min_lr: float
    max_lr: float
    factor: float = 1.5

    @classmethod
    def of(cls, algo_cfg) -> AdaptiveKL | None:
        """The schedule of an ``algo`` config (PPOCfg), or None when ``desired_kl`` is null (a fixed lr)."""
        if not algo_cfg.desired_kl:
            return None
        return cls(algo_cfg.desired_kl, min_lr=algo_cfg.actor_lr_min, max_lr=algo_cfg.actor_lr_max)

    def step(self, group: dict, kl: float) -> None:
        if kl > 2.0 * self.desired_kl:
            group["lr"] = max(self.min_lr, group["lr"] / self.factor)
        elif kl < 0.5 * self.desired_kl:
            group["lr"] = min(self.max_lr, group["lr"] * self.factor)


class PPOUpdater:
    """Runs the minibatch epochs of one PPO iteration and returns averaged metrics.

    With a distributed ``ctx`` (``mimic.algos.distributed``) each rank runs the same number of minibatch steps on
    its own data; gradients are averaged over ranks after backward, the KL is averaged before the lr decision and
    advantages are standardised over the union of the ranks' minibatches (instead of inside the loss), so all
    ranks take identical steps. The returned metrics are averaged over ranks.
    """

    def __init__(self, actor, critic, loss: ClipPPOLoss, optimizer, algo_cfg, ctx: SingleProcess | None = None):
        self.actor, self.critic, self.loss, self.optimizer = actor, critic, loss, optimizer
        self.ctx = ctx or SingleProcess()
        # The release's clip acts on advantages standardised over the whole batch, which then replaces the loss's
        # per-minibatch normalisation.
        self.advantage_clip = algo_cfg.advantage_clip
        if self.advantage_clip is not None:
            loss.normalize_advantage = False
        # Across ranks the loss's own per-minibatch normalisation would use local statistics only.
        self.standardize_advantage = self.ctx.enabled and bool(loss.normalize_advantage)
        if self.standardize_advantage:
            loss.normalize_advantage = False
        self.num_epochs = int(algo_cfg.num_epochs)
        self.num_minibatches = int(algo_cfg.num_minibatches)
        self.max_grad_norm = algo_cfg.max_grad_norm
        self.kl_schedule = AdaptiveKL.of(algo_cfg)
        self._actor_params = [p for p in actor.parameters() if p.requires_grad]
        self._critic_params = [p for p in critic.parameters() if p.requires_grad]
        self._all_params = unique_params(self._actor_params, self._critic_params)

    def update(self, data: TensorDictBase) -> dict[str, float]:
        """``data``: [N, T] batch with advantage / value_target already computed."""
        flat = data.reshape(-1)
        n = flat.shape[0]
        if self.advantage_clip is not None:
            key = self.loss.tensor_keys.advantage
            flat.set(key, clipped_advantages(flat.get(key), self.advantage_clip, self.ctx))
        mb = max(1, n // self.num_minibatches)
        sums: dict[str, torch.Tensor] = {}
        count = 0
        for epoch in range(self.num_epochs):
            perm = torch.randperm(n, device=flat.device)
            for start in range(0, n - mb + 1, mb):
                batch = flat[perm[start : start + mb]]
                if self.standardize_advantage:
                    key = self.loss.tensor_keys.advantage
                    batch.set(key, standardize(batch.get(key), self.ctx))
                out = self.loss(batch)
                kl = self.ctx.all_reduce(kl_estimate(out).detach(), op="mean")
                if self.kl_schedule is not None:  # before the step, as rsl_rl: this step already uses the new lr
                    self.kl_schedule.step(self.optimizer.param_groups[0], float(kl))
                total = out["loss_objective"] + out["loss_critic"]
                if "loss_entropy" in out.keys():
                    total = total + out["loss_entropy"]
                self.optimizer.zero_grad(set_to_none=True)
                total.backward()
                self.ctx.average_gradients_(self._all_params)
                grad_norms = self._clip_grads()
                # A NaN/inf loss or gradient would make every parameter NaN at this step: stop before it.
                if not bool(torch.isfinite(torch.stack([total.detach(), *grad_norms.values()])).all()):
                    raise NonFiniteError(
                        f"non-finite PPO loss or gradient at epoch {epoch + 1}, minibatch {start // mb + 1} "
                        f"(policy loss {float(out['loss_objective'].detach()):.4g}, critic loss "
                        f"{float(out['loss_critic'].detach()):.4g}"
                        + "".join(f", {k} {float(v):.4g}" for k, v in grad_norms.items()) + ")")
                self.optimizer.step()
                step_metrics = {
                    "loss_policy": out["loss_objective"].detach(),
                    "loss_critic": out["loss_critic"].detach(),
                    "kl": kl,
                    "kl_approx": out["kl_approx"].detach(),
                    "clip_fraction": out["clip_fraction"].detach(),
                    **grad_norms,
                }
                if "entropy" in out.keys():
                    step_metrics["entropy"] = out["entropy"].detach()
                for key, value in step_metrics.items():
                    sums[key] = sums.get(key, 0.0) + value
                count += 1
        metrics = {key: float(value) / count for key, value in sums.items()}
        # Of the critic before this update (the values the estimator used): how well it predicted these returns.
        metrics["explained_variance"] = float(explained_variance(flat["value_target"], flat["state_value"]))
        metrics = mean_over_ranks(metrics, self.ctx)
        metrics["action_std"] = float(action_std(self.actor).mean())
        metrics["actor_lr"] = float(self.optimizer.param_groups[0]["lr"])
        return metrics

    def _clip_grads(self) -> dict[str, torch.Tensor]:
        if self.max_grad_norm is None:
            return {}
        return {
            "grad_norm_actor": torch.nn.utils.clip_grad_norm_(self._actor_params, self.max_grad_norm).detach(),
            "grad_norm_critic": torch.nn.utils.clip_grad_norm_(self._critic_params, self.max_grad_norm).detach(),
        }
