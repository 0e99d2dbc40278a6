"""A folder of finished chunks: one ``.npz`` file per chunk and a JSON index.

Layout of a store (one job)::

    <folder>/job.json                           the index: the job's identity and its hash, the chunks
                                                with their checksums, and one line per run
    <folder>/members-00000000-00000250.npz      members 0 to 249: the arrays, plus a __chunk__ record
                                                (config hash, seed, member range, SHA-256 of the arrays)

Each chunk is written to a temporary file and renamed into place, so a chunk file is either absent or
complete, even when the process is killed mid-write. Chunk files describe themselves, so a run killed
before it rewrote the index loses nothing: opening the store finds and checks them. Opening refuses a
folder that holds another job's results, and a chunk whose checksum does not match; it changes no
existing file in either case. One process at a time may write a store (an advisory lock).
"""

from __future__ import annotations

import datetime
import hashlib
import json
import os
import re
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from rigdyn.errors import ConfigError
from rigdyn.execute.job import Job

try:
    import fcntl
except ImportError:  # Windows: no advisory locks, one writer is then the user's business
    fcntl = None

__all__ = ["ChunkStore"]

INDEX = "job.json"
FORMAT = "rigdyn.chunk-store/1"
_CHUNK = re.compile(r"members-(\d{8,})-(\d{8,})\.npz")
_META = "__chunk__"


def checksum(arrays: Mapping[str, np.ndarray]) -> str:
    """SHA-256 (hex) of named arrays: names, dtypes, shapes and bytes, in name order."""
    digest = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        digest.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        digest.update(a.tobytes())
    return digest.hexdigest()


class ChunkStore:
    """The finished chunks of one job in one folder; use as a context manager (it holds a lock).

    Parameters
    ----------
    folder : str or Path
        Where the job's chunks live; created if missing.
    job : Job
        The job the folder must hold (or be empty for).

    Raises
    ------
    ConfigError
        If the folder holds another job's results, a corrupted chunk, overlapping chunks, or is being
        written by another process. Nothing in the folder is changed then.
    """

    def __init__(self, folder: str | Path, job: Job):
        self.folder, self.job = Path(folder), job
        self._lock_file = None
        self.chunks: dict[str, dict[str, Any]] = {}  # file name -> {start, stop, sha256}
        self._index: dict[str, Any] = {}

    def __enter__(self) -> "ChunkStore":
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise ConfigError("store", str(self.folder), f"a folder that can be created ({error.strerror})") from None
        self._lock()
        try:
            self._open()
        except BaseException:
            self._unlock()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        try:
            self._write_index()
        finally:
            self._unlock()

    @property
    def finished(self) -> list[tuple[int, int]]:
        """Member ranges ``[start, stop)`` already stored, sorted."""
        return sorted((c["start"], c["stop"]) for c in self.chunks.values())

    def write(self, start: int, stop: int, arrays: Mapping[str, np.ndarray]) -> None:
        """Store members ``start`` to ``stop - 1`` atomically (write a temporary file, then rename)."""
        name = f"members-{start:08d}-{stop:08d}.npz"
        digest = checksum(arrays)
        meta = {"config_hash": self.job.config_hash, "seed": self.job.seed, "start": start, "stop": stop,
                "sha256": digest, "job": self.job.name}
        tmp = self.folder / f".{name}.tmp-{os.getpid()}"
        with open(tmp, "wb") as f:
            np.savez(f, **arrays, **{_META: np.array(json.dumps(meta))})
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.folder / name)
        _fsync_folder(self.folder)
        self.chunks[name] = {"start": start, "stop": stop, "sha256": digest}

    def load(self) -> dict[str, np.ndarray]:
        """All members' arrays in member order, every chunk checked again.

        Raises
        ------
        ConfigError
            If chunks are missing (the job has not finished) or one is corrupted.
        """
        pieces = [self._read(name) for name in sorted(self.chunks, key=lambda n: self.chunks[n]["start"])]
        covered = sum(c["stop"] - c["start"] for c in self.chunks.values())
        if covered != self.job.members:
            raise ConfigError(f"store {self.folder}", f"{covered} of {self.job.members} members",
                              "a finished job (run it again to compute the missing chunks)")
        return {v.name: np.concatenate([p[v.name] for p in pieces]) for v in self.job.variables}

    def record_run(self, **facts: Any) -> None:
        """Add a line about this run (reused and computed chunks, executor) to the index."""
        stamp = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
        self._index.setdefault("runs", []).append({"finished": stamp, **facts})

    # -- opening: identity, chunk discovery and checks ---------------------------------------------

    def _open(self) -> None:
        path = self.folder / INDEX
        if path.exists():
            try:
                index = json.loads(path.read_text(encoding="utf-8"))
                assert index.get("format") == FORMAT
            except (OSError, ValueError, AssertionError):
                raise self._error(f"{INDEX} that is not a rigdyn chunk index",
                                  "a folder for this job's results: use another --out") from None
            if index.get("config_hash") != self.job.config_hash:
                stored = index.get("identity") if isinstance(index.get("identity"), dict) else {}
                raise self._error(f"results of another job ({_difference(stored, self.job.identity())})",
                                  "a folder with this job's results or none: use another --out, or delete "
                                  f"{self.folder} to recompute")
            self._index = index
        else:
            created = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
            self._index = {"format": FORMAT, "config_hash": self.job.config_hash, "created": created,
                           "identity": self.job.identity(), "chunks": {}, "runs": []}
        recorded = self._index.get("chunks", {})
        for name in self._chunk_files():
            self._read(name, recorded.get(name, {}).get("sha256"))
        self._check_no_overlap()
        for stale in self.folder.glob(".members-*.tmp-*"):  # from a writer that died; we hold the lock
            stale.unlink(missing_ok=True)

    def _chunk_files(self) -> Iterator[str]:
        for entry in sorted(os.listdir(self.folder)):
            if _CHUNK.fullmatch(entry):
                yield entry

    def _read(self, name: str, recorded_sha: str | None = None) -> dict[str, np.ndarray]:
        """Read and check one chunk; register it in :attr:`chunks`."""
        meta, arrays = read_chunk(self.folder, name, recorded_sha)
        if meta.get("config_hash") != self.job.config_hash:
            raise _error(self.folder, f"{name}, a chunk of another job (config hash "
                         f"{str(meta.get('config_hash'))[:12]})", "a folder with this job's results only: "
                         "use another --out")
        if sorted(arrays) != sorted(v.name for v in self.job.variables):
            raise _corrupt(self.folder, name, "its arrays are not the job's variables")
        self.chunks[name] = {"start": meta["start"], "stop": meta["stop"], "sha256": meta["sha256"]}
        return arrays

    def _check_no_overlap(self) -> None:
        end = 0
        for start, stop in self.finished:
            if start < end or stop > self.job.members or start >= stop:
                raise self._error(f"overlapping or out-of-range chunks near members {start}-{stop}",
                                  "one chunk per member range: delete the extra files")
            end = stop

    def _error(self, given: str, allowed: str) -> ConfigError:
        return _error(self.folder, given, allowed)

    # -- index and lock ------------------------------------------------------------------------------

    def _write_index(self) -> None:
        self._index["chunks"] = dict(sorted(self.chunks.items()))
        tmp = self.folder / f".{INDEX}.tmp-{os.getpid()}"
        tmp.write_text(json.dumps(self._index, indent=1), encoding="utf-8")
        os.replace(tmp, self.folder / INDEX)

    def _lock(self) -> None:
        if fcntl is None:
            return
        self._lock_file = open(self.folder / ".lock", "w")  # noqa: SIM115 - held until __exit__
        try:
            fcntl.flock(self._lock_file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock_file.close()
            self._lock_file = None
            raise self._error("a store another process is writing",
                              "one run per store at a time: wait for it, or use another --out") from None

    def _unlock(self) -> None:
        if self._lock_file is not None:
            self._lock_file.close()  # closing releases the flock; the kernel does it if we are killed
            self._lock_file = None


def read_chunk(folder: Path, name: str, recorded_sha: str | None = None) -> tuple[dict, dict[str, np.ndarray]]:
    """Read one chunk file and check it against its own record and the index's checksum.

    Returns
    -------
    meta : dict
        The chunk's record: config_hash, seed, start, stop, sha256, job.
    arrays : dict of str to ndarray

    Raises
    ------
    ConfigError
        If the file is unreadable, its record disagrees with its name, or a checksum does not match.
    """
    start, stop = (int(g) for g in _CHUNK.fullmatch(name).groups())
    try:
        with np.load(folder / name, allow_pickle=False) as data:
            meta = json.loads(str(data[_META]))
            arrays = {key: data[key] for key in data.files if key != _META}
    except Exception as error:  # noqa: BLE001 - zip, CRC, header or JSON errors all mean damage
        raise _corrupt(folder, name, f"unreadable: {type(error).__name__}: {error}") from None
    if not isinstance(meta, dict) or (meta.get("start"), meta.get("stop")) != (start, stop):
        raise _corrupt(folder, name, "its record does not match its name")
    digest = checksum(arrays)
    expected = recorded_sha or meta.get("sha256")
    if digest != meta.get("sha256") or digest != expected:
        raise _corrupt(folder, name, f"checksum {digest[:12]}, recorded {str(expected)[:12]}")
    if any(a.ndim < 1 or a.shape[0] != stop - start for a in arrays.values()):
        raise _corrupt(folder, name, "its arrays do not have one row per member")
    return meta, arrays


def verify_folder(folder: Path) -> None:
    """Check every chunk of a store folder without knowing its job (before a command touches anything).

    Raises
    ------
    ConfigError
        For the first corrupted chunk.
    """
    try:
        recorded = json.loads((folder / INDEX).read_text(encoding="utf-8")).get("chunks", {})
    except (OSError, ValueError, AttributeError):
        recorded = {}
    for entry in sorted(os.listdir(folder)):
        if _CHUNK.fullmatch(entry):
            sha = recorded.get(entry, {}).get("sha256") if isinstance(recorded, dict) else None
            read_chunk(folder, entry, sha)


def _error(folder: Path, given: str, allowed: str) -> ConfigError:
    return ConfigError(f"store {folder}", given, allowed)


def _corrupt(folder: Path, name: str, why: str) -> ConfigError:
    return _error(folder, f"corrupted chunk {name} ({why})",
                  "intact chunks: delete that file and rerun to recompute its members")


def _fsync_folder(folder: Path) -> None:
    """Make the rename durable (POSIX); a no-op where folders cannot be opened."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _difference(stored: Mapping[str, Any], current: Mapping[str, Any]) -> str:
    """The first few fields in which two job identities differ, as ``field stored -> current``."""
    changes = []
    for key in sorted(set(stored) | set(current)):
        old, new = stored.get(key), current.get(key)
        if key == "config" and isinstance(old, dict) and isinstance(new, dict):
            changes += [f"config.{k} {_change(old.get(k), new.get(k))}"
                        for k in sorted(set(old) | set(new)) if old.get(k) != new.get(k)]
        elif old != new:
            changes.append(f"{key} {_change(old, new)}")
    return "; ".join(changes[:3]) + ("; ..." if len(changes) > 3 else "") or "its identity"


def _change(old: Any, new: Any, limit: int = 40) -> str:
    """``old -> new``, each cut to ``limit`` characters around where the two first differ (two
    long names of functions in one module differ only after their common start)."""
    a, b = repr(old), repr(new)
    common = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
    start = max(0, common - 20) if max(len(a), len(b)) > limit else 0

    def cut(text: str) -> str:
        part = ("..." if start else "") + text[start:]
        return part if len(part) <= limit else part[: limit - 3] + "..."

    return f"{cut(a)} -> {cut(b)}"
