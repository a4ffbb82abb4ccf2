"""A run's output folder as one unit: checked before any work, locked, written aside, renamed into place.

A reader (``rvq plot``, ``rvq transfer``, ``rvq reproduce``) sees a whole run or no folder,
never two runs mixed nor half of one:

- ``check_out`` refuses an empty path, a file, a folder under a file, an unwritable place, a
  link that leads nowhere and a name too long for the file system before anything is
  trained; for a folder renamed into place, also ``.``, ``..``, the current folder, and an
  input folder or one holding it (``rvq transfer BAR --out BAR`` would replace what it reads).
- ``OutputFolder`` holds a lock beside the folder (``.NAME.lock``, an ``flock`` that the
  kernel releases when its holder dies), so a second run into the same folder is refused
  at once. It refuses a folder that already holds a run unless ``overwrite``.
- The run is written into a sibling ``.NAME.tmp-PID``; only when all of it is written does
  the sibling take the folder's name. With ``overwrite``, the previous run stays readable
  until then and is removed after. A run stopped by Ctrl-C, SIGTERM or SIGHUP removes its
  sibling before it ends, a second signal meanwhile notwithstanding (rvq.runs.signals);
  one killed by SIGKILL leaves only its sibling, which the next run into that folder
  removes (under the lock, so never another live run's).
- What a run streams while it trains (``--stream-metrics``) cannot be in that hidden sibling,
  which vanishes: it goes to ``NAME.live/`` beside the folder (:func:`live_folder`). When the
  run is complete its files move into the folder and ``NAME.live`` becomes a link to it, so
  the path a user was given holds the same files during the run and after it.
"""

from __future__ import annotations

import contextlib
import errno
import fnmatch
import os
import shutil
from pathlib import Path

from rvq.errors import ConfigError, os_failure, reporting
from rvq.files import FILE_MODE
from rvq.runs.signals import signals_held, terminations_interrupt

LIVE_FILES = frozenset({"checkpoints_live.csv", "tensorboard"})
"""What a run streams while it trains (rvq.runs.monitor.metric_streams)."""

RUN_FILES = frozenset({"config.toml", "summary.json", "episodes.csv", "checkpoints.csv", "timing.json",
                       "agents", "transfer.json", "funcmax.png", "greedy_paths.png", "bar_traces.png",
                       "learning_curves.png", "summary.md", "monitor", *LIVE_FILES})
"""Names an rvq output folder holds: ``overwrite`` replaces only a folder made of these (and
transfer and plot outputs inside it), never a folder of someone else's files."""

RUN_FILE_PATTERNS = ("transfer-*", "watch_seed_*.gif", "watch_seed_*.mp4", "*.live", ".*")
"""Names of files that rvq writes into a run folder after the run (transfer, watch) or while it writes it."""

NAME_MAX = 255
"""Bytes in one file name on the common file systems (ext4, XFS, Btrfs, tmpfs, APFS)."""
PATH_MAX = 4096
"""Bytes in a whole path on Linux."""
SIBLING_BYTES = len(".") + len(".tmp-") + 7
"""What a staged run's hidden sibling ``.NAME.tmp-PID`` adds to NAME (process ids have up to 7 digits)."""
INSIDE_BYTES = 200
"""Room the longest path inside a run folder takes (``agents/seed_000_master.npz``, tensorboard's files)."""


def check_out(path: str | Path | None, flag: str = "--out", *, whole: bool = False,
              inputs: tuple[Path, ...] = ()) -> Path | None:
    """``path`` as a Path when a command can write there, else a ConfigError naming it.

    ``whole``: the command writes a run folder aside and renames it into ``path`` (OutputFolder),
    which needs a name of its own: not ``.``, ``..``, the current folder or one holding it, nor
    one of ``inputs``, a folder holding one of them, or a folder among an input's own files.
    """
    if path is None:
        return None
    if not str(path).strip():
        raise ConfigError(f"{flag} must name a folder, got an empty path")
    path = Path(path)
    check_lengths(path, flag, SIBLING_BYTES if whole else 0)
    if path.is_symlink() and not path.exists():
        if _loops(path):
            raise ConfigError(f"{flag} {path} is a link that leads round in a loop")
        raise ConfigError(f"{flag} {path} is a link to {os.readlink(path)}, which does not exist: "
                          "make that folder or choose another")
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{flag} {path} is a file, not a folder")
    # a run renamed into place is written beside the folder, so it is the folder above that must take it
    for place in [*([] if whole else [path]), *path.absolute().parents]:
        if not place.exists():
            if place.is_symlink():
                raise ConfigError(f"{flag} {path}: {place} is a link to {os.readlink(place)}, which does not exist")
            continue
        if not place.is_dir():
            raise ConfigError(f"{flag} {path}: {place} is a file, not a folder")
        if not os.access(place, os.W_OK | os.X_OK):
            why = "a read-only file system" if os.statvfs(place).f_flag & os.ST_RDONLY else "permission denied"
            raise ConfigError(f"{flag} {path}: cannot write into {place} ({why})")
        break
    if whole:
        _check_own_name(path, flag, inputs)
    return path


def _loops(path: Path) -> bool:
    try:
        os.stat(path)
    except OSError as exc:
        return exc.errno == errno.ELOOP
    return False


def check_lengths(path: Path, flag: str, sibling: int = 0) -> None:
    """Names the file system would refuse with ENAMETOOLONG, refused before any work with what fits."""
    parts = path.absolute().parts
    for i, part in enumerate(parts):
        limit = NAME_MAX - (sibling if i == len(parts) - 1 else 0)
        size = len(os.fsencode(part))
        if size > limit:
            room = f"{limit} bytes, the hidden sibling the run is written in needing the rest of 255 bytes" \
                if limit < NAME_MAX else "255 bytes"
            raise ConfigError(f"{flag} {path}: the name '{part[:40]}...' is {size} bytes; a file system takes "
                              f"names of at most {room}")
    size = len(os.fsencode(str(path.absolute())))
    if size + INSIDE_BYTES > PATH_MAX:
        raise ConfigError(f"{flag} {path} is {size} bytes long; with the files a run writes inside it, paths must "
                          f"stay under {PATH_MAX} bytes: choose a shorter one")


def _check_own_name(path: Path, flag: str, inputs: tuple[Path, ...]) -> None:
    """A folder a run can be renamed into: a name of its own, neither the current folder nor an input's."""
    if path.name in ("", ".", ".."):
        raise ConfigError(f"{flag} {path} names a folder by '.' or '..'; the run is written aside and renamed into "
                          "place, so give the folder its name (e.g. --out runs/nav)")
    target = Path(os.path.realpath(path))
    here = Path(os.path.realpath(os.getcwd()))
    if here.is_relative_to(target):
        what = "is the current folder" if here == target else "holds the current folder"
        raise ConfigError(f"{flag} {path} {what}, which a run cannot replace: name a folder inside it")
    if os.path.ismount(target):
        raise ConfigError(f"{flag} {path} is a mount point, which a run written aside cannot be renamed onto: "
                          "name a folder inside it")
    for source in inputs:
        source_target = Path(os.path.realpath(source))
        if source_target == target:
            raise ConfigError(f"{flag} {path} is the input folder {source}: the run would replace what it reads; "
                              "choose another folder")
        if source_target.is_relative_to(target):
            raise ConfigError(f"{flag} {path} holds the input folder {source}: the run would replace it; "
                              "choose another folder")
        if target.is_relative_to(source_target) and target.relative_to(source_target).parts[0] in RUN_FILES:
            raise ConfigError(f"{flag} {path} is among the files of the input folder {source}: choose a new name "
                              "inside it or another folder")


def run_file(name: str) -> bool:
    """Whether an entry of an output folder named ``name`` is one rvq writes."""
    return name in RUN_FILES or any(fnmatch.fnmatchcase(name, pattern) for pattern in RUN_FILE_PATTERNS)


def missing_folders(path: Path) -> list[Path]:
    """``path`` and the folders above it that do not exist yet, deepest first: what making it makes."""
    path = Path(path).absolute()
    return [p for p in [path, *path.parents] if not os.path.lexists(p)]


def remove_empty(folders: list[Path]) -> None:
    """Each of ``folders`` (deepest first) that nothing went into: what a failed command made, undone."""
    for folder in folders:
        with contextlib.suppress(OSError):
            folder.rmdir()


@contextlib.contextmanager
def made_for(path: Path):
    """Within the block, ``path``'s missing folders may be made; if the block fails they are removed when empty."""
    made = missing_folders(path)
    try:
        yield
    except BaseException:
        remove_empty(made)
        raise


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


def lock_for(path: Path, busy: str) -> FolderLock:
    """The lock of the folder ``path`` beside its real place, so that every spelling of one folder
    (``.``, ``../x``, a link to it) takes the same lock; ``busy`` is the refusal while another holds it."""
    target = Path(os.path.realpath(path))
    return FolderLock(target.parent / f".{target.name}.lock", busy)


class OutputFolder:
    """``with OutputFolder(out, overwrite=...) as stage:`` write the run into ``stage``; it becomes ``out`` at the end.

    ``out`` may be a link to a folder: the run replaces the folder it leads to, and the link stays.
    An OSError on the way (a full disk, a folder that cannot be written) leaves the previous run
    as it was, removes what this run made, and is reported as a PathError naming ``out``.
    """

    def __init__(self, path: str | Path, *, overwrite: bool = False, flag: str = "--out",
                 inputs: tuple[Path, ...] = ()) -> None:
        self.path = check_out(path, flag, whole=True, inputs=inputs)
        self.overwrite, self.flag = overwrite, flag
        self.target = Path(os.path.realpath(self.path))
        self.parent, self.name = self.target.parent, self.target.name
        self.stage = self.parent / f".{self.name}.tmp-{os.getpid()}"

    def __enter__(self) -> Path:
        # until the folder is committed or removed, kill PID and a closed terminal stop the run as Ctrl-C
        # does, so that its cleanup runs and no hidden sibling is left for the next run to remove
        self.stops = terminations_interrupt()
        self.stops.__enter__()
        try:
            return self._begin()
        except BaseException:
            self.stops.__exit__(None, None, None)
            raise

    def _begin(self) -> Path:
        self.made = missing_folders(self.parent)
        try:
            with reporting("make the folder for", self.path):
                self.parent.mkdir(parents=True, exist_ok=True)
            self.lock = lock_for(self.target, f"another rvq run is writing into {self.path}; wait for it or stop it")
            with reporting("lock", self.path):
                self.lock.__enter__()
        except BaseException:
            with signals_held():
                remove_empty(self.made)
            raise
        try:
            self._check_previous()
            with reporting("make the folder for", self.path):
                self._remove_stale()
                os.mkdir(self.stage)
            return self.stage
        except BaseException:
            with signals_held():
                shutil.rmtree(self.stage, ignore_errors=True)
                self.lock.__exit__(None, None, None)
                remove_empty(self.made)
            raise

    def __exit__(self, exc_type, exc, tb) -> None:
        committed = False
        try:
            with signals_held():  # a second signal must not cut the commit or the removal short
                try:
                    if exc_type is None:
                        with reporting("move the finished run into", self.path):
                            self._commit()
                        committed = True
                finally:
                    if not committed:
                        shutil.rmtree(self.stage, ignore_errors=True)
                    self.lock.__exit__(None, None, None)
                    if not committed:
                        remove_empty(self.made)
        finally:
            self.stops.__exit__(None, None, None)
        if isinstance(exc, OSError):
            raise os_failure(exc, "write the run into", self.path) from None

    def _check_previous(self) -> None:
        if not holds_files(self.target):
            return
        if not self.overwrite:
            raise ConfigError(f"{self.flag} {self.path} already holds files (a previous run?); pass --overwrite "
                              "to replace it or choose another folder")
        foreign = sorted(p.name for p in self.target.iterdir() if not run_file(p.name))
        if foreign:
            raise ConfigError(f"{self.flag} {self.path} holds '{foreign[0]}', which no rvq run writes; "
                              "--overwrite replaces rvq output folders only: choose another folder")

    def _remove_stale(self) -> None:
        """What killed runs into this folder left beside it (under the lock: none of them is alive)."""
        for pattern in (f".{self.name}.tmp-*", f".{self.name}.old-*"):
            for stale in self.parent.glob(pattern):
                if stale.is_symlink():  # what an older rvq left of a link named by --out
                    stale.unlink()
                else:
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
        if self.target.exists():
            old = self.parent / f".{self.name}.old-{os.getpid()}"
            os.rename(self.target, old)
        try:
            os.rename(self.stage, self.target)
        except OSError:
            if old is not None:
                os.rename(old, self.target)
            raise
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


def output_folder(path: Path | None, overwrite: bool = False, inputs: tuple[Path, ...] = ()):
    """An OutputFolder for ``path``, or a stand-in that yields None when a run writes nothing."""
    return contextlib.nullcontext(None) if path is None else OutputFolder(path, overwrite=overwrite, inputs=inputs)
