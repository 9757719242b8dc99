"""The GPU lease's device-side scripts (scripts/gpu/), run here on the CPU with LOCAL=1: a watch returns inside the
time it is given and leaves its snapshot, and a run set parses into the supervisor's runs."""

import os
import subprocess
import tarfile
import time

from mimic import PROJECT_ROOT

GPU = PROJECT_ROOT / "scripts" / "gpu"


def local_env(tmp_path, **extra):
    out = tmp_path / "out"
    out.mkdir(exist_ok=True)
    (tmp_path / "lease_t0").write_text(str(int(time.time())))
    return {**os.environ, "LOCAL": "1", "DEVICE": "cpu", "OUT": str(out), "ROOT": str(tmp_path / "runs"), **extra}


def test_a_watch_returns_inside_its_time_and_leaves_a_snapshot(tmp_path):
    """A watch given W seconds (here 27: it keeps 25 s for the call's transfers) must return inside W, even while the
    runs go on (a call of W plus the transfers must not overrun its limit), and leave the runs' metrics so far in
    $OUT/snapshot.tar.gz."""
    runs = tmp_path / "runs"
    (runs / "walk").mkdir(parents=True)
    (runs / "walk" / "metrics.csv").write_text("iteration,samples\n1,100\n")
    (runs / "walk.log").write_text("it 1\n")
    supervisor = subprocess.Popen(["sleep", "300"])  # a supervisor that outlives the watch
    try:
        (runs / "supervisor.pid").write_text(str(supervisor.pid))
        (runs / "supervisor.log").write_text("")
        t0 = time.monotonic()
        out = subprocess.run(["bash", str(GPU / "watch.sh"), "27"], env=local_env(tmp_path), cwd=PROJECT_ROOT,
                             capture_output=True, text=True, timeout=120)
        took = time.monotonic() - t0
    finally:
        supervisor.kill()
    assert out.returncode == 0, out.stderr
    assert took < 27, f"a 27 s watch took {took:.0f} s"
    with tarfile.open(tmp_path / "out" / "snapshot.tar.gz") as snapshot:
        assert "./walk/metrics.csv" in snapshot.getnames()


def test_every_run_set_names_its_runs_once_with_a_budget():
    for path in sorted((GPU / "sets").glob("*.txt")):
        lines = [line for line in path.read_text().splitlines() if line.strip() and not line.startswith("#")]
        common = [line for line in lines if line.startswith("common:")]
        runs = [line.split() for line in lines if not line.startswith("common:")]
        assert len(common) == 1, path.name
        names = [run[0] for run in runs]
        assert runs and len(set(names)) == len(names), path.name
        for run in runs:
            assert float(run[1]) > 0, (path.name, run)
            assert all("=" in override for override in run[2:]), (path.name, run)
