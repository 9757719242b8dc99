"""Hydra structured config schema of mimic.

The dataclasses below are registered in Hydra's ConfigStore as ``base_config`` (first entry of the defaults list
in ``conf/config.yaml``). Because every section is typed, Hydra rejects typos and wrong types at compose time:
``env.rsi=flase`` (not a bool), ``env.foo=1`` (no such key), ``algo.lrr=1`` (no such key). The character / skill /
task / reward groups are free-form mappings owned by the env side; they are typed ``Dict[str, Any]`` so their
yaml files may carry whatever keys they need.

Values here are schema defaults; the paper's numbers live in ``conf/*.yaml`` (they override these).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Dict, List, Optional

from hydra.core.config_store import ConfigStore


class Estimator(Enum):
    """Advantage / value-target estimator. Member names are the yaml spellings."""

    gae = "gae"
    td_lambda = "td_lambda"


class HiddenPrecision(Enum):
    """Arithmetic of the networks' hidden layers (the output layer is always float32). ``auto`` picks bfloat16 on
    a CPU that computes it natively (AMX or AVX512-BF16) and float32 elsewhere: on other CPUs bfloat16 is emulated
    and slower, and on CUDA it has not been measured yet."""

    float32 = "float32"
    bfloat16 = "bfloat16"
    auto = "auto"


def as_member(enum_cls: type[Enum], value) -> Enum:
    """``value`` as a member of ``enum_cls``: members pass through, names (the yaml spellings) are looked up."""
    return value if isinstance(value, enum_cls) else enum_cls[str(value)]


@dataclass
class EnvCfg:
    num_envs: int = 32
    device: str = "cpu"
    rsi: bool = True  # reference state initialisation (random start phase)
    et: bool = True  # early termination on a fall
    policy_hz: int = 30
    substeps: int = 8  # physics substeps per policy step
    time_limit_s: float = 20.0  # training episode length before truncation
    eval_horizon_s: float = 10.0  # evaluation episode length (looping clips)
    layout: str = "auto"
    shard_size: int = 32
    sim_threads: int = 1  # CPU: threads stepping the MuJoCo shards in parallel (mj_step releases the GIL)
    reference_action_obs: bool = False  # append the action that reproduces the next reference pose (not in the paper)
    residual_action: bool = False  # the action is an offset from that reference action (not in the paper)


@dataclass
class PPOCfg:
    name: str = "ppo"
    gamma: float = 0.95
    lmbda: float = 0.95
    estimator: Estimator = Estimator.gae
    clip_epsilon: float = 0.2
    entropy_coeff: float = 0.0  # 0 disables the entropy bonus (a fixed std has constant entropy)
    critic_coeff: float = 1.0
    loss_critic_type: str = "l2"
    normalize_advantage: bool = True
    actor_lr: float = 1e-6  # start value when desired_kl adapts it
    actor_lr_min: float = 1e-7
    actor_lr_max: float = 1e-3
    critic_lr: float = 1e-3
    adam_eps: float = 1e-5
    num_epochs: int = 5
    num_minibatches: int = 4
    max_grad_norm: Optional[float] = 1.0  # clipped separately for actor and critic; null = no clipping
    desired_kl: Optional[float] = 0.02  # adaptive actor learning rate (null = fixed actor_lr)
    actor_hidden: List[int] = field(default_factory=lambda: [1024, 512])
    critic_hidden: List[int] = field(default_factory=lambda: [1024, 512])
    action_std: float = 0.03
    learn_std: bool = False
    actor_out_init: float = 0.0  # last actor layer ~ U(-x, x); 0: initial actions exactly zero
    obs_norm_clip: float = 5.0
    obs_norm_min_std: float = 1e-2
    obs_norm_freeze_samples: Optional[int] = None
    hidden_precision: HiddenPrecision = HiddenPrecision.float32


@dataclass
class TrainCfg:
    steps_per_env: int = 64  # T: frames per env per iteration (batch = num_envs * T)
    max_iterations: Optional[int] = None
    max_samples: Optional[int] = None
    max_wall_seconds: Optional[float] = None  # total training time of the run, across resumes
    eval_every: int = 10  # iterations between evaluations (0 = never)
    eval_episodes: int = 8  # evaluation envs run in parallel, one episode each
    checkpoint_every: int = 50  # iterations between checkpoints (one is also written at exit)
    keep_checkpoints: int = 3
    log_every: int = 10  # iterations between printed summary lines


@dataclass
class Config:
    env: EnvCfg = field(default_factory=EnvCfg)
    algo: PPOCfg = field(default_factory=PPOCfg)
    train: TrainCfg = field(default_factory=TrainCfg)
    character: Dict[str, Any] = field(default_factory=dict)
    skill: Dict[str, Any] = field(default_factory=dict)
    task: Dict[str, Any] = field(default_factory=dict)
    reward: Dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    resume: Optional[str] = None  # run directory or checkpoint file to continue from
    run_dir: Optional[str] = None  # null: Hydra's output directory (or the resumed run's directory)


def register_configs() -> None:
    """Store the schema as ``base_config`` (idempotent: storing the same name again replaces it)."""
    ConfigStore.instance().store(name="base_config", node=Config)


register_configs()
