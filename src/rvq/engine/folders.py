"""A run's output folder as one unit: checked before any work, locked, written aside, renamed into place.

A reader (``rvq plot``, ``rvq transfer``, ``rvq reproduce``) sees a whole run or no folder,
never two runs mixed nor half of one:

- ``check_out`` refuses an empty path, a file, a folder under a file and an unwritable
  place before anything is trained.
- ``OutputFolder`` holds a lock beside the folder (``.NAME.lock``, an ``flock`` that the
  kernel releases when its holder dies), so a second run into the same folder is refused
  at once. It refuses a folder that already holds a run unless ``overwrite``.
- The run is written into a sibling ``.NAME.tmp-PID``; only when all of it is written does
  the sibling take the folder's name. With ``overwrite``, the previous run stays readable
  until then and is removed after. A killed run leaves only its sibling, which the next
  run into that folder removes (under the lock, so never another live run's).
- What a run streams while it trains (``--stream-metrics``) cannot be in that hidden sibling,
  which vanishes: it goes to ``NAME.live/`` beside the folder (:func:`live_folder`). When the
  run is complete its files move into the folder and ``NAME.live`` becomes a link to it, so
  the path a user was given holds the same files during the run and after it.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path

from rvq.errors import ConfigError
from rvq.files import FILE_MODE

LIVE_FILES = frozenset({"checkpoints_live.csv", "tensorboard"})
"""What a run streams while it trains (rvq.engine.monitor.metric_streams)."""

RUN_FILES = frozenset({"config.toml", "summary.json", "episodes.csv", "checkpoints.csv", "timing.json",
                       "agents", "transfer.json", "funcmax.png", "greedy_paths.png", "bar_traces.png",
                       "learning_curves.png", "summary.md", "monitor", *LIVE_FILES})
"""Names an rvq output folder holds: ``overwrite`` replaces only a folder made of these (and
transfer and plot outputs inside it), never a folder of someone else's files."""


def check_out(path: str | Path | None, flag: str = "--out") -> Path | None:
    """``path`` as a Path when a run can write a folder there, else a ConfigError naming it."""
    if path is None:
        return None
    if not str(path).strip():
        raise ConfigError(f"{flag} must name a folder, got an empty path")
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{flag} {path} is a file, not a folder")
    for place in [path, *path.absolute().parents]:
        if not place.exists():
            continue
        if not place.is_dir():
            raise ConfigError(f"{flag} {path}: {place} is a file, not a folder")
        if not os.access(place, os.W_OK | os.X_OK):
            raise ConfigError(f"{flag} {path}: cannot write into {place} (permission denied)")
        break
    return path


def holds_files(path: Path) -> bool:
    return path.is_dir() and any(path.iterdir())


class FolderLock:
    """An exclusive ``flock`` on ``path`` (a small file), refused at once when another process holds it."""

    def __init__(self, path: Path, busy: str) -> None:
        self.path, self.busy, self.fd = path, busy, None

    def __enter__(self) -> FolderLock:
        import fcntl

        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, FILE_MODE)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise ConfigError(self.busy) from None
            # the previous holder removes the file as it leaves; a lock on a removed file guards nothing
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                self.fd = fd
                return self
            os.close(fd)

    def __exit__(self, *exc) -> None:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.path)  # while still held, so no one can be waiting on this inode
        os.close(self.fd)


class OutputFolder:
    """``with OutputFolder(out, overwrite=...) as stage:`` write the run into ``stage``; it becomes ``out`` at the end."""

    def __init__(self, path: str | Path, *, overwrite: bool = False, flag: str = "--out") -> None:
        self.path = check_out(path, flag)
        self.overwrite, self.flag = overwrite, flag
        self.parent, self.name = self.path.absolute().parent, self.path.name
        self.stage = self.parent / f".{self.name}.tmp-{os.getpid()}"

    def __enter__(self) -> Path:
        self.parent.mkdir(parents=True, exist_ok=True)
        self.lock = FolderLock(self.parent / f".{self.name}.lock",
                               f"another rvq run is writing into {self.path}; wait for it or stop it")
        self.lock.__enter__()
        try:
            self._check_previous()
            self._remove_stale()
            os.mkdir(self.stage)
        except BaseException:
            self.lock.__exit__(None, None, None)
            raise
        return self.stage

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if exc_type is None:
                self._commit()
            else:
                shutil.rmtree(self.stage, ignore_errors=True)
        finally:
            self.lock.__exit__(None, None, None)

    def _check_previous(self) -> None:
        if not holds_files(self.path):
            return
        if not self.overwrite:
            raise ConfigError(f"{self.flag} {self.path} already holds files (a previous run?); pass --overwrite "
                              "to replace it or choose another folder")
        foreign = sorted(p.name for p in self.path.iterdir() if p.name not in RUN_FILES
                         and not p.name.startswith(("transfer-", "."))) if self.path.is_dir() else []
        if foreign:
            raise ConfigError(f"{self.flag} {self.path} holds '{foreign[0]}', which no rvq run writes; "
                              "--overwrite replaces rvq output folders only: choose another folder")

    def _remove_stale(self) -> None:
        """What killed runs into this folder left beside it (under the lock: none of them is alive)."""
        for pattern in (f".{self.name}.tmp-*", f".{self.name}.old-*"):
            for stale in self.parent.glob(pattern):
                shutil.rmtree(stale, ignore_errors=True)
        live = self.parent / f"{self.name}.live"
        if live.is_symlink():
            live.unlink()  # a finished run's link: this run streams afresh or not at all
        elif live.is_dir():
            if {p.name for p in live.iterdir()} - LIVE_FILES:
                raise ConfigError(f"{live} holds files that no rvq run streams; the run would stream into it: "
                                  "move it or choose another --out")
            shutil.rmtree(live)

    def _commit(self) -> None:
        live = self.parent / f"{self.name}.live"
        streamed = live.is_dir() and not live.is_symlink()
        if streamed:  # the same inodes: a reader following a file keeps following it
            for entry in live.iterdir():
                os.rename(entry, self.stage / entry.name)
        old = None
        if self.path.exists():
            old = self.parent / f".{self.name}.old-{os.getpid()}"
            os.rename(self.path, old)
        os.rename(self.stage, self.path)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        if streamed:
            os.rmdir(live)
            with contextlib.suppress(OSError):  # where links cannot be made, the files are in the folder alone
                os.symlink(self.name, live, target_is_directory=True)
        with contextlib.suppress(OSError):
            fd = os.open(self.parent, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)


def live_folder(stage: Path | None) -> Path | None:
    """Where the run being written into ``stage`` (an OutputFolder's) streams: ``NAME.live`` beside its folder."""
    if stage is None:
        return None
    name = stage.name[1:].rsplit(".tmp-", 1)[0]
    live = stage.parent / f"{name}.live"
    live.mkdir(exist_ok=True)
    return live


def output_folder(path: Path | None, overwrite: bool = False):
    """An OutputFolder for ``path``, or a stand-in that yields None when a run writes nothing."""
    return contextlib.nullcontext(None) if path is None else OutputFolder(path, overwrite=overwrite)
