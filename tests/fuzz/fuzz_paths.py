"""The fuzz suite's cases of paths, file-system errors and signals.

Output paths a run cannot be renamed into (``.``, ``..``, the current folder, dangling links,
names too long for the file system, an input folder), a disk that fills up, folders that cannot
be written, and a ``kill`` of a run on the process pool. ``PATH_CASES`` are refusals in the form
of fuzz_cases.CLI_CASES; ``PATH_FUNCTION_CASES`` return an outcome as fuzz_folders' cases do.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import resource
import signal
import subprocess
import time
from pathlib import Path

from cli_judge import CLEAN, SILENT, TRACEBACK, UNCLEAR, Result, cli, judge, refuse, snapshot
from fuzz_cases import SPEC, write
from fuzz_harness import BAR, NAV, proc, reap

LONG = "n" * 300
"""A file name over the 255 bytes a Linux file system takes."""
NEARLY_LONG = "m" * 250
"""A name that fits, but not with the hidden siblings a run is staged in (``.NAME.tmp-PID``)."""
TWO_JOBS = SPEC.replace("eta = [0.2]", "eta = [0.2, 0.3]")
"""A sweep spec whose summary draws a figure (one parameter with two values)."""


def link(tmp: Path, name: str, target: str) -> Path:
    path = tmp / name
    path.symlink_to(target)
    return path


def transfer(*extra):
    return ["transfer", *extra, "--trials", "0", "--engine", "reference", "--workers", "1", "--no-progress"]


PATH_CASES = [
    ("out-dot-navigation", lambda ws, tmp: ["train", "navigation", *NAV, "--out", "."], "--out ."),
    ("out-dot-bar", lambda ws, tmp: ["train", "bar", *BAR, "--out", "."], "--out ."),
    ("out-dot-funcmax", lambda ws, tmp: ["funcmax", "--seeds", "1", "--evals", "5", "--out", "."], "--out ."),
    ("out-dot-transfer", lambda ws, tmp: transfer(ws.folder("bar_rvq"), "--out", "."), "--out ."),
    ("out-dotdot", lambda ws, tmp: ["train", "navigation", *NAV, "--out", "sub/.."], "--out sub/.."),
    ("out-current-folder", lambda ws, tmp: ["train", "navigation", *NAV, "--out", Path("..") / tmp.name],
     "current folder"),
    ("out-holds-current-folder", lambda ws, tmp: ["funcmax", "--seeds", "1", "--evals", "5", "--out", "..",
                                                  "--overwrite"], "--out .."),
    ("out-dangling-link", lambda ws, tmp: ["train", "navigation", *NAV, "--out", link(tmp, "dl", "nowhere")], "dl"),
    ("out-dangling-link-overwrite", lambda ws, tmp: ["funcmax", "--seeds", "1", "--evals", "5", "--out",
                                                     link(tmp, "dl", "nowhere"), "--overwrite"], "dl"),
    ("out-link-loop", lambda ws, tmp: ["train", "navigation", *NAV, "--out", link(tmp, "loop", "loop")], "loop"),
    ("out-name-too-long", lambda ws, tmp: ["train", "navigation", *NAV, "--out", tmp / LONG], "255 bytes"),
    ("out-name-too-long-staged", lambda ws, tmp: ["funcmax", "--seeds", "1", "--evals", "5", "--out",
                                                  tmp / NEARLY_LONG], "255 bytes"),
    ("out-parent-name-too-long", lambda ws, tmp: ["train", "bar", *BAR, "--out", tmp / LONG / "x"], "255 bytes"),
    ("layout-name-too-long", lambda ws, tmp: ["train", "navigation", *NAV, "--out", tmp / "o", "--layout", LONG],
     LONG[:40]),
    ("config-name-too-long", lambda ws, tmp: ["train", "navigation", *NAV, "--out", tmp / "o", "--config",
                                              LONG + ".toml"], LONG[:40]),
    ("transfer-out-is-input", lambda ws, tmp: transfer(ws.copy("bar_rvq", tmp / "bar"), "--out", tmp / "bar",
                                                       "--overwrite"), "bar"),
    ("transfer-out-holds-input", lambda ws, tmp: transfer(ws.copy("bar_rvq", tmp / "p" / "bar"), "--out", tmp / "p",
                                                          "--overwrite"), "bar"),
    ("transfer-out-in-agents", lambda ws, tmp: transfer(ws.copy("bar_rvq", tmp / "bar"), "--out",
                                                        tmp / "bar" / "agents", "--overwrite"), "agents"),
    ("plot-out-dangling-link", lambda ws, tmp: ["plot", ws.folder("nav_rvq"), "--out", link(tmp, "dl", "nowhere")],
     "dl"),
    ("plot-out-name-too-long", lambda ws, tmp: ["plot", ws.folder("nav_rvq"), "--out", tmp / LONG], "255 bytes"),
    ("watch-gif-name-too-long", lambda ws, tmp: ["watch", ws.folder("nav_rvq"), "--gif", tmp / (LONG + ".gif")],
     "255 bytes"),
    ("sweep-out-dangling-link", lambda ws, tmp: ["sweep", write(tmp, "s.toml", SPEC), "--out",
                                                 link(tmp, "dl", "nowhere"), "--backend", "serial", "--no-progress"],
     "dl"),
    ("sweep-out-name-too-long", lambda ws, tmp: ["sweep", write(tmp, "s.toml", SPEC), "--out", tmp / LONG,
                                                 "--backend", "serial", "--no-progress"], "255 bytes"),
]


# --- the disk fills up ---------------------------------------------------------------------------

FILE_LIMIT = 2048
"""Bytes any one file may grow to in a run under ``small_disk``: the first agent file is larger."""


def _limit_files(limit: int) -> None:
    # the kernel then refuses the write with EFBIG, as a full disk refuses it with ENOSPC
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))


def small_disk(argv: list, cwd: Path, limit: int = FILE_LIMIT) -> Result:
    """``rvq ARGV`` as a process whose files cannot grow past ``limit`` bytes."""
    p = proc(argv, cwd=cwd, preexec_fn=lambda: _limit_files(limit))
    out, err = p.communicate(timeout=300)
    return Result(p.returncode, out, err)


def _digest(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _full_disk_refusal(r: Result, tmp: Path, before: set[str], needle: str) -> str:
    """One line that names what was being written and why it failed; nothing new left in ``tmp``."""
    verdict = judge(r, needle, sorted(snapshot(tmp) - before))
    if verdict.outcome == CLEAN and "File too large" not in r.err:
        return UNCLEAR
    return verdict.outcome


def full_disk(argv_of, needle: str, limit: int = FILE_LIMIT):
    def case(ws, tmp):
        argv = argv_of(ws, tmp)
        before = snapshot(tmp)
        return _full_disk_refusal(small_disk(argv, tmp, limit), tmp, before, needle)
    return case


def full_disk_keeps_previous(ws, tmp):
    """An overwrite that runs out of space leaves the previous run as it was."""
    out = ws.copy("nav_rvq", tmp / "X")
    digest, before = _digest(out), snapshot(tmp)
    r = small_disk(["train", "navigation", "--agent", "q4", *NAV, "--out", out, "--overwrite"], tmp)
    outcome = _full_disk_refusal(r, tmp, before, "X")
    return outcome if outcome != CLEAN or _digest(out) == digest else SILENT


def full_disk_plot_not_mixed(ws, tmp):
    """A plot that fails half-way changes no figure: the old ones stay, all of them."""
    run = ws.copy("nav_rvq", tmp / "run")
    assert cli(["plot", run]).code == 0
    digest, before = _digest(run), snapshot(tmp)
    r = small_disk(["plot", run, "--label", "again"], tmp)
    outcome = _full_disk_refusal(r, tmp, before, "run")
    return outcome if outcome != CLEAN or _digest(run) == digest else SILENT


# --- folders that cannot be written ---------------------------------------------------------------

@contextlib.contextmanager
def read_only(folder: Path):
    """``folder`` read-only, for root too (a read-only bind mount), else by its mode; False if neither can be made."""
    if os.geteuid() != 0:
        mode = folder.stat().st_mode
        folder.chmod(0o555)
        try:
            yield True
        finally:
            folder.chmod(mode)
        return
    made = subprocess.run(["mount", "--bind", folder, folder], capture_output=True).returncode == 0
    if made and subprocess.run(["mount", "-o", "remount,bind,ro", folder], capture_output=True).returncode != 0:
        subprocess.run(["umount", folder], capture_output=True)
        made = False
    try:
        yield made
    finally:
        if made:
            subprocess.run(["umount", folder], check=True, capture_output=True)


def out_on_mount_point(ws, tmp):
    """``--out M``, M a mount point: refused before the run, whose rename onto M would fail (EBUSY) and lose it."""
    folder = tmp / "M"
    folder.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", folder], capture_output=True).returncode:
        return CLEAN  # nothing to try where nothing can be mounted
    try:
        return refuse(["funcmax", "--seeds", "1", "--evals", "5", "--out", folder], tmp, "mount point").outcome
    finally:
        subprocess.run(["umount", folder], check=True, capture_output=True)


def refused_read_only(make, argv_of, needle: str):
    """``rvq ARGV`` where the folder ``make(ws, tmp)`` gives cannot be written: refused in one line, no trace."""
    def case(ws, tmp):
        folder = make(ws, tmp)
        digest = _digest(folder)
        with read_only(folder) as made:
            if not made:
                return CLEAN  # nothing to try where no folder can be made read-only
            verdict = refuse(argv_of(ws, tmp), tmp, needle)
        return verdict.outcome if verdict.outcome != CLEAN or _digest(folder) == digest else SILENT
    return case


def _sweep_folder(ws, tmp):
    out = tmp / "s"
    assert cli(["sweep", write(tmp, "s.toml", TWO_JOBS), "--out", out, "--backend", "serial",
                "--no-progress"]).code == 0
    return out


# --- runs rvq itself left in a folder --------------------------------------------------------------

def overwrite_takes_own_files(ws, tmp):
    """A run folder that holds what rvq watch, plot and --stream-metrics wrote is rvq's to replace."""
    out = tmp / "X"
    assert cli(["train", "navigation", "--agent", "rvq", *NAV, "--out", out, "--stream-metrics"]).code == 0
    assert cli(["plot", out]).code == 0
    assert cli(["watch", out]).code == 0
    assert cli(["watch", out, "--seed", "0", "--gif", out / "watch_seed_0_unstuck.gif", "--unstick"]).code == 0
    (out / "checkpoints_live.csv").touch()
    (out / "tensorboard").mkdir(exist_ok=True)
    r = cli(["train", "navigation", "--agent", "q4", *NAV, "--out", out, "--overwrite"])
    if r.exc:
        return TRACEBACK
    return CLEAN if r.code == 0 and "q4" in (out / "summary.json").read_text() else SILENT


def overwrite_through_link(ws, tmp):
    """``--out LINK --overwrite``, LINK a link to a run: the run behind it is replaced, the link stays, nothing else."""
    ws.copy("nav_rvq", tmp / "real")
    out = link(tmp, "X", "real")
    r = cli(["train", "navigation", "--agent", "q4", *NAV, "--out", out, "--overwrite"])
    if r.exc:
        return TRACEBACK
    ok = (r.code == 0 and out.is_symlink() and os.readlink(out) == "real"
          and "q4" in (tmp / "real" / "summary.json").read_text()
          and sorted(p.name for p in tmp.iterdir()) == ["X", "real"])
    return CLEAN if ok else SILENT


def transfer_into_itself_keeps_run(ws, tmp):
    """``rvq transfer BAR --out BAR --overwrite`` is refused and BAR keeps its trained teams."""
    bar = ws.copy("bar_rvq", tmp / "bar")
    digest = _digest(bar)
    verdict = refuse(transfer(bar, "--out", bar, "--overwrite"), tmp, "bar")
    return verdict.outcome if verdict.outcome != CLEAN or _digest(bar) == digest else SILENT


# --- kill ---------------------------------------------------------------------------------------

def _start_time(pid: int) -> str | None:
    """The process's start time (its identity against reused ids), None once it is gone or a zombie."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return None if fields[0] in ("Z", "X") else fields[19]


def descendants(pid: int) -> dict[int, str]:
    """Every live process below ``pid``, with its start time."""
    parents: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            with contextlib.suppress(OSError, IndexError, ValueError):
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
                parents.setdefault(ppid, []).append(int(entry.name))
    found, todo = {}, [pid]
    while todo:
        for child in parents.get(todo.pop(), []):
            started = _start_time(child)
            if started is not None:
                found[child] = started
                todo.append(child)
    return found


POOL_NAV = ["--episodes", "400", "--seeds", "2", "--set", "env.max_episode_steps=150", "--set", "eval_every=50",
            "--engine", "reference", "--workers", "2", "--no-progress"]
"""Two seeds on two processes that train for minutes: a kill finds them running."""


def killed_pool_leaves_no_child(sig: signal.Signals, argv_of, group: bool = False):
    """``rvq ARGV`` on two worker processes, sent ``sig`` (the main process alone, or its whole group as a
    terminal's Ctrl-C is): it ends, no process it started is alive 5 s later, and it leaves no file."""
    def case(ws, tmp):
        if not Path("/proc/self/stat").exists():
            return CLEAN  # processes are counted from /proc: nothing to try without it
        p = proc([*argv_of(ws), "--out", tmp / "X"], start_new_session=True)
        try:
            deadline = time.monotonic() + 120
            children = {}
            while time.monotonic() < deadline and p.poll() is None and len(children) < 3:
                children = descendants(p.pid)
                time.sleep(0.05)
            if len(children) < 3:  # two workers and multiprocessing's resource tracker
                return SILENT  # never saw the pool: the case tried nothing
            if group:
                os.killpg(p.pid, sig)
            else:
                p.send_signal(sig)
            try:
                p.wait(timeout=60)
            except subprocess.TimeoutExpired:
                return SILENT  # the run went on: the signal stopped nothing
            alive = children
            deadline = time.monotonic() + 5
            while alive and time.monotonic() < deadline:
                alive = {pid: t for pid, t in alive.items() if _start_time(pid) == t}
                time.sleep(0.05)
        finally:
            err = reap(p)
        if "Traceback" in err:
            return TRACEBACK
        # a SIGKILL leaves the hidden sibling the run was written in, which the next run into X removes
        leftovers = [q.name for q in tmp.iterdir() if not (sig == signal.SIGKILL and q.name.startswith(".X."))]
        return CLEAN if not alive and not leftovers and p.returncode != 0 else SILENT
    return case


PATH_FUNCTION_CASES = {
    "disk-full-navigation": full_disk(lambda ws, tmp: ["train", "navigation", *NAV, "--out", tmp / "X"], "X"),
    "disk-full-bar": full_disk(lambda ws, tmp: ["train", "bar", *BAR, "--out", tmp / "X"], "X"),
    "disk-full-funcmax": full_disk(lambda ws, tmp: ["funcmax", "--seeds", "1", "--evals", "5", "--out",
                                                    tmp / "X"], "X"),
    "disk-full-transfer": full_disk(lambda ws, tmp: transfer(ws.folder("bar_rvq"), "--out", tmp / "X"), "X", 256),
    "disk-full-sweep": full_disk(lambda ws, tmp: ["sweep", write(tmp, "s.toml", SPEC), "--out", tmp / "X",
                                                  "--backend", "serial", "--no-progress"], "X", 256),
    "disk-full-gym": full_disk(lambda ws, tmp: ["train", "gym:Pendulum-v1", "--seeds", "1", "--set", "steps=400",
                                                "--engine", "reference", "--workers", "1",
                                                "--no-progress", "--out", tmp / "X"], "X"),
    "disk-full-suite": full_disk(lambda ws, tmp: ["suite", "--quick", "--seeds", "1", "--agents", "q", "--workers", "1",
                                                  "--no-progress", "--out", tmp / "X"], "X"),
    "disk-full-reproduce": full_disk(lambda ws, tmp: ["reproduce", "--quick", "--workers", "1", "--engine", "reference",
                                                      "--no-progress", "--out", tmp / "X"], "X"),
    "disk-full-watch": full_disk(lambda ws, tmp: ["watch", ws.folder("nav_rvq"), "--gif", tmp / "w.gif"], "w.gif"),
    "disk-full-overwrite-keeps-previous": full_disk_keeps_previous,
    "disk-full-plot-not-mixed": full_disk_plot_not_mixed,
    "read-only-plot": refused_read_only(lambda ws, tmp: ws.copy("nav_rvq", tmp / "run"),
                                        lambda ws, tmp: ["plot", tmp / "run"], "run"),
    "read-only-watch": refused_read_only(lambda ws, tmp: ws.copy("nav_rvq", tmp / "run"),
                                         lambda ws, tmp: ["watch", tmp / "run"], "run"),
    "read-only-sweep-summary": refused_read_only(
        _sweep_folder, lambda ws, tmp: ["sweep", "--summary", tmp / "s", "--metric", "final_error"], "s"),
    "read-only-train-parent": refused_read_only(lambda ws, tmp: (tmp / "ro").mkdir() or tmp / "ro",
                                                lambda ws, tmp: ["train", "navigation", *NAV, "--out",
                                                                 tmp / "ro" / "X"], "ro"),
    "out-mount-point": out_on_mount_point,
    "overwrite-own-files": overwrite_takes_own_files,
    "overwrite-through-link": overwrite_through_link,
    "transfer-into-itself-keeps-run": transfer_into_itself_keeps_run,
    "kill-term-navigation-pool": killed_pool_leaves_no_child(signal.SIGTERM, lambda ws: ["train", "navigation",
                                                                                         *POOL_NAV]),
    "kill-hup-navigation-pool": killed_pool_leaves_no_child(signal.SIGHUP, lambda ws: ["train", "navigation",
                                                                                       *POOL_NAV]),
    "kill-int-group-navigation-pool": killed_pool_leaves_no_child(
        signal.SIGINT, lambda ws: ["train", "navigation", *POOL_NAV], group=True),
    "kill-9-navigation-pool": killed_pool_leaves_no_child(signal.SIGKILL, lambda ws: ["train", "navigation",
                                                                                     *POOL_NAV]),
    "kill-term-bar-pool": killed_pool_leaves_no_child(
        signal.SIGTERM, lambda ws: ["train", "bar", "--trials", "400", "--seeds", "2", "--set", "env.max_cycles=200",
                                    "--engine", "reference", "--workers", "2", "--no-progress"]),
    "kill-term-gym-pool": killed_pool_leaves_no_child(
        signal.SIGTERM, lambda ws: ["train", "gym:Pendulum-v1", "--seeds", "2", "--set", "steps=1000000",
                                    "--engine", "reference", "--workers", "2", "--no-progress"]),
    "kill-term-transfer-pool": killed_pool_leaves_no_child(
        signal.SIGTERM, lambda ws: ["transfer", ws.folder("bar_rvq"), "--trials", "2000", "--engine", "reference",
                                    "--workers", "2", "--no-progress"]),
}
