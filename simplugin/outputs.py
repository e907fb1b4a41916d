"""Output files, the same rule for every command that writes one.

* :func:`check_file` (call it before the run starts): the path is a new name or an existing
  **regular** file, its folder exists and is writable. Devices, FIFOs, sockets and folders
  are refused; a symlink is refused unless ``force`` (then the link itself is replaced by a
  regular file, its target is never written through). Folders are never created for a file
  output: a missing folder is an error at the start, in every command.
* :func:`check_folder`: for outputs that are a folder (``demo --out``): an existing folder,
  or a new one whose parent exists (created by :func:`make_folder` once all checks passed).
* :func:`atomic_write` / :func:`write_bytes` / :func:`write_text` / :func:`save_image`:
  write to a temporary file beside the target, then ``os.replace`` it there, so a reader
  never sees half a file and a failure leaves nothing behind (the temporary is removed).
  The file gets mode 0666 minus the umask (0644 with the usual 022), as ``open()`` would.

Every refusal is an :class:`OutputError` (a :class:`~simplugin.errors.ConfigError`: exit 2)
naming the path.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

from .errors import ConfigError


class OutputError(ConfigError):
    """An output path that cannot be written safely (names the path)."""


def _umask() -> int:
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    old = os.umask(0o022)  # not thread-safe, hence only the fallback
    os.umask(old)
    return old


def check_file(path: str | os.PathLike, what: str = "output", *, force: bool = False) -> Path:
    """``path`` as a Path if a regular file may be written there (see the module docstring)."""
    p = Path(path)
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise OutputError(f"{what} {str(p)!r}: {exc.strerror}") from None
    if st is not None:
        if stat.S_ISLNK(st.st_mode):
            if not force:
                raise OutputError(
                    f"{what} {str(p)!r} is a symbolic link (not replaced; use --force to "
                    "replace the link with a file)"
                )
        elif stat.S_ISDIR(st.st_mode):
            raise OutputError(f"{what} {str(p)!r} is a folder, not a file")
        elif not stat.S_ISREG(st.st_mode):
            kind = (
                "a device"
                if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                else "a FIFO"
                if stat.S_ISFIFO(st.st_mode)
                else "a socket"
                if stat.S_ISSOCK(st.st_mode)
                else "not a regular file"
            )
            raise OutputError(f"{what} {str(p)!r} is {kind}; only regular files are replaced")
    _check_parent(p, what)
    return p


def _check_parent(p: Path, what: str) -> None:
    """The folder a new output would go in exists and is writable (never created here)."""
    folder = p.absolute().parent
    if not folder.is_dir():
        raise OutputError(f"{what} {str(p)!r}: folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"{what} {str(p)!r}: folder {str(folder)!r} is not writable")


def check_folder(path: str | os.PathLike, what: str = "output folder") -> Path:
    """``path`` as a Path if it is a folder, or a new name in an existing writable folder."""
    p = Path(path)
    if p.is_symlink() and not p.is_dir():
        raise OutputError(f"{what} {str(p)!r} is a symbolic link to no folder")
    if p.exists():
        if not p.is_dir():
            raise OutputError(f"{what} {str(p)!r} exists and is not a folder")
        if not os.access(p, os.W_OK | os.X_OK):
            raise OutputError(f"{what} {str(p)!r} is not writable")
        return p
    _check_parent(p, what)
    return p


def make_folder(path: str | os.PathLike, what: str = "output folder") -> Path:
    """Create the folder :func:`check_folder` accepted (one level, never parents)."""
    p = check_folder(path, what)
    p.mkdir(exist_ok=True)
    return p


@contextlib.contextmanager
def atomic_write(
    path: str | os.PathLike, mode: str = "wb", *, force: bool = False, what: str = "output"
) -> Iterator:
    """``with atomic_write(p) as fh: fh.write(...)``: see the module docstring."""
    target = check_file(path, what, force=force)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{target.name}.", suffix=".tmp", dir=target.absolute().parent
    )
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, mode, newline=None if "b" in mode else "") as fh:
            yield fh
            fh.flush()
        check_file(target, what, force=force)  # nothing else was put there meanwhile
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def temp_path(path: str | os.PathLike, *, force: bool = False, what: str = "output") -> Iterator:
    """For libraries that want a file name (imageio, matplotlib): yields a temporary path
    beside ``path`` with the same suffix; renamed onto ``path`` when the block succeeds."""
    target = check_file(path, what, force=force)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{target.stem}.", suffix=target.suffix, dir=target.absolute().parent
    )
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        check_file(target, what, force=force)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_bytes(path: str | os.PathLike, data: bytes, **kw) -> Path:
    with atomic_write(path, "wb", **kw) as fh:
        fh.write(data)
    return Path(path)


def write_text(path: str | os.PathLike, text: str, **kw) -> Path:
    with atomic_write(path, "w", **kw) as fh:
        fh.write(text)
    return Path(path)


def save_image(path: str | os.PathLike, image, format: str | None = None, **kw) -> Path:
    """Save a PIL image or an (H, W, C) uint8 array; ``format`` from the suffix by default."""
    from PIL import Image

    p = Path(path)
    img = image if isinstance(image, Image.Image) else Image.fromarray(image)
    fmt = format or Image.registered_extensions().get(p.suffix.lower(), "PNG")
    save_kw = {k: kw.pop(k) for k in list(kw) if k not in ("force", "what")}
    with atomic_write(p, "wb", **kw) as fh:
        img.save(fh, format=fmt, **save_kw)
    return p
