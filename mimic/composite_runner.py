"""A composite policy (``mimic.algos.composite``) wired to the env it acts in, and played.

:func:`build_composite` reads and checks the experts of a ``conf/composite/<name>.yaml``, builds the env from the
first expert's run (:func:`composite_env_config`: its clip start is where every episode begins; no early
termination, since a fallen character is a getup's to raise; the composite's PD-target action taken as is, with no
reference action of the env's own) and one clip clock per expert (``mimic.envs.expert_references``).
:func:`play_composite` steps it, optionally pushing every character once (``mimic.envs.push``), and records what
``mimic.algos.recovery`` judges.
"""

from __future__ import annotations

import torch
from omegaconf import OmegaConf
from tensordict import TensorDict

from mimic.algos.composite import CompositePolicy, ExpertRun, check_experts, expert_paths, load_expert, read_expert
from mimic.algos.recovery import CompositeRollout
from mimic.config import CompositeCfg
from mimic.envs.character import load_character
from mimic.envs.expert_references import ExpertReferences, ExpertView
from mimic.envs.factory import build_library, make_env, skill_clips
from mimic.envs.observations import mimic_observation_dim
from mimic.envs.push import push_root
from mimic.errors import ConfigError

__all__ = ["composite_env_config", "build_composite", "play_composite"]


def _expert_clip(run: ExpertRun, character) -> str:
    files = skill_clips(character, run.cfg.skill)
    if len(files) != 1:
        raise ConfigError(f"composite expert '{run.name}' ({run.checkpoint}) trained on {len(files)} clips: a "
                          "composite combines single-clip experts (each has one phase)")
    return files[0]


def composite_env_config(first: ExpertRun, clip_file: str, device: str) -> dict:
    """The env config of a composite (plain): the first expert's run, starting at its clip's start (no RSI), with
    no early termination, no task, and the composite's PD-target action taken as is."""
    plain = OmegaConf.to_container(first.cfg, resolve=True, enum_to_str=True)
    plain["env"].update(device=device, rsi=False, et=False, residual_action=False, reference_action_obs=False)
    plain["skill"] = {"name": first.name, "clips": [clip_file], "fall_contact_bodies": [], "clip_reward": None}
    plain["task"] = {"name": "none"}
    return plain


def build_composite(cfg: CompositeCfg, num_envs: int, device: str = "cpu", seed: int = 0):
    """(env, composite policy) for ``num_envs`` characters (see the module docstring)."""
    runs = [read_expert(path) for path in expert_paths(cfg)]
    check_experts(runs)
    character = load_character(runs[0].cfg.character)
    clips = [_expert_clip(run, character) for run in runs]
    env = make_env(composite_env_config(runs[0], clips[0], device), num_envs=num_envs, eval_mode=True, seed=seed)
    views = [ExpertView(i, bool(r.cfg.env.reference_action_obs), bool(r.cfg.env.residual_action))
             for i, r in enumerate(runs)]
    action_dim = env.action_map.action_dim
    state_dim = mimic_observation_dim(character.num_bodies)
    experts = [load_expert(run, state_dim + (action_dim if view.reference_action_obs else 0), action_dim, device)
               for run, view in zip(runs, views)]
    library = build_library(character, clips, device)
    references = ExpertReferences(library, env.action_map, env.policy_dt, views, num_envs)
    return env, CompositePolicy(experts, references, cfg.temperature, cfg.selection, seed=seed)


@torch.no_grad()
def play_composite(env, composite: CompositePolicy, steps: int, push_step: int | None = None,
                   pushes: torch.Tensor | None = None, record_env: int | None = None) -> CompositeRollout:
    """Reset every env and step ``steps`` policy steps under ``composite``; before step ``push_step`` add
    ``pushes`` ([N, 3] m/s) to every root's velocity. Done flags are not acted on (the composite env has no early
    termination; its time limit does not stop a trial); an env whose physics failed (it restarts at the clip
    start) restarts its expert clocks too. ``record_env``: keep that env's joint coordinates (for a video)."""
    n = int(env.batch_size.numel())
    all_envs = torch.arange(n, device=env.device)
    env.reset()
    composite.reset(all_envs)
    heights, coms, acting, poses = [], [], [], []

    def record(state):
        heights.append(state.root_pos[:, 2].clone())
        coms.append(state.com_pos[:, :2].clone())
        if record_env is not None:
            poses.append(state.joint_q[record_env].clone())

    record(env.sim.get_state())
    for t in range(steps):
        if push_step is not None and t == push_step:
            push_root(env.sim, all_envs, pushes)
        decision = composite.act(env.sim.get_state())
        out = env.step(TensorDict(action=decision.action, batch_size=env.batch_size, device=env.device))
        composite.advance(decision)
        failed = out["next", "sim_failure"].reshape(n)
        if bool(failed.any()):
            composite.reset(failed.nonzero().squeeze(-1))
        acting.append(decision.acting.clone())
        record(env.sim.get_state())
    return CompositeRollout(torch.stack(heights), torch.stack(coms), torch.stack(acting),
                            torch.stack(poses) if record_env is not None else None)
