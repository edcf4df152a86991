"""A terminal for the table commands' tests: a real pty whose slave end is a child process's
stdin, stdout and stderr (as a person's terminal is), and whose master end the test types on
and reads from."""

from __future__ import annotations

import fcntl
import os
import struct
import subprocess
import sys
import termios
import threading
import time
from pathlib import Path

__all__ = ["ROOT", "Terminal"]

ROOT = Path(__file__).resolve().parent.parent


class Terminal:
    def __init__(self, columns: int = 200) -> None:
        self.master, self.slave = os.openpty()
        # A window as wide as a laptop's terminal, so the live line is not cut.
        fcntl.ioctl(self.slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, columns, 0, 0))
        self.proc: subprocess.Popen[bytes] | None = None
        self._out = bytearray()
        self._seen = 0
        self._changed = threading.Condition()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        while True:
            try:
                data = os.read(self.master, 4096)
            except OSError:
                data = b""
            with self._changed:
                if not data:
                    self._changed.notify_all()
                    return
                self._out += data
                self._changed.notify_all()

    def spawn(self, *args: str) -> subprocess.Popen[bytes]:
        """``aksen-bridge ARGS`` with this terminal as its stdin, stdout and stderr."""
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "aksen_bridge.cli", *args],
            stdin=self.slave, stdout=self.slave, stderr=self.slave, cwd=ROOT,
            env={**os.environ, "PYTHONPATH": str(ROOT)}, start_new_session=True,
        )  # fmt: skip
        return self.proc

    def expect(self, text: str, timeout: float = 20.0) -> str:
        """Wait until ``text`` appears after what earlier calls saw; returns the output up to
        and including it."""
        deadline = time.monotonic() + timeout
        needle = text.encode()
        with self._changed:
            while True:
                found = self._out.find(needle, self._seen)
                if found >= 0:
                    end = found + len(needle)
                    chunk = bytes(self._out[self._seen : end])
                    self._seen = end
                    return chunk.decode("utf-8", "replace")
                left = deadline - time.monotonic()
                exited = self.proc is not None and self.proc.poll() is not None
                if left <= 0 or (exited and not self._changed.wait(0.2)):
                    raise AssertionError(f"{text!r} did not come; the terminal shows:\n{self.text}")
                self._changed.wait(min(left, 0.1))

    @property
    def text(self) -> str:
        with self._changed:
            return self._out.decode("utf-8", "replace")

    def type(self, keys: bytes) -> None:
        os.write(self.master, keys)

    def close(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(10)
        os.close(self.slave)
        os.close(self.master)
        self._reader.join(5)

    def __enter__(self) -> Terminal:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
