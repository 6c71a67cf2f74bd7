"""Room for the next record: a full disk or a file-size limit met while HDF5 writes a record leaves the file
unreadable (the superblock then points past the end of the file), so every record before it would be lost.

Before each write, :func:`reserve` allocates on disk the room the write may need past the file's end of
allocated space (the HDF5 end-of-file address, ``eoa``: where the library puts anything new), with
``posix_fallocate``. HDF5 then writes only inside blocks that already exist, which cannot fail for want of
space; and if the room cannot be had, :class:`OutputSpaceError` is raised before anything of the record is
written, so the file holds every record before it, intact. The reserved bytes past ``eoa`` are ignored by
readers (HDF5 accepts a file longer than its ``eoa``) and cut off when the file is closed (:func:`trim`).
"""

from __future__ import annotations

import errno
import os
import struct

SIGNATURE = b"\x89HDF\r\n\x1a\n"
NO_ROOM = (errno.ENOSPC, errno.EFBIG, errno.EDQUOT)


class OutputError(OSError):
    """The output file could not be written; ``kept`` says whether what was committed before is intact."""

    def __init__(self, path, what: str, cause: BaseException, kept: bool):
        self.path = str(path)
        self.what = what
        self.kept = kept
        self.cause = cause
        reason = os.strerror(cause.errno) if isinstance(cause, OSError) and cause.errno else str(cause)
        if isinstance(cause, OSError) and cause.errno == errno.EFBIG:
            reason += " (the file-size limit, ulimit -f)"
        super().__init__(getattr(cause, "errno", None), f"cannot write {what} to {self.path}: {reason}")

    def __str__(self) -> str:
        return self.strerror


class OutputSpaceError(OutputError):
    """No room on disk (or under the file-size limit) for the next write; nothing of it was written."""


def eoa(path) -> int | None:
    """The HDF5 end-of-file address in the superblock of ``path`` (None when it cannot be read)."""
    try:
        with open(path, "rb") as f:
            for base in (0, 512, 1024, 2048):  # a user block moves the superblock to a power of two from 512
                f.seek(base)
                b = f.read(64)
                if b[:8] == SIGNATURE:
                    break
            else:
                return None
    except OSError:
        return None
    version = b[8]
    if version >= 2:
        size = b[9]
        at = 12 + 2 * size
    else:
        size = b[13]
        at = (24 if version == 0 else 28) + 2 * size
    fmt = {4: "<I", 8: "<Q"}.get(size)
    if fmt is None or len(b) < at + size:
        return None
    return base + struct.unpack_from(fmt, b, at)[0]


def reserve(path, nbytes: int, what: str = "") -> None:
    """Allocate ``nbytes`` on disk past the HDF5 end of allocated space of ``path``; OutputSpaceError (naming
    ``what`` was to be written) if the disk or the file-size limit has no room for them."""
    if not hasattr(os, "posix_fallocate"):  # macOS, Windows: written unguarded
        return
    end = eoa(path)
    if end is None:
        try:
            end = os.path.getsize(path)
        except OSError:
            return
    try:
        fd = os.open(path, os.O_WRONLY)
    except OSError:
        return
    try:
        os.posix_fallocate(fd, end, int(nbytes))
    except OSError as e:
        if e.errno in NO_ROOM:
            raise OutputSpaceError(path, f"{what or 'the next record'} (no room for {nbytes / 2**20:.1f} MiB)", e,
                                   kept=True) from None
        # a file system without allocation (EOPNOTSUPP, EINVAL): write unguarded
    finally:
        os.close(fd)


def trim(path) -> None:
    """Cut off the reserved bytes past the HDF5 end of allocated space of a closed file."""
    end = eoa(path)
    try:
        if end is not None and os.path.getsize(path) > end:
            os.truncate(path, end)
    except OSError:
        pass
