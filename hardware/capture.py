"""Camera capture behind one small protocol: a live camera, or a folder of recorded frames.

:class:`OpenCVCamera` wraps ``cv2.VideoCapture`` (a device index or a stream URL);
:class:`FolderCamera` serves the image files of a folder in name order, one per capture,
for replaying a recorded session and for tests. Frames come back as RGB uint8.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol, runtime_checkable

import cv2
import numpy as np

from hardware.faults import CameraError
from hardware.profile import CameraConfig

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp")


@runtime_checkable
class Camera(Protocol):
    def capture(self) -> np.ndarray:
        """One frame, RGB uint8 (H, W, 3)."""

    def close(self) -> None:
        """Release the device."""


class OpenCVCamera:
    """A camera OpenCV can open: ``source`` is a device index ("0") or a URL/path."""

    def __init__(self, source: int | str = 0, width: int = 0, height: int = 0,
                 warmup_frames: int = 3) -> None:
        self.source: int | str = int(source) if isinstance(source, str) and source.isdigit() else source
        self.width, self.height, self.warmup_frames = width, height, warmup_frames
        self._cap: cv2.VideoCapture | None = None

    def open(self) -> None:
        """Open the device now (raises CameraError), so a broken camera shows before drawing."""
        self._open()

    def _open(self) -> cv2.VideoCapture:
        if self._cap is None:
            cap = cv2.VideoCapture(self.source)
            if not cap.isOpened():
                cap.release()
                raise CameraError(f"camera {self.source!r}: cannot open it")
            if self.width:
                cap.set(cv2.CAP_PROP_FRAME_WIDTH, self.width)
            if self.height:
                cap.set(cv2.CAP_PROP_FRAME_HEIGHT, self.height)
            self._cap = cap
        return self._cap

    def capture(self) -> np.ndarray:
        cap = self._open()
        for _ in range(self.warmup_frames):
            cap.grab()  # drop buffered frames: the kept one must show the finished drawing
        ok, frame = cap.read()
        if not ok or frame is None:
            raise CameraError(f"camera {self.source!r}: returned no frame")
        return cv2.cvtColor(frame, cv2.COLOR_BGR2RGB) if frame.ndim == 3 else frame

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None


class FolderCamera:
    """The images of ``folder`` in name order, one per :meth:`capture` (``loop`` to cycle)."""

    def __init__(self, folder: str | Path, loop: bool = False) -> None:
        self.folder = Path(folder)
        if not self.folder.is_dir():
            raise CameraError(f"camera folder {self.folder}: not a directory")
        self.loop = loop
        self._next = 0
        self.served: list[Path] = []

    def files(self) -> list[Path]:
        """Listed at each capture, so frames may be added while a session runs."""
        return sorted(p for p in self.folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)

    def capture(self) -> np.ndarray:
        files = self.files()
        if not files:
            raise CameraError(f"camera folder {self.folder}: no image files")
        if self._next >= len(files):
            if not self.loop:
                raise CameraError(f"camera folder {self.folder}: all {len(files)} images served")
            self._next = 0
        path = files[self._next]
        self._next += 1
        img = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if img is None:
            raise CameraError(f"camera folder {self.folder}: {path.name} is not a readable image")
        self.served.append(path)
        return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)

    def close(self) -> None:
        pass


def make_camera(cfg: CameraConfig) -> Camera:
    """The camera a profile describes."""
    if cfg.kind == "folder":
        return FolderCamera(cfg.source)
    return OpenCVCamera(cfg.source, cfg.width, cfg.height, cfg.warmup_frames)
