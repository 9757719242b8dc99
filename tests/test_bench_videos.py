"""The --videos paths of bench_terrain and bench_throw: each report renders an MP4 per run (or per variant)
through mimic.replay, on tiny untrained runs with short episodes."""

import imageio.v3 as iio

from mimic.commands import bench_terrain, bench_throw
from tests.bench_scripts import tiny_run


def frames(path) -> int:
    return len(iio.imread(path))


def test_terrain_report_renders_a_video_per_run(tmp_path):
    root = tmp_path / "terrain"
    tiny_run(root / "run_flat", "skill=run", "task=traverse", "env.eval_horizon_s=0.2")
    videos = tmp_path / "videos"
    assert bench_terrain.main(["report", "--root", str(root), "--flat", "run_flat", "--eval-episodes", "2",
                               "--videos", str(videos), "--out", str(tmp_path / "T.md")]) == 0
    video = videos / "terrain_run_flat.mp4"
    assert 2 <= frames(video) <= 7  # the episode's steps and its first frame, at most the 6-step horizon
    assert f"`{video}`" in (tmp_path / "T.md").read_text()


def test_throw_report_renders_a_video_per_variant(tmp_path):
    root = tmp_path / "throw"
    tiny_run(root / "imitation_task_s0", "skill=throw", "task=throw", "env.et=true")
    videos = tmp_path / "videos"
    assert bench_throw.main(["report", "--root", str(root), "--variants", "imitation_task", "--seeds", "0",
                             "--episodes", "2", "--videos", str(videos), "--out", str(tmp_path / "T.md")]) == 0
    video = videos / "throw_imitation_task.mp4"
    assert frames(video) >= 2
    assert f"`{video}`" in (tmp_path / "T.md").read_text()
