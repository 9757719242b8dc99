"""A trained policy played once and filmed: a deterministic episode from the clip start, its NR and length, and an
MP4 of the simulated character with the reference motion beside it as a ghost, the task's goal drawn and a caption
of what drives the character (a selector's requested skill, a multi-clip reward's winning clip, a composite's
acting expert). ``scripts/replay.py`` plays a run with it; the benchmarks film their runs with it."""

from __future__ import annotations

from pathlib import Path

__all__ = ["replay_composite", "replay_run"]


def _step_caption(env) -> str | None:
    """What to write on the frame after a step of env 0, or None: a selector's requested skill or a multi-clip
    reward's winning clip, then the task's line about its goal."""
    parts = []
    if env.clip_selector is not None:
        parts.append(f"requested: {env.clip_selector.skill_names[int(env.clip_selector.requested[0])]}")
    elif env.multi_clip is not None and int(env.multi_clip.winner[0]) >= 0:
        name = env.multi_clip.metric_names[int(env.multi_clip.winner[0])].removeprefix("clip_share_")
        parts.append(f"best clip: {name}")
    goal = env.goal_caption(0)
    if goal:
        parts.append(goal)
    return " | ".join(parts) or None


def _render(env, sim_q, out, backend: str, gif: bool, ghost_q=None, captions=None, markers=None):
    import torch

    from mimic.render import render_video

    if captions is not None and all(c is None for c in captions):
        captions = None
    if captions is not None:
        captions = [c or "" for c in captions]
    frames = torch.stack(sim_q).cpu()
    ground = None
    if getattr(env, "terrain", None) is not None:  # the terrain under the episode's path, 4 m around it
        low, high = frames[:, :2].amin(0) - 4.0, frames[:, :2].amax(0) + 4.0
        ground = env.terrain.local_ground(0, tuple(low.tolist()), tuple(high.tolist()))
    result = render_video(env.character.mjcf_path, frames, out,
                          fps=int(round(env.settings.policy_hz)),
                          ghost_joint_q=None if ghost_q is None else torch.stack(ghost_q).cpu(),
                          backend=backend, gif=gif, captions=captions, ground=ground, markers=markers)
    print(f"wrote {result.path} ({result.frames} frames, backend {result.backend})")
    return result


def replay_run(source: str | Path, out: str | Path, device: str = "cpu", seconds: float | None = None,
               switch_every: float | None = None, backend: str = "auto", gif: bool = False) -> dict:
    """Play a run directory's newest valid checkpoint (or a checkpoint file) for one episode and write its video to
    ``out``. ``seconds``: the episode length of a looping clip (the run's ``env.eval_horizon_s``);
    ``switch_every``: a skill-selector run switches its requested skill every that many seconds. Returns ``nr``,
    ``episode_length``, ``frames`` and ``path``."""
    import torch
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from mimic.algos.evaluate import normalized_return
    from mimic.trained_run import load_trained_run

    def configure(cfg):
        if seconds is not None:
            cfg.env.eval_horizon_s = float(seconds)
        if switch_every is not None:
            if cfg.task.name != "skill_selector":
                raise SystemExit(f"switch_every is for a skill-selector run; this one has task={cfg.task.name}")
            cfg.task.switch_interval_min_s = cfg.task.switch_interval_max_s = float(switch_every)

    env, policy = load_trained_run(source, device, configure)
    horizon = env.eval_horizon_steps
    sim_q, ref_q, captions, markers, total, steps = [], [], [], [], 0.0, 0
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.reset()
        sim_q.append(env.sim.get_state().joint_q[0].clone())
        ref_q.append(env.reference_state().joint_q[0].clone())
        captions.append(_step_caption(env))
        markers.append(env.goal_markers(0))
        for _ in range(horizon):
            td = env.step(policy.actor(td))
            nxt = td["next"]
            total += float(nxt["reward"])
            steps += 1
            sim_q.append(env.sim.get_state().joint_q[0].clone())
            ref_q.append(env.reference_state().joint_q[0].clone())
            captions.append(_step_caption(env))
            markers.append(env.goal_markers(0))
            if bool(nxt["done"]):
                break
            td = nxt.clone()
    nr = normalized_return(total, horizon, env.max_step_reward)
    fell = bool(nxt["terminated"])
    print(f"checkpoint {policy.checkpoint} (iteration {policy.iteration}, {policy.samples} samples)")
    print(f"NR {nr:.3f} | episode length {steps} / {horizon} steps ({steps / env.settings.policy_hz:.2f} s)"
          f"{' | fell' if fell else ''}")
    result = _render(env, sim_q, Path(out), backend, gif, ghost_q=ref_q, captions=captions, markers=markers)
    env.close()
    return {"nr": nr, "episode_length": steps, "frames": result.frames, "path": result.path}


def replay_composite(composite: str | Path, out: str | Path, device: str = "cpu", seconds: float = 10.0,
                     push: float | None = None, push_at: float = 2.0, overrides: list[str] | None = None,
                     backend: str = "auto", gif: bool = False) -> dict:
    """Play a composite of trained experts (``conf/composite/<name>.yaml`` or a yaml file, with ``overrides`` of
    its keys: ``root=``, ``temperature=``, ``selection=``) for ``seconds`` and write its video to ``out``, the
    acting expert on screen; ``push``: shove the character at that many m/s in a random ground direction
    ``push_at`` seconds in. Returns ``acting_share``, ``frames`` and ``path``."""
    import torch

    from mimic.algos.composite import load_composite_config
    from mimic.algos.recovery import acting_shares
    from mimic.composite_runner import build_composite, play_composite
    from mimic.envs.push import horizontal_pushes

    cfg = load_composite_config(composite, list(overrides or []))
    env, experts = build_composite(cfg, num_envs=1, device=device)
    steps = int(round(float(seconds) * env.settings.policy_hz))
    push_step = pushes = None
    if push is not None:
        push_step = int(round(float(push_at) * env.settings.policy_hz))
        pushes = horizontal_pushes(1, float(push), torch.Generator().manual_seed(0)).to(env.device)
    rollout = play_composite(env, experts, steps, push_step=push_step, pushes=pushes, record_env=0)
    names = experts.names
    acting = rollout.acting[:, 0].tolist()
    captions = [f"acting: {names[acting[0]]}"] + [
        f"acting: {names[a]}" + (" | pushed" if push_step is not None and push_step <= t < push_step + 15 else "")
        for t, a in enumerate(acting)]
    shares = acting_shares(rollout.acting, names)
    print(f"composite {composite}: experts {names}, T={cfg.temperature}, selection {cfg.selection}")
    print("acting share: " + ", ".join(f"{name} {share:.2f}" for name, share in shares.items())
          + f" | final root height {float(rollout.root_height[-1, 0]):.2f} m")
    result = _render(env, list(rollout.joint_q), Path(out), backend, gif, captions=captions)
    env.close()
    return {"acting_share": shares, "frames": result.frames, "path": result.path}
