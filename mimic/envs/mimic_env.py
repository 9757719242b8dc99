"""MimicEnv: N physics characters tracking reference clips, as a batched TorchRL ``EnvBase``.

One policy step (30 Hz by default): action -> PD targets -> ``substeps`` physics steps -> observation, imitation
(and task) reward, termination flags. Episodes start at a uniformly random time of a random clip with the
reference pose and velocities (Reference State Initialization, ``rsi``) or at the clip start; they end on a fall
(Early Termination, ``et``: a fall body touches the ground -> ``terminated``; the skill's own fall bodies, else the
character's, none meaning no contact termination), at the time limit or at the end of a
non-looping clip (-> ``truncated``), or when the physics of that env blows up (-> ``terminated`` with
``sim_failure`` set; the env is reset on its own and counted in ``sim_failures``). Under ET a body farther from
its reference than ``tracking_termination_m`` (when set) ends the episode as a fall does. The trainer may anneal
the time limit (``set_time_limit``).

With ``sync_root_position`` (``mimic.envs.root_sync``) the reference's horizontal root is moved onto the
character's at each new cycle of a looping clip, so that the reward, the tracking termination, the videos' ghost
and the viewer all compare the character with this cycle's reference instead of a reference that drifts on.

A skill of several clips rewards one clip drawn per episode, or, with ``clip_reward="max"``, the best of them at
the episode clip's phase (``mimic.envs.multiclip``). Under a task that selects clips (``tasks.base.ClipSelector``,
the skill selector) each env's clip follows the task's request, and a non-looping clip that ends restarts instead of
ending the episode.

On a ``terrain`` (``mimic.envs.terrain``; None: the plane at z = 0) every env lives on its own place of one
heightfield: a reset lifts the reference pose onto the ground under it, the reward compares the simulated
character with the reference raised onto the ground under the reference's root (so heights above the ground
match, as in the released code), the observed root height is its height above the ground under it, a
heightmap (``mimic.envs.heightmap``) is appended to the observation, and under ET a root that sinks below the
terrain's ``fall_height`` (down a gap, into the pit) ends the episode as a fall does.
"""

from __future__ import annotations

import math
import warnings

import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from mimic.config import CLIP_REWARDS, EnvCfg, RewardCfg
from mimic.envs.actions import ActionMap
from mimic.envs.character import Character
from mimic.envs.heightmap import HeightmapGrid
from mimic.envs.multiclip import MultiClipReward
from mimic.envs.observations import MIMIC_OBSERVATION_PARTS, mimic_observation, mimic_observation_dim
from mimic.envs.rewards import ImitationReward, task_mix
from mimic.envs.root_sync import ReferenceRootSync, new_cycle
from mimic.envs.sim import Simulator
from mimic.envs.sim.ball import Ball
from mimic.envs.tasks.base import ClipSelector, Task, goal_caption, goal_markers
from mimic.envs.terrain import Terrain, raised
from mimic.markers import Marker
from mimic.motion.joint_layout import ROOT_COORDS
from mimic.motion.library import MotionLibrary
from mimic.motion.state import CharacterState


class MimicEnv(EnvBase):
    """Batched DeepMimic environment (batch_size ``[num_envs]``)."""

    batch_locked = True

    def __init__(
        self,
        character: Character,
        library: MotionLibrary,
        reward_cfg: RewardCfg,
        settings: EnvCfg,
        *,
        seed: int,
        task: Task | None = None,
        task_weights: tuple[float, float] | None = None,
        fall_contact_body_ids: tuple[int, ...] | None = None,
        clip_reward: str = "sampled",
        terrain: Terrain | None = None,
        ball: Ball | None = None,
    ):
        """``task_weights``: (w_I, w_G) of the task's reward mix, given with a ``task``.
        ``fall_contact_body_ids``: bodies whose ground contact ends an episode under ET (a skill's own list,
        see ``factory.skill_fall_contact_body_ids``); None = the character's ``fall_contact_body_ids``, () = none.
        ``clip_reward``: ``sampled`` (the episode's clip) or ``max`` (the best of the library's clips).
        ``terrain``: the ground of every env (None: the plane), built for ``settings.num_envs`` envs.
        ``ball``: a ball in every env that no task uses (the robustness benchmark's projectile: ``env.sim``'s
        ``ball_*`` methods move it); a task with a ball of its own brings that one instead."""
        if task is not None and task_weights is None:
            raise ValueError("a task needs its task_weights (w_I, w_G)")
        if clip_reward not in CLIP_REWARDS:
            raise ValueError(f"clip_reward must be {' or '.join(map(repr, CLIP_REWARDS))}, got {clip_reward!r}")
        if clip_reward == "max" and terrain is not None:
            raise ValueError("clip_reward='max' compares every clip on flat ground; it does not run on a terrain yet")
        if ball is not None and getattr(task, "ball", None) is not None:
            raise ValueError(f"the task brings its own ball; the env has room for one ({ball} given besides)")
        device = torch.device(settings.device)
        n = settings.num_envs
        super().__init__(device=device, batch_size=torch.Size([n]))
        if library.device != device:
            raise ValueError(f"the motion library lives on {library.device}, the env on {device}")
        self.character, self.library, self.settings, self.task = character, library, settings, task
        self.task_weights = task_weights
        self.fall_contact_body_ids = tuple(character.fall_contact_body_ids if fall_contact_body_ids is None
                                           else fall_contact_body_ids)
        if terrain is not None and terrain.num_envs != n:
            raise ValueError(f"the terrain places {terrain.num_envs} envs, the env has {n}")
        self.terrain = terrain
        ground = {} if terrain is None else dict(ground=terrain.field.ground_field(),
                                                 env_origins=terrain.env_origins.cpu().numpy())
        self.sim = Simulator(character, settings, contact_bodies=list(self.fall_contact_body_ids),
                             ball=ball if ball is not None else getattr(task, "ball", None), **ground)
        if getattr(task, "ball", None) is not None:
            # A task whose goal is a simulated body (the throw's ball) reads and writes it, by clip time.
            task.attach(self.sim, lambda: self.motion_time)
        self.layout = character.layout.to(device)
        self.action_map = ActionMap(self.layout, character.joint_limits, device=device)
        self.imitation_reward = ImitationReward.of_character(reward_cfg, character, device=device)
        self.multi_clip = MultiClipReward(library, self.imitation_reward, n) if clip_reward == "max" else None
        self.clip_selector = task if isinstance(task, ClipSelector) else None
        if self.multi_clip is not None and self.clip_selector is not None:
            raise ValueError("clip_reward='max' rewards the best clip, a clip selector the requested one: pick one")
        self.policy_dt = 1.0 / settings.policy_hz
        self.max_steps = int(round(settings.time_limit_s * settings.policy_hz))
        # Where each env's reference stands: moved onto the character at each new cycle of a looping clip.
        self.root_sync = ReferenceRootSync(n, device, position=settings.sync_root_position,
                                           rotation=settings.sync_root_rotation)
        self.max_step_reward = 1.0  # imitation and task weights are normalized so a perfect step scores 1

        # Per-env episode bookkeeping.
        self.clip_ids = torch.zeros(n, dtype=torch.long, device=device)
        self.start_time = torch.zeros(n, dtype=torch.float64, device=device)
        self.step_count = torch.zeros(n, dtype=torch.long, device=device)
        self.sim_failures = 0  # total envs reset because their physics blew up
        # The reference one policy step ahead. One sample serves three uses: the observation's reference action,
        # the next step's residual target, and, once that step is taken, the reward's reference.
        self._ref_ahead: CharacterState | None = None
        # The last observation of every env: a partial reset recomputes only the rows of the envs it restarts.
        self._last_obs: torch.Tensor | None = None
        self.rng = torch.Generator(device=device)
        self.rng.manual_seed(seed)

        self.observation_parts = MIMIC_OBSERVATION_PARTS  # the paper state's layout, for readers of the observation
        obs_dim = mimic_observation_dim(character.num_bodies) + (task.goal_dim if task is not None else 0)
        if settings.reference_action_obs:
            obs_dim += self.action_map.action_dim
        # On a terrain the heightmap comes last: ``heightmap_layout`` tells a network where it is and its shape.
        self.heightmap = None if terrain is None else HeightmapGrid(
            settings.heightmap_size, settings.heightmap_spacing, settings.heightmap_forward, device)
        self.heightmap_layout = None if self.heightmap is None else {"start": obs_dim, "shape": self.heightmap.shape}
        if self.heightmap is not None:
            obs_dim += self.heightmap.dim
        # Per-step task metrics (e.g. heading error) travel as info keys so evaluation can average them.
        self.metric_names = tuple(getattr(task, "metric_names", ())) if task is not None else ()
        if self.multi_clip is not None:  # which clip won each step
            self.metric_names += self.multi_clip.metric_names
        # ... of which these are read at each episode's end instead of averaged over its steps (e.g. a hit flag).
        self.final_metric_names = tuple(getattr(task, "final_metric_names", ())) if task is not None else ()
        # Every step's reward terms travel under "reward_terms": each imitation term's reward before weighting,
        # the weighted imitation total and, with a task, the task reward (the logs and the evaluation read them).
        with_task = ("task",) if task is not None else ()
        self.reward_term_names = (*self.imitation_reward.weights, "imitation", *with_task)
        if len(set(self.reward_term_names)) != len(self.reward_term_names):
            raise ValueError(f"reward terms may not be called 'imitation' or 'task': {self.reward_term_names}")
        self.observation_spec = Composite(
            observation=Unbounded((n, obs_dim), device=device),
            fell=Categorical(2, (n, 1), dtype=torch.bool, device=device),
            sim_failure=Categorical(2, (n, 1), dtype=torch.bool, device=device),
            **{k: Unbounded((n, 1), device=device) for k in self.metric_names},
            reward_terms=Composite({k: Unbounded((n, 1), device=device) for k in self.reward_term_names},
                                   shape=(n,), device=device),
            shape=(n,),
            device=device,
        )
        self.action_spec = Bounded(-1.0, 1.0, (n, self.action_map.action_dim), device=device)
        self.reward_spec = Unbounded((n, 1), device=device)
        self.done_spec = Composite(
            done=Categorical(2, (n, 1), dtype=torch.bool, device=device),
            terminated=Categorical(2, (n, 1), dtype=torch.bool, device=device),
            truncated=Categorical(2, (n, 1), dtype=torch.bool, device=device),
            shape=(n,),
            device=device,
        )

    # ------------------------------------------------------------------ episode clock
    @property
    def motion_time(self) -> torch.Tensor:
        """[N] float64 time in the clip of each env."""
        return self.start_time + self.step_count.double() * self.policy_dt

    @property
    def eval_horizon_steps(self) -> int:
        """Steps of a full evaluation episode from the clip start: the clip for non-looping clips,
        ``eval_horizon_s`` for looping ones (never past the time limit)."""
        loop = bool(self.library.loop.all()) or self.clip_selector is not None  # a selector restarts ended clips
        horizon_s = self.settings.eval_horizon_s if loop else float(self.library.durations.max())
        return min(self.max_steps, int(math.floor(horizon_s * self.settings.policy_hz + 1e-9)))

    def reference_state(self) -> CharacterState:
        """The reference motion at every env's current time, where it stands for that env (root sync applied)."""
        return self.root_sync.apply(self.library.sample(self.clip_ids, self.motion_time))

    def set_time_limit(self, seconds: float) -> None:
        """Training episodes are truncated after ``seconds`` from now on (the trainer's annealed time limit)."""
        self.max_steps = max(1, int(round(seconds * self.settings.policy_hz)))

    def goal_markers(self, env_id: int = 0) -> list[Marker]:
        """What a video of env ``env_id`` draws of its task's goal now, env-local ([] for a task that shows none)."""
        state = self.sim.get_state()
        ground = 0.0
        if self.terrain is not None:
            ids = torch.tensor([env_id], device=self.device)
            ground = float(self._ground_under(state.index(ids), ids)[0])
        return goal_markers(self.task, state, env_id, ground)

    def goal_caption(self, env_id: int = 0) -> str | None:
        """A line about env ``env_id``'s goal for its video (None for a task that writes none)."""
        return goal_caption(self.task, self.sim.get_state(), env_id)

    def _reference_ahead(self) -> CharacterState:
        """The library's reference one policy step after every env's current time (sampled once per step, then
        cached), before the root sync moves it: its joints are the same either way."""
        if self._ref_ahead is None:
            times = self.start_time + (self.step_count + 1).double() * self.policy_dt
            self._ref_ahead = self.library.sample(self.clip_ids, times)
        return self._ref_ahead

    # ------------------------------------------------------------------ resume protocol (mimic.algos.trainer)
    def get_resume_state(self) -> dict[str, torch.Tensor]:
        """What a checkpoint needs to continue these episodes: the clock of every env, its clip, the physics
        coordinates and the env's RNG (MuJoCo's solver warm-start is not included, so a resumed step matches an
        uninterrupted one to solver tolerance rather than bit for bit), and the task's goals under ``task.``."""
        state = self.sim.get_state()
        resume = {
            "clip_ids": self.clip_ids.clone(),
            "start_time": self.start_time.clone(),
            "step_count": self.step_count.clone(),
            "joint_q": state.joint_q.clone(),
            "joint_qd": state.joint_qd.clone(),
            "rng": self.rng.get_state(),
            "sim_failures": torch.tensor(self.sim_failures),
            **{f"root_sync.{key}": value for key, value in self.root_sync.state().items()},
        }
        if self.task is not None:
            resume.update({f"task.{key}": value for key, value in self.task.get_resume_state().items()})
        return resume

    def set_resume_state(self, state: dict[str, torch.Tensor]) -> None:
        n = self.batch_size[0]
        if state["joint_q"].shape != (n, self.character.num_coords):
            raise ValueError(
                f"checkpointed env state is for {state['joint_q'].shape[0]} envs of {state['joint_q'].shape[1]} "
                f"coordinates; this env has {n} of {self.character.num_coords}"
            )
        # First, so that goals for another number of envs raise before anything has changed.
        task_state = {key[len("task."):]: value for key, value in state.items() if key.startswith("task.")}
        if self.task is not None and task_state:
            self.task.set_resume_state(task_state)
        elif self.task is not None:
            warnings.warn("the checkpoint holds no task goals (written before they were saved): the envs keep the "
                          "goals they have now", stacklevel=2)
        self._ref_ahead, self._last_obs = None, None
        self.clip_ids.copy_(state["clip_ids"])
        self.start_time.copy_(state["start_time"])
        self.step_count.copy_(state["step_count"])
        self.sim.reset_envs(torch.arange(n, device=self.device), state["joint_q"].to(self.device),
                            state["joint_qd"].to(self.device))
        self.rng.set_state(state["rng"].cpu() if self.device.type == "cpu" else state["rng"])
        self.sim_failures = int(state["sim_failures"])
        self.root_sync.load_state({key[len("root_sync."):]: value for key, value in state.items()
                                   if key.startswith("root_sync.")})

    # ------------------------------------------------------------------ TorchRL hooks
    def _set_seed(self, seed: int | None):
        self.rng.manual_seed(int(seed) if seed is not None else 0)

    def _reset(self, tensordict: TensorDict | None = None, **kwargs) -> TensorDict:
        n = self.batch_size[0]
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict["_reset"].reshape(n)
        else:
            mask = torch.ones(n, dtype=torch.bool, device=self.device)
        env_ids = mask.nonzero().squeeze(-1)
        # "clip_id" [N] in the reset's input picks each env's clip (e.g. one skill per evaluation); else RSI draws.
        clips = tensordict.get("clip_id", None) if tensordict is not None else None
        self._reset_envs(env_ids, None if clips is None else clips.reshape(n).to(self.device, torch.long)[env_ids])
        state = self.sim.get_state()
        false = torch.zeros(n, 1, dtype=torch.bool, device=self.device)
        partial = self._last_obs is not None and env_ids.numel() < n
        return TensorDict(
            observation=self._observe(state, env_ids if partial else None),
            **self._metrics(state),
            reward_terms=self._reward_terms({k: torch.zeros(n, device=self.device) for k in self.reward_term_names}),
            fell=false.clone(),
            sim_failure=false.clone(),
            done=false.clone(),
            terminated=false.clone(),
            truncated=false.clone(),
            batch_size=self.batch_size,
            device=self.device,
        )

    def _reset_envs(self, env_ids: torch.Tensor, clips: torch.Tensor | None = None) -> None:
        k = env_ids.numel()
        if k == 0:
            return
        lib = self.library
        if clips is None:
            clips = torch.randint(0, lib.num_clips, (k,), generator=self.rng, device=self.device)
        if self.settings.rsi:
            u = torch.rand(k, generator=self.rng, device=self.device, dtype=torch.float64)
            start = u * lib.durations[clips]
        else:
            start = torch.zeros(k, dtype=torch.float64, device=self.device)
        self.clip_ids[env_ids] = clips
        self.start_time[env_ids] = start
        self.step_count[env_ids] = 0
        self.root_sync.reset(env_ids)
        ref = lib.sample(clips, start)
        # Both starts copy the reference pose *and* velocities; without RSI the time is always the clip start.
        # On a terrain the pose is lifted onto the highest ground under any of its bodies.
        joint_q = ref.joint_q if self.terrain is None else \
            raised(ref, self.terrain.height(ref.body_pos[..., :2], env_ids).amax(-1)).joint_q
        self.sim.reset_envs(env_ids, joint_q, ref.joint_qd)
        if self.task is not None:
            self.task.reset(env_ids, ref, self.rng)
        if self.clip_selector is not None:
            self.clip_selector.request(env_ids, clips)
        if self.multi_clip is not None:
            self.multi_clip.reset(env_ids)
        if self._ref_ahead is not None:
            self._ref_ahead.assign_rows(env_ids, lib.sample(clips, start + self.policy_dt))

    def _step(self, tensordict: TensorDict) -> TensorDict:
        action = tensordict["action"]
        # The reference pose at the end of this step: the one the observation's reference action showed.
        ref = self._reference_ahead()
        if self.settings.residual_action:
            action = action + self._action_of(ref.joint_q)
        action = action.clamp(-1.0, 1.0)
        self.sim.set_targets(self.action_map.action_to_targets(action))
        self.sim.step()
        self.step_count += 1
        self._ref_ahead = None
        state = self.sim.get_state()
        if self.root_sync.enabled:
            lib, time = self.library, self.motion_time
            due = new_cycle(lib.durations[self.clip_ids], lib.loop[self.clip_ids], time - self.policy_dt, time)
            self.root_sync.sync(due, state, ref)
        ref = self.root_sync.apply(ref)

        failed = ~state.is_finite() | (state.body_lin_vel.norm(dim=-1).amax(-1) > self.settings.max_body_speed)
        if self.terrain is not None:
            ground_ref, ground_sim = self._ground_under(ref), self._ground_under(state)
            ref = raised(ref, ground_ref)
        if self.multi_clip is not None:
            reward, terms = self.multi_clip(state, self.clip_ids, self.motion_time, self.root_sync.apply)
        elif self.terrain is None:
            reward, terms = self.imitation_reward(state, ref)
        else:
            reward, terms = self.imitation_reward(state, ref, ground_sim - ground_ref)
        terms["imitation"] = reward
        if self.task is not None:
            terms["task"] = self.task.reward(state)
            reward = task_mix(reward, terms["task"], *self.task_weights)
        if self.settings.et and self.fall_contact_body_ids:
            fell = self.sim.ground_contacts().any(-1)
        else:
            fell = torch.zeros_like(failed)  # ET off, or a skill without contact termination (e.g. the getups)
        if self.settings.et and self.terrain is not None:
            # A root this low is down a gap or in the pit beside the beam, whose floor a character could walk on.
            fell = fell | (state.root_pos[:, 2] < self.terrain.fall_height)
        if self.settings.et and self.settings.tracking_termination_m is not None:
            fell = fell | self._off_track(state, ref, self.settings.tracking_termination_m)
        truncated = self.step_count >= self.max_steps
        if self.clip_selector is None:  # a selector restarts an ended clip (_follow_requests)
            truncated = truncated | self._clip_over()
        terminated = fell | failed
        truncated = truncated & ~terminated
        if self.task is not None:
            # Before observing: the policy must see the goal that its next reward is computed against.
            self.task.step(state, self.rng)
        if self.clip_selector is not None:
            self._follow_requests()
        metrics = self._metrics(state)
        obs = self._observe(state)
        if bool(failed.any()):
            # A blown-up env gets no reward and a finite terminal observation; it is restarted right away so the
            # broken physics never reaches the next step, whatever the caller does with the done flag.
            bad = failed.nonzero().squeeze(-1)
            self.sim_failures += int(bad.numel())
            reward = torch.where(failed, torch.zeros_like(reward), reward)
            terms = {name: torch.where(failed, torch.zeros_like(value), value) for name, value in terms.items()}
            obs = torch.where(failed[:, None], torch.zeros_like(obs), obs)
            self._reset_envs(bad)
        return TensorDict(
            observation=obs,
            **metrics,
            reward=reward.unsqueeze(-1),
            reward_terms=self._reward_terms(terms),
            fell=fell.unsqueeze(-1),
            sim_failure=failed.unsqueeze(-1),
            done=(terminated | truncated).unsqueeze(-1),
            terminated=terminated.unsqueeze(-1),
            truncated=truncated.unsqueeze(-1),
            batch_size=self.batch_size,
            device=self.device,
        )

    def _reward_terms(self, terms: dict[str, torch.Tensor]) -> TensorDict:
        """The step's "reward_terms" entry: ``terms`` (name -> [N]) as [N, 1] values."""
        return TensorDict({name: terms[name].unsqueeze(-1) for name in self.reward_term_names},
                          batch_size=self.batch_size, device=self.device)

    @staticmethod
    def _off_track(state: CharacterState, ref: CharacterState, distance: float) -> torch.Tensor:
        """[N] bool: some body's origin is farther than ``distance`` m from its reference's."""
        return (state.body_pos - ref.body_pos).square().sum(-1).amax(-1) > distance * distance

    def _clip_over(self) -> torch.Tensor:
        """[N] bool: the env's clip does not loop and its time has reached the clip's end."""
        lib = self.library
        return ~lib.loop[self.clip_ids] & (self.motion_time >= lib.durations[self.clip_ids] - 1e-9)

    def _follow_requests(self) -> None:
        """Envs whose requested clip is not theirs, or whose non-looping clip has ended, start the requested clip:
        at the time the selector's ``switch_times`` gives, and at phase 0 after an ended clip (batched over all
        envs, kept where a switch is due, so the host never waits to learn how many switched)."""
        lib, requested = self.library, self.clip_selector.requested
        ended = self._clip_over()
        switch = ended | (requested != self.clip_ids)
        new_time = self.clip_selector.switch_times(lib.phase(self.clip_ids, self.motion_time), lib.durations[requested])
        new_time = torch.where(ended, torch.zeros_like(new_time), new_time)
        elapsed = self.step_count.double() * self.policy_dt
        self.start_time.copy_(torch.where(switch, new_time - elapsed, self.start_time))
        self.clip_ids.copy_(torch.where(switch, requested, self.clip_ids))

    def _ground_under(self, state: CharacterState, env_ids: torch.Tensor | None = None) -> torch.Tensor:
        """[N] terrain height under each character's root (of every env, or of ``env_ids``)."""
        return self.terrain.height(state.root_pos[:, None, :2], env_ids)[:, 0]

    def _metrics(self, state: CharacterState) -> dict[str, torch.Tensor]:
        if not self.metric_names:
            return {}
        values = dict(self.task.metrics(state)) if self.task is not None else {}
        if self.multi_clip is not None:
            values.update(self.multi_clip.metrics())
        return {k: values[k].unsqueeze(-1) for k in self.metric_names}

    def _observe(self, state: CharacterState, env_ids: torch.Tensor | None = None) -> torch.Tensor:
        """The observation of every env, or with ``env_ids`` that of those envs written into the last one."""
        rows = slice(None) if env_ids is None else env_ids
        sub = state if env_ids is None else state.index(env_ids)
        phase = self.library.phase(self.clip_ids[rows], self.motion_time[rows])
        # [paper state | reference action | task goal | heightmap]: the heightmap last, where its encoder finds it.
        # On a terrain the root height is observed above the ground under the root (everything else is relative).
        on_ground = sub if self.terrain is None else raised(sub, -self._ground_under(sub, env_ids))
        parts = [mimic_observation(on_ground, phase)]
        if self.settings.reference_action_obs:
            parts.append(self._action_of(self._reference_ahead().joint_q[rows]))
        if self.task is not None:
            parts.append(self.task.observe(state)[rows])
        if self.heightmap is not None:
            parts.append(self.heightmap.observe(self.terrain, sub.root_pos, sub.root_rot, env_ids))
        obs = torch.cat(parts, dim=-1) if len(parts) > 1 else parts[0]
        if env_ids is not None:
            obs, rows_obs = self._last_obs.clone(), obs
            obs[env_ids] = rows_obs
        self._last_obs = obs
        return obs

    def reference_action(self, times: torch.Tensor) -> torch.Tensor:
        """[N, A] normalized action whose PD targets are the reference pose of every env's clip at ``times``."""
        return self._action_of(self.library.sample(self.clip_ids, times).joint_q)

    def _action_of(self, joint_q: torch.Tensor) -> torch.Tensor:
        """[N, A] normalized action whose PD targets are the joints of the poses ``joint_q`` (root dropped)."""
        return self.action_map.targets_to_action(joint_q[:, ROOT_COORDS:])
