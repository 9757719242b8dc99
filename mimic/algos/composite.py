"""Composite policy (DeepMimic sec. 8): independently trained single-skill experts combined at run time by their
value functions, p_i(s) = exp(V_i(s) / T) / sum_j exp(V_j(s) / T).

Each expert is a run of one clip and no task goal (``conf/composite/<name>.yaml`` lists their run directories or
checkpoint files). It keeps its own actor, critic and observation normaliser (the first layer of both networks)
and sees the observation its training env built, phase and reference action of its own clip
(``mimic.envs.expert_references`` keeps one clip clock per expert). Selection (``selection``): ``argmax`` acts with
the expert of the largest p_i, ``sample`` with one drawn from p every step, ``mix`` with sum_i p_i a_i (each a_i the
PD-target action of expert i, residual experts' reference action added). The acting expert (the drawn one, or the
largest p_i under ``mix``) is the one whose clock runs as "acting".

All experts must be of one character with one control rate (:func:`check_experts`). The env they act in and the
clocks are wired up by ``mimic.composite_runner``; this module sees only their observations and values.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from mimic import CONF_DIR
from mimic.algos.networks import OBS_KEY, actor_normalizer, build_actor_critic
from mimic.algos.policy_io import load_run_state
from mimic.config import CompositeCfg, run_config, typed_section
from mimic.errors import ConfigError

__all__ = ["boltzmann_weights", "combine_actions", "ExpertRun", "Expert", "read_expert", "load_expert",
           "check_experts", "CompositePolicy", "CompositeStep", "load_composite_config", "expert_paths"]

SELECTIONS = ("argmax", "sample", "mix")
COMPOSITE_CONF_DIR = CONF_DIR / "composite"


def boltzmann_weights(values: torch.Tensor, temperature: float) -> torch.Tensor:
    """[N, E] p_i = exp(V_i / T) / sum_j exp(V_j / T) of the experts' values [N, E] (softmax: no overflow)."""
    if not temperature > 0:
        raise ValueError(f"the temperature must be > 0, got {temperature}")
    return torch.softmax(values / temperature, dim=-1)


def combine_actions(actions: torch.Tensor, weights: torch.Tensor, selection: str,
                    generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """(action [N, A], acting expert [N]) from the experts' actions [N, E, A] and weights [N, E]: ``argmax`` the
    action of the largest weight, ``sample`` of an expert drawn from the weights, ``mix`` the weighted sum (acting:
    the largest weight)."""
    rows = torch.arange(actions.shape[0], device=actions.device)
    if selection == "argmax":
        acting = weights.argmax(dim=-1)
        return actions[rows, acting], acting
    if selection == "sample":
        acting = torch.multinomial(weights, 1, generator=generator).squeeze(-1)
        return actions[rows, acting], acting
    if selection == "mix":
        return (weights.unsqueeze(-1) * actions).sum(dim=1), weights.argmax(dim=-1)
    raise ValueError(f"composite selection must be one of {list(SELECTIONS)}, got {selection!r}")


# ------------------------------------------------------------------------------------------------ experts
@dataclass
class ExpertRun:
    """A trained single-skill run as saved: its config and checkpoint contents."""

    name: str  # its skill's name
    checkpoint: Path
    cfg: DictConfig  # the run's config (typed)
    state: dict  # the checkpoint's contents (CPU)


@dataclass
class Expert:
    """An expert ready to act and to value: its run and its networks (with their shared normaliser)."""

    run: ExpertRun
    actor: torch.nn.Module
    critic: torch.nn.Module

    @property
    def name(self) -> str:
        return self.run.name

    @property
    def obs_dim(self) -> int:
        return actor_normalizer(self.actor).size


def read_expert(run_or_checkpoint: str | Path) -> ExpertRun:
    """A run directory's newest valid checkpoint, or a checkpoint file, with the run's config."""
    path, state = load_run_state(run_or_checkpoint)
    if not state.get("critic"):
        raise ConfigError(f"composite expert {run_or_checkpoint}: checkpoint {path} has no critic (a slim checkpoint "
                          "from bench_skills.py pack?); the composite weighs experts by their values")
    cfg = run_config(state["config"])
    return ExpertRun(str(cfg.skill.name), path, cfg, state)


def load_expert(run: ExpertRun, obs_dim: int, action_dim: int, device: str | torch.device = "cpu") -> Expert:
    """The run's actor and critic for observations of ``obs_dim`` and actions of ``action_dim`` features."""
    actor, critic, _ = build_actor_critic(obs_dim, action_dim, run.cfg.algo, device=device)
    try:
        actor.load_state_dict(run.state["actor"])
        critic.load_state_dict(run.state["critic"])
    except RuntimeError as exc:
        raise ConfigError(f"composite expert '{run.name}' ({run.checkpoint}): its networks do not take the "
                          f"{obs_dim} observation and {action_dim} action features its config gives "
                          f"({str(exc).splitlines()[0]})") from None
    actor.eval()
    critic.eval()
    return Expert(run, actor, critic)


def _differences(a, b, prefix: str = "") -> list[str]:
    """Dotted keys where the plain nested mappings ``a`` and ``b`` differ."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return [d for key in sorted(set(a) | set(b), key=str)
                for d in _differences(a.get(key), b.get(key), f"{prefix}{key}.")]
    return [] if a == b else [prefix[:-1]]


def check_experts(experts: Sequence[ExpertRun]) -> None:
    """A ConfigError unless the experts are at least two, all of one character (the same character config) and
    one control rate, each a pure-imitation run (no task goal) of one clip."""
    if len(experts) < 2:
        raise ConfigError(f"a composite needs at least two experts, got {len(experts)}")
    first = experts[0]
    first_character = OmegaConf.to_container(first.cfg.character, resolve=True)
    for expert in experts:
        where = f"composite expert '{expert.name}' ({expert.checkpoint})"
        character = OmegaConf.to_container(expert.cfg.character, resolve=True)
        if character["name"] != first_character["name"]:
            raise ConfigError(f"{where} is a {character['name']}, expert '{first.name}' a {first_character['name']}: "
                              "a composite combines skills of one character")
        differ = _differences(first_character, character)
        if differ:
            raise ConfigError(f"{where} was trained with another {character['name']} config than expert "
                              f"'{first.name}' (character.{', character.'.join(differ[:3])}): a composite combines "
                              "skills of one character")
        for key in ("policy_hz", "substeps"):
            if expert.cfg.env[key] != first.cfg.env[key]:
                raise ConfigError(f"{where} runs at env.{key}={expert.cfg.env[key]}, expert '{first.name}' at "
                                  f"{first.cfg.env[key]}: the experts must share the control rate")
        if expert.cfg.task.name != "none":
            raise ConfigError(f"{where} was trained with task={expert.cfg.task.name}: a composite combines "
                              "pure-imitation experts (task=none), whose observation has no goal")
    names = [e.name for e in experts]
    if len(set(names)) != len(names):
        raise ConfigError(f"composite experts must be of different skills, got {names}")


# ------------------------------------------------------------------------------------------------ the policy
@dataclass
class CompositeStep:
    """One decision of the composite, for N envs."""

    action: torch.Tensor  # [N, A] PD-target action for the env
    weights: torch.Tensor  # [N, E] Boltzmann weights
    values: torch.Tensor  # [N, E] the experts' values of their own observations
    acting: torch.Tensor  # [N] the acting expert


class CompositePolicy:
    """Experts weighted by p_i(s) = softmax(V_i / T); call :meth:`act` on the character's state, step the env with
    its action, then :meth:`advance` the experts' clocks (see the module docstring)."""

    def __init__(self, experts: Sequence[Expert], references, temperature: float, selection: str, seed: int = 0):
        """``references``: the experts' clocks and views (``mimic.envs.expert_references.ExpertReferences``)."""
        if selection not in SELECTIONS:
            raise ConfigError(f"composite selection must be one of {list(SELECTIONS)}, got {selection!r}")
        if not temperature > 0:
            raise ConfigError(f"composite temperature must be > 0, got {temperature}")
        if references.num_experts != len(experts):
            raise ValueError(f"{references.num_experts} expert clocks for {len(experts)} experts")
        self.experts, self.references = list(experts), references
        self.temperature, self.selection = float(temperature), selection
        self.generator = torch.Generator(device=references.library.device)
        self.generator.manual_seed(int(seed))

    @property
    def names(self) -> list[str]:
        return [e.name for e in self.experts]

    @torch.no_grad()
    def act(self, state) -> CompositeStep:
        """The composite's decision for the simulated ``state`` (deterministic expert actions: their means)."""
        refs = self.references
        reference_actions = refs.reference_actions()
        observations = refs.observations(state, reference_actions)
        raw, values = [], []
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            for expert, obs in zip(self.experts, observations):
                if obs.shape[-1] != expert.obs_dim:
                    raise ValueError(f"expert '{expert.name}' takes {expert.obs_dim} observation features, its view "
                                     f"builds {obs.shape[-1]}")
                td = TensorDict({OBS_KEY: obs}, batch_size=obs.shape[:1])
                raw.append(expert.actor(td.clone())["action"])
                values.append(expert.critic(td)["state_value"].squeeze(-1))
        actions = refs.env_actions(torch.stack(raw, dim=1), reference_actions)
        values = torch.stack(values, dim=1)
        weights = boltzmann_weights(values, self.temperature)
        action, acting = combine_actions(actions, weights, self.selection, self.generator)
        return CompositeStep(action, weights, values, acting)

    def advance(self, step: CompositeStep) -> None:
        self.references.advance(step.acting)

    def reset(self, env_ids: torch.Tensor) -> None:
        self.references.reset(env_ids)


# ------------------------------------------------------------------------------------------------ building
def load_composite_config(name_or_path: str | Path, overrides: Sequence[str] = ()) -> CompositeCfg:
    """``conf/composite/<name>.yaml`` (or a yaml file) with ``key=value`` overrides, typed and checked."""
    path = Path(str(name_or_path))
    if not path.is_file():
        path = COMPOSITE_CONF_DIR / f"{name_or_path}.yaml"
    if not path.is_file():
        known = sorted(p.stem for p in COMPOSITE_CONF_DIR.glob("*.yaml"))
        raise ConfigError(f"composite={name_or_path}: no such file, nor conf/composite/{name_or_path}.yaml "
                          f"(known: {known})")
    node = OmegaConf.merge(OmegaConf.load(path), OmegaConf.from_dotlist(list(overrides)))
    return typed_section(node, CompositeCfg, "composite")


def expert_paths(cfg: CompositeCfg) -> list[Path]:
    root = Path(cfg.root) if cfg.root else Path.cwd()
    return [Path(p) if Path(p).is_absolute() else root / p for p in cfg.experts]
