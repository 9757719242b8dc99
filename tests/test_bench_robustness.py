"""The robustness benchmark (scripts/bench_robustness.py, mimic.algos.robustness): the level search's bookkeeping,
the push times, and the script end to end on a tiny run on the CPU."""

from __future__ import annotations

from types import SimpleNamespace

import imageio.v3 as iio
import pytest
import torch

from mimic.algos.checkpoint import CheckpointError
from mimic.algos.robustness import Job, force_levels, largest_survived, next_round, trial_start_steps
from mimic.commands.bench_robustness import measure
from mimic.errors import ConfigError
from tests.tiny_run import write_run

# Trials pushed early in the walk (seed 1 draws push times of 0.07-0.3 s) and watched briefly: the untrained policy
# (its last layer is zero, so it plays the reference pose through the PD drives) stands that long unpushed.
BENCH = ["push.trials=4", "push.force_step=500", "push.max_force=1500", "max_envs=16", "timing.settle_s=0",
         "timing.watch_s=0.3", "seed=1", "projectile.trials=4", "projectile.speeds=[15,30]"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A run directory as scripts/train.py writes it: the default humanoid walk's untrained networks."""
    return write_run(tmp_path_factory.mktemp("robustness") / "run", "env.num_envs=2", "algo.actor_hidden=[32]",
                     "algo.critic_hidden=[16]", "algo.hidden_precision=float32")


def bench():
    return measure


def test_levels_rounds_and_the_largest_force_survived():
    assert force_levels(50.0, 175.0) == [50.0, 100.0, 150.0]
    assert force_levels(50.0, 200.0) == [50.0, 100.0, 150.0, 200.0]
    pending = {"forward": [50.0, 100.0, 150.0], "left": [50.0]}
    assert next_round(pending, 3) == [Job("forward", 50.0), Job("left", 50.0), Job("forward", 100.0)]
    assert pending == {"forward": [150.0], "left": []}
    assert next_round(pending, 3) == [Job("forward", 150.0)] and next_round(pending, 3) == []
    levels = [(50.0, 1.0), (100.0, 0.95), (150.0, 0.5), (200.0, 1.0)]
    assert largest_survived(levels, 0.9) == 100.0  # 200 N is past the first level not survived
    assert largest_survived(levels, 0.4) == 200.0
    assert largest_survived([(50.0, 0.5)], 0.9) == 0.0


def test_push_times_cover_a_cycle_of_a_looping_clip_and_a_phase_range_of_one_that_ends():
    library = SimpleNamespace(durations=torch.tensor([1.0, 2.0], dtype=torch.float64),
                              loop=torch.tensor([True, False]))
    cfg = SimpleNamespace(settle_s=0.5, phase_range=[0.25, 0.75])
    clips = torch.tensor([0, 0, 1, 1, 1])
    u = torch.tensor([0.0, 0.9, 0.0, 0.5, 1.0])
    start = trial_start_steps(library, clips, u, cfg, policy_hz=30, window=6)
    # looping: 0.5 s + u * 1 s; once: (0.25 + 0.5 u) * 2 s, at most 2 s - the window (54 steps)
    assert start.tolist() == [15, 42, 15, 30, 45]
    assert trial_start_steps(library, clips, u, SimpleNamespace(settle_s=0.5, phase_range=[1.0, 1.0]), 30,
                             6).tolist()[2:] == [54, 54, 54]


def test_bad_run_or_keys_are_one_clear_error(run, tmp_path):
    with pytest.raises(FileNotFoundError, match="no run directory or checkpoint at .*nowhere"):
        bench()([f"run={tmp_path / 'nowhere'}"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(CheckpointError, match="no checkpoint found"):
        bench()([f"run={tmp_path / 'empty'}"])
    with pytest.raises(ConfigError, match="push.trails"):
        bench()([f"run={run}", "push.trails=3"])
    with pytest.raises(ConfigError, match="whole number of policy steps"):
        bench()([f"run={run}", "push.duration_s=0.25"])
    with pytest.raises(ConfigError, match="aim_body='belly'"):
        bench()([f"run={run}", "projectile.aim_body=belly"])
    with pytest.raises(ConfigError, match="tests="):
        bench()([f"run={run}", "tests=[jump]"])
    with pytest.raises(SystemExit):
        bench()(["push.trials=3"])  # no run


def test_the_script_measures_pushes_and_balls_and_writes_the_tables_and_a_video(run, tmp_path):
    out, video = tmp_path / "ROBUSTNESS.md", tmp_path / "push.mp4"
    result = bench()([f"run={run}", *BENCH, "--out", str(out), "--video", str(video)])
    search = result["search"]
    assert search.unpushed == 1.0  # every fall below is the push's doing
    fractions = [fraction for levels in search.levels.values() for _, fraction in levels]
    assert all(0.0 <= f <= 1.0 for f in fractions) and min(fractions) < 0.9  # and some pushes do fell it
    for direction in ("forward", "backward", "left", "right"):
        levels = search.levels[direction]
        forces = [force for force, _ in levels]
        assert forces == [500.0 * (i + 1) for i in range(len(forces))]  # rising, from the first level
        # A direction stops at its first level not survived (its round may have taken the next one already).
        failed = [i for i, (_, fraction) in enumerate(levels) if fraction < 0.9]
        assert not failed or len(levels) <= failed[0] + 2
        largest = search.largest[direction]
        assert largest == largest_survived(levels, 0.9)
        cell = f">= {largest:g} (the last level)" if search.exhausted[direction] else \
            (f"{largest:g}" if largest else "< 500")
        assert f"| {direction} | {cell} |" in result["table"]
    # Balls of 2 kg at 15 and 30 m/s, aimed at the walking character's chest from all round: they hit it.
    balls = result["projectiles"]
    assert [row.speed for row in balls] == [15.0, 30.0] and all(row.thrown == 4 for row in balls)
    assert all(row.hits >= 3 and row.hits_survived <= row.hits for row in balls)
    for row in balls:
        survived = f"{row.hits_survived / row.hits:.2f} ({row.hits_survived}/{row.hits})"
        assert f"| {row.speed:g} | {row.hits}/4 | {survived} |" in result["table"]
    text = out.read_text()
    assert text.count("### humanoid walk") == 1 and "| force (N) | forward | backward | left | right |" in text
    assert "| ball speed (m/s) | hits / thrown | hits survived | misses survived |" in text
    assert text.strip() == result["table"].strip()
    assert result["video"] == video and search.video is not None and search.video.direction == "forward"
    frames = iio.imread(video)
    assert len(frames) == len(search.video.sim_q) > search.video.start_step + search.window_steps
