"""bench_skills pack / unpack (mimic.bench.pack): no file over --max-mb (a file larger than that alone travels in
chunks), at most --max-files files, and unpacking every part gives back each packed file byte for byte."""

import random
import shutil
import subprocess
from pathlib import Path

import pytest
import torch

from mimic.algos.checkpoint import save_checkpoint
from mimic.bench import pack
from mimic.bench.runs import find_runs
from mimic.commands.bench_skills import main

LIMIT_MB = 0.05
LIMIT = int(LIMIT_MB * 2**20)


def random_checkpoint(run_dir: Path, rng: torch.Generator) -> None:
    weights = {"w": torch.randn(96, 96, generator=rng), "b": torch.randn(96, generator=rng)}
    save_checkpoint(run_dir, {"iteration": 3, "samples": 300, "actor": weights, "critic": dict(weights),
                              "optimizer": {}, "rng": {}, "config": {"seed": 0}})


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    """Four runs of random (incompressible) files, 0.19 MiB in all; one metrics.csv larger than the limit."""
    root = tmp_path_factory.mktemp("runs")
    rng, gen = random.Random(0), torch.Generator().manual_seed(0)
    for name, metrics_kb in (("walk", 20), ("backflip", 30), ("big", 70), ("spinkick", 5)):
        run = root / name
        run.mkdir()
        (run / "metrics.csv").write_bytes(rng.randbytes(metrics_kb * 1024))
        (run / "config.yaml").write_bytes(rng.randbytes(4 * 1024))
        (root / f"{name}.log").write_text("started\n" + "".join(f"it {i} 3.1it/s\r\n" for i in range(50)) + "done\n")
        if name != "spinkick":
            random_checkpoint(run, gen)
    return root


def expected_files(root: Path) -> dict[str, bytes]:
    return {name: data for run in find_runs(root) for name, data, _ in pack.run_files(root, run)}


def unpacked_files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_parts_stay_under_the_limit_and_unpack_byte_for_byte(root, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["pack", "--root", str(root), "--out", str(out), "--max-mb", str(LIMIT_MB)]) == 0
    parts = sorted(out.iterdir())
    assert 3 <= len(parts) <= 8 and all(p.stat().st_size <= LIMIT for p in parts)
    chunks = [p.name for p in parts if ".tar.gz." in p.name]
    assert chunks and all(c.split(".tar.gz.")[1] in ("001of002", "002of002") for c in chunks)  # big/metrics.csv
    printed = capsys.readouterr().out
    assert all(f"{p}  " in printed for p in parts) and "MiB" in printed
    assert main(["unpack", "--parts", *map(str, parts), "--into", str(tmp_path / "back")]) == 0
    expected = expected_files(root)
    assert unpacked_files(tmp_path / "back") == expected
    assert expected["walk.log"] == b"started\ndone"  # the progress bar's lines are left out
    assert "walk/checkpoints/ckpt_00000003.pt" in expected and "spinkick/metrics.csv" in expected


def test_parts_read_with_tar_and_chunks_with_cat(root, tmp_path):
    if shutil.which("tar") is None:
        pytest.skip("no tar on this machine")
    out = tmp_path / "out"
    main(["pack", "--root", str(root), "--out", str(out), "--max-mb", str(LIMIT_MB)])
    back = tmp_path / "back"
    back.mkdir()
    for part in sorted(out.glob("*.tar.gz")):
        subprocess.run(["tar", "-xzf", str(part), "-C", str(back)], check=True)
    stem = min(out.glob("*.tar.gz.*")).name.split(".tar.gz.")[0]
    subprocess.run(f"cat {out}/{stem}.tar.gz.* | tar -xz -C {back}", shell=True, check=True)
    assert unpacked_files(back) == expected_files(root)


def test_more_files_than_allowed_is_refused_before_writing(root, tmp_path):
    out = tmp_path / "out"
    with pytest.raises(SystemExit, match="needs [0-9]+ files of at most 0.05 MiB, more than --max-files 2"):
        main(["pack", "--root", str(root), "--out", str(out), "--max-mb", str(LIMIT_MB), "--max-files", "2"])
    assert not out.exists()


def test_packing_over_earlier_parts_is_refused(root, tmp_path):
    out = tmp_path / "out"
    main(["pack", "--root", str(root), "--out", str(out)])
    with pytest.raises(SystemExit, match="already holds packed parts"):
        main(["pack", "--root", str(root), "--out", str(out)])


def test_unpack_refuses_missing_chunks_and_foreign_files(root, tmp_path):
    out = tmp_path / "out"
    main(["pack", "--root", str(root), "--out", str(out), "--max-mb", str(LIMIT_MB)])
    first_chunk = min(out.glob("*.tar.gz.*"))
    rest = [str(p) for p in sorted(out.iterdir()) if p != first_chunk]
    with pytest.raises(SystemExit, match=r"chunks \[1\] of 2 are missing"):
        main(["unpack", "--parts", *rest, "--into", str(tmp_path / "back")])
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(SystemExit, match="not a part that pack writes"):
        main(["unpack", "--parts", str(tmp_path / "notes.txt"), "--into", str(tmp_path / "back")])


def test_plan_closes_a_part_before_the_limit():
    members = [b"a" * n for n in (40, 30, 30, 100, 10)]
    end = len(pack.TAR_END)
    parts = pack.plan_parts(members, limit=70 + end)
    assert parts == [[0, 1], [2], [3], [4]]  # 40 + 30 fits exactly; 100 alone is larger than any part
    files = pack.part_files(parts, members, limit=70 + end)
    assert all(len(data) <= 70 + end for _, data in files)
    assert [name for name, _ in files][2:4] == ["skills_3.tar.gz.001of002", "skills_3.tar.gz.002of002"]
