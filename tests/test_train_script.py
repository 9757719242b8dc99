"""scripts/train.py and scripts/replay.py end to end on the real humanoid env (tiny networks, CPU): a run that
is SIGKILLed mid-training resumes from its last checkpoint, a truncated checkpoint is skipped with a warning,
and replay writes an MP4 with one frame per step."""

import os
import signal
import subprocess
import sys
import time

import imageio.v3 as iio
import pytest

from mimic import PROJECT_ROOT
from mimic.algos.checkpoint import list_checkpoints, load_latest

TINY = ["env.num_envs=2", "train.steps_per_env=4", "train.checkpoint_every=1", "train.keep_checkpoints=3",
        "train.eval_every=0", "algo.actor_hidden=[32]", "algo.critic_hidden=[32]", "algo.num_epochs=1",
        "algo.num_minibatches=1", "hydra/job_logging=disabled", "hydra/hydra_logging=disabled"]


def train(run_dir, *extra, wait=True):
    cmd = [sys.executable, str(PROJECT_ROOT / "scripts" / "train.py"), f"run_dir={run_dir}", *TINY, *extra]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    if wait:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)


# ~30 s of real training subprocesses; the resume and checkpoint-corruption paths also have fast tests in
# test_checkpoint.py and test_run_safety.py
@pytest.mark.slow
def test_sigkill_resume_and_corrupt_checkpoint(tmp_path):
    run = tmp_path / "run"
    proc = train(run, "train.max_iterations=1000", wait=False)
    deadline = time.time() + 300
    while len(list_checkpoints(run)) < 3 and time.time() < deadline:
        time.sleep(0.5)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert len(list_checkpoints(run)) >= 3, "training never wrote its checkpoints"
    metrics = (run / "metrics.csv").read_text().strip().splitlines()
    assert {"reward_pose", "reward_end_effector", "reward_imitation"} <= set(metrics[0].split(","))  # the terms
    last_logged = int(metrics[-1].split(",")[0])
    path, state = load_latest(run)
    assert last_logged - int(state["iteration"]) <= 1  # at most one iteration lost

    # A torn newest checkpoint: resume must skip it (with a warning naming it) and use the previous one.
    newest = list_checkpoints(run)[-1]
    newest.write_bytes(newest.read_bytes()[:100])
    previous_iteration = int(load_latest(run)[1]["iteration"])
    out = train(run, f"resume={run}", f"train.max_iterations={previous_iteration + 2}")
    assert out.returncode == 0, out.stderr[-2000:]
    assert newest.name in out.stderr
    # It says what it resumed and how it ended; Warp's banner and module lines went to train.log only.
    resumed = run / "checkpoints" / f"ckpt_{previous_iteration:08d}.pt"
    assert f"resumed {resumed} (iteration {previous_iteration}," in out.stdout
    assert f"done: run directory {run} | stopped (max_iterations) at iteration {previous_iteration + 2}" in out.stdout
    assert "Warp" not in out.stdout + out.stderr and "load on device" not in out.stdout + out.stderr
    log = (run / "train.log").read_text()
    assert "Warp 1." in log and "load on device" in log and "building 2 training envs of humanoid" in log
    assert (run / "checkpoints" / f"{newest.name}.rejected").exists()  # the torn one, set aside
    _, state = load_latest(run)
    assert int(state["iteration"]) == previous_iteration + 2
    rows = [r.split(",")[0] for r in (run / "metrics.csv").read_text().strip().splitlines()[1:]]
    assert rows[-2:] == [str(previous_iteration + 1), str(previous_iteration + 2)]

    # Replay the result to a video.
    replay = subprocess.run([sys.executable, str(PROJECT_ROOT / "scripts" / "replay.py"), f"run={run}",
                             f"out={tmp_path / 'r.mp4'}", "seconds=1", "backend=matplotlib"],
                            capture_output=True, text=True, timeout=300)
    assert replay.returncode == 0, replay.stderr[-2000:]
    assert "NR " in replay.stdout
    steps = int(replay.stdout.split("episode length ")[1].split(" ")[0])
    frames = iio.imread(tmp_path / "r.mp4")
    assert frames.shape[0] == steps + 1 and frames.shape[1:] == (480, 640, 3)


def test_unknown_override_is_rejected(tmp_path):
    out = train(tmp_path / "x", "env.rsi=flase")
    assert out.returncode != 0 and "rsi" in out.stderr
