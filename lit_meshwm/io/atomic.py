"""Atomic, race-checked writes: an output file appears whole or not at all, and never replaces a file
another writer put there meanwhile.

Temporary files are named ``.NAME.HOST-PID-RANDOM.meshwm-tmp`` next to the target; those left by a
killed writer of this host are removed by the next write to that folder. The final rename happens under
an exclusive ``flock`` on the folder, and only if the target is still what the caller saw
(:func:`file_identity`).
"""
from __future__ import annotations

import os
import secrets
import socket
from pathlib import Path
from types import ModuleType
from typing import Any, Callable, Optional, Union

from lit_meshwm.io.load import MeshFileError, PathLike

__all__ = ["atomic_write", "default_permissions", "file_identity"]

_TMP_TAG = ".meshwm-tmp"
_swept: set = set()


def _host() -> str:
    return "".join(c for c in socket.gethostname() if c.isalnum())[:32] or "host"


def file_identity(path: PathLike) -> Optional[tuple]:
    """What ``path`` is now (device, inode, size, mtime), or ``None`` when it does not exist."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return None
    return st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns


def _sweep_stale_temps(parent: Path) -> None:
    """Remove temporary files of this host's writers that died (SIGKILL) in ``parent``; once per process."""
    if parent in _swept:
        return
    _swept.add(parent)
    host = _host()
    try:
        entries = [e.name for e in os.scandir(parent) if e.name.startswith(".") and _TMP_TAG in e.name]
    except OSError:
        return
    for name in entries:
        owner = name[:name.index(_TMP_TAG)].rsplit(".", 1)[-1]  # HOST-PID-RANDOM
        h, _, rest = owner.rpartition("-")[0].rpartition("-")
        if h != host or not rest.isdigit():
            continue
        try:
            os.kill(int(rest), 0)
        except ProcessLookupError:  # the writer is gone: its file can never be completed
            try:
                os.unlink(parent / name)
            except OSError:
                pass
        except OSError:  # alive (another user's process): leave it
            pass


def atomic_write(path: PathLike, write: Union[bytes, str, Callable[[str], Any]], suffix: Optional[str] = None,
                 expect: Any = "any") -> Path:
    """Write ``path`` whole or not at all; ``write`` is the content, or ``write(tmp_path)`` writes it.

    The content goes to a hidden temporary file beside ``path`` (``.NAME.HOST-PID-RANDOM.meshwm-tmp``)
    that is renamed onto ``path``. It is removed on any exception (``SIGTERM`` / ``SIGINT`` reach it as
    exceptions in the CLI); one left by a killed process is removed by the next write to that folder.
    Content given as bytes is ready before the temporary file is made, so a kill never leaves it empty
    while the content is being computed.

    ``expect`` (``"any"``: replace whatever is there; or a :func:`file_identity` taken when the work
    began, ``None`` for no file) makes the rename conditional:
    under an exclusive lock on the folder, ``path`` must still be what it was then, or nothing is
    written and :class:`MeshFileError` says another writer got there first.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _sweep_stale_temps(path.parent)
    tag = f"{_host()}-{os.getpid()}-{secrets.token_hex(3)}"
    tmp = str(path.parent / f".{path.name}.{tag}{_TMP_TAG}{suffix or path.suffix}")
    try:
        if callable(write):
            open(tmp, "xb").close()
            write(tmp)
        else:
            data = write.encode("utf-8") if isinstance(write, str) else bytes(write)
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # the umask applies
            try:
                view = memoryview(data)
                while view:
                    view = view[os.write(fd, view):]
            finally:
                os.close(fd)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        _commit(tmp, path, expect)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def _commit(tmp: str, path: Path, expect: Any) -> None:
    if isinstance(expect, str):  # "any"
        os.replace(tmp, path)
        return
    fcntl: Optional[ModuleType]
    try:
        import fcntl
    except ImportError:  # no advisory locks (Windows): the identity check alone
        fcntl = None
    dfd = os.open(path.parent, os.O_RDONLY)
    try:
        if fcntl is not None:
            fcntl.flock(dfd, fcntl.LOCK_EX)
        if file_identity(path) != expect:
            raise MeshFileError(path, "was written by another process while this one worked; "
                                      "not overwritten (run again to replace it)")
        os.replace(tmp, path)
    finally:
        os.close(dfd)  # releases the lock


def default_permissions(path: PathLike) -> None:
    """Give a file written through a temporary file the permissions ``open()`` would (``0666 & ~umask``)."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, 0o666 & ~umask)
