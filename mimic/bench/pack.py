"""A bench's results packed for the trip back from a lent machine: metrics, configs, log tails and slim checkpoints
(float16 actor and critic) of every run under a root, in files of at most a given size, and unpacked back home.

Each part is a valid .tar.gz on its own (so a lost part loses only its own files) whose size is known exactly
before it is written: every tar member is gzip-compressed as its own gzip member, and concatenated gzip members
are one gzip stream to every reader (gzip -d, tar xz, Python's tarfile), so a part's size is the sum of its
members' compressed sizes. A member larger than the limit alone goes into a tarball of its own, cut into byte
chunks NAME.tar.gz.001of003 ... that `cat` rejoins in name order.
"""

from __future__ import annotations

import gzip
import io
import re
import tarfile
from pathlib import Path

from mimic.algos.checkpoint import list_checkpoints
from mimic.algos.logger import METRICS_FILE
from mimic.bench.runs import find_runs

__all__ = ["PART_PREFIX", "TAR_END", "archives", "gz_member", "pack_runs", "part_files", "plan_parts", "run_files",
           "unpack_parts"]

PART_PREFIX = "skills"
TAR_END = gzip.compress(b"\0" * (2 * tarfile.BLOCKSIZE), mtime=0)  # a tar archive ends with two zero blocks
_CHUNK = re.compile(r"^(?P<stem>.+\.tar\.gz)\.(?P<k>\d{3})of(?P<n>\d{3})$")


def gz_member(name: str, data: bytes, mtime: float) -> bytes:
    """One file as a gzip-compressed tar member (header, data, padding to the tar block size)."""
    info = tarfile.TarInfo(name)
    info.size, info.mtime, info.mode = len(data), int(mtime), 0o644
    block = info.tobuf(tarfile.GNU_FORMAT) + data + b"\0" * (-len(data) % tarfile.BLOCKSIZE)
    return gzip.compress(block, compresslevel=6, mtime=0)


def plan_parts(members: list[bytes], limit: int) -> list[list[int]]:
    """Members (their indices, in order) of each part: a part closes before the next member would take it over
    ``limit`` bytes; a member too large for any part is a part alone (written in chunks)."""
    parts: list[list[int]] = []
    size = limit + 1  # no part open
    for i, blob in enumerate(members):
        if size + len(blob) > limit:
            parts.append([])
            size = len(TAR_END)
        parts[-1].append(i)
        size += len(blob)
    return parts


def part_files(parts: list[list[int]], members: list[bytes], limit: int) -> list[tuple[str, bytes]]:
    """(file name, content) of every file the parts take: one .tar.gz per part, or a part's chunks."""
    files = []
    for number, indices in enumerate(parts, start=1):
        name = f"{PART_PREFIX}_{number}.tar.gz"
        data = b"".join(members[i] for i in indices) + TAR_END
        if len(data) <= limit:
            files.append((name, data))
            continue
        chunks = [data[k:k + limit] for k in range(0, len(data), limit)]
        files.extend((f"{name}.{k:03d}of{len(chunks):03d}", c) for k, c in enumerate(chunks, start=1))
    return files


def run_files(root: Path, run_dir: Path) -> list[tuple[str, bytes, float]]:
    """(name in the archive, content, mtime) of what travels back of one run: metrics, config, the log's tail and
    a slim checkpoint (actor and critic, float16 weights) of its newest checkpoint."""
    n = run_dir.name
    out = [(f"{n}/{f}", (run_dir / f).read_bytes(), (run_dir / f).stat().st_mtime)
           for f in (METRICS_FILE, "config.yaml") if (run_dir / f).exists()]
    log = root / f"{n}.log"
    if log.exists():
        # The progress bar's carriage-return lines are most of a log; keep the rest.
        kept = [ln for ln in log.read_text(errors="replace").splitlines() if "\r" not in ln and "it/s" not in ln]
        out.append((f"{n}.log", "\n".join(kept[-200:]).encode(), log.stat().st_mtime))
    ckpts = list_checkpoints(run_dir)
    if ckpts:
        out.append((f"{n}/checkpoints/{ckpts[-1].name}", slim_checkpoint(ckpts[-1]), ckpts[-1].stat().st_mtime))
    return out


def slim_checkpoint(path: Path) -> bytes:
    from mimic.algos.checkpoint import load_checkpoint, slim_checkpoint_bytes

    return slim_checkpoint_bytes(load_checkpoint(path, map_location="cpu"))


def pack_runs(root: Path, out: Path, max_mb: float = 15.0, max_files: int = 8) -> int:
    """Pack every run under ``root`` into parts under ``out`` (an empty folder), no file over ``max_mb`` MiB;
    refused before anything is written when that takes more than ``max_files`` files."""
    root, out = Path(root), Path(out)
    runs = find_runs(root)
    if not runs:
        raise SystemExit(f"no runs (*/{METRICS_FILE}) under {root}")
    limit = int(max_mb * 2**20)
    if limit <= len(TAR_END):
        raise SystemExit(f"--max-mb {max_mb}: too small for any tarball")
    members = [gz_member(name, data, mtime) for run_dir in runs for name, data, mtime in run_files(root, run_dir)]
    files = part_files(plan_parts(members, limit), members, limit)
    if len(files) > max_files:
        total = sum(len(data) for _, data in files) / 2**20
        raise SystemExit(f"packing {len(runs)} runs ({total:.1f} MiB compressed) needs {len(files)} files of at most "
                         f"{max_mb:g} MiB, more than --max-files {max_files}: raise --max-mb or pack a --root "
                         "with fewer runs")
    stale = sorted(out.glob(f"{PART_PREFIX}_*"))
    if stale:  # their parts would mix with these when unpacked together
        raise SystemExit(f"{out} already holds packed parts ({stale[0].name} ...): pack into an empty --out")
    out.mkdir(parents=True, exist_ok=True)
    for name, data in files:
        (out / name).write_bytes(data)
        print(f"{out / name}  {len(data) / 2**20:.3f} MiB")
    print(f"packed {len(runs)} runs into {len(files)} file(s) under {out} (each <= {max_mb:g} MiB); unpack: "
          f"python scripts/bench_skills.py unpack --parts {out}/{PART_PREFIX}_* --into DIR")
    return 0


def archives(parts: list[Path]) -> list[tuple[str, bytes]]:
    """(name, tar.gz content) of each archive among ``parts``: a .tar.gz as it is, chunks joined in order (all of
    them must be there)."""
    whole, chunks = [], {}
    for path in parts:
        match = _CHUNK.match(path.name)
        if match:
            chunks.setdefault(str(path.parent / match["stem"]), {})[int(match["k"])] = (int(match["n"]), path)
        elif path.name.endswith(".tar.gz"):
            whole.append((str(path), path.read_bytes()))
        else:
            raise SystemExit(f"{path}: not a part that pack writes (*.tar.gz or *.tar.gz.NNNofNNN)")
    for stem, found in sorted(chunks.items()):
        count = next(iter(found.values()))[0]
        if sorted(found) != list(range(1, count + 1)):
            missing = sorted(set(range(1, count + 1)) - set(found))
            raise SystemExit(f"{stem}: chunks {missing} of {count} are missing")
        whole.append((stem, b"".join(found[k][1].read_bytes() for k in range(1, count + 1))))
    return sorted(whole)


def unpack_parts(parts: list[Path], into: Path) -> int:
    """Unpack every file that :func:`pack_runs` wrote (chunks rejoined) into ``into``."""
    into = Path(into)
    into.mkdir(parents=True, exist_ok=True)
    for name, data in archives([Path(p) for p in parts]):
        try:
            with tarfile.open(fileobj=io.BytesIO(data), mode="r:gz") as tar:
                tar.extractall(into, filter="data")  # refuses absolute paths and links out of ``into``
        except (tarfile.TarError, OSError, EOFError) as exc:
            raise SystemExit(f"{name}: not a readable tarball ({exc})") from None
        print(f"unpacked {name} into {into}")
    return 0
