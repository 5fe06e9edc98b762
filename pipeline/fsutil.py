"""File-system helpers: the atomic folder swap, environment errors, and a fault hook.

* :func:`swap_in` puts a staged folder at ``build/<knot>/`` with
  ``renameat2(RENAME_EXCHANGE)`` (through ctypes), so at every instant the path holds
  either the old complete folder or the new complete one. Where the file system or
  kernel has no exchange (``EINVAL``, ``ENOSYS``), it falls back to two renames with the
  old folder parked in ``build/.staging/<knot>.old.*``; :func:`recover` puts it back
  if a kill lands between the two, and the runner calls it before every build. No
  symlink is flipped: users copy and diff ``build/``, and git and ``cp -r`` keep links.
* :func:`environment_error` turns an ``OSError`` of the build folder (read-only, full,
  a file where a folder should be, no permission) into a :class:`KnotError` that names
  the path, the OS error and the fix (exit status 2): it is not the knot file's fault.
* :func:`fault` is the test hook. ``KNOTFIX_FAULTS="point=ACTION,..."`` makes the named
  point raise ``OSError(ACTION)`` (an errno name: ``ENOSPC``, ``EROFS``, ``EINVAL``) or
  stop the process (``stop``: SIGSTOP, so a test can look and then kill it; ``kill``:
  SIGKILL). ``point@N`` fires from the N-th call on. Tests run as root, which ignores
  ``chmod``, so this is how they get a read-only or full disk. Points: ``mkdir``,
  ``write`` (every file the build writes), ``stage`` (a file into the staging folder),
  ``lock``, ``renameat2``, ``swap`` (just before the swap), ``aside`` (fallback: the
  old folder moved aside, the new one not yet in), ``swapped`` (just after).

Standard library only; ctypes is imported on the first swap.
"""

from __future__ import annotations

import errno
import functools
import os
import shutil
import signal
import stat
from pathlib import Path

from pipeline.errors import KnotError

FAULTS_ENV = "KNOTFIX_FAULTS"
AT_FDCWD = -100
RENAME_EXCHANGE = 2
# renameat2's syscall number, for a libc without the wrapper (glibc < 2.28, old musl).
_SYS_RENAMEAT2 = {"x86_64": 316, "aarch64": 276, "i386": 353, "i686": 353, "armv7l": 382, "ppc64le": 357,
                  "s390x": 347, "riscv64": 276}
# Errors meaning "no atomic exchange here", after which the fallback runs.
_NO_EXCHANGE = {errno.EINVAL, errno.ENOSYS, getattr(errno, "ENOTSUP", errno.EOPNOTSUPP), errno.EOPNOTSUPP}

_faults_text = None
_faults: dict = {}
_calls: dict = {}


# ------------------------------------------------------------------------ fault hook


def fault(point: str, path=None) -> None:
    """The test hook (see the module docstring); does nothing unless ``KNOTFIX_FAULTS`` names ``point``."""
    text = os.environ.get(FAULTS_ENV)
    if not text:
        return
    global _faults_text, _faults
    if text != _faults_text:  # parsed once per value; counters restart with a new value
        _faults_text, _faults = text, {}
        _calls.clear()
        for item in text.split(","):
            name, _, action = item.strip().partition("=")
            name, _, start = name.partition("@")
            _faults[name] = (action.strip(), int(start) if start else 1)
    if point not in _faults:
        return
    action, start = _faults[point]
    _calls[point] = _calls.get(point, 0) + 1
    if _calls[point] < start:
        return
    if action == "stop":
        os.kill(os.getpid(), signal.SIGSTOP)
    elif action == "kill":
        os.kill(os.getpid(), signal.SIGKILL)
    else:
        code = getattr(errno, action, None)
        if code is None:
            raise ValueError(f"{FAULTS_ENV}: unknown action {action!r} for {point!r}")
        raise OSError(code, os.strerror(code), None if path is None else str(path))


# ------------------------------------------------------------------ folders and files


def makedirs(path: Path) -> None:
    """``mkdir -p`` through the fault hook."""
    fault("mkdir", path)
    Path(path).mkdir(parents=True, exist_ok=True)


def repair_folders(base: Path, path: Path, note=None) -> None:
    """Make ``path`` a folder, replacing any non-folder at or below ``base`` on the way.

    ``base`` is a folder knotfix owns (``build/.cache``, ``build/.staging``): a file
    there in place of a folder is a damaged cache, so it is removed (and ``note`` told),
    not reported. Above ``base`` nothing is touched.
    """
    base, path = Path(base), Path(path)
    parts = path.relative_to(base).parts
    for here in [base] + [base.joinpath(*parts[:i + 1]) for i in range(len(parts))]:
        try:
            mode = os.lstat(here).st_mode
        except FileNotFoundError:
            break
        if stat.S_ISDIR(mode):
            continue
        if stat.S_ISLNK(mode) and os.path.isdir(here):
            continue
        if note:
            note(f"{here} was a file, not a folder; replaced it")
        os.unlink(here)
        break
    makedirs(path)


def remove_tree(path: Path) -> None:
    """Remove a folder (or a file or link) if it is there; errors are ignored."""
    try:
        if os.path.isdir(path) and not os.path.islink(path):
            shutil.rmtree(path, ignore_errors=True)
        else:
            os.unlink(path)
    except OSError:
        pass


# --------------------------------------------------------------------- atomic swap


@functools.lru_cache(maxsize=1)
def _renameat2():
    import ctypes
    import platform

    libc = ctypes.CDLL(None, use_errno=True)
    func = getattr(libc, "renameat2", None)
    if func is not None:
        func.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
        func.restype = ctypes.c_int
        return func, ctypes
    number = _SYS_RENAMEAT2.get(platform.machine())
    if number is None or not hasattr(libc, "syscall"):
        return None, ctypes
    syscall = libc.syscall
    syscall.restype = ctypes.c_long

    def via_syscall(olddirfd, old, newdirfd, new, flags):
        return syscall(ctypes.c_long(number), ctypes.c_int(olddirfd), ctypes.c_char_p(old), ctypes.c_int(newdirfd),
                       ctypes.c_char_p(new), ctypes.c_uint(flags))

    return via_syscall, ctypes


def exchange(a: Path, b: Path) -> None:
    """Swap two existing paths atomically (Linux ``renameat2(RENAME_EXCHANGE)``).

    Raises
    ------
    OSError
        ``EINVAL`` where the file system cannot exchange, ``ENOSYS`` where the kernel
        or platform has no renameat2, or the error of the call.
    """
    fault("renameat2", b)
    if not hasattr(os, "uname") or os.uname().sysname != "Linux":
        raise OSError(errno.ENOSYS, "renameat2 is Linux only", str(a))
    func, ctypes = _renameat2()
    if func is None:
        raise OSError(errno.ENOSYS, "no renameat2 in this C library", str(a))
    if func(AT_FDCWD, os.fsencode(str(a)), AT_FDCWD, os.fsencode(str(b)), RENAME_EXCHANGE) != 0:
        code = ctypes.get_errno()
        raise OSError(code, os.strerror(code), str(a), None, str(b))


def swap_in(staging: Path, out: Path, aside: Path) -> Path | None:
    """Put the folder ``staging`` at ``out``; return where the old ``out`` now is (or None).

    With an atomic exchange the old folder ends at ``staging``; in the fallback it is
    renamed to ``aside`` first (same file system, so both renames are atomic) and the
    window between the two renames is covered by :func:`recover`. ``staging`` and
    ``aside`` must lie on ``out``'s file system.
    """
    fault("swap", out)
    if not os.path.lexists(out):
        os.rename(staging, out)
        fault("swapped", out)
        return None
    try:
        exchange(staging, out)
    except OSError as exc:
        if exc.errno not in _NO_EXCHANGE:
            raise
    else:
        fault("swapped", out)
        return Path(staging)
    os.rename(out, aside)
    fault("aside", out)
    try:
        os.rename(staging, out)
    except BaseException:
        os.rename(aside, out)  # the old folder goes back
        raise
    fault("swapped", out)
    return Path(aside)


def recover(out: Path, staging_root: Path, name: str, note=None) -> bool:
    """Put back the old folder a kill left aside in the fallback's window; True when it did."""
    if os.path.lexists(out):
        return False
    try:
        parked = sorted(Path(staging_root).glob(f"{name}.old.*"), key=lambda p: p.stat().st_mtime)
    except OSError:
        return False
    if not parked:
        return False
    os.rename(parked[-1], out)
    if note:
        note(f"{out} was missing (a build was killed while publishing it); put the previous one back")
    return True


# ------------------------------------------------------------------- user messages


class EnvironmentFault(KnotError):
    """An OS error of the build folder: not the knot file's fault, still exit status 2."""


def _blocker(path: Path) -> Path | None:
    """The first component of ``path`` that exists and is not a folder."""
    path = Path(path)
    for here in reversed([path, *path.parents]):
        try:
            if not os.path.isdir(here):
                return here if os.path.lexists(here) else None
        except OSError:
            return None
    return None


def environment_error(exc: OSError, what: str = "cannot write the build") -> KnotError:
    """A :class:`KnotError` for an OS error: the path, the OS error and what to do about it."""
    from pipeline.loader import display_path

    path = exc.filename
    shown = display_path(Path(path)) if path else None
    code = errno.errorcode.get(exc.errno, str(exc.errno))
    elsewhere = "or build elsewhere with --build-dir DIR"
    fixes = {
        errno.EROFS: f"the file system is mounted read-only: remount it read-write, {elsewhere}",
        errno.ENOSPC: f"the disk is full: free some space (`make clean` removes build/), {elsewhere}",
        errno.EDQUOT: f"your disk quota is used up: free some space, {elsewhere}",
        errno.EACCES: f"you may not write there: fix the folder's permissions, {elsewhere}",
        errno.EPERM: f"you may not write there: fix the folder's permissions, {elsewhere}",
        errno.EISDIR: f"a folder stands where knotfix writes a file: move it away, {elsewhere}",
        errno.EMFILE: "too many open files: raise the limit (ulimit -n) or build fewer knots at once",
        errno.ENAMETOOLONG: f"the path is too long: {elsewhere} with a shorter path",
    }
    fix = fixes.get(exc.errno)
    if exc.errno in (errno.ENOTDIR, errno.EEXIST) and path:
        blocker = _blocker(Path(path))
        if blocker is not None:
            fix = f"{display_path(blocker)} is a file, not a folder: move it away, {elsewhere}"
            shown = display_path(blocker)
    text = f"{what}: {exc.strerror or 'error'} ({code})"
    return EnvironmentFault(text, file=shown, fix=fix or f"check the path and the disk, {elsewhere}")
