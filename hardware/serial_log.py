"""What went over the wire, per execution: the G-code program and a timed serial transcript.

The env's run directories (``agents/run_log/record.py``) record plans, camera pictures and
assessments; on a real robot the post-mortem question is "what did the controller get and
say", so with ``log_dir`` set in the profile each execution also leaves
``execution_NNN.nc`` (the program as sent) and ``execution_NNN.serial.jsonl`` (one JSON
object per line: seconds since the start, ``tx``/``rx``, text; flushed as it happens, so a
crash keeps everything up to the line in flight) and a final ``{"end": …}`` summary.

A log directory that already holds executions (a resumed run, a second session on the same
robot) is appended to: numbering continues after the highest execution there, so the files of
an execution that faulted are never overwritten.
"""

from __future__ import annotations

import json
import re
import threading
import time
from pathlib import Path
from typing import IO, Any


class SerialLog:
    """Writes one execution's program and transcript into ``directory``."""

    def __init__(self, directory: str | Path) -> None:
        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        self._fh: IO[str] | None = None
        self._t0 = 0.0
        self._lock = threading.Lock()  # the e-stop may write from another thread
        self.path: Path | None = None
        found = [int(m.group(1)) for f in self.dir.iterdir()
                 if (m := re.fullmatch(r"execution_(\d+)\.(?:nc|serial\.jsonl)", f.name))]
        self.offset = max(found, default=0)
        """Executions already in the directory: this session's ``index`` 1 is file offset + 1."""

    def begin(self, index: int, program_text: str) -> Path:
        """Start this session's execution ``index`` (1-based): write its program, open its
        transcript, after any executions the directory held already."""
        self.end()
        n = self.offset + index
        (self.dir / f"execution_{n:03d}.nc").write_text(program_text, encoding="utf-8")
        self.path = self.dir / f"execution_{n:03d}.serial.jsonl"
        self._fh = open(self.path, "w", encoding="utf-8")  # noqa: SIM115 - open across calls
        self._t0 = time.monotonic()
        return self.path

    def record(self, direction: str, text: str) -> None:
        with self._lock:
            if self._fh is None:
                return
            self._fh.write(json.dumps({"t": round(time.monotonic() - self._t0, 6), "dir": direction,
                                       "text": text}) + "\n")
            self._fh.flush()

    def end(self, summary: dict[str, Any] | None = None) -> None:
        with self._lock:
            if self._fh is None:
                return
            if summary is not None:
                self._fh.write(json.dumps({"end": summary}, default=str) + "\n")
            self._fh.close()
            self._fh = None


def read_transcript(path: str | Path) -> list[dict[str, Any]]:
    """The entries of a transcript file (a torn last line, from a crash, is skipped)."""
    out = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            break
    return out
