"""The disk under a mission's record, as the record writes to it: every byte of the trace, the
pictures, the plans, the MCAP file and result.json goes through a RecordDisk, so that a full
disk can be met on purpose (the `disk_full` fault, executive.faults) as well as by accident.

A real full disk raises OSError(ENOSPC) from a write, possibly after part of it went out. The
injected one does the same: `fill(bytes_left)` lets that many more bytes through, then a write
puts out what still fits and raises. What the record does about it is the record's business
(executive.runtime.record): the mission goes on, the trace stays whole lines, and the record
says what it lost.
"""

from __future__ import annotations

import errno
import math
import os
import pathlib
import threading
from typing import IO, cast

INJECTED = "No space left on device (injected fault disk_full)"


class RecordDisk:
    """Byte accounting for the record's writes; unlimited until `fill`."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.bytes_left = math.inf
        self.refused = 0  # writes refused since the disk filled

    def fill(self, bytes_left: int = 0) -> None:
        with self._lock:
            self.bytes_left = float(max(0, bytes_left))

    @property
    def full(self) -> bool:
        return self.bytes_left <= 0

    def take(self, n: int) -> int:
        """Reserve up to `n` bytes; returns how many fit (all of them on a disk with room)."""
        with self._lock:
            fit = int(min(n, self.bytes_left))
            self.bytes_left -= fit
            if fit < n:
                self.refused += 1
            return fit

    def write_fd(self, fd: int, data: bytes) -> None:
        """os.write all of `data`, or as much as fits and then OSError(ENOSPC)."""
        fit = self.take(len(data))
        view = memoryview(data)[:fit]
        while view:
            n = os.write(fd, view)
            view = view[n:]
        if fit < len(data):
            raise OSError(errno.ENOSPC, INJECTED)

    def write_file(self, path: pathlib.Path, data: bytes) -> None:
        """A whole file at once (a picture): written, or nothing left of it on ENOSPC."""
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
        try:
            self.write_fd(fd, data)
        except OSError:
            os.close(fd)
            path.unlink(missing_ok=True)
            raise
        os.close(fd)

    def wrap(self, fh: IO[bytes]) -> IO[bytes]:
        """A binary file (opened for a streaming writer: mission.mcap) whose writes go through
        this disk; the writer closes it (it uses write, flush, tell, fileno and close)."""
        return cast(IO[bytes], _DiskFile(fh, self))


class _DiskFile:
    """A binary file whose writes this disk accounts for (what a streaming writer needs)."""

    def __init__(self, inner: IO[bytes], disk: RecordDisk) -> None:
        self._inner, self._disk = inner, disk

    def write(self, data: bytes) -> int:
        fit = self._disk.take(len(data))
        if fit:
            self._inner.write(bytes(memoryview(data)[:fit]))
        if fit < len(data):
            raise OSError(errno.ENOSPC, INJECTED)
        return fit

    def flush(self) -> None:
        self._inner.flush()

    def fileno(self) -> int:
        return self._inner.fileno()

    def tell(self) -> int:
        return self._inner.tell()

    def seek(self, offset: int, whence: int = 0) -> int:
        return self._inner.seek(offset, whence)

    def close(self) -> None:
        self._inner.close()

    @property
    def closed(self) -> bool:
        return self._inner.closed

    def writable(self) -> bool:
        return True
