"""One atomic write for every file that specshade writes.

:func:`write_atomically` calls ``write(file)`` with a binary file object and puts what it
wrote at ``path``. What happens depends on what ``path`` names when the write begins:

nothing, or a regular file
    The content goes into a new temporary file in the same folder, ``.NAME.XXXXXXXXXXXX.tmp``
    (a unique name: two processes writing the same path never share one), which is flushed to
    disk (``fsync``) and renamed over ``path`` (``os.replace``: a reader sees the old file or
    the new one, never half of one); then the folder is flushed, so that the rename survives
    a crash. On any failure the temporary file is removed and ``path`` is left as it was;
    missing folders above ``path`` are created, and removed again (where still empty) when
    the write fails.
a symbolic link
    Followed to the end of its chain: the file it points at is replaced as above, and the
    link stays a link. A dangling link creates the file it names, as :func:`open` would; a
    link to a device or FIFO writes through it, opened by the link's name (``/dev/stdout``
    names a pipe that has no path of its own).
a character device or a FIFO
    Written through, in place (``/dev/null``, ``/dev/stdout``, a named pipe): such a file
    cannot be replaced by a regular one, and a stream has no half-written state to hide.
    ``/dev/full`` fails with "No space left on device" and stays a device.
a directory, a block device, a socket, anything else
    Refused before anything is written: an :class:`OSError` (:class:`IsADirectoryError` for
    a directory) whose ``filename`` is ``path``.

Every :class:`OSError` raised names ``path`` (its ``filename``), never the temporary file.

**Mode.** A file written here gets ``0o666 & ~umask``, the mode ``open(path, "w")`` gives a
new file: the kernel applies the umask (and a default ACL of the folder) as it creates the
temporary file. A replaced file gets that mode too, not its old one, so that writing a
report twice gives the same modes both times. A device or FIFO written through keeps its own.

:func:`write_together` writes several files so that a failure leaves none of them changed
(short of a failure between two renames), and :func:`check_writable` applies the same rule to
a path without writing anything (:func:`check_writable_folder` to a folder), for a command to
refuse its arguments before any work.

Examples
--------
>>> import tempfile, pathlib
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> write_text(folder / "a" / "note.txt", "hello\\n") == folder / "a" / "note.txt"
True
>>> (folder / "a" / "note.txt").read_text()
'hello\\n'
>>> write_json(folder / "data.json", {"n": 2}).read_text()
'{\\n "n": 2\\n}\\n'
>>> import shutil; shutil.rmtree(folder)
"""

from __future__ import annotations

import errno
import os
import secrets
import stat
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import BinaryIO

from ._json import dumps

__all__ = [
    "check_writable",
    "check_writable_folder",
    "write_atomically",
    "write_bytes",
    "write_json",
    "write_text",
    "write_together",
]

Writer = Callable[[BinaryIO], object]

_FILE_MODE = 0o666  # before the umask, as open() asks for
_NAME_ROOM = 100  # characters of the target's name kept in the temporary file's name
# Folders where fsync is not supported or not allowed: the file itself is already on disk.
_FOLDER_SYNC_ERRORS = {errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EACCES, errno.EPERM}


def _named(error: OSError, path: Path, *ours) -> OSError:
    """``error`` as an :class:`OSError` of the same kind that names ``path``, where it named
    no file or one of ``ours`` (the temporary file, the resolved target)."""
    filename = error.filename
    if isinstance(filename, os.PathLike):
        filename = os.fspath(filename)
    if error.errno is None or filename not in (None, *map(str, ours)):
        return error
    named = OSError(error.errno, error.strerror or os.strerror(error.errno), str(path))
    named.__cause__ = error
    return named


def _refusal(path: Path, mode: int) -> OSError:
    if stat.S_ISDIR(mode):
        return IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(path))
    kind = (
        "a block device"
        if stat.S_ISBLK(mode)
        else "a socket"
        if stat.S_ISSOCK(mode)
        else "not a regular file"
    )
    return OSError(
        errno.EINVAL,
        f"Is {kind}; specshade writes only regular files, character devices and FIFOs",
        str(path),
    )


def _resolve(path: Path) -> tuple[Path, bool]:
    """The file to write for ``path`` and whether it is a stream (character device or FIFO)
    to write through; refuse anything else that exists."""
    try:
        mode = os.stat(path).st_mode  # through every link
    except FileNotFoundError:
        mode = None
    except OSError as error:
        raise _named(error, path) from None
    if mode is not None and (stat.S_ISCHR(mode) or stat.S_ISFIFO(mode)):
        # Opened by the name given: a link such as /dev/stdout may name no real path.
        return path, True
    if mode is not None and not stat.S_ISREG(mode):
        raise _refusal(path, mode)
    # A regular file, or none yet: the rename must happen where the links lead.
    target = Path(os.path.realpath(path))
    try:
        if stat.S_ISLNK(os.lstat(target).st_mode):  # realpath stops at a loop
            raise OSError(errno.ELOOP, os.strerror(errno.ELOOP), str(path))
    except FileNotFoundError:
        pass
    return target, False


def _missing_folders(path: Path, folder: Path) -> list[Path]:
    """The folders above ``path`` to create, outermost first; refuse a file in the way."""
    missing = []
    while True:
        try:
            mode = os.stat(folder).st_mode
        except FileNotFoundError:
            missing.append(folder)
            folder = folder.parent
            continue
        except OSError as error:
            raise _named(error, path, folder) from None
        if not stat.S_ISDIR(mode):
            raise NotADirectoryError(
                errno.ENOTDIR,
                f"{os.strerror(errno.ENOTDIR)} ({folder} is not a folder)",
                str(path),
            )
        return missing[::-1]


def _remove_folders(folders: list[Path]) -> None:
    for folder in reversed(folders):
        try:
            os.rmdir(folder)
        except OSError:
            return  # not empty: another writer has used it since


def _sync_folder(folder: Path) -> None:
    try:
        handle = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except OSError as error:
        if error.errno in _FOLDER_SYNC_ERRORS:
            return
        raise
    try:
        os.fsync(handle)
    except OSError as error:
        if error.errno not in _FOLDER_SYNC_ERRORS:
            raise
    finally:
        os.close(handle)


class _Pending:
    """One write, staged (a temporary file beside the target) and then committed."""

    def __init__(self, path, write: Writer | bytes):
        self.path = Path(os.fspath(path))
        self.write = write if callable(write) else lambda file, data=bytes(write): file.write(data)
        self.target, self.stream = _resolve(self.path)
        self.temporary: Path | None = None
        self.created: list[Path] = []

    def stage(self) -> None:
        if self.stream:
            return  # written through at commit
        folder = self.target.parent
        for missing in _missing_folders(self.path, folder):
            try:
                os.mkdir(missing)
            except FileExistsError:
                continue  # another writer made it
            except OSError as error:
                raise _named(error, self.path, missing) from None
            self.created.append(missing)
        flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC
        while True:
            name = f".{self.target.name[:_NAME_ROOM]}.{secrets.token_hex(6)}.tmp"
            try:
                handle = os.open(folder / name, flags, _FILE_MODE)
            except FileExistsError:
                continue
            except OSError as error:
                raise _named(error, self.path, folder / name) from None
            self.temporary = folder / name
            break
        try:
            with os.fdopen(handle, "wb") as file:
                self.write(file)
                file.flush()
                os.fsync(file.fileno())
        except OSError as error:
            raise _named(error, self.path, self.temporary, self.target) from None

    def commit(self) -> None:
        if self.stream:
            try:
                with open(self.target, "wb") as file:
                    self.write(file)
            except OSError as error:
                raise _named(error, self.path, self.target) from None
            return
        assert self.temporary is not None  # made by the write above
        try:
            os.replace(self.temporary, self.target)
        except OSError as error:
            if os.path.isdir(self.target):  # made since the check
                raise _refusal(self.path, stat.S_IFDIR) from None
            raise _named(error, self.path, self.temporary, self.target) from None
        self.temporary = None
        _sync_folder(self.target.parent)

    def discard(self) -> None:
        if self.temporary is not None:
            try:
                os.unlink(self.temporary)
            except FileNotFoundError:
                pass
            self.temporary = None
        _remove_folders(self.created)
        self.created = []


def write_together(writes: Iterable[tuple[object, Writer | bytes]]) -> list[Path]:
    """Write several files, each by the module's rule, so that a failure changes none of them.

    Every path is checked first, then every regular file is staged beside its target, then
    the devices and FIFOs are written through, and last the staged files are renamed into
    place. A failure before the renames removes every staged file (and any folder made for
    one), so the targets are as before; only a device or FIFO already written through, or a
    failure of a rename itself, can leave part of the set written.

    Parameters
    ----------
    writes
        ``(path, content)`` pairs: ``content`` is the file's bytes, or ``write`` as for
        :func:`write_atomically`.

    Returns
    -------
    list of pathlib.Path
        The paths, as given.
    """
    pending = [_Pending(path, write) for path, write in writes]
    try:
        for item in pending:
            item.stage()
        for item in pending:
            if item.stream:
                item.commit()
        for item in pending:
            if not item.stream:
                item.commit()
    except BaseException:
        for item in pending:
            item.discard()
        raise
    return [item.path for item in pending]


def write_atomically(path, write: Writer) -> Path:
    """Call ``write(file)`` with a binary file object and put what it wrote at ``path``, by
    the module's rule: atomically for a regular file, through for a device or FIFO.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    OSError
        Naming ``path``, when it cannot be written; whatever ``write`` raises is raised as
        it is (an :class:`OSError` made to name ``path``), the target left as it was.
    """
    return write_together([(path, write)])[0]


def write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` by the module's rule."""
    return write_together([(path, data)])[0]


def write_text(path, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` (encoded, newlines as they are) to ``path`` by the module's rule."""
    return write_bytes(path, text.encode(encoding))


def write_json(
    path, value, indent: int | None = 1, separators: tuple[str, str] | None = None
) -> Path:
    """Write ``value`` as JSON (numpy values made plain, non-finite floats ``null``) and a
    newline to ``path`` by the module's rule."""
    return write_text(path, dumps(value, indent=indent, separators=separators) + "\n")


def check_writable(path) -> None:
    """Refuse, by the module's rule and without creating anything, a path that cannot be
    written: a directory or other special file, a file in the way of its folder, or a folder
    (the nearest one that exists) where no file can be created.

    Raises
    ------
    OSError
        Naming ``path``, as :func:`write_atomically` would.
    """
    path = Path(os.fspath(path))
    target, stream = _resolve(path)
    if stream:
        if not os.access(target, os.W_OK):
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))
        return
    # A regular file is replaced, not opened: only its folder's permissions matter.
    _check_folder(path, target.parent)


def check_writable_folder(path) -> None:
    """Refuse, without creating anything, a folder that files cannot be written into: a path
    that is not a folder (a link to one is followed), a file in the way of it, or a folder
    (the nearest one that exists) where no file can be created.

    Raises
    ------
    OSError
        Naming ``path``: :class:`NotADirectoryError` where it, or a part of it, is a file.
    """
    path = Path(os.fspath(path))
    folder = Path(os.path.realpath(path))
    try:
        mode = os.stat(folder).st_mode
    except FileNotFoundError:
        mode = None
    except OSError as error:
        raise _named(error, path, folder) from None
    if mode is not None and not stat.S_ISDIR(mode):
        raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), str(path))
    _check_folder(path, folder)


def _check_folder(path: Path, folder: Path) -> None:
    missing = _missing_folders(path, folder)
    existing = missing[0].parent if missing else folder
    # access() answers for the real user and tells a read-only file system (EROFS).
    if not os.access(existing, os.W_OK | os.X_OK):
        error = errno.EROFS if _read_only(existing) else errno.EACCES
        raise OSError(error, os.strerror(error), str(path))


def _read_only(folder: Path) -> bool:
    try:
        return bool(os.statvfs(folder).f_flag & os.ST_RDONLY)
    except OSError:
        return False
