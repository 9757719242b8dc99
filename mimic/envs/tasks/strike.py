"""Strike a target (DeepMimic sec. 9: a spin kick or a punch that hits a target placed at random).

Each episode places a target near where the clip's own strike lands: the named effector body's position at the
clip's strike time (by default the moment that body moves fastest), plus an offset drawn uniformly inside a
ball of radius ``target_spread`` (its height kept at least ``min_height``). The target is a point in the env's
frame, not a simulated body, so it never collides with the character. It is hit once the effector's origin
comes within ``hit_radius`` of it; it then stays hit until the episode ends.

Task reward  r_G = 1 once the target is hit, otherwise exp(-distance_scale * |p_target - p_effector|^2).
Goal observation (4): the target relative to the root in the character's heading frame (3), and the hit flag.
Metrics (evaluation, read at each episode's end): ``target_hit`` (1 if hit: its mean is the hit rate) and
``strike_distance`` (the closest the effector came, m).
In a video: the target as a sphere of radius ``hit_radius``, red until hit and green after; the caption gives the
effector's distance to it.
"""

from __future__ import annotations

import torch

from mimic.config import EnvCfg, StrikeTaskCfg
from mimic.envs.observations import target_flag_observation
from mimic.envs.tasks.base import restore_tensors, saved_tensors
from mimic.markers import HIT_RGBA, TARGET_RGBA, Marker
from mimic.motion.state import CharacterState

__all__ = ["StrikeTask", "strike_reward", "strike_goal_observation", "clip_strike_point"]


def strike_reward(effector_pos: torch.Tensor, target_pos: torch.Tensor, hit: torch.Tensor,
                  distance_scale: float) -> torch.Tensor:
    """[N] r_G: 1 where ``hit`` [N], else exp(-distance_scale |target - effector|^2) for positions [N, 3]."""
    near = torch.exp(-distance_scale * (target_pos - effector_pos).square().sum(-1))
    return torch.where(hit, torch.ones_like(near), near)


def strike_goal_observation(state: CharacterState, target_pos: torch.Tensor, hit: torch.Tensor) -> torch.Tensor:
    """[N, 4]: the target minus the root position, rotated into the character's heading frame, then the hit
    flag (0 / 1)."""
    return target_flag_observation(state, target_pos, hit)


def clip_strike_point(library, effector: int, clip: int = 0, strike_time_s: float | None = None,
                      samples: int = 512) -> tuple[torch.Tensor, float]:
    """The effector body's position [3] in the clip's own frame at ``strike_time_s`` (None: the sampled time at
    which that body moves fastest), and that time."""
    duration = float(library.durations[clip])
    device = library.device
    if strike_time_s is None:
        times = torch.linspace(0.0, duration, samples, dtype=torch.float64, device=device)
        ref = library.sample(torch.full((samples,), clip, dtype=torch.long, device=device), times)
        strike_time_s = float(times[int(torch.argmax(ref.body_lin_vel[:, effector].norm(dim=-1)))])
    elif not 0.0 <= strike_time_s <= duration:
        raise ValueError(f"task.strike_time_s={strike_time_s} lies outside the clip (0 .. {duration:.3f} s)")
    ref = library.sample(torch.tensor([clip], device=device),
                         torch.tensor([strike_time_s], dtype=torch.float64, device=device))
    return ref.body_pos[0, effector].float(), strike_time_s


class StrikeTask:
    """Per-env target and hit flag, on the env's device (see the module docstring)."""

    goal_dim = 4
    metric_names = ("target_hit", "strike_distance")
    final_metric_names = ("target_hit", "strike_distance")  # read at the episode's end, not averaged over steps

    def __init__(self, num_envs: int, device: str | torch.device, effector: int, center: torch.Tensor, *,
                 target_spread: float, min_height: float, hit_radius: float, distance_scale: float):
        # The bounds of each value are its schema's (mimic.config.StrikeTaskCfg).
        self.num_envs, self.device, self.effector = num_envs, torch.device(device), int(effector)
        self.center = torch.as_tensor(center, dtype=torch.float32, device=self.device).reshape(3)
        self.target_spread, self.min_height = float(target_spread), float(min_height)
        self.hit_radius, self.distance_scale = float(hit_radius), float(distance_scale)
        self.target_pos = self.center.expand(num_envs, 3).clone()  # env frame, m
        self.hit = torch.zeros(num_envs, dtype=torch.bool, device=self.device)
        self.closest = torch.full((num_envs,), float("inf"), device=self.device)  # m, this episode

    @classmethod
    def from_config(cls, cfg: StrikeTaskCfg, character, env_cfg: EnvCfg, library=None,
                    terrain=None) -> StrikeTask:
        """From ``conf/task/strike.yaml``: the effector is a body name of the character; the target's centre is
        that body's position in the skill's first clip at ``strike_time_s`` (null: its fastest moment). The
        target does not depend on the ``terrain``."""
        if library is None:
            raise ValueError("task strike: the target is placed from the clip, so it needs the motion library")
        effector = character.body_index(cfg.effector)
        center, _ = clip_strike_point(library, effector, strike_time_s=cfg.strike_time_s)
        return cls(env_cfg.num_envs, env_cfg.device, effector, center, target_spread=cfg.target_spread,
                   min_height=cfg.min_height, hit_radius=cfg.hit_radius, distance_scale=cfg.distance_scale)

    # ------------------------------------------------------------------ Task protocol
    def reset(self, env_ids: torch.Tensor, ref: CharacterState, rng: torch.Generator) -> None:
        k = env_ids.numel()
        if k == 0:
            return
        # Uniform in the ball: a normal direction, radius spread * u^(1/3).
        direction = torch.randn(k, 3, generator=rng, device=self.device)
        direction = direction / direction.norm(dim=-1, keepdim=True).clamp_min(1e-9)
        radius = self.target_spread * torch.rand(k, 1, generator=rng, device=self.device).pow(1.0 / 3.0)
        target = self.center + direction * radius
        target[:, 2] = target[:, 2].clamp_min(self.min_height)
        self.target_pos[env_ids] = target
        self.hit[env_ids] = False
        self.closest[env_ids] = float("inf")

    def _effector_pos(self, state: CharacterState) -> torch.Tensor:
        return state.body_pos[:, self.effector]

    def observe(self, state: CharacterState) -> torch.Tensor:
        return strike_goal_observation(state, self.target_pos, self.hit)

    def reward(self, state: CharacterState) -> torch.Tensor:
        """r_G of this step; a step that brings the effector within ``hit_radius`` already counts as a hit."""
        self._update_hit(state)
        return strike_reward(self._effector_pos(state), self.target_pos, self.hit, self.distance_scale)

    def _update_hit(self, state: CharacterState) -> None:
        distance = (self._effector_pos(state) - self.target_pos.to(state.body_pos.dtype)).norm(dim=-1)
        self.closest = torch.minimum(self.closest, distance.to(self.closest.dtype))
        self.hit = self.hit | (distance < self.hit_radius)

    def step(self, state: CharacterState, rng: torch.Generator) -> None:
        """The target does not move."""

    def goal_markers(self, state: CharacterState, env_id: int, ground: float) -> list[Marker]:
        """Env ``env_id``'s target: a sphere of the hit radius, coloured by its hit flag (module docstring)."""
        rgba = HIT_RGBA if bool(self.hit[env_id]) else TARGET_RGBA
        return [Marker("sphere", tuple(self.target_pos[env_id].tolist()), self.hit_radius, rgba)]

    def goal_caption(self, state: CharacterState, env_id: int) -> str:
        distance = float((self._effector_pos(state)[env_id] - self.target_pos[env_id].to(state.body_pos)).norm())
        return f"target {distance:.2f} m away" + (" | hit" if bool(self.hit[env_id]) else "")

    _RESUME_KEYS = ("target_pos", "hit", "closest")

    def get_resume_state(self) -> dict[str, torch.Tensor]:
        return saved_tensors(self, self._RESUME_KEYS)

    def set_resume_state(self, state: dict[str, torch.Tensor]) -> None:
        restore_tensors(self, self._RESUME_KEYS, state, "strike task")

    def metrics(self, state: CharacterState) -> dict[str, torch.Tensor]:
        """``target_hit`` [N] 0/1 and ``strike_distance`` [N], the closest approach so far (m)."""
        return {"target_hit": self.hit.float(), "strike_distance": self.closest.clone()}
