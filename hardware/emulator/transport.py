"""The wire: a real pseudo-terminal and the firmware's serial receive buffer.

The driver opens the pty's slave exactly as it would open ``/dev/ttyUSB0``, so the tests
exercise the same pyserial code paths as a real robot. The receive buffer is where
character-counting streaming succeeds or overruns: bytes beyond its capacity are lost.
"""

from __future__ import annotations

import contextlib
import os
import select
import time
import tty

from hardware.emulator.machine import Flavour


class PtyTransport:
    """The master side of a raw pty (no echo, no line discipline: bytes as a UART gives them)."""

    def __init__(self) -> None:
        self.master = -1
        self.slave = -1
        self.port = ""

    @property
    def is_open(self) -> bool:
        return self.master >= 0

    def open(self) -> str:
        """Create the pty; returns the slave's path, the port the driver opens."""
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.port = os.ttyname(self.slave)
        return self.port

    def write_line(self, text: str) -> bool:
        """Send one reply line with grbl's CR-LF; False when the pty is gone."""
        try:
            os.write(self.master, (text + "\r\n").encode("ascii"))
        except OSError:
            return False
        return True

    def read(self, timeout: float) -> bytes | None:
        """Bytes the driver sent within ``timeout`` (b"" if none); None once the pty is closed."""
        try:
            ready, _, _ = select.select([self.master], [], [], timeout)
        except (OSError, ValueError):
            return None
        if not ready:
            return b""
        try:
            data = os.read(self.master, 4096)
        except OSError:
            data = b""
        if not data:
            time.sleep(0.01)  # no slave open any more (driver closed): serve a later open
        return data

    def close(self) -> None:
        for name in ("master", "slave"):
            fd = getattr(self, name)
            if fd >= 0:
                with contextlib.suppress(OSError):
                    os.close(fd)
                setattr(self, name, -1)


class RxBuffer:
    """The controller's serial receive buffer, and the count of lines still owed a reply."""

    def __init__(self, capacity: int, flavour: Flavour) -> None:
        self.capacity = capacity
        self.flavour: Flavour = flavour
        self.data = bytearray()
        self.overflows = 0
        """Bytes that arrived while the buffer was full (a real controller loses them)."""
        self.unanswered = 0
        self.max_unanswered = 0
        """Most lines ever received and not yet answered (1 under ok-per-line streaming)."""
        self._last_eol = b""

    def __len__(self) -> int:
        return len(self.data)

    def receive(self, ch: bytes) -> None:
        """One non-real-time byte off the wire."""
        if len(self.data) >= self.capacity:
            self.overflows += 1
            return
        self.data.extend(ch)
        if ch in (b"\n", b"\r"):
            self.unanswered += 1  # corrected in take_line for a CR-LF pair's second half
            self.max_unanswered = max(self.max_unanswered, self.unanswered)

    def answered(self) -> None:
        """A line got its reply (or was consumed by an alarm)."""
        self.unanswered = max(0, self.unanswered - 1)

    def clear(self) -> None:
        """A soft reset empties the buffer; what was in it is never answered."""
        self.data.clear()
        self.unanswered = 0

    def take_line(self) -> str | None:
        """The next complete line without its terminator, or None while none is complete."""
        while True:
            idx = [i for i in (self.data.find(b"\n"), self.data.find(b"\r")) if i >= 0]
            if not idx:
                return None
            i = min(idx)
            eol = bytes(self.data[i:i + 1])
            raw = bytes(self.data[:i]).decode("ascii", "replace")
            del self.data[:i + 1]
            if not raw and self._last_eol and self._last_eol != eol and self.flavour == "grblhal":
                # grblHAL: the second half of a CR-LF pair is not an empty line
                self._last_eol = b""
                self.answered()
                continue
            self._last_eol = eol
            return raw
