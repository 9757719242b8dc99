"""Load a trained policy (with its observation normalizer) from a run directory, a checkpoint file or the name of a
policy that ships with mimic (``assets/policies/<character>/<skill>.pt``, e.g. ``humanoid/backflip``)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch
from omegaconf import DictConfig

from mimic.algos.checkpoint import load_checkpoint, load_latest
from mimic.algos.encoders import heightmap_input
from mimic.algos.networks import build_actor_critic
from mimic.config import run_config

# Trained policies in the repository: slim checkpoints (actor, critic, config; float16 weights) of GPU runs.
SHIPPED_POLICIES = Path(__file__).resolve().parents[2] / "assets" / "policies"


def shipped_policies() -> list[str]:
    """Names (``character/skill``) of the policies that ship with mimic."""
    return sorted(p.relative_to(SHIPPED_POLICIES).with_suffix("").as_posix() for p in SHIPPED_POLICIES.glob("*/*.pt"))


def shipped_policy(name: str) -> Path:
    """The checkpoint of a shipped policy ``character/skill``; an unknown name is an error that lists them."""
    path = SHIPPED_POLICIES / f"{name.removesuffix('.pt')}.pt"
    if name.count("/") != 1 or not path.is_file():
        known = ", ".join(shipped_policies()) or "none"
        raise FileNotFoundError(f"no shipped policy '{name}' (shipped: {known}); names are character/skill")
    return path


def run_source(args) -> str | Path:
    """What a script's ``checkpoint=``, ``run=`` or ``policy=`` (a shipped policy's name, character/skill) names,
    in that order of precedence."""
    return args.get("checkpoint") or args.get("run") or shipped_policy(args["policy"])


@dataclass
class LoadedPolicy:
    checkpoint: Path
    cfg: DictConfig  # the run's resolved config, as saved in the checkpoint (typed: mimic.config.run_config)
    actor: torch.nn.Module
    iteration: int
    samples: int


def load_run_state(run_or_checkpoint: str | Path) -> tuple[Path, dict]:
    """(checkpoint path, its contents on the CPU) of a run directory (its newest valid checkpoint) or a file."""
    target = Path(run_or_checkpoint)
    if target.is_dir():
        return load_latest(target, map_location="cpu")
    if target.is_file():
        return target, load_checkpoint(target, map_location="cpu")
    raise FileNotFoundError(f"no run directory or checkpoint at {target}")


def load_policy(run_or_checkpoint: str | Path, env, device=None) -> LoadedPolicy:
    """The actor of ``run_or_checkpoint`` (a run directory: its newest valid checkpoint; or a file), built for
    ``env``'s observation and action sizes and loaded with the saved weights and normalizer statistics."""
    path, state = load_run_state(run_or_checkpoint)
    cfg = run_config(state["config"])
    obs_dim = env.observation_spec["observation"].shape[-1]
    action_dim = env.action_spec.shape[-1]
    actor, _, _ = build_actor_critic(obs_dim, action_dim, cfg.algo, action_spec=env.action_spec,
                                     device=device or env.device, heightmap=heightmap_input(env))
    actor.load_state_dict(state["actor"])
    actor.eval()
    return LoadedPolicy(path, cfg, actor, int(state["iteration"]), int(state["samples"]))


def saved_config(run_or_checkpoint: str | Path) -> DictConfig:
    """Just the resolved config of a run, typed (to build its env before the policy)."""
    return run_config(load_run_state(run_or_checkpoint)[1]["config"])
