"""Target heading (DeepMimic sec. 9): move along a desired ground direction d* at a target speed v*.

Task reward, with v the planar (xy) velocity of the character's centre of mass (the paper's) or of its root:
- ``paper``:  r_G = exp(-scale * max(0, v* - v . d*)^2): falling short of v* along d* is penalized; going faster,
  or sideways, is not. At v = v* a heading error of 20 deg still scores 0.991 (10 deg: 0.9994), so a policy
  gains almost nothing by turning the last 20-30 deg (scripts/probe_heading.py; the creatures' 17-25 deg errors
  in benchmarks/GPU.md).
- ``vector``: r_G = exp(-scale * |v - v* d*|^2): the whole velocity error, so a heading error of 10 deg at v* =
  1 m/s costs 7% of r_G and 20 deg 26%, and going faster than v* costs as much as going slower.
Goal observation (3): [cos, sin] of d*'s angle relative to the character's heading, then v*.

Metrics (evaluation): the heading error and the speed along d* of the COM's mean velocity over the last
``metric_window_s``, only from ``metric_settle_s`` after each reset or direction change (NaN before, which the
evaluation skips): a gait sways from side to side within a stride (the T-Rex root's instantaneous velocity is
8 deg off its path on average when it walks straight), and a turn takes time.

In a video (``goal_markers``): an arrow on the ground from under the root along d*, as long as the path of
``ARROW_SECONDS`` at v*; the caption gives v* and the speed along d* that the reward sees.

Goal dynamics, per env and batched: at reset d* starts at the reference root's heading plus a uniform offset in
+-``reset_heading_range``, so the clip and the task agree at first; then, after a hold time drawn uniformly in
[``change_interval_min_s``, ``change_interval_max_s``], d* turns by a uniform angle in +-``max_turn`` (180 deg
makes the new direction uniform on the circle, independent of the old) and v* is drawn again uniformly in
[``speed_min``, ``speed_max``]. Every draw comes from the generator the env passes in, and every step draws for all
envs at once (kept only where a change is due) so the GPU never waits on the host to learn how many changed.
"""

from __future__ import annotations

import math

import torch

from mimic.config import EnvCfg, HeadingTaskCfg
from mimic.envs.tasks.base import restore_tensors, saved_tensors
from mimic.markers import DIRECTION_RGBA, GROUND_LIFT, Marker
from mimic.motion.rotations import heading_angle
from mimic.motion.state import CharacterState

__all__ = ["HeadingTask", "heading_reward", "heading_goal_observation", "planar_heading_metrics"]

# Below this planar speed the velocity has no usable direction; the heading error then uses the facing direction.
_STANDING_SPEED = 1e-6

# The video's d* arrow: the ground path of this long at v* (1 m/s -> 1.5 m), this thick.
ARROW_SECONDS = 1.5  # s
ARROW_RADIUS = 0.04  # m


def _direction(angle: torch.Tensor) -> torch.Tensor:
    """[N, 2] unit ground vectors of yaw angles [N]."""
    return torch.stack([torch.cos(angle), torch.sin(angle)], dim=-1)


def _wrap(angle: torch.Tensor) -> torch.Tensor:
    """Angles to (-pi, pi]."""
    return torch.atan2(torch.sin(angle), torch.cos(angle))


def heading_reward(velocity: torch.Tensor, target_angle: torch.Tensor, target_speed: torch.Tensor,
                   scale: float = 2.5, form: str = "paper") -> torch.Tensor:
    """[N] r_G for world velocities [N, 3] (only xy counts) and world yaw angles [N]: ``paper``
    exp(-scale * max(0, v* - v_xy . d*)^2), ``vector`` exp(-scale * |v_xy - v* d*|^2)."""
    d = _direction(target_angle).to(velocity.dtype)
    v_star = target_speed.to(velocity.dtype)
    if form == "paper":
        shortfall = (v_star - (velocity[:, :2] * d).sum(-1)).clamp_min(0.0)
        return torch.exp(-scale * shortfall.square())
    if form == "vector":
        return torch.exp(-scale * (velocity[:, :2] - v_star[:, None] * d).square().sum(-1))
    raise ValueError(f"task.reward_form must be 'paper' or 'vector', got {form!r}")


def heading_goal_observation(root_rot: torch.Tensor, target_angle: torch.Tensor,
                             target_speed: torch.Tensor) -> torch.Tensor:
    """[N, 3] = [cos, sin of (target yaw - character heading), v*]: d* in the heading frame, and the speed."""
    relative = target_angle.to(root_rot.dtype) - heading_angle(root_rot)
    return torch.cat([_direction(relative), target_speed.to(root_rot.dtype).unsqueeze(-1)], dim=-1)


def planar_heading_metrics(velocity: torch.Tensor, root_rot: torch.Tensor, target_angle: torch.Tensor,
                           target_speed: torch.Tensor) -> dict[str, torch.Tensor]:
    """``heading_error_deg`` [N]: unsigned angle in [0, 180] between the planar velocity ([N, 2] or [N, 3], xy
    used) and d* (the facing direction stands in for a character with no planar velocity); ``speed`` [N]: planar
    velocity along d*, m/s (negative when moving away from d*); ``speed_error`` [N]: |speed - v*|, m/s."""
    v = velocity[:, :2]
    d = _direction(target_angle).to(v.dtype)
    along = (v * d).sum(-1)
    across = v[:, 0] * d[:, 1] - v[:, 1] * d[:, 0]
    moving_error = torch.atan2(across.abs(), along)
    facing_error = _wrap(target_angle.to(v.dtype) - heading_angle(root_rot).to(v.dtype)).abs()
    standing = v.norm(dim=-1) < _STANDING_SPEED
    return {"heading_error_deg": torch.rad2deg(torch.where(standing, facing_error, moving_error)), "speed": along,
            "speed_error": (along - target_speed.to(v.dtype)).abs()}


class HeadingTask:
    """Per-env target direction and speed, on the env's device (see the module docstring)."""

    goal_dim = 3
    metric_names = ("heading_error_deg", "speed", "speed_error")

    def __init__(self, num_envs: int, device: str | torch.device, policy_hz: float, *, speed_min: float,
                 speed_max: float, change_interval_min_s: float, change_interval_max_s: float,
                 max_turn_deg: float, reset_heading_range_deg: float, reward_scale: float, reward_form: str,
                 velocity: str, metric_window_s: float, metric_settle_s: float):
        # The bounds and choices of each value are its schema's (mimic.config.HeadingTaskCfg); the order of pairs
        # is checked here.
        if not 0.0 <= speed_min <= speed_max:
            raise ValueError(f"task: need 0 <= speed_min <= speed_max, got {speed_min}, {speed_max}")
        if not 0.0 < change_interval_min_s <= change_interval_max_s:
            raise ValueError("task: need 0 < change_interval_min_s <= change_interval_max_s, got "
                             f"{change_interval_min_s}, {change_interval_max_s}")
        if not 0.0 < metric_window_s <= metric_settle_s:
            raise ValueError("task: need 0 < metric_window_s <= metric_settle_s (the window must not reach back "
                             f"past a direction change), got {metric_window_s}, {metric_settle_s}")
        self.num_envs, self.device, self.policy_hz = num_envs, torch.device(device), float(policy_hz)
        self.speed_min, self.speed_max = float(speed_min), float(speed_max)
        # Hold times in whole policy steps; at least one so a direction always lasts a step.
        self.interval_min_steps = max(1, int(round(change_interval_min_s * self.policy_hz)))
        self.interval_max_steps = max(self.interval_min_steps, int(round(change_interval_max_s * self.policy_hz)))
        self.max_turn = math.radians(max_turn_deg)
        self.reset_range = math.radians(reset_heading_range_deg)
        self.reward_scale, self.reward_form, self.velocity = float(reward_scale), reward_form, velocity
        self.window_steps = max(1, int(round(metric_window_s * self.policy_hz)))
        self.settle_steps = max(self.window_steps, int(round(metric_settle_s * self.policy_hz)))

        self.target_angle = torch.zeros(num_envs, device=self.device)  # world yaw of d*, (-pi, pi]
        self.target_speed = torch.full((num_envs,), self.speed_min, device=self.device)  # v*, m/s
        self.steps_to_change = torch.full((num_envs,), self.interval_max_steps, dtype=torch.long, device=self.device)
        # For the metrics: steps since the last reset or direction change, and the COM's ground positions of the
        # last window_steps + 1 steps (a ring, row ``step_count % (window_steps + 1)`` written last).
        self.steps_since_change = torch.zeros(num_envs, dtype=torch.long, device=self.device)
        self.com_history = torch.zeros(self.window_steps + 1, num_envs, 2, device=self.device)
        self.history_step = torch.zeros((), dtype=torch.long, device=self.device)

    @classmethod
    def from_config(cls, cfg: HeadingTaskCfg, character, env_cfg: EnvCfg, library=None,
                    terrain=None) -> HeadingTask:
        """From ``conf/task/heading.yaml`` and the env's num_envs, device and policy_hz. With ``speed_reference:
        clip`` the speeds are fractions of the skill's clips' mean ground speed (``library.mean_planar_speed``,
        averaged over its clips), so a T-Rex (0.7 m/s) is not asked to walk at 1 m/s. The goals do not depend
        on the ``terrain``."""
        speed_unit = 1.0
        if cfg.speed_reference == "clip":
            if library is None:
                raise ValueError("task heading: speed_reference=clip needs the motion library")
            speed_unit = float(library.mean_planar_speed.mean())
            if speed_unit < 0.05:
                raise ValueError(f"task heading: speed_reference=clip, but the skill's clips move {speed_unit:.3f} "
                                 "m/s over the ground; give speed_min/speed_max in m/s (task.speed_reference=absolute)")
        return cls(env_cfg.num_envs, env_cfg.device, env_cfg.policy_hz, speed_min=cfg.speed_min * speed_unit,
                   speed_max=cfg.speed_max * speed_unit, change_interval_min_s=cfg.change_interval_min_s,
                   change_interval_max_s=cfg.change_interval_max_s, max_turn_deg=cfg.max_turn_deg,
                   reset_heading_range_deg=cfg.reset_heading_range_deg, reward_scale=cfg.reward_scale,
                   reward_form=cfg.reward_form, velocity=cfg.velocity, metric_window_s=cfg.metric_window_s,
                   metric_settle_s=cfg.metric_settle_s)

    # ------------------------------------------------------------------ sampling
    def _uniform(self, k: int, low: float, high: float, rng: torch.Generator) -> torch.Tensor:
        return low + (high - low) * torch.rand(k, generator=rng, device=self.device)

    def _hold_steps(self, k: int, rng: torch.Generator) -> torch.Tensor:
        return torch.randint(self.interval_min_steps, self.interval_max_steps + 1, (k,), generator=rng,
                             device=self.device)

    # ------------------------------------------------------------------ Task protocol
    def reset(self, env_ids: torch.Tensor, ref: CharacterState, rng: torch.Generator) -> None:
        k = env_ids.numel()
        if k == 0:
            return
        start = heading_angle(ref.root_rot).to(self.target_angle.dtype)
        offset = self._uniform(k, -self.reset_range, self.reset_range, rng)
        self.target_angle[env_ids] = _wrap(start + offset)
        self.target_speed[env_ids] = self._uniform(k, self.speed_min, self.speed_max, rng)
        self.steps_to_change[env_ids] = self._hold_steps(k, rng)
        self.steps_since_change[env_ids] = 0

    def _velocity(self, state: CharacterState) -> torch.Tensor:
        return state.com_vel if self.velocity == "com" else state.root_lin_vel

    def observe(self, state: CharacterState) -> torch.Tensor:
        return heading_goal_observation(state.root_rot, self.target_angle, self.target_speed)

    def reward(self, state: CharacterState) -> torch.Tensor:
        return heading_reward(self._velocity(state), self.target_angle, self.target_speed, self.reward_scale,
                              self.reward_form)

    def step(self, state: CharacterState, rng: torch.Generator) -> None:
        n = self.num_envs
        self.steps_to_change -= 1
        due = self.steps_to_change <= 0
        turned = _wrap(self.target_angle + self._uniform(n, -self.max_turn, self.max_turn, rng))
        self.target_angle = torch.where(due, turned, self.target_angle)
        self.target_speed = torch.where(due, self._uniform(n, self.speed_min, self.speed_max, rng), self.target_speed)
        self.steps_to_change = torch.where(due, self._hold_steps(n, rng), self.steps_to_change)
        self.steps_since_change = torch.where(due, torch.zeros_like(self.steps_since_change),
                                              self.steps_since_change + 1)
        self.history_step += 1
        row = self.history_step % self.com_history.shape[0]
        self.com_history.index_copy_(0, row.reshape(1), state.com_pos[None, :, :2].to(self.com_history.dtype))

    def goal_markers(self, state: CharacterState, env_id: int, ground: float) -> list[Marker]:
        """The d* arrow of env ``env_id``, on the ``ground`` under its root (module docstring)."""
        x, y = (float(v) for v in state.root_pos[env_id, :2])
        angle, length = float(self.target_angle[env_id]), ARROW_SECONDS * float(self.target_speed[env_id])
        z = ground + GROUND_LIFT
        tip = (x + length * math.cos(angle), y + length * math.sin(angle), z)
        return [Marker("arrow", (x, y, z), ARROW_RADIUS, DIRECTION_RGBA, tip=tip)]

    def goal_caption(self, state: CharacterState, env_id: int) -> str:
        """v* and the planar speed along d* (of the velocity the reward reads) of env ``env_id``."""
        angle = float(self.target_angle[env_id])
        vx, vy = (float(v) for v in self._velocity(state)[env_id, :2])
        along = vx * math.cos(angle) + vy * math.sin(angle)
        return f"v* {float(self.target_speed[env_id]):.2f} m/s | along d* {along:.2f} m/s"

    _RESUME_KEYS = ("target_angle", "target_speed", "steps_to_change")

    def get_resume_state(self) -> dict[str, torch.Tensor]:
        return saved_tensors(self, self._RESUME_KEYS)

    def set_resume_state(self, state: dict[str, torch.Tensor]) -> None:
        restore_tensors(self, self._RESUME_KEYS, state, "heading task")
        # The metrics' window restarts: it would hold positions the checkpoint did not keep.
        self.steps_since_change = torch.zeros_like(self.steps_since_change)

    def metrics(self, state: CharacterState) -> dict[str, torch.Tensor]:
        """Per-env evaluation numbers, each [N] float: ``planar_heading_metrics`` of the COM's mean velocity over
        the last ``window_steps``; NaN for envs less than ``settle_steps`` past a reset or direction change."""
        rows = self.com_history.shape[0]
        oldest = self.com_history[(self.history_step + 1) % rows]
        mean_velocity = (state.com_pos[:, :2].to(oldest.dtype) - oldest) * (self.policy_hz / self.window_steps)
        out = planar_heading_metrics(mean_velocity, state.root_rot, self.target_angle, self.target_speed)
        settled = self.steps_since_change >= self.settle_steps
        return {key: torch.where(settled, value, torch.full_like(value, float("nan"))) for key, value in out.items()}
