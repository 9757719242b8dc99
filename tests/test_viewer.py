"""The web viewer without a browser (tests/test_viewer_browser.py drives the page in one): the playback's live NR
ends at the evaluation's NR, restart and clip selection start the chosen clip from its start, the stepping loop
keeps to the policy rate times the speed and stops while paused, the figures are the MJCF's geoms posed by forward
kinematics, and the served page's scene and controls follow the playback."""

import math
import time

import mujoco
import numpy as np
import pytest
import torch
from tensordict import TensorDict

from mimic.algos.evaluate import evaluate, normalized_return
from mimic.commands import view as view_program
from mimic.render import GHOST_OFFSET
from mimic.trained_run import load_trained_run
from mimic.viewer.geometry import CharacterPoser, geom_mesh
from mimic.viewer.page import ViewerPage, follow_shift, status_markdown
from mimic.viewer.playback import Playback
from mimic.viewer.stepping import SteppingLoop, checked_speed, step_interval
from tests.tiny_run import write_run

CLIPS = ("walk", "run")
# Untrained networks of the default humanoid walk on two clips (the viewer's menu needs more than one); a non-zero
# last actor layer makes the policy's actions its own rather than the reference's.
RUN = ["env.num_envs=2", "algo.actor_hidden=[32]", "algo.critic_hidden=[16]", "algo.actor_out_init=0.3",
       "algo.hidden_precision=float32", f"skill.clips=[{','.join(CLIPS)}]"]
HORIZON_S = 1.0  # episode length of the looping clips here: 30 steps


def short_episodes(cfg):
    cfg.env.eval_horizon_s = HORIZON_S


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return write_run(tmp_path_factory.mktemp("viewer") / "run", *RUN)


@pytest.fixture(scope="module")
def loaded(run):
    """The run's evaluation env and policy; each test starts its own playback on it (which resets it)."""
    env, policy = load_trained_run(run, "cpu", short_episodes)
    yield env, policy
    env.close()


def test_the_live_nr_climbs_to_the_evaluation_nr_and_the_clip_starts_again(run, loaded):
    env, policy = loaded
    playback = Playback(env, policy.actor, clip=1)
    assert playback.horizon == round(HORIZON_S * 30) and playback.nr == 0.0
    rewards, result = [], None
    for _ in range(playback.horizon):
        before = playback.total_reward
        result = playback.step()
        if result is not None:
            break
        rewards.append(playback.total_reward - before)
        assert playback.nr == pytest.approx(normalized_return(sum(rewards), playback.horizon, 1.0))
    assert result is not None and result.clip == "run" and result == playback.last_episode
    assert all(r >= 0 for r in rewards) and 0 < result.nr <= 1

    twin, twin_policy = load_trained_run(run, "cpu", short_episodes)
    try:
        start = TensorDict(clip_id=torch.ones(1, dtype=torch.long), batch_size=[1])
        metrics = evaluate(twin_policy.actor, twin, start=start)
    finally:
        twin.close()
    assert result.nr == pytest.approx(metrics["nr"], abs=1e-6)
    assert result.steps == metrics["episode_length"] and result.fell == (metrics["terminated_fraction"] == 1.0)
    # The clip started again from its start: nothing collected yet, the character on the reference.
    assert playback.steps == 0 and playback.nr == 0.0 and playback.episodes == 1
    simulated, reference = playback.joint_q()
    np.testing.assert_allclose(simulated, reference, atol=1e-5)


def test_restart_and_clip_selection_start_the_chosen_clip_from_its_start(loaded):
    env, policy = loaded
    playback = Playback(env, policy.actor)
    for _ in range(5):
        playback.step()
    assert playback.steps == 5 and playback.total_reward > 0
    playback.restart(1)
    assert playback.clip == 1 and int(env.clip_ids[0]) == 1 and playback.steps == 0 and playback.nr == 0.0
    start = env.library.sample(torch.ones(1, dtype=torch.long), torch.zeros(1, dtype=torch.float64))
    simulated, reference = playback.joint_q()
    np.testing.assert_allclose(reference, start.joint_q[0].double().numpy(), atol=1e-6)
    np.testing.assert_allclose(simulated, reference, atol=1e-5)
    playback.step()
    playback.restart()  # the same clip again
    assert playback.clip == 1 and playback.steps == 0
    with pytest.raises(ValueError, match="2 clips"):
        playback.restart(2)


class CountingPlayback:
    """What the stepping loop drives, counted: it needs only ``policy_hz``, ``step`` and ``restart``."""

    def __init__(self, policy_hz: float, fail_at: int | None = None):
        self.policy_hz, self.fail_at = policy_hz, fail_at
        self.steps, self.restarts = 0, []

    def step(self):
        self.steps += 1
        if self.steps == self.fail_at:
            raise RuntimeError("physics exploded")

    def restart(self, clip=None):
        self.restarts.append(clip)


def test_the_loop_steps_at_the_policy_rate_times_the_speed_and_not_while_paused():
    assert step_interval(30, 2.0) == pytest.approx(1 / 60) and step_interval(30, 0.5) == pytest.approx(1 / 15)
    for bad in (0, -1, math.nan, math.inf):
        with pytest.raises(ValueError, match="positive"):
            checked_speed(bad)
    playback = CountingPlayback(policy_hz=20)
    shown = []
    loop = SteppingLoop(playback, lambda p: shown.append(p.steps), speed=0.5)  # a step every 0.1 s
    loop.start()
    try:
        time.sleep(0.45)
        slow = playback.steps
        assert 1 <= slow <= 6  # never faster than the pace (0.45 s / 0.1 s, plus the first step at once)
        loop.speed = 100.0  # a step every 0.5 ms
        time.sleep(0.3)
        assert playback.steps - slow >= 15
        loop.paused = True
        time.sleep(0.05)  # a step in flight finishes
        held = playback.steps
        time.sleep(0.3)
        assert playback.steps == held and loop.paused
        loop.restart(1)  # shown at once, paused or not
        assert playback.restarts == [1] and shown[-1] == held
        loop.paused = False
        time.sleep(0.2)
        assert playback.steps > held
    finally:
        loop.stop()
    assert not loop.running and loop.error is None
    assert sorted(set(shown)) == list(range(1, playback.steps + 1))  # every step was shown

    failing = CountingPlayback(policy_hz=1000, fail_at=3)
    loop = SteppingLoop(failing, lambda p: None)
    loop.start()
    deadline = time.monotonic() + 5
    while loop.running and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not loop.running and isinstance(loop.error, RuntimeError) and failing.steps == 3


def test_the_figures_are_the_mjcf_geoms_posed_by_forward_kinematics(loaded):
    env, _ = loaded
    poser = CharacterPoser(env.character.mjcf_path)
    skeleton = env.character.structure
    meshes = poser.meshes()
    spec = mujoco.MjSpec.from_file(str(env.character.mjcf_path))
    bodies_with_geoms = {geom.parent.name for geom in spec.geoms}
    for copy in ("character", "ghost"):
        assert {m.body for m in meshes[copy]} == bodies_with_geoms
    # humanoid.xml: right_hip_geom is a capsule of radius 0.055 and half-length 0.15 along the body's z, centred
    # 0.21 m below the hip; its mesh spans that, in the body's frame.
    hip = next(m for m in meshes["character"] if m.body == "right_hip")
    low, high = hip.vertices.min(0), hip.vertices.max(0)
    np.testing.assert_allclose(high - low, [0.11, 0.11, 0.41], atol=2e-3)
    np.testing.assert_allclose(0.5 * (low + high), [0, 0, -0.21], atol=1e-3)
    with pytest.raises(ValueError, match="'floor'.*PLANE"):
        geom_mesh(mujoco, int(mujoco.mjtGeom.mjGEOM_PLANE), np.ones(3), "floor")

    frames = env.library.sample(torch.zeros(2, dtype=torch.long), torch.tensor([0.3, 0.8], dtype=torch.float64))
    simulated, reference = frames.joint_q[0].double().numpy(), frames.joint_q[1].double().numpy()
    poses = poser.pose(simulated, reference)
    pos, rot = skeleton.forward_kinematics(frames.joint_q)
    np.testing.assert_allclose(poses["character"].position, pos[0].numpy(), atol=1e-5)
    np.testing.assert_allclose(poses["ghost"].position, pos[1].numpy() + np.array(GHOST_OFFSET), atol=1e-5)
    wxyz = rot[0][:, [3, 0, 1, 2]].numpy()
    alignment = np.abs((poses["character"].wxyz * wxyz).sum(-1))  # q and -q are one rotation
    np.testing.assert_allclose(alignment, 1.0, atol=1e-5)


def test_the_page_shows_the_playback_and_its_controls_act(loaded):
    env, policy = loaded
    playback = Playback(env, policy.actor)
    page = ViewerPage(playback, env.character.mjcf_path, port=0, paused=True)
    try:
        assert page.url.startswith("http://127.0.0.1:") and page.port > 0
        assert page.play_button.label == "Play" and "NR 0.000" in page.status.content
        assert page.clip_menu.options == CLIPS and page.speed_menu.value == "1x"

        def shown_positions():  # in the /world frame, which the follow shift moves
            return np.stack([frame.position for frame in page.bodies["character"]])

        poses = page.poser.pose(*playback.joint_q())
        np.testing.assert_allclose(page.world.position, follow_shift(poses))
        np.testing.assert_allclose(shown_positions(), poses["character"].position, atol=1e-6)
        time.sleep(0.2)
        assert playback.steps == 0  # paused

        page.set_paused(False)
        assert page.play_button.label == "Pause"
        deadline = time.monotonic() + 30
        while playback.steps < 3 and time.monotonic() < deadline:
            time.sleep(0.02)
        page.set_paused(True)
        time.sleep(0.1)
        held, text = playback.steps, page.status.content
        assert held >= 3 and f"step {held} /" in text and ", paused" in text
        moved = page.poser.pose(*playback.joint_q())["character"].position
        np.testing.assert_allclose(shown_positions(), moved, atol=1e-6)
        assert np.abs(moved - poses["character"].position).max() > 1e-3
        time.sleep(0.2)
        assert playback.steps == held and page.status.content == text

        page.clip_menu.value = "run"  # as a choice in the browser's menu does
        assert playback.clip == 1 and playback.steps == 0 and "clip run" in page.status.content
        page.speed_menu.value = "2x"
        assert page.loop.speed == 2.0 and ", 2x" in page.status.content
        page.follow.value = False
        np.testing.assert_allclose(page.world.position, 0.0)
        np.testing.assert_allclose(page.grid.position, 0.0)
    finally:
        page.close()
    assert not page.loop.running


def test_status_text_names_the_last_episode(loaded):
    env, policy = loaded
    playback = Playback(env, policy.actor)
    while playback.step() is None:
        pass
    text = status_markdown(playback, 0.5, paused=False)
    last = playback.last_episode
    assert f"last episode: NR {last.nr:.3f}, {last.steps} steps" in text and "0.5x" in text


def test_the_script_turns_bad_arguments_into_one_line(run, tmp_path, capsys):
    script = view_program
    for argv, message in ((["speed=2"], "needs run=<dir>"), ([f"run={run}", "colour=red"], "unknown argument"),
                          ([f"run={run}", "port=http"], "TCP port"), ([f"run={run}", "speed=0"], "positive"),
                          ([f"run={run}", "seconds=x"], "positive"), ([f"run={run}", "speed=inf"], "positive")):
        with pytest.raises(SystemExit, match=message):
            script.parse(argv)
    with pytest.raises(FileNotFoundError, match="no run directory"):
        script.open_viewer(script.parse([f"run={tmp_path / 'missing'}"]))
    with pytest.raises(SystemExit, match="not one of the run's clips: walk, run"):
        script.open_viewer(script.parse([f"run={run}", "clip=backflip"]))
    page, env = script.open_viewer(script.parse([f"run={run}", "port=0", "clip=run", "speed=0.25", "seconds=2"]))
    try:
        assert page.playback.clip == 1 and page.loop.speed == 0.25 and page.playback.horizon == 60
        assert f"viewer: {page.url}" in capsys.readouterr().out
    finally:
        page.close()
        env.close()
