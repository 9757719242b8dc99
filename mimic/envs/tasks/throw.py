"""Throw a ball at a target (DeepMimic sec. 9's baseball pitch; study 004, "Learning to Throw as a Humanoid").

The ball is a simulated body in every env (mimic.envs.sim.ball: a free sphere that collides with the ground only,
never with a character). It is held in the skill's hand (``skill.throw``) until the clip's release time and then
flies under physics, let go with the velocity of the point of the hand that holds it.

Holding: after every policy step the ball is written back onto its hold point (the hand's pose and the velocity
of that point of the hand), instead of a weld constraint inside the substeps. The ball touches nothing but the
ground, so what it does inside a step changes nothing else; and what the task reads, at the end of each step, is
exact: the ball sits on its hold point, and at the release it has that point's velocity. In between, the
simulated ball drifts from the hand (free fall over one 1/30 s step: 5 mm, plus the hand's acceleration times
dt^2 / 2); that drift is overwritten, never read. The one approximation is the release moment: the first policy
step that ends at or after ``release_time_s`` (up to one step, 33 ms, late). A weld inside the substeps would let
the ball's weight pull on the hand and need a per-substep release inside the CUDA graph, for no gain in what the
task measures.

Flight: landing is where the ball's centre comes down to its radius above the ground (the ground is flat, z = 0).
Each step in flight the ballistic continuation of the simulated state (position, velocity, gravity; MuJoCo has no
air drag) predicts the landing point and the flight's closest approach to the target; the ball has landed once
that prediction said it would within the step, or it is at the ground or touches it. The landing point is then the
last prediction made in free flight, so an episode that ends with the ball in the air still has its landing.

Task reward (0 before the release), paid every step after it so the release's consequences are paid at once:
- ``target``: r_G = exp(-distance_scale d^2), d the closest approach of the flight to the target so far,
  completed by its predicted continuation. The policy's throw is decided at the release; with gamma = 0.95 at
  30 Hz the credit horizon is ~0.7 s, shorter than a flight (~1 s), so paying the running minimum of the
  simulated positions alone would pay most of it a second after the decision, and paying once at landing would be
  a single sparse step. The prediction is exact while the ball flies freely (tests/test_throw.py compares the
  simulated ball with the parabola), so it changes when the reward is paid, not what.
- ``forward`` (study 004's "ball distance thrown forward"): r_G = 1 - exp(-max(0, f) / forward_scale), f the
  landing point's distance from the release point along the clip's throw direction.

Targets: at each reset, on the ground (centre height = the ball's radius, so a landing's distance to it is the
ground distance) at a distance uniform in [``target_distance_min``, ``target_distance_max``] from the clip's own
release point, within +-``target_angle_deg`` of the clip's throw direction (its hand's horizontal velocity at the
release). An episode started past the release (RSI) starts with the reference's ball: its throw flown
ballistically to that time, or resting where it landed.

Goal observation (4): the target minus the root position in the character's heading frame (3), and whether the
ball has been released (0 / 1).
Metrics (evaluation, read at each episode's end): ``landing_error`` (m, ground distance from the landing point to
the target; a ball never released counts from where it is), ``target_hit`` (landing_error < ``hit_radius``: its
mean is the hit rate) and ``throw_distance`` (m, ground distance from the release point to the landing point, 0
if never released).

In a video: the target as a disc of radius ``hit_radius`` on the ground (red, green once the ball has landed on
it) and the simulated ball (no part of the character's coordinates that a video replays), drawn at least
``BALL_MARKER_RADIUS`` big so that it shows from as far as the camera backs off to show the target; the caption
says where the ball is.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import torch

from mimic.config import EnvCfg, SkillCfg, ThrowTaskCfg
from mimic.envs.observations import target_flag_observation
from mimic.envs.sim.ball import Ball
from mimic.envs.tasks.base import restore_tensors, saved_tensors
from mimic.errors import ConfigError
from mimic.markers import BALL_RGBA, GROUND_LIFT, HIT_RGBA, TARGET_RGBA, Marker
from mimic.motion.rotations import quat_rotate
from mimic.motion.state import CharacterState

__all__ = ["ThrowTask", "ballistic_landing", "flight_closest_approach", "hold_point", "throw_goal_observation",
           "throw_reward"]

# A video draws the ball at least this big: a 3.7 cm baseball is a pixel from ~15 m, where the camera shows the target.
BALL_MARKER_RADIUS = 0.07  # m

# The first policy step whose end is this close below the release time still releases (float clock round-off).
_TIME_TOLERANCE = 1e-6


def ballistic_landing(pos: torch.Tensor, vel: torch.Tensor, g: float, height: float
                      ) -> tuple[torch.Tensor, torch.Tensor]:
    """(time [N] >= 0, point [N, 3]) at which a body at ``pos`` [N, 3] moving at ``vel`` [N, 3] under gravity ``g``
    [m/s^2] along -z comes down to z = ``height``; one already below it lands at once (time 0), one at it when it
    is not moving up."""
    if g <= 0.0:
        raise ValueError(f"gravity must pull down (-z), got g = {g}")
    vz, above = vel[:, 2], pos[:, 2] - height
    time = ((vz + torch.sqrt((vz.square() + 2.0 * g * above).clamp_min(0.0))) / g).clamp_min(0.0)
    time = torch.where(above >= 0.0, time, torch.zeros_like(time))
    return time, ballistic_position(pos, vel, g, time)


def ballistic_position(pos: torch.Tensor, vel: torch.Tensor, g: float, time: torch.Tensor) -> torch.Tensor:
    """[N, 3] position after ``time`` [N] (or [N, K] -> [N, K, 3]) of free flight from ``pos``, ``vel`` [N, 3]
    under gravity ``g`` along -z."""
    if time.dim() == 2:
        pos, vel = pos[:, None], vel[:, None]
    out = pos + vel * time[..., None]
    out[..., 2] -= 0.5 * g * time.square()
    return out


def ballistic_velocity(vel: torch.Tensor, g: float, time: torch.Tensor) -> torch.Tensor:
    """[N, 3] velocity after ``time`` [N] of free flight from ``vel`` [N, 3] under gravity ``g`` along -z."""
    out = vel.clone()
    out[:, 2] -= g * time
    return out


def flight_closest_approach(pos: torch.Tensor, vel: torch.Tensor, target: torch.Tensor, g: float,
                            duration: torch.Tensor, samples: int = 32, refinements: int = 4) -> torch.Tensor:
    """[N] smallest distance between ``target`` [N, 3] and the free flight from ``pos``, ``vel`` [N, 3] under
    gravity ``g`` along -z over [0, ``duration``] [N] s: the best of ``samples`` evenly spaced times, refined by
    Newton steps on the squared distance's slope (kept inside the flight), and never worse than the best sample."""
    u = torch.linspace(0.0, 1.0, samples, dtype=pos.dtype, device=pos.device)
    times = duration[:, None] * u  # [N, K]
    gap = ballistic_position(pos, vel, g, times) - target[:, None]  # [N, K, 3]
    sampled = gap.square().sum(-1)
    best = sampled.argmin(-1, keepdim=True)
    t = times.gather(1, best)[:, 0]
    for _ in range(refinements):
        d = ballistic_position(pos, vel, g, t) - target
        v = ballistic_velocity(vel, g, t)
        slope = (d * v).sum(-1)  # half the derivative of |d|^2
        curvature = (v.square().sum(-1) - g * d[:, 2]).clamp_min(1e-6)
        t = torch.minimum((t - slope / curvature).clamp_min(0.0), duration)
    refined = (ballistic_position(pos, vel, g, t) - target).square().sum(-1)
    return torch.minimum(refined, sampled.gather(1, best)[:, 0]).sqrt()


def hold_point(state: CharacterState, hand: int, offset: torch.Tensor, hand_com: torch.Tensor
               ) -> tuple[torch.Tensor, torch.Tensor]:
    """(position [N, 3], velocity [N, 3]) of the point ``offset`` [3] of body ``hand`` (in its frame), whose centre
    of mass is at ``hand_com`` [3] in its frame: v = v_com + w x (p - p_com)."""
    rot = state.body_rot[:, hand]
    origin = state.body_pos[:, hand]
    point = origin + quat_rotate(rot, offset.to(origin).expand_as(origin))
    com = origin + quat_rotate(rot, hand_com.to(origin).expand_as(origin))
    vel = state.body_lin_vel[:, hand] + torch.linalg.cross(state.body_ang_vel[:, hand], point - com)
    return point, vel


def throw_goal_observation(state: CharacterState, target_pos: torch.Tensor, released: torch.Tensor) -> torch.Tensor:
    """[N, 4]: the target minus the root position, rotated into the character's heading frame, then the released
    flag (0 / 1)."""
    return target_flag_observation(state, target_pos, released)


def throw_reward(form: str, released: torch.Tensor, approach: torch.Tensor, forward: torch.Tensor,
                 distance_scale: float, forward_scale: float) -> torch.Tensor:
    """[N] r_G: 0 where not ``released``; else ``target`` exp(-distance_scale approach^2) ([N] m) or ``forward``
    1 - exp(-max(0, forward) / forward_scale) ([N] m)."""
    if form == "target":
        paid = torch.exp(-distance_scale * approach.square())
    elif form == "forward":
        paid = 1.0 - torch.exp(-forward.clamp_min(0.0) / forward_scale)
    else:
        raise ValueError(f"task.reward_form must be 'target' or 'forward', got {form!r}")
    return torch.where(released, paid, torch.zeros_like(paid))


def _direction(yaw: torch.Tensor) -> torch.Tensor:
    return torch.stack([torch.cos(yaw), torch.sin(yaw)], dim=-1)


class ThrowTask:
    """Per-env target, ball hold / release and flight bookkeeping (see the module docstring). The env adds
    :attr:`ball` to its simulation and calls :meth:`attach` with the simulator and its clip clock before the first
    reset."""

    goal_dim = 4
    metric_names = ("landing_error", "target_hit", "throw_distance")
    final_metric_names = metric_names  # read at the episode's end, not averaged over its steps

    def __init__(self, num_envs: int, device: str | torch.device, policy_hz: float, *, ball: Ball, hand: int,
                 hand_com: torch.Tensor, hold_offset, release_time_s: float, release_pos: torch.Tensor,
                 release_vel: torch.Tensor, reward_form: str, distance_scale: float, forward_scale: float,
                 target_distance_min: float, target_distance_max: float, target_angle_deg: float,
                 hit_radius: float):
        # The bounds and choices of each value are its schema's (mimic.config.ThrowTaskCfg); pairs are checked here.
        if not target_distance_min <= target_distance_max:
            raise ValueError(f"task: need target_distance_min <= target_distance_max, got {target_distance_min}, "
                             f"{target_distance_max}")
        release_vel = torch.as_tensor(release_vel, dtype=torch.float32)
        if float(release_vel[:2].norm()) < 1e-3:
            raise ValueError("task throw: the clip's hand does not move horizontally at skill.throw.release_time_s, "
                             "so it gives no throw direction")
        self.num_envs, self.device, self.policy_dt = num_envs, torch.device(device), 1.0 / float(policy_hz)
        self.ball, self.hand, self.release_time_s = ball, int(hand), float(release_time_s)
        self.hand_com = torch.as_tensor(hand_com, dtype=torch.float32, device=self.device)
        self.hold_offset = torch.as_tensor(hold_offset, dtype=torch.float32, device=self.device).reshape(3)
        self.reward_form, self.distance_scale, self.forward_scale = reward_form, distance_scale, forward_scale
        self.target_distance = (float(target_distance_min), float(target_distance_max))
        self.target_angle = math.radians(target_angle_deg)
        self.hit_radius = float(hit_radius)
        # The clip's own throw: where and how its hand lets go.
        self.reference_release = (torch.as_tensor(release_pos, dtype=torch.float32, device=self.device).reshape(3),
                                  release_vel.to(self.device).reshape(3))
        self.throw_yaw = math.atan2(float(release_vel[1]), float(release_vel[0]))
        self.throw_direction = torch.tensor([math.cos(self.throw_yaw), math.sin(self.throw_yaw)], device=self.device)
        self.sim = None
        self.clock: Callable[[], torch.Tensor] | None = None

        n, dev = num_envs, self.device
        self.target_pos = torch.zeros(n, 3, device=dev)  # env frame, m
        self.held = torch.zeros(n, dtype=torch.bool, device=dev)
        self.released = torch.zeros(n, dtype=torch.bool, device=dev)
        self.landed = torch.zeros(n, dtype=torch.bool, device=dev)
        self.release_pos = torch.zeros(n, 3, device=dev)
        self.approach = torch.full((n,), float("inf"), device=dev)  # m, closest approach of the flight
        self.landing_pos = torch.zeros(n, 3, device=dev)  # predicted, then actual
        self.land_time = torch.zeros(n, device=dev)  # s from the last flight update to the predicted landing

    @classmethod
    def from_config(cls, cfg: ThrowTaskCfg, character, env_cfg: EnvCfg, library=None, *,
                    skill: SkillCfg | None = None, terrain=None) -> ThrowTask:
        """From ``conf/task/throw.yaml`` and the skill's ``throw:`` (hand, hold offset, release time), the clip's
        hand state at the release giving the target's centre and direction. On flat ground only: the flight's
        landing and the targets are computed against the plane z = 0, so a ``terrain`` is refused."""
        if terrain is not None:
            raise ConfigError(f"task throw runs on flat ground (terrain=flat): its targets and the ball's landing are "
                              f"computed on the plane z = 0, not on terrain={terrain.name}")
        if skill is None or skill.throw is None:
            raise ConfigError("task throw needs a throwing skill: one whose config has throw: {hand, hold_offset, "
                             "release_time_s} (e.g. skill=throw)")
        if library is None or library.num_clips != 1:
            raise ConfigError("task throw: the skill must have exactly one clip (its release time is that clip's)")
        throw = skill.throw
        if len(throw.hold_offset) != 3:
            raise ConfigError(f"skill.throw.hold_offset must be [x, y, z], got {list(throw.hold_offset)}")
        duration = float(library.durations[0])
        if throw.release_time_s >= duration:
            raise ConfigError(f"skill.throw.release_time_s={throw.release_time_s} is not inside the clip "
                             f"(0 .. {duration:.3f} s)")
        hand = character.body_index(throw.hand)
        hand_com = character.structure.body_com[hand].float()
        ref = library.sample(torch.zeros(1, dtype=torch.long, device=library.device),
                             torch.tensor([throw.release_time_s], dtype=torch.float64, device=library.device))
        pos, vel = hold_point(ref, hand, torch.tensor(list(throw.hold_offset), dtype=torch.float32), hand_com)
        return cls(env_cfg.num_envs, env_cfg.device, env_cfg.policy_hz, ball=Ball(cfg.ball_radius, cfg.ball_mass),
                   hand=hand, hand_com=hand_com, hold_offset=list(throw.hold_offset),
                   release_time_s=throw.release_time_s, release_pos=pos[0].cpu(), release_vel=vel[0].cpu(),
                   reward_form=cfg.reward_form, distance_scale=cfg.distance_scale, forward_scale=cfg.forward_scale,
                   target_distance_min=cfg.target_distance_min, target_distance_max=cfg.target_distance_max,
                   target_angle_deg=cfg.target_angle_deg, hit_radius=cfg.hit_radius)

    def attach(self, sim, clock: Callable[[], torch.Tensor]) -> None:
        """The simulator that holds the balls (``sim.ball_state``, ``sim.write_ball``) and the env's clip clock
        (``clock()``: [N] clip time of every env)."""
        self.sim, self.clock = sim, clock
        gravity = sim.gravity.tolist()
        if abs(gravity[0]) + abs(gravity[1]) > 1e-9 or gravity[2] >= 0.0:
            raise ValueError(f"task throw: the ball's flight is computed for gravity along -z, got {gravity}")
        self.g = -gravity[2]

    # ------------------------------------------------------------------ the flight
    def _ground(self) -> float:
        return self.ball.radius  # the centre's height when the ball touches the flat ground

    def _start_flight(self, mask: torch.Tensor, pos: torch.Tensor, vel: torch.Tensor) -> None:
        """Where ``mask``: the flight from ``pos``, ``vel`` predicts the landing and the closest approach."""
        time, landing = ballistic_landing(pos, vel, self.g, self._ground())
        closest = flight_closest_approach(pos, vel, self.target_pos, self.g, time)
        self.approach = torch.where(mask, torch.minimum(self.approach, closest), self.approach)
        self.landing_pos = torch.where(mask[:, None], landing, self.landing_pos)
        self.land_time = torch.where(mask, time, self.land_time)

    def _follow_flight(self) -> None:
        flying = self.released & ~self.landed
        pos, vel = self.sim.ball_state()
        down = (self.land_time <= self.policy_dt + _TIME_TOLERANCE) | (pos[:, 2] <= self._ground() + 1e-3)
        landed_now = flying & (down | self.sim.ball_ground_contacts().to(self.device))
        self._start_flight(flying & ~landed_now, pos.to(self.device), vel.to(self.device))
        self.landed = self.landed | landed_now

    def _forward_distance(self) -> torch.Tensor:
        return ((self.landing_pos - self.release_pos)[:, :2] * self.throw_direction).sum(-1)

    # ------------------------------------------------------------------ Task protocol
    def reset(self, env_ids: torch.Tensor, ref: CharacterState, rng: torch.Generator) -> None:
        k = env_ids.numel()
        if k == 0:
            return
        if self.sim is None:
            raise RuntimeError("the throw task must be attached to the env's simulator before a reset")
        dev = self.device
        low, high = self.target_distance
        distance = low + (high - low) * torch.rand(k, generator=rng, device=dev)
        yaw = self.throw_yaw + self.target_angle * (2.0 * torch.rand(k, generator=rng, device=dev) - 1.0)
        p_rel, v_rel = self.reference_release
        target = torch.empty(k, 3, device=dev)
        target[:, :2] = p_rel[:2] + distance[:, None] * _direction(yaw)
        target[:, 2] = self._ground()
        self.target_pos[env_ids] = target

        # Before the release the ball is in the hand; past it, it is the reference's ball (module docstring).
        since = (self.clock()[env_ids].to(dev) - self.release_time_s).float()
        held = since < -_TIME_TOLERANCE
        hand_pos, hand_vel = hold_point(ref, self.hand, self.hold_offset, self.hand_com)
        ref_land_time, ref_landing = ballistic_landing(p_rel[None], v_rel[None], self.g, self._ground())
        after = since.clamp_min(0.0)
        ref_landed = after >= ref_land_time
        in_flight = ballistic_position(p_rel.expand(k, 3), v_rel.expand(k, 3), self.g, after)
        flight_vel = ballistic_velocity(v_rel.expand(k, 3), self.g, after)
        pos = torch.where(held[:, None], hand_pos.to(dev), torch.where(ref_landed[:, None], ref_landing, in_flight))
        vel = torch.where(held[:, None], hand_vel.to(dev),
                          torch.where(ref_landed[:, None], torch.zeros_like(flight_vel), flight_vel))

        self.held[env_ids] = held
        self.released[env_ids] = ~held
        self.landed[env_ids] = ~held & ref_landed
        self.release_pos[env_ids] = p_rel.expand(k, 3)
        self.approach[env_ids] = float("inf")
        self.land_time[env_ids] = 0.0
        mask = torch.zeros(self.num_envs, dtype=torch.bool, device=dev)
        mask[env_ids] = True
        full_pos, full_vel = torch.zeros(self.num_envs, 3, device=dev), torch.zeros(self.num_envs, 3, device=dev)
        full_pos[env_ids], full_vel[env_ids] = pos, vel
        self.sim.write_ball(mask, full_pos, full_vel)
        self._start_flight(mask & self.released & ~self.landed, full_pos, full_vel)
        # A reference ball already down: its flight is over, landed where the reference's landed.
        down = mask & self.landed
        self.landing_pos = torch.where(down[:, None], ref_landing.expand(self.num_envs, 3), self.landing_pos)
        ground_gap = (self.landing_pos - self.target_pos).norm(dim=-1)
        self.approach = torch.where(down, ground_gap, self.approach)

    def observe(self, state: CharacterState) -> torch.Tensor:
        return throw_goal_observation(state, self.target_pos, self.released)

    def reward(self, state: CharacterState) -> torch.Tensor:
        """r_G of this step, after following the balls in flight through it."""
        self._follow_flight()
        return throw_reward(self.reward_form, self.released, self.approach, self._forward_distance(),
                            self.distance_scale, self.forward_scale)

    def step(self, state: CharacterState, rng: torch.Generator) -> None:
        """Held balls back onto the hand; those due are let go from it, with its velocity."""
        due = self.held & (self.clock().to(self.device) >= self.release_time_s - _TIME_TOLERANCE)
        pos, vel = hold_point(state, self.hand, self.hold_offset, self.hand_com)
        pos, vel = pos.to(self.device), vel.to(self.device)
        self.sim.write_ball(self.held, pos, vel)
        self.release_pos = torch.where(due[:, None], pos, self.release_pos)
        self._start_flight(due, pos, vel)
        self.released = self.released | due
        self.held = self.held & ~due

    def goal_markers(self, state: CharacterState, env_id: int, ground: float) -> list[Marker]:
        """Env ``env_id``'s target on the ``ground`` and its ball where the simulation has it (module docstring)."""
        x, y, _ = self.target_pos[env_id].tolist()
        hit = bool(self.landed[env_id]) and self._landing_error(env_id) < self.hit_radius
        ball = tuple(self.sim.ball_state()[0][env_id].tolist())
        return [Marker("disc", (x, y, ground + GROUND_LIFT), self.hit_radius, HIT_RGBA if hit else TARGET_RGBA),
                Marker("sphere", ball, max(self.ball.radius, BALL_MARKER_RADIUS), BALL_RGBA)]

    def goal_caption(self, state: CharacterState, env_id: int) -> str:
        if bool(self.held[env_id]):
            return "ball in hand"
        if not bool(self.landed[env_id]):
            return "ball in flight"
        return f"ball landed {self._landing_error(env_id):.2f} m from the target"

    def _landing_error(self, env_id: int) -> float:
        return float((self.landing_pos[env_id] - self.target_pos[env_id])[:2].norm())

    _RESUME_KEYS = ("target_pos", "held", "released", "landed", "release_pos", "approach", "landing_pos",
                    "land_time")

    _BALL_KEYS = ("ball_pos", "ball_vel")  # the simulated balls, not attributes of the task

    def get_resume_state(self) -> dict[str, torch.Tensor]:
        out = saved_tensors(self, self._RESUME_KEYS)
        pos, vel = self.sim.ball_state()
        out["ball_pos"], out["ball_vel"] = pos.clone(), vel.clone()
        return out

    def set_resume_state(self, state: dict[str, torch.Tensor]) -> None:
        missing = [key for key in self._BALL_KEYS if key not in state]
        if missing:
            raise ValueError(f"throw task resume state lacks {missing}")
        for key in self._BALL_KEYS:
            if tuple(state[key].shape) != (self.num_envs, 3):
                raise ValueError(f"throw task resume state '{key}' has shape {tuple(state[key].shape)}; this task "
                                 f"has {(self.num_envs, 3)}")
        restore_tensors(self, self._RESUME_KEYS, state, "throw task")  # checks its keys before changing any
        every = torch.ones(self.num_envs, dtype=torch.bool, device=self.device)
        self.sim.write_ball(every, state["ball_pos"].to(self.device).float(), state["ball_vel"].to(self.device).float())

    def metrics(self, state: CharacterState) -> dict[str, torch.Tensor]:
        """``landing_error`` [N] m, ``target_hit`` [N] 0/1 and ``throw_distance`` [N] m (module docstring)."""
        ball_pos, _ = self.sim.ball_state()
        landing = torch.where(self.released[:, None], self.landing_pos, ball_pos.to(self.device))
        error = (landing - self.target_pos)[:, :2].norm(dim=-1)
        thrown = (landing - self.release_pos)[:, :2].norm(dim=-1)
        return {"landing_error": error, "target_hit": (self.released & (error < self.hit_radius)).float(),
                "throw_distance": torch.where(self.released, thrown, torch.zeros_like(thrown))}
