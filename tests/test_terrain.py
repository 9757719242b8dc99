"""Terrains: height queries against hand values and against MuJoCo's own heightfield, the kinds' generators, the
env on a terrain (spawn, reward ground, observation, different terrain per env, both layouts), the heightmap
observation, the traverse task, and ``terrain=flat`` leaving everything as it was."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest
import torch

from mimic.config import TaskCfg, TerrainCfg, compose_config, run_config, typed_section
from mimic.envs.factory import make_env
from mimic.envs.heightmap import HeightmapGrid
from mimic.envs.mimic_env import MimicEnv
from mimic.envs.tasks import make_task
from mimic.envs.terrain import HeightField, Terrain, build_terrain, raised
from mimic.envs.terrain_kinds import beam_centre, check_terrain_cfg, strip
from mimic.errors import ConfigError
from mimic.motion.rotations import quat_from_rotvec

# A small strip terrain (few cells, few strips) keeps the env builds of these tests quick.
SMALL = ["terrain.cell=0.1", "terrain.strips=3", "terrain.strip_length=14.0", "terrain.strip_width=2.0"]


def terrain_cfg(kind: str, *overrides: str) -> TerrainCfg:
    return typed_section(compose_config(f"terrain={kind}", *overrides).terrain, TerrainCfg, "terrain")


def field(heights, cell=0.1, origin=(0.0, 0.0), floor=-1.0) -> HeightField:
    return HeightField(torch.as_tensor(heights, dtype=torch.float32), cell, origin, floor)


def uniform_terrain(num_envs: int, heights, cell=0.1, spacing=3.0, floor=-1.0) -> Terrain:
    """A hand-made terrain: ``heights`` [rows, cols] centred on the world origin, env i's origin at y = (i - (n -
    1) / 2) * spacing on the field's centre line, path +x."""
    heights = torch.as_tensor(heights, dtype=torch.float32)
    rows, cols = heights.shape
    hf = field(heights, cell, (-0.5 * (cols - 1) * cell, -0.5 * (rows - 1) * cell), floor)
    y = (torch.arange(num_envs, dtype=torch.float32) - 0.5 * (num_envs - 1)) * spacing
    origins = torch.stack([torch.zeros(num_envs), y, torch.zeros(num_envs)], -1)
    return Terrain("hand", hf, origins, torch.zeros(num_envs, dtype=torch.long), torch.zeros(1, cols))


# ------------------------------------------------------------------------------------------- height queries
def test_height_of_a_step_and_a_gap_by_hand():
    xs = np.arange(31) * 0.1  # a 3 m long field, 3 rows, constant across y
    # A step up to 0.2 m from x = 1.0 on, a gap 0.5 m deep from x = 2.0 to 2.4 (vertices strictly inside it).
    profile = np.where(xs >= 1.0 - 1e-9, 0.2, 0.0)
    profile[(xs > 2.0 + 1e-9) & (xs < 2.4 - 1e-9)] = -0.5
    hf = field(np.tile(profile, (3, 1)))
    q = torch.tensor([[0.5, 0.1], [1.5, 0.05], [0.95, 0.1], [2.2, 0.1], [2.05, 0.1], [-0.3, 0.1], [1.5, 5.0]])
    expected = torch.tensor([0.0, 0.2,
                             0.1,  # halfway up the one-cell ramp between the vertices at 0.9 m and 1.0 m
                             -0.5,  # in the gap
                             0.2 + 0.5 * (-0.5 - 0.2),  # halfway down its wall
                             -1.0, -1.0])  # beyond the field: the floor
    torch.testing.assert_close(hf.height_at(q), expected, atol=1e-6, rtol=0)


def test_each_cell_is_two_triangles_split_along_its_rising_diagonal():
    # One cell, only the vertex at (x1, y0) raised: on the lower-right triangle (u >= v) it shows, on the
    # upper-left one it does not; along the diagonal both agree.
    hf = field([[0.0, 1.0], [0.0, 0.0]], cell=1.0)
    q = torch.tensor([[0.5, 0.25], [0.25, 0.5], [0.5, 0.5], [1.0, 0.0], [0.9, 0.1]])
    torch.testing.assert_close(hf.height_at(q), torch.tensor([0.25, 0.0, 0.0, 1.0, 0.8]), atol=1e-6, rtol=0)


def test_heights_match_mujocos_heightfield():
    """The query against ``mj_ray`` straight down onto the heightfield MuJoCo compiled from the terrain."""
    env = make_env(compose_config("terrain=mixed", *SMALL), num_envs=2)
    shard = env.sim.backend.shards[0]
    m, d = shard.mj_model, shard.mj_data
    mujoco.mj_forward(m, d)
    hfield = int(np.flatnonzero(m.geom_type == mujoco.mjtGeom.mjGEOM_HFIELD)[0])
    hf = env.terrain.field
    rows, cols = hf.heights.shape
    rng = np.random.default_rng(0)
    points = np.stack([hf.origin[0] + rng.uniform(0, (cols - 1) * hf.cell, 3000),
                       hf.origin[1] + rng.uniform(0, (rows - 1) * hf.cell, 3000)], 1)
    hit, geom = [], np.zeros(1, np.int32)
    for x, y in points:
        distance = mujoco.mj_ray(m, d, np.array([x, y, 10.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, geom)
        hit.append(10.0 - distance if distance >= 0 and geom[0] == hfield else np.nan)  # nan: a character hit
    hit = np.array(hit)
    ours = hf.height_at(torch.tensor(points, dtype=torch.float32)).numpy()
    seen = ~np.isnan(hit)
    assert seen.sum() > 2500 and np.ptp(ours[seen]) > 0.5  # obstacles were probed, not just flat ground
    np.testing.assert_allclose(ours[seen], hit[seen], atol=1e-4)


def test_raised_moves_positions_only():
    from tests.character_states import humanoid_layout, random_state
    s = random_state(humanoid_layout(), n=3, seed=1)
    up = raised(s, torch.tensor([0.5, -1.0, 0.0]))
    dz = torch.tensor([0.5, -1.0, 0.0])
    torch.testing.assert_close(up.body_pos[..., 2] - s.body_pos[..., 2], dz[:, None].expand(3, s.body_pos.shape[1]))
    torch.testing.assert_close(up.joint_q[:, 2] - s.joint_q[:, 2], dz)
    torch.testing.assert_close(up.com_pos - s.com_pos, torch.stack([0 * dz, 0 * dz, dz], -1))
    assert torch.equal(up.root_rot, s.root_rot) and torch.equal(up.body_lin_vel, s.body_lin_vel)
    assert torch.equal(up.joint_q[:, 3:], s.joint_q[:, 3:]) and torch.equal(up.joint_qd, s.joint_qd)


# ------------------------------------------------------------------------------------------- the kinds
def test_stairs_climb_flights_and_come_back_down():
    cfg = terrain_cfg("stairs")
    xs = np.arange(0.0, cfg.strip_length, 0.01)
    heights, yaw = strip(cfg, np.random.default_rng(3), xs, np.zeros(2))
    profile = heights[0]
    assert np.all(profile[xs < cfg.start_length - 1e-9] == 0.0) and np.all(yaw == 0.0)
    rises = np.diff(profile)[np.abs(np.diff(profile)) > 1e-9]
    assert len(rises) > 10
    assert np.all((np.abs(rises) >= cfg.step_height[0] - 1e-9) & (np.abs(rises) <= cfg.step_height[1] + 1e-9))
    assert profile.min() >= -1e-9 and profile.max() <= cfg.steps_per_flight[1] * cfg.step_height[1] + 1e-9
    assert np.all(heights == heights[0])  # the same across the strip


def test_gaps_have_their_widths_and_depth():
    cfg = terrain_cfg("gaps")
    xs = np.arange(0.0, cfg.strip_length, 0.005)
    profile = strip(cfg, np.random.default_rng(4), xs, np.zeros(1))[0][0]
    assert set(np.unique(profile)) == {0.0, -cfg.pit_depth}
    in_gap = np.concatenate([[0], (profile < 0).astype(int), [0]])
    starts, ends = np.flatnonzero(np.diff(in_gap) == 1), np.flatnonzero(np.diff(in_gap) == -1)
    widths = (ends - starts) * 0.005
    assert len(widths) > 10 and xs[starts[0]] >= cfg.start_length
    assert np.all((widths >= cfg.gap_length[0] - 0.01) & (widths <= cfg.gap_length[1] + 0.01))


def test_mixed_obstacles_stay_within_their_levels():
    cfg = terrain_cfg("mixed")
    xs = np.arange(0.0, cfg.strip_length, 0.01)
    profile = strip(cfg, np.random.default_rng(5), xs, np.zeros(1))[0][0]
    assert (profile == -cfg.pit_depth).any() and (profile > 0).any()  # gaps and raised ground
    solid = profile[profile > -cfg.pit_depth]
    assert solid.min() >= -1e-9 and solid.max() <= 3 * cfg.step_height[1] + cfg.block_height[1] + 1e-9


def test_the_beam_winds_and_its_path_follows_it():
    cfg = terrain_cfg("beam")
    xs = np.arange(0.0, cfg.strip_length, 0.02)
    ys = np.arange(-1.5, 1.5, 0.02)
    heights, yaw = strip(cfg, np.random.default_rng(6), xs, ys)
    offset, _ = beam_centre(cfg, np.random.default_rng(6), xs)
    beyond = xs > cfg.start_length + 0.5
    assert np.abs(offset[beyond]).max() >= cfg.beam_amplitude[0] - 1e-6  # it does swing sideways
    # Every column past the run-up has ground only around the centre line, about beam_width wide across it.
    for j in np.flatnonzero(beyond)[::25]:
        on = ys[heights[:, j] == 0.0]
        assert on.size and abs(on.mean() - offset[j]) < 0.03
        assert (on.max() - on.min()) * math.cos(yaw[j]) == pytest.approx(cfg.beam_width, abs=0.05)
    # The path's yaw is the centre line's direction: tan(yaw) = d offset / dx.
    slope = np.gradient(offset, xs)
    np.testing.assert_allclose(np.tan(yaw[beyond]), slope[beyond], atol=0.02)


def test_a_kind_needs_its_keys_and_takes_no_others():
    with pytest.raises(ConfigError, match=r"terrain 'gaps': needs \['gap_length'\]"):
        check_terrain_cfg(terrain_cfg("gaps", "terrain.gap_length=null"))
    with pytest.raises(ConfigError, match=r"takes no \['beam_width'\]"):
        check_terrain_cfg(terrain_cfg("stairs", "terrain.beam_width=0.3"))
    with pytest.raises(ConfigError, match="swings"):
        check_terrain_cfg(terrain_cfg("beam", "terrain.strip_width=1.0"))
    with pytest.raises(ConfigError, match=r"gap_length must be a range"):
        check_terrain_cfg(terrain_cfg("gaps", "terrain.gap_length=[0.8,0.3]"))


def test_strips_lie_side_by_side_and_envs_share_them_round_robin():
    cfg = terrain_cfg("gaps", *SMALL)
    t = build_terrain(cfg, 5, 0, "cpu")
    assert t.env_strip.tolist() == [0, 1, 2, 0, 1]
    y = t.env_origins[:, 1]
    torch.testing.assert_close(y[1] - y[0], torch.tensor(cfg.strip_width))
    assert torch.equal(t.env_origins[0], t.env_origins[3])
    # Each env's ground along its path: its own strip's gaps, not a neighbour's.
    ahead = torch.stack([torch.linspace(0, 12.0, 600), torch.zeros(600)], -1).expand(5, 600, 2)
    ground = t.height(ahead)
    assert torch.equal(ground[0], ground[3]) and not torch.equal(ground[0], ground[1])
    assert not torch.equal(ground[1], ground[2])
    # The same seed draws the same terrain, another seed another one.
    assert torch.equal(build_terrain(cfg, 5, 0, "cpu").field.heights, t.field.heights)
    assert not torch.equal(build_terrain(cfg, 5, 1, "cpu").field.heights, t.field.heights)
    assert build_terrain(terrain_cfg("flat"), 5, 0, "cpu") is None


# ------------------------------------------------------------------------------------------- heightmap
def test_a_step_ahead_shows_in_the_heightmap_rows_ahead_and_turns_with_the_heading():
    # Ground 0 for x < 1 m, 0.3 m from x = 1 m on (vertices 0.1 m apart; the ramp is the cell before 1 m).
    xs = torch.arange(-40, 41) * 0.1
    heights = torch.where(xs >= 1.0 - 1e-6, 0.3, 0.0).expand(81, 81)
    t = uniform_terrain(1, heights)
    grid = HeightmapGrid([8, 5], spacing=0.5, forward=1.0)  # rows ahead at -0.75 .. 2.75 m, columns -1 .. 1 m
    root = torch.tensor([[0.0, 0.0, 0.9]])
    facing_x = torch.tensor([[0.0, 0.0, 0.0, 1.0]])
    image = grid.observe(t, root, facing_x).reshape(8, 5)
    ahead = torch.tensor([-0.75 + 0.5 * i for i in range(8)])
    expected_rows = torch.where(ahead >= 1.0, 0.3, 0.0) - 0.9
    torch.testing.assert_close(image, expected_rows[:, None].expand(8, 5), atol=1e-6, rtol=0)
    # Facing +y (yaw 90 deg), the step at x >= 1 lies to the character's right: columns at lateral <= -1 m.
    facing_y = quat_from_rotvec(torch.tensor([[0.0, 0.0, math.pi / 2]]))
    image = grid.observe(t, root, facing_y).reshape(8, 5)
    lateral = torch.tensor([-1.0, -0.5, 0.0, 0.5, 1.0])
    expected_cols = torch.where(-lateral >= 1.0, 0.3, 0.0) - 0.9
    torch.testing.assert_close(image, expected_cols[None, :].expand(8, 5), atol=1e-5, rtol=0)
    # ... and the root's height is subtracted: 0.5 m higher, every entry 0.5 lower.
    torch.testing.assert_close(grid.observe(t, root + torch.tensor([0.0, 0.0, 0.5]), facing_y),
                               image.reshape(1, -1) - 0.5, atol=1e-6, rtol=0)


# ------------------------------------------------------------------------------------------- the env
def foot_sole_heights(env) -> torch.Tensor:
    """[N] lowest point of either foot box of each env above the ground under that point (MuJoCo's geoms)."""
    lows = []
    for shard in env.sim.backend.shards:
        m, d = shard.mj_model, shard.mj_data
        mujoco.mj_kinematics(m, d)
        feet = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX]
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
        per_char = {}
        for g in feet:
            points = d.geom_xpos[g] + (corners * m.geom_size[g]) @ d.geom_xmat[g].reshape(3, 3).T
            ground = env.terrain.field.height_at(torch.tensor(points[:, :2], dtype=torch.float32)).numpy()
            char = int(shard.geom_char[g])
            per_char[char] = min(per_char.get(char, np.inf), float((points[:, 2] - ground).min()))
        lows += [per_char[c] for c in range(shard.count)]
    return torch.tensor(lows)


def test_rsi_spawns_on_the_ground_under_the_character():
    """On a plateau 0.4 m up, every RSI start has its lower foot on the ground (not below it, within 2 cm above);
    over a 0.15 m step under the characters, no foot starts below the ground."""
    cfg = compose_config("terrain=gaps", *SMALL)
    env = make_env(cfg, num_envs=8)  # its character, clips and settings, on hand-made terrains below
    plateau = uniform_terrain(8, torch.full((41, 201), 0.4), spacing=0.5)
    on_plateau = MimicEnv(env.character, env.library, cfg.reward, env.settings, seed=3, terrain=plateau)
    on_plateau.reset()
    low = foot_sole_heights(on_plateau)
    assert float(low.min()) >= -1e-3 and float(low.max()) <= 0.02, low
    state = on_plateau.sim.get_state()
    ref = on_plateau.reference_state()
    torch.testing.assert_close(state.root_pos[:, 2], ref.root_pos[:, 2] + 0.4, atol=1e-5, rtol=0)
    # A step of 0.15 m at x = 0.3 m (env-local) under each character's feet.
    xs = torch.arange(-100, 101) * 0.1
    step = uniform_terrain(8, torch.where(xs >= 0.3, 0.15, 0.0).expand(41, 201).clone(), spacing=0.5)
    on_step = MimicEnv(env.character, env.library, cfg.reward, env.settings, seed=3, terrain=step)
    on_step.reset()
    assert float(foot_sole_heights(on_step).min()) >= -1e-3


def test_observation_reward_and_ground_on_a_terrain():
    env = make_env(compose_config("terrain=stairs", "task=traverse", *SMALL), num_envs=3)
    td = env.reset()
    layout = env.heightmap_layout
    assert layout["shape"] == tuple(env.settings.heightmap_size)
    obs = td["observation"]
    assert obs.shape[-1] == layout["start"] + layout["shape"][0] * layout["shape"][1]
    state = env.sim.get_state()
    # On the run-up the ground is 0: the root height entry (index 1) is the root's z, the heightmap -z.
    torch.testing.assert_close(obs[:, 1], state.root_pos[:, 2])
    # The first row lies 0.94 m behind the root; its middle columns (within 0.75 m of the centre line) on the
    # run-up (the outer ones reach past the 2 m wide strips of the first and last env).
    behind = obs[:, layout["start"] + 10: layout["start"] + 22]
    torch.testing.assert_close(behind, -state.root_pos[:, 2:3].expand(3, 12), atol=1e-6, rtol=0)
    td = env.step(td.set("action", torch.zeros(3, env.action_spec.shape[-1])))
    assert torch.isfinite(td["next", "observation"]).all() and torch.isfinite(td["next", "reward"]).all()
    assert set(env.task.metric_names) <= set(td["next"].keys())


def test_envs_see_different_terrain_in_the_physics():
    """Characters of one shard dropped on different strips land on different ground: the one whose strip is a
    step higher under it stands higher by that much (one world holds every env's strip)."""
    heights = torch.zeros(61, 61)
    heights[:30] = 0.25  # the strip of env 0 (y < 0) is 0.25 m up, env 1's (y > 0) at 0
    t = uniform_terrain(2, heights, spacing=3.0)
    cfg = compose_config("terrain=gaps", *SMALL)
    base = make_env(cfg, num_envs=2)
    env = MimicEnv(base.character, base.library, cfg.reward, dataclasses.replace(base.settings, rsi=False),
                   seed=0, terrain=t)
    env.reset()  # both at the clip's start, each on its own ground
    start = env.sim.get_state().root_pos[:, 2].clone()
    env.sim.set_targets(env.reference_state().joint_q[:, 7:])
    for _ in range(10):
        env.sim.step()
    z = env.sim.get_state().root_pos[:, 2]
    assert float(start[0] - start[1]) == pytest.approx(0.25, abs=1e-5)
    assert float(z[0] - z[1]) == pytest.approx(0.25, abs=0.01) and float((start - z).abs().max()) < 0.2


@pytest.mark.parametrize("task", ["none", "traverse"])
def test_on_a_plateau_the_reward_is_the_flat_grounds(task):
    """The same episodes on the plane and 0.4 m up on a plateau score the same imitation reward: under the paper's
    world frames (task none) the reference is raised onto the ground under it, under the heading frames (task
    traverse) heights are taken above the ground under each root."""
    cfg = compose_config(f"task={task}")
    flat = make_env(cfg, num_envs=4)
    plateau = uniform_terrain(4, torch.full((41, 201), 0.4), spacing=0.5)
    task_cfg = typed_section(cfg.task, TaskCfg, "task")
    high = MimicEnv(flat.character, flat.library, cfg.reward, flat.settings, seed=0, terrain=plateau,
                    task=make_task(task_cfg, flat.character, flat.settings, flat.library, terrain=plateau),
                    task_weights=flat.task_weights)
    flat.set_seed(0)
    a, b = flat.reset(), high.reset()
    torch.testing.assert_close(high.sim.get_state().root_pos[:, 2], flat.sim.get_state().root_pos[:, 2] + 0.4)
    zero = torch.zeros(4, flat.action_spec.shape[-1])
    for _ in range(2):
        a, b = flat.step(a.set("action", zero))["next"], high.step(b.set("action", zero))["next"]
    for term in ("end_effector", "com", "imitation"):
        torch.testing.assert_close(b["reward_terms", term], a["reward_terms", term], atol=0.02, rtol=0)
    assert float(a["reward_terms", "end_effector"].min()) > 0.3  # a reward a 0.4 m offset would wipe out


def test_a_root_down_in_the_pit_ends_the_episode_under_et():
    heights = torch.zeros(61, 61)
    heights[30:] = -2.0  # env 1 (y > 0) starts down in the pit, on its floor
    t = uniform_terrain(2, heights, spacing=3.0, floor=-2.0)
    cfg = compose_config("terrain=gaps", *SMALL)
    base = make_env(cfg, num_envs=2)
    fell = {}
    for et in (True, False):
        env = MimicEnv(base.character, base.library, cfg.reward, dataclasses.replace(base.settings, et=et), seed=0,
                       terrain=t)
        td = env.reset()
        fell[et] = env.step(td.set("action", torch.zeros(2, env.action_spec.shape[-1])))["next", "fell"].flatten()
    assert fell[True].tolist() == [False, True] and fell[False].tolist() == [False, False]


def test_flat_terrain_leaves_the_env_exactly_as_without_one():
    plain = make_env(compose_config("task=heading"), num_envs=3)
    flat = make_env(compose_config("task=heading", "terrain=flat"), num_envs=3)
    assert flat.terrain is None and flat.heightmap_layout is None
    a, b = plain.reset(), flat.reset()
    actions = torch.randn(4, 3, plain.action_spec.shape[-1], generator=torch.Generator().manual_seed(0)) * 0.1
    for action in actions:
        a = plain.step(a.set("action", action))["next"]
        b = flat.step(b.set("action", action))["next"]
        assert torch.equal(a["observation"], b["observation"]) and torch.equal(a["reward"], b["reward"])


def test_a_run_saved_before_terrains_resumes_on_flat_ground():
    from omegaconf import OmegaConf

    from mimic.config import resume_differences
    cli = compose_config()
    saved = OmegaConf.to_container(cli, resolve=True, enum_to_str=True)
    del saved["terrain"]
    assert run_config(saved).terrain.name == "flat"
    assert resume_differences(saved, cli) == []


def test_a_video_draws_the_env_local_terrain_under_the_character():
    """What scripts/replay.py hands the renderer: the env's ground around its path, in its env-local frame, as
    MuJoCo's heightfield of the video's scene (probed with a ray, no OpenGL needed)."""
    from mimic.render import MujocoScene

    t = build_terrain(terrain_cfg("stairs", *SMALL), 2, 0, "cpu")
    ground = t.local_ground(1, (-1.0, -1.0), (12.0, 1.0))
    assert ground.heights.shape[0] < t.field.heights.shape[0]  # cropped to the rectangle (plus a cell)
    scene = MujocoScene(load_character_mjcf(), ground=ground)
    m, d = scene.model, scene.data
    mujoco.mj_forward(m, d)
    terrain_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "terrain")
    geom = np.zeros(1, np.int32)
    for x in (0.5, 6.3, 8.8, 11.0):
        distance = mujoco.mj_ray(m, d, np.array([x, 0.55, 5.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, geom)
        assert geom[0] == terrain_geom
        expected = float(t.height(torch.tensor([[[x, 0.55]]] * 2))[1, 0])
        assert 5.0 - distance == pytest.approx(expected, abs=1e-4)


def load_character_mjcf():
    from mimic.envs.character import load_character
    return load_character("humanoid").mjcf_path


@pytest.mark.slow
def test_envs_see_different_terrain_on_the_worlds_layout():
    """The GPU layout (MuJoCo-Warp worlds, here on the CPU): every world shares the one heightfield as a global
    shape and its character lives at its env's origin on it, so two worlds stand on different ground."""
    heights = torch.zeros(61, 61)
    heights[:30] = 0.25
    t = uniform_terrain(2, heights, spacing=3.0)
    cfg = compose_config("terrain=gaps", *SMALL, "env.layout=worlds")
    base = make_env(cfg, num_envs=2)
    env = MimicEnv(base.character, base.library, cfg.reward, dataclasses.replace(base.settings, rsi=False),
                   seed=0, terrain=t)
    env.reset()
    start = env.sim.get_state().root_pos.clone()
    env.sim.set_targets(env.reference_state().joint_q[:, 7:])
    for _ in range(10):
        env.sim.step()
    end = env.sim.get_state().root_pos
    torch.testing.assert_close(start[:, :2], torch.zeros(2, 2))  # env-local, as on the CPU layout
    assert float(start[0, 2] - start[1, 2]) == pytest.approx(0.25, abs=1e-5)
    assert float(end[0, 2] - end[1, 2]) == pytest.approx(0.25, abs=0.01)
