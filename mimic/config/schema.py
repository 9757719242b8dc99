"""The typed schema of mimic's config: one dataclass per section, each field with its type, its default (or none)
and its allowed values (``spec(32, ge=1)``, checked by :mod:`mimic.config.checks`).

Hydra composes ``conf/`` onto these dataclasses once :func:`mimic.config.store.register_configs` has stored them
(``base_config``, the first entry of the defaults list in ``conf/config.yaml``, and each task's as
``schema/task/<name>``, named in the defaults list of ``conf/task/<name>.yaml``). Every section is typed, so Hydra
rejects typos and wrong types at compose time: ``env.rsi=flase`` (not a bool), ``env.foo=1`` (no such key),
``character.joints.neck.kp=stiff`` (not a number). Importing this module registers nothing: it is plain data that
the env, the learner and the tools read without Hydra.

Where a key's value comes from (one place per key):

* ``env``, ``algo``, ``train`` and the top-level keys: the defaults of the dataclasses below. No yaml repeats
  them (``conf/config.yaml`` holds only the defaults list and Hydra's settings; ``conf/algo/ppo.yaml`` names the
  option); the command line overrides them (``env.num_envs=512``).
* ``character``, ``skill``, ``reward``, ``task`` (the groups with several options): the option's yaml,
  ``conf/<group>/<option>.yaml``. Their fields here have no default (``MISSING``: the yaml must set them) or
  ``None`` (not used, e.g. ``skill.clips``). A group option may set keys of another group on purpose
  (``conf/task/heading.yaml`` compares two reward terms in the heading frame), as an override would.

``tests/test_config.py`` checks this: no key has both a default here (other than MISSING / None / empty) and a
value in a yaml, and every option of every group composes into a config that validates.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Dict, List, Optional

from omegaconf import MISSING

from mimic.config.fields import spec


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


# ------------------------------------------------------------------------------------------------ env, algo, train
SIM_BACKENDS = ("one_world", "worlds")  # MuJoCo C shards (CPU), MuJoCo-Warp worlds (GPU, or CPU): mimic.envs.sim
SIM_LAYOUTS = ("auto", *SIM_BACKENDS)  # env.layout; auto: by device


@dataclass
class EnvCfg:
    """How the characters are simulated and how episodes run (the env is built from this, ``mimic.envs.factory``)."""

    num_envs: int = spec(128, ge=1)  # characters stepped together (CPU: four MuJoCo shards of 32; GPU: thousands)
    device: str = "cpu"  # where physics and tensors live: cpu | cuda
    rsi: bool = True  # reference state initialisation: an episode starts at a random time of its clip
    et: bool = True  # early termination: ground contact of a fall body ends the episode
    policy_hz: int = spec(30, gt=0)  # control rate (paper: 30 Hz)
    substeps: int = spec(8, ge=1)  # physics substeps per policy step (8: 240 Hz physics)
    time_limit_s: float = spec(20.0, gt=0)  # training episode length before truncation (paper: up to 20 s)
    # Annealed time limit of DeepMimic's release (null: time_limit_s throughout): a training episode may last
    # start + (time_limit_s - start) * min(1, samples / anneal_samples) ** anneal_power seconds (release: 0.5 s,
    # 32M, 4); evaluation always plays its full horizon
    time_limit_start_s: Optional[float] = spec(None, gt=0)
    time_limit_anneal_samples: int = spec(32_000_000, ge=1)  # samples over which the limit grows to time_limit_s
    time_limit_anneal_power: float = spec(4.0, gt=0)  # exponent of the release's annealer (1: linear)
    eval_horizon_s: float = spec(10.0, gt=0)  # evaluation episode length for looping clips
    # At each new cycle of a looping clip the reference's horizontal root position is set to the character's, so
    # world-frame terms measure tracking, not drift accumulated over earlier cycles (the release's
    # sync_char_root_pos); in training and in evaluation
    sync_root_position: bool = True
    sync_root_rotation: bool = False  # ... and its heading turned to the character's (the release: off)
    # Tracking-error termination (MimicKit's pose termination; null: off): a body whose origin is farther than
    # this many metres from its reference's ends the episode as a fall does, under ET
    tracking_termination_m: Optional[float] = spec(None, gt=0)
    # auto: by device; one_world: MuJoCo C shards (CPU); worlds: MuJoCo-Warp worlds (GPU)
    layout: str = spec("auto", choices=SIM_LAYOUTS)
    shard_size: int = spec(32, ge=1)  # CPU: characters per MuJoCo shard
    sim_threads: int = spec(2, ge=1)  # CPU: threads stepping the shards in parallel (mj_step releases the GIL)
    solver_iterations: Optional[int] = spec(None, ge=1)  # MuJoCo solver iterations cap (null: Newton's, 100)
    solver_ls_iterations: Optional[int] = spec(None, ge=1)  # its line-search iterations cap (null: Newton's, 50)
    njmax: int = spec(200, ge=1)  # GPU: constraint rows per world (MuJoCo-Warp preallocates them)
    nconmax: int = spec(100, ge=1)  # GPU: contacts per world (40 overflowed for lying humanoids)
    max_body_speed: float = spec(100.0, gt=0)  # m/s; a body faster than this is a physics failure (the env restarts)
    reference_action_obs: bool = True  # observe the action that reproduces the next reference pose (not in the paper)
    residual_action: bool = True  # the action is an offset from that reference action (not in the paper)
    # Heightmap observation, on a terrain other than flat (mimic.envs.heightmap): terrain heights relative to the root
    # on a grid in the character's heading frame
    heightmap_size: List[int] = spec(lambda: [32, 32], ge=2)  # [forward, lateral] samples
    heightmap_spacing: float = spec(0.125, gt=0)  # [m] between samples
    heightmap_forward: float = spec(1.0)  # [m] the grid's centre lies this far ahead of the root


@dataclass
class PPOCfg:
    """PPO as in DeepMimic (Peng et al. 2018, sec. 6 and appendix), with Adam instead of the paper's SGD."""

    name: str = "ppo"
    gamma: float = spec(0.95, ge=0, le=1)  # discount (paper)
    lmbda: float = spec(0.95, ge=0, le=1)  # lambda of TD(lambda) / GAE (paper)
    estimator: Estimator = Estimator.gae  # gae | td_lambda (same value targets; GAE also gives the advantages)
    clip_epsilon: float = spec(0.2, gt=0)  # PPO's ratio clip (paper)
    entropy_coeff: float = spec(0.0, ge=0)  # entropy bonus (0: none; the paper's std is fixed)
    critic_coeff: float = spec(1.0, ge=0)  # weight of the value loss
    loss_critic_type: str = spec("l2", choices=("l1", "l2", "smooth_l1"))  # value loss
    normalize_advantage: bool = True  # standardise the advantages per minibatch
    # clip the advantages, standardised over the whole batch, at +- this (the release: 4; null: no clip, and the
    # standardisation stays per minibatch)
    advantage_clip: Optional[float] = spec(None, gt=0)
    actor_lr: float = spec(1e-6, gt=0)  # the actor's start learning rate (desired_kl adapts it)
    actor_lr_min: float = spec(1e-7, gt=0)  # lower bound of the adapted actor learning rate
    actor_lr_max: float = spec(1e-3, gt=0)  # upper bound of the adapted actor learning rate
    critic_lr: float = spec(1e-3, gt=0)  # the critic's (fixed) learning rate
    adam_eps: float = spec(1e-5, gt=0)  # Adam's epsilon
    num_epochs: int = spec(3, ge=1)  # passes over each batch
    num_minibatches: int = spec(4, ge=1)  # minibatch = num_envs * steps_per_env / num_minibatches
    max_grad_norm: Optional[float] = spec(1.0, gt=0)  # gradient clip, separately for actor and critic (null: none)
    desired_kl: Optional[float] = spec(0.02, gt=0)  # KL target per minibatch of the adaptive actor lr (null: fixed)
    actor_hidden: List[int] = spec(lambda: [1024, 512], ge=1)  # actor hidden layer sizes (paper)
    critic_hidden: List[int] = spec(lambda: [1024, 512], ge=1)  # critic hidden layer sizes (paper)
    action_std: float = spec(0.05, gt=0)  # std of the Gaussian policy in normalised action units (paper, release)
    learn_std: bool = False  # learn the std (paper: fixed)
    actor_out_init: float = spec(0.0, ge=0)  # last actor layer ~ U(-x, x); 0: the untrained policy acts exactly 0
    obs_norm_clip: float = spec(5.0, gt=0)  # clamp normalised observations at +- this many std
    obs_norm_min_std: float = spec(1e-2, gt=0)  # floor of the normaliser's std
    obs_norm_freeze_samples: Optional[int] = spec(None, ge=0)  # stop updating the normaliser after this many samples
    hidden_precision: HiddenPrecision = HiddenPrecision.auto  # hidden layers' arithmetic: float32 | bfloat16 | auto
    # When the observation carries a heightmap (a terrain other than flat), both networks encode it first (paper,
    # fig. 4): convolutions, then a fully connected layer, whose output joins the rest of the observation
    heightmap_channels: List[int] = spec(lambda: [16, 32, 32], ge=1)  # filters per convolution (paper)
    heightmap_kernels: List[int] = spec(lambda: [8, 4, 4], ge=1)  # their square kernel sizes (paper)
    heightmap_strides: List[int] = spec(lambda: [2, 2, 1], ge=1)  # their strides (not in the paper)
    heightmap_features: int = spec(64, ge=1)  # units of the fully connected layer after them (paper)


@dataclass
class TrainCfg:
    """How long a run trains and how often it evaluates, logs and saves. Budgets (null: none) are totals over the
    whole run, counted across resumes."""

    steps_per_env: int = spec(16, ge=1)  # T: frames per env per iteration (batch = num_envs * T)
    max_iterations: Optional[int] = spec(None, ge=0)  # stop at this iteration
    max_samples: Optional[int] = spec(None, ge=0)  # stop at this many samples
    max_wall_seconds: Optional[float] = spec(None, ge=0)  # stop after this much training time
    eval_every: int = spec(10, ge=0)  # iterations between evaluations (0: never)
    eval_episodes: int = spec(8, ge=1)  # evaluation envs run in parallel, one episode each
    # evaluate in a second process while training goes on (mimic.algos.background_eval); null: on a CUDA device
    eval_in_background: Optional[bool] = None
    checkpoint_every: int = spec(50, ge=0)  # iterations between checkpoints (0: by time only; one also at exit)
    checkpoint_every_s: Optional[float] = spec(60.0, ge=0)  # and seconds between them (0 or null: by iteration only)
    keep_checkpoints: int = spec(3, ge=0)  # newest checkpoints kept (0: all)
    log_every: int = spec(10, ge=0)  # iterations between printed summary lines (0: none)


# ---------------------------------------------------------------------- character, skill, reward, task (the groups)
# Their values come from conf/<group>/<option>.yaml: a field is MISSING (the yaml must set it) or None (not used).
@dataclass
class JointCfg:
    """PD control of one actuated MJCF joint."""

    kp: float = spec(MISSING, ge=0)  # proportional gain [N m/rad]
    kd: float = spec(MISSING, ge=0)  # derivative gain [N m s/rad]
    torque_limit: float = spec(MISSING, ge=0)  # [N m], per DoF
    limits: List[float] = MISSING  # [lo, hi] rad: only scale the action (bounds mid +- 2 (hi - lo))
    armature: Optional[float] = spec(None, ge=0)  # this joint's rotor inertia [kg m^2] (null: the character's)


@dataclass
class RetargetCfg:
    """How scripts/retarget_clips.py makes this character's clips from another's (mimic.authoring.retarget)."""

    source: str = MISSING  # character whose clips are retargeted
    clips: Dict[str, str] = MISSING  # output clip -> the source's skill
    feet: List[str] = MISSING  # foot bodies (contacts and sole heights)
    hips: List[str] = MISSING  # hip bodies (their distance to the soles gives the leg-length ratio)
    contact_height: float = spec(MISSING, ge=0)  # [m] a sole below this height may be in contact
    contact_speed: float = spec(MISSING, ge=0)  # [m/s] ... and is when slower than this
    smooth_time: float = spec(MISSING, ge=0)  # [s] Gaussian smoothing of the root height correction


@dataclass
class CharacterCfg:
    """A character: its MJCF and how it is controlled (conf/character/<name>.yaml; mimic.envs.character)."""

    name: str = MISSING
    mjcf: str = MISSING  # MJCF file, relative to the project root
    clip_layout: str = MISSING  # column layout of its clips (mimic.motion.clip.CLIP_LAYOUTS)
    clip_joints: Dict[str, str] = MISSING  # clip joint -> MJCF joint
    armature: float = spec(MISSING, ge=0)  # rotor inertia [kg m^2] added to every actuated DoF
    joints: Dict[str, JointCfg] = MISSING  # every actuated MJCF joint -> its PD control
    end_effectors: List[str] = MISSING  # bodies of the end-effector reward term
    fall_contact_bodies: List[str] = MISSING  # bodies whose ground contact ends an episode (a skill may override)
    skills: Dict[str, str] = MISSING  # skill -> clip name or file
    retarget: Optional[RetargetCfg] = None  # how its clips are made from another character's (null: they are not)
    # 'root' and every actuated joint -> its weight in the pose and velocity terms of a reward that takes them from
    # the character (reward.joint_weights_from: character), summing to 1; null: all alike (mimic.envs.character)
    reward_joint_weights: Optional[Dict[str, float]] = None


@dataclass
class ThrowSkillCfg:
    """How a throwing clip holds and lets go of the ball (the throw task, mimic.envs.tasks.throw)."""

    hand: str = MISSING  # body of the character that holds the ball
    hold_offset: List[float] = MISSING  # [m] the ball's centre in the hand body's frame, [x, y, z]
    release_time_s: float = spec(MISSING, ge=0)  # [s] clip time of the release (at the first policy step ending then)


CLIP_REWARDS = ("sampled", "max")  # skill.clip_reward (null: sampled)


@dataclass
class SkillCfg:
    """What a skill trains on (conf/skill/<name>.yaml): its clips and its termination contacts."""

    name: str = MISSING  # the character's skill of this name (conf/character/<name>.yaml, skills:)
    clips: Optional[List[str]] = None  # skill names or clip files to train on instead (null: name's clip)
    fall_contact_bodies: Optional[List[str]] = None  # ET bodies of this skill ([]: none; null: the character's)
    # how several clips reward: sampled (one clip drawn per episode) or max (r_I = max over the clips, all at the
    # same phase; mimic.envs.multiclip); null: sampled
    clip_reward: Optional[str] = spec(None, choices=CLIP_REWARDS)
    throw: Optional[ThrowSkillCfg] = None  # a throwing clip's hand and release (null: the clip throws nothing)


@dataclass
class RewardTermCfg:
    """One imitation reward term r = exp(-scale * err) (mimic.envs.rewards.REWARD_TERMS). Besides weight and scale a
    term takes exactly the options its error function names; the others stay null."""

    weight: float = spec(MISSING, ge=0)  # share of the imitation reward (weights are divided by their sum; 0: off)
    scale: float = spec(MISSING, gt=0)  # r = exp(-scale * err)
    frame: Optional[str] = spec(None, choices=("world", "heading"))  # positions in the world or heading frame
    reduce: Optional[str] = spec(None, choices=("sum", "mean"))  # how end effectors' errors combine
    position_weight: Optional[float] = spec(None, ge=0)  # weight of the position error in err
    velocity_weight: Optional[float] = spec(None, ge=0)  # weight of the velocity error in err
    rotation_weight: Optional[float] = spec(None, ge=0)  # weight of the rotation error in err
    lin_vel_weight: Optional[float] = spec(None, ge=0)  # weight of the linear velocity error in err
    ang_vel_weight: Optional[float] = spec(None, ge=0)  # weight of the angular velocity error in err


@dataclass
class RewardCfg:
    """The imitation reward (conf/reward/<name>.yaml): r_I = sum_i w_i exp(-scale_i err_i) / sum_i w_i."""

    terms: Dict[str, RewardTermCfg] = MISSING  # term name -> its weight, scale and options
    include_root_rotation: bool = MISSING  # the pose and velocity terms include the root's rotation
    # where the pose and velocity terms' per-joint weights come from: character (its reward_joint_weights, which
    # fit any character) or null (joint_weights below)
    joint_weights_from: Optional[str] = spec(None, choices=("character",))
    joint_weights: Optional[Dict[str, float]] = None  # joint (and 'root') -> weight in pose / velocity (null: all 1)


TERRAIN_NAMES = ("flat", "stairs", "gaps", "mixed", "beam")  # flat: the plane; the others: mimic.envs.terrain_kinds


@dataclass
class TerrainCfg:
    """The ground (conf/terrain/<name>.yaml; mimic.envs.terrain): ``flat`` is the plane; the others are strips of
    obstacles along +x, side by side in one heightfield, env i on strip i mod ``strips``. A kind takes the keys its
    generator names (mimic.envs.terrain_kinds); the others stay null. Ranges [lo, hi] are drawn uniformly."""

    name: str = spec(MISSING, choices=TERRAIN_NAMES)
    cell: Optional[float] = spec(None, gt=0)  # [m] heightfield grid spacing
    strips: Optional[int] = spec(None, ge=1)  # distinct strips (fewer than envs: envs share them round-robin)
    strip_length: Optional[float] = spec(None, gt=0)  # [m] along +x; beyond its end lies the pit
    strip_width: Optional[float] = spec(None, gt=0)  # [m]
    start_length: Optional[float] = spec(None, gt=0)  # [m] flat run-up at each strip's start, where envs spawn
    spawn_x: Optional[float] = spec(None, ge=0)  # [m] the env origin's distance from its strip's start
    pit_depth: Optional[float] = spec(None, gt=0)  # [m] floor of gaps, of the pit around the beam and around it all
    step_height: Optional[List[float]] = spec(None, ge=0)  # [m] stairs, mixed: riser height
    step_length: Optional[List[float]] = spec(None, gt=0)  # [m] stairs: tread depth
    steps_per_flight: Optional[List[int]] = spec(None, ge=1)  # stairs: steps up, then as many down
    landing_length: Optional[List[float]] = spec(None, gt=0)  # [m] stairs: flat between flights
    gap_length: Optional[List[float]] = spec(None, gt=0)  # [m] gaps, mixed: gap width along x
    platform_length: Optional[List[float]] = spec(None, gt=0)  # [m] gaps, mixed: flat ground between obstacles
    block_height: Optional[List[float]] = spec(None, gt=0)  # [m] mixed: blocks to step over
    block_length: Optional[List[float]] = spec(None, gt=0)  # [m] mixed: their length along x
    beam_width: Optional[float] = spec(None, gt=0)  # [m] beam: width of the balance beam
    beam_amplitude: Optional[List[float]] = spec(None, ge=0)  # [m] beam: lateral swing of its centre line
    beam_wavelength: Optional[List[float]] = spec(None, gt=0)  # [m] beam: length of one swing


TASK_NAMES = ("none", "heading", "strike", "skill_selector", "traverse", "throw")  # none: pure imitation


@dataclass
class TaskCfg:
    """A task goal on top of imitation (conf/task/<name>.yaml); ``none`` is pure imitation."""

    name: str = spec(MISSING, choices=TASK_NAMES)


@dataclass
class WeightedTaskCfg(TaskCfg):
    """A task with a goal reward r_G: the keys every such task has."""

    imitation_weight: float = spec(MISSING, ge=0)  # w_I of r = (w_I r_I + w_G r_G) / (w_I + w_G)
    task_weight: float = spec(MISSING, ge=0)  # w_G


@dataclass
class VelocityGoalCfg(WeightedTaskCfg):
    """A goal to move along a ground direction d* at a speed v*: the keys the heading and traverse tasks share."""

    reward_scale: float = spec(MISSING, gt=0)  # the scale in r_G's exponent
    # r_G: vector exp(-scale |v - v* d*|^2) or the paper's exp(-scale max(0, v* - v . d*)^2)
    reward_form: str = spec(MISSING, choices=("vector", "paper"))
    velocity: str = spec(MISSING, choices=("com", "root"))  # whose planar velocity v is
    speed_reference: str = spec(MISSING, choices=("clip", "absolute"))  # speeds in units of the clips' speed, or m/s
    speed_min: float = spec(MISSING, ge=0)  # v* is drawn uniformly in [speed_min, speed_max]
    speed_max: float = spec(MISSING, ge=0)


@dataclass
class HeadingTaskCfg(VelocityGoalCfg):
    """Target heading (DeepMimic sec. 9; mimic.envs.tasks.heading)."""

    change_interval_min_s: float = spec(MISSING, gt=0)  # d* holds for a uniform time in [min, max] s ...
    change_interval_max_s: float = spec(MISSING, gt=0)
    max_turn_deg: float = spec(MISSING, ge=0)  # ... then turns by a uniform angle in +- this
    reset_heading_range_deg: float = spec(MISSING, ge=0)  # at reset d* = reference heading + uniform(+- this)
    metric_window_s: float = spec(MISSING, gt=0)  # [s] the metrics use the COM's mean velocity over this window ...
    metric_settle_s: float = spec(MISSING, gt=0)  # [s] ... from this long after each reset or direction change


@dataclass
class StrikeTaskCfg(WeightedTaskCfg):
    """Strike a target (DeepMimic sec. 9; mimic.envs.tasks.strike)."""

    effector: str = MISSING  # body of the character that strikes
    strike_time_s: Optional[float] = spec(MISSING, ge=0)  # [s] clip time of the strike (null: the effector's fastest)
    target_spread: float = spec(MISSING, ge=0)  # [m] the target is drawn in a ball this wide around the strike point
    min_height: float = spec(MISSING)  # [m] lowest target
    hit_radius: float = spec(MISSING, gt=0)  # [m] effector-to-target distance that counts as a hit
    distance_scale: float = spec(MISSING, gt=0)  # r_G = exp(-distance_scale |p_target - p_effector|^2) until hit


@dataclass
class SkillSelectorTaskCfg(WeightedTaskCfg):
    """One policy, several skills: the goal is a one-hot of the requested skill (mimic.envs.tasks.skill_selector).
    It has no goal reward of its own: its task_weight is 0."""

    # the request holds for a uniform time in [min, max] s, then switches to another skill (null: only the user
    # switches it)
    switch_interval_min_s: Optional[float] = spec(MISSING, gt=0)
    switch_interval_max_s: Optional[float] = spec(MISSING, gt=0)
    switch_phase: str = spec(MISSING, choices=("start", "match"))  # the new clip starts at phase 0, or the old one's


@dataclass
class TraverseTaskCfg(VelocityGoalCfg):
    """Terrain traversal (DeepMimic sec. 9): heading with d* along the terrain's path (mimic.envs.tasks.traverse);
    v* is drawn once per episode."""

    metric_window_s: float = spec(MISSING, gt=0)  # [s] the metrics use the COM's mean velocity over this window ...
    metric_settle_s: float = spec(MISSING, gt=0)  # [s] ... from this long after each reset


@dataclass
class ThrowTaskCfg(WeightedTaskCfg):
    """Throw a ball at a target (DeepMimic sec. 9; mimic.envs.tasks.throw). Needs a skill with ``throw:``; an
    imitation_weight of 0 trains on the goal reward only."""

    # r_G after the release: target exp(-distance_scale d^2), d the flight's closest approach to the target;
    # forward (study 004): 1 - exp(-max(0, distance thrown forward) / forward_scale). Before the release r_G = 0.
    reward_form: str = spec(MISSING, choices=("target", "forward"))
    distance_scale: float = spec(MISSING, gt=0)  # [1/m^2] in the target form's exponent
    forward_scale: float = spec(MISSING, gt=0)  # [m] in the forward form
    target_distance_min: float = spec(MISSING, ge=0)  # [m] the target lies this far from the clip's release point ...
    target_distance_max: float = spec(MISSING, ge=0)  # [m] ... (uniform in [min, max]) ...
    target_angle_deg: float = spec(MISSING, ge=0, le=180)  # ... within +- this of the clip's throw direction
    hit_radius: float = spec(MISSING, gt=0)  # [m] a landing this close to the target is a hit
    ball_radius: float = spec(MISSING, gt=0)  # [m]
    ball_mass: float = spec(MISSING, gt=0)  # [kg]


# Task name -> its schema, one per name of TASK_NAMES in its order. conf/task/<name>.yaml names its schema in its
# defaults list (/schema/task/<name>).
TASK_SCHEMAS: dict[str, type[TaskCfg]] = dict(zip(TASK_NAMES, (
    TaskCfg, HeadingTaskCfg, StrikeTaskCfg, SkillSelectorTaskCfg, TraverseTaskCfg, ThrowTaskCfg), strict=True))


@dataclass
class CompositeCfg:
    """Independently trained single-skill experts combined at run time by their values (conf/composite/<name>.yaml;
    mimic.algos.composite): p_i(s) = exp(V_i(s) / T) / sum_j exp(V_j(s) / T)."""

    experts: List[str] = MISSING  # run directories (their newest valid checkpoint) or checkpoint files
    root: Optional[str] = None  # directory the relative expert paths are under (null: the current directory)
    temperature: float = spec(MISSING, gt=0)  # T
    # argmax: the expert of the largest p_i acts; sample: one drawn from p each step; mix: sum_i p_i a_i
    selection: str = spec(MISSING, choices=("argmax", "sample", "mix"))


PUSH_DIRECTIONS = ("forward", "backward", "left", "right")  # in the character's heading frame
ROBUSTNESS_TESTS = ("push", "projectile")


@dataclass
class TrialTimingCfg:
    """When a robustness trial is perturbed and how long it is watched (conf/bench/robustness.yaml)."""

    watch_s: float = spec(MISSING, gt=0)  # a trial fell if the env terminates before this long after the perturbation
    settle_s: float = spec(MISSING, ge=0)  # looping clips: perturbed at a uniform time of one cycle after this
    phase_range: List[float] = spec(MISSING, ge=0, le=1)  # non-looping clips: perturbed at a uniform phase in here


@dataclass
class PushBenchCfg:
    """Pushes of DeepMimic's robustness test (sec. 10; scripts/bench_robustness.py): a force on the root body for
    ``duration_s``, raised level by level until the policy falls."""

    duration_s: float = spec(MISSING, gt=0)  # how long each push lasts (a whole number of policy steps)
    force_step: float = spec(MISSING, gt=0)  # N: the levels are force_step, 2 force_step, ... up to max_force
    max_force: float = spec(MISSING, gt=0)  # N
    directions: List[str] = spec(MISSING, choices=PUSH_DIRECTIONS)  # each searched on its own
    trials: int = spec(MISSING, ge=1)  # per level and direction, each at its own (seeded) push time
    survive_fraction: float = spec(MISSING, gt=0, le=1)  # a level is survived when this share of its trials is


@dataclass
class ProjectileBenchCfg:
    """Balls thrown at the character (DeepMimic sec. 10; mimic.envs.projectile): the share of hits survived."""

    radius: float = spec(MISSING, gt=0)  # m
    mass: float = spec(MISSING, gt=0)  # kg
    speeds: List[float] = spec(MISSING, gt=0)  # m/s, horizontal: one row of the table each
    distance: float = spec(MISSING, gt=0)  # m from the aimed body, horizontally, at the throw
    aim_body: str = MISSING  # body of the character the balls are aimed at
    azimuth_range_deg: List[float] = MISSING  # heading frame, 0 = from the front, 90 = from the left: drawn in here
    trials: int = spec(MISSING, ge=1)  # per speed, each at its own (seeded) time and direction


@dataclass
class RobustnessCfg:
    """scripts/bench_robustness.py: how a trained policy is perturbed and judged (conf/bench/robustness.yaml)."""

    tests: List[str] = spec(MISSING, choices=ROBUSTNESS_TESTS)  # which perturbations to run
    timing: TrialTimingCfg = field(default_factory=TrialTimingCfg)
    push: PushBenchCfg = field(default_factory=PushBenchCfg)
    projectile: ProjectileBenchCfg = field(default_factory=ProjectileBenchCfg)
    max_envs: int = spec(MISSING, ge=1)  # envs stepped together: trials x jobs per round
    seed: int = MISSING  # draws the trials' times (the same for every level and direction) and throw directions


@dataclass
class Config:
    env: EnvCfg = field(default_factory=EnvCfg)
    algo: PPOCfg = field(default_factory=PPOCfg)
    train: TrainCfg = field(default_factory=TrainCfg)
    # The groups are null until a group option fills them (a config made from this schema alone, as the toy-env
    # tests make, has none).
    character: Optional[CharacterCfg] = None
    skill: Optional[SkillCfg] = None
    task: Optional[TaskCfg] = None
    reward: Optional[RewardCfg] = None
    terrain: Optional[TerrainCfg] = None  # null: flat (a run saved before terrains existed)
    seed: int = 0  # seeds the networks, the envs (seed + rank) and the evaluation envs (seed + 1)
    resume: Optional[str] = None  # run directory or checkpoint file to continue from
    run_dir: Optional[str] = None  # null: Hydra's output directory (or the resumed run's directory)
