"""The sweep folder: ``sweep.json`` (the spec as resolved) and one ``jobs/<id>.json`` per job.

Every file is written whole or not at all (temporary file in the same folder, fsync,
``os.replace``), so a crash or a kill leaves either the old state or the new one, never a
half-written record. Finished jobs are found by reading the folder, which is what makes a
sweep resumable without any other bookkeeping.
"""

from __future__ import annotations

import contextlib
import json
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from rvq.errors import CheckpointError, ConfigError, os_failure, reporting
from rvq.files import TEMP_PREFIX, write_json_atomic
from rvq.runs.folders import missing_folders, remove_empty
from rvq.sweep.jobs import canonical_json

SPEC_FILE = "sweep.json"
JOBS_DIR = "jobs"
LOCK_FILE = ".sweep.lock"
FORMAT_VERSION = 1


def read_json(path: Path) -> Any:
    try:
        with path.open(encoding="utf-8") as fh:
            return json.load(fh)
    except FileNotFoundError:
        raise CheckpointError(f"missing file: {path}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise CheckpointError(f"corrupt JSON in {path}: {exc}") from None
    except RecursionError:
        raise CheckpointError(f"corrupt JSON in {path}: nested too deeply") from None


def _whole(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def checked_spec(data: Any, path: Path) -> dict[str, Any]:
    """``data`` read from ``path`` if it has sweep.json's shape: the spec's keys with their types."""
    def bad(what: str) -> CheckpointError:
        return CheckpointError(f"{path} is not an rvq sweep record: {what}")

    if not isinstance(data, dict):
        raise bad(f"it holds {type(data).__name__}, not a table")
    if not isinstance(data.get("experiment"), str):
        raise bad(f"experiment must be a name, got {data.get('experiment')!r}")
    for key in ("seeds", "base_seed"):
        if not _whole(data.get(key)) or data[key] < (1 if key == "seeds" else 0):
            raise bad(f"{key} must be a {'positive' if key == 'seeds' else 'non-negative'} integer, got {data.get(key)!r}")
    configurations = data.get("configurations")
    if not isinstance(configurations, list) or not all(isinstance(c, dict) for c in configurations):
        raise bad("configurations must be a list of tables")
    return data


def checked_record(record: Any, path: Path) -> dict[str, Any]:
    """A job record from ``path`` if it has the keys and types run_sweep writes."""
    if (not isinstance(record, dict) or not {"params", "seed_index", "status"} <= record.keys()
            or not isinstance(record["params"], dict) or not _whole(record["seed_index"])
            or not isinstance(record["status"], str)
            or not isinstance(record.get("result") if record.get("result") is not None else {}, dict)):
        raise CheckpointError(f"{path} is not a sweep job record")
    return record


def _first_difference(old: dict[str, Any], new: dict[str, Any]) -> str:
    for key in dict.fromkeys([*old, *new]):
        if canonical_json(old.get(key)) != canonical_json(new.get(key)):
            return f"{key}: {canonical_json(old.get(key))[:60]} there, {canonical_json(new.get(key))[:60]} now"
    return "format"


class SweepFolder:
    """Reads and writes one sweep's output folder."""

    def __init__(self, out_dir: str | Path) -> None:
        self.root = Path(out_dir)
        self.spec_path = self.root / SPEC_FILE
        self.jobs_dir = self.root / JOBS_DIR

    @contextlib.contextmanager
    def locked(self) -> Iterator[None]:
        """Hold the folder for one run, so that two runs never do the same jobs at once.

        ``flock`` is released by the kernel when the holder dies, so a killed run leaves no
        stale lock behind.
        """
        self._refuse_foreign_folder()
        made = missing_folders(self.root)
        try:
            with reporting("make the sweep folder", self.root):
                self.root.mkdir(parents=True, exist_ok=True)
            with self._flock():
                yield
        except OSError as exc:
            self._remove_if_empty(made)
            raise os_failure(exc, "write the sweep into", self.root) from None
        except BaseException:
            self._remove_if_empty(made)
            raise

    @contextlib.contextmanager
    def _flock(self) -> Iterator[None]:
        try:
            import fcntl
        except ImportError:  # no advisory locks on this platform: run unguarded
            yield
            return
        with (self.root / LOCK_FILE).open("a") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise ConfigError(f"another sweep run is writing into {self.root}; wait for it or stop it") from None
            yield

    def _remove_if_empty(self, made: list[Path]) -> None:
        """A folder this run made and that holds no finished job: a failed first run leaves nothing."""
        if not made or self.record_paths():
            return
        shutil.rmtree(self.root, ignore_errors=True)
        remove_empty(made[1:])

    def _refuse_foreign_folder(self) -> None:
        if not self.root.exists() or self.spec_path.exists():
            return
        if not self.root.is_dir():
            raise ConfigError(f"out_dir {self.root} is a file, not a folder")
        if any(entry.name != LOCK_FILE for entry in self.root.iterdir()):
            raise ConfigError(f"out_dir {self.root} is not empty and holds no {SPEC_FILE}; choose a new or empty folder")

    def claim(self, spec: dict[str, Any]) -> None:
        """Record ``spec`` as this folder's sweep, or refuse if the folder holds another one."""
        record = {"format": FORMAT_VERSION, **spec}
        if self.spec_path.exists():
            old = read_json(self.spec_path)
            # Compared as JSON text, which is how the spec is stored (tuples become lists).
            new = json.loads(json.dumps(record))
            if not isinstance(old, dict) or canonical_json(old) != canonical_json(new):
                detail = _first_difference(old, new) if isinstance(old, dict) else "unreadable"
                raise ConfigError(f"{self.root} holds a different sweep ({detail}); use another out_dir")
        else:
            self._refuse_foreign_folder()
            write_json_atomic(self.spec_path, record)
        self.jobs_dir.mkdir(exist_ok=True)

    def spec(self) -> dict[str, Any]:
        """``sweep.json``, checked against the shape SweepSpec.to_dict writes (any other is a CheckpointError)."""
        if not self.spec_path.exists():
            raise CheckpointError(f"no sweep in {self.root}: {SPEC_FILE} is missing")
        return checked_spec(read_json(self.spec_path), self.spec_path)

    def remove_stale_temp_files(self) -> None:
        """Temporary files of a run that was killed mid-write; only called under the lock."""
        for temp in self.jobs_dir.glob(TEMP_PREFIX + "*"):
            with contextlib.suppress(FileNotFoundError):
                temp.unlink()

    def record_paths(self) -> list[Path]:
        if not self.jobs_dir.is_dir():
            return []
        return sorted(p for p in self.jobs_dir.glob("*.json") if not p.name.startswith(TEMP_PREFIX))

    def finished_ids(self) -> set[str]:
        """Ids of jobs that succeeded; failed and unreadable records count as not done."""
        done = set()
        for path in self.record_paths():
            try:
                record = read_json(path)
            except CheckpointError:
                continue
            if isinstance(record, dict) and record.get("status") == "ok":
                done.add(path.stem)
        return done

    def write_record(self, record: dict[str, Any]) -> None:
        write_json_atomic(self.jobs_dir / f"{record['id']}.json", record)
