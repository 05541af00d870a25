"""The hardware profile: port, sheet placement, pen heights, feeds, safety envelope, camera.

One YAML file per robot (``configs/hardware/example.yaml`` documents every key with the
thesis platform's numbers: drawing area up to 800 × 700 mm, z travel 150 mm). Machine
coordinates are mm (X, Y, Z) and degrees (A = brush rotation about Z, B = pitch).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from robodraw_core.configio import load_config
from robodraw_core.errors import ConfigError

Marks = Literal["both", "aruco", "crosses"]


@dataclass(frozen=True)
class SerialConfig:
    """How to reach the motion controller (a GRBL-like controller on a serial line)."""

    port: str = "/dev/ttyUSB0"
    baud: int = field(default=115200, metadata={"range": (300, 4_000_000)})
    connect_timeout_s: float = field(default=2.0, metadata={"range": (0.01, 120.0)})
    """How long to wait for the controller's banner after opening the port."""
    reply_timeout_s: float = field(default=10.0, metadata={"range": (0.01, 3600.0)})
    """How long the controller may answer neither a line nor a status query ``?`` before the
    connection counts as lost. A busy controller (the ``ok`` to ``M2`` waits for all queued
    motion) still answers ``?``; waits for motion have their own limit from the program's
    length and feeds."""
    hold_timeout_s: float = field(default=600.0, metadata={"range": (1.0, 86400.0)})
    """How long a feed hold (``!``, the machine's hold button) may last before the run stops."""
    axes: str = "XYZAB"
    """The axes the robot has, as the controller's ``$I`` ``[AXS:]`` names them; connecting
    to a controller that lacks one of them is refused."""
    work_offsets: Literal["g53", "require_zero", "clear"] = "g53"
    """How work offsets (G54–G59, G92) are handled, since the envelope is in machine
    coordinates: ``g53``: every move carries G53 (machine coordinates, offsets ignored);
    ``require_zero``: refuse to draw while any offset is active; ``clear``: zero the active
    coordinate system (G10 L2, written to the controller's EEPROM) and G92 (G92.1) first."""
    home_timeout_s: float = field(default=120.0, metadata={"range": (0.01, 3600.0)})
    home_on_connect: bool = False
    streaming: Literal["ack", "buffered"] = "ack"
    """``ack``: one line in flight (stops exactly at a refused line); ``buffered``: GRBL-style
    character counting, so the controller plans through polyline vertices without stopping."""
    rx_buffer_bytes: int = field(default=128, metadata={"range": (16, 65536)})
    """The controller's serial receive buffer (GRBL: 128 bytes); ``buffered`` mode only."""


@dataclass(frozen=True)
class SheetPlacement:
    """Where the drawing lies on the machine bed."""

    origin_x_mm: float = 100.0
    """Machine X of the drawing's top-left corner (target-image pixel (0, 0))."""
    origin_y_mm: float = 600.0
    """Machine Y of the drawing's top-left corner."""
    flip_y: bool = True
    """True when machine +Y points up the sheet (image y points down), the usual case."""
    margin_mm: float = field(default=25.0, metadata={"range": (0.0, 500.0)})
    """Paper margin around the drawing, where the registration marks are printed."""
    marks: Marks = "both"
    """Which registration marks the sheet carries (``robodraw_env.vision.layout``)."""


@dataclass(frozen=True)
class MotionConfig:
    """Pen heights, feeds and the park position, in machine coordinates."""

    pen_down_z_mm: float = field(default=0.0, metadata={"range": (-1000.0, 1000.0)})
    """Machine Z at which the brush tip just touches the paper (plan z = 0)."""
    pen_up_z_mm: float = field(default=5.0, metadata={"range": (-1000.0, 1000.0)})
    """Machine Z for travel between strokes."""
    travel_feed_mm_min: float = field(default=6000.0, metadata={"range": (1.0, 100_000.0)})
    draw_feed_mm_min: float = field(default=1500.0, metadata={"range": (1.0, 100_000.0)})
    plunge_feed_mm_min: float = field(default=300.0, metadata={"range": (1.0, 100_000.0)})
    simplify_tol_px: float = field(default=0.25, metadata={"range": (0.0, 100.0)})
    decimals: int = field(default=3, metadata={"range": (0, 6)})
    park_x_mm: float | None = None
    """Where the brush waits (at pen-up height) while the camera photographs the sheet,
    out of its view; ``None`` leaves it over the last stroke's end."""
    park_y_mm: float | None = None


@dataclass(frozen=True)
class AxisRange:
    min: float
    max: float


@dataclass(frozen=True)
class SafetyConfig:
    """The safety envelope: no command outside it is ever sent.

    Checked for the whole plan before anything moves, and again for each line just before
    it is written to the port.
    """

    x: AxisRange = AxisRange(0.0, 800.0)
    y: AxisRange = AxisRange(0.0, 700.0)
    z: AxisRange = AxisRange(-4.0, 145.0)
    a: AxisRange = AxisRange(-180.0, 180.0)
    b: AxisRange = AxisRange(-45.0, 45.0)
    max_feed_xy_mm_min: float = field(default=8000.0, metadata={"range": (1.0, 100_000.0)})
    """Highest feed allowed on a move that travels in X/Y."""
    max_feed_z_mm_min: float = field(default=1000.0, metadata={"range": (1.0, 100_000.0)})
    """Highest feed allowed on a move along Z alone (plunge / lift)."""
    max_depth_mm: float = field(default=3.0, metadata={"range": (0.0, 50.0)})
    """Deepest the brush may press below the paper surface (``motion.pen_down_z_mm``)."""


@dataclass(frozen=True)
class CameraConfig:
    """The camera that photographs the sheet (≈30° from it, thesis §2.3)."""

    kind: Literal["opencv", "folder"] = "opencv"
    source: str = "0"
    """``opencv``: a device index ("0") or a stream URL; ``folder``: a directory of images
    served in name order (replaying a recorded session)."""
    width: int = field(default=0, metadata={"range": (0, 16384)})
    """Requested frame width in px (0 = the camera's default); height likewise."""
    height: int = field(default=0, metadata={"range": (0, 16384)})
    warmup_frames: int = field(default=3, metadata={"range": (0, 100)})
    """Frames read and discarded before the one kept (auto-exposure settles)."""
    settle_s: float = field(default=0.0, metadata={"range": (0.0, 60.0)})
    """Wait after parking before the picture (vibration, ink sheen)."""
    camera_matrix: tuple[float, ...] = ()
    """Lens intrinsics, row-major 3×3 (``robodraw camera calibrate`` writes them); empty: an
    uncalibrated lens, captures are used as they come."""
    dist_coeffs: tuple[float, ...] = ()
    """OpenCV distortion coefficients (k1, k2, p1, p2[, k3])."""
    calibrated_size: tuple[int, int] = (0, 0)
    """(width, height) px of the pictures the calibration holds for."""

    def __post_init__(self) -> None:
        if self.camera_matrix and len(self.camera_matrix) != 9:
            raise ConfigError(f"camera.camera_matrix: expected 9 numbers (row-major 3x3), "
                              f"got {len(self.camera_matrix)}")
        if self.dist_coeffs and len(self.dist_coeffs) not in (4, 5, 8, 12, 14):
            raise ConfigError(f"camera.dist_coeffs: expected 4, 5, 8, 12 or 14 numbers, "
                              f"got {len(self.dist_coeffs)}")
        if self.camera_matrix and not all(v > 0 for v in self.calibrated_size):
            raise ConfigError(f"camera.calibrated_size: expected the calibration's (width, height), "
                              f"got {list(self.calibrated_size)}")


@dataclass(frozen=True)
class HardwareProfile:
    """One robot: everything the hardware executor needs."""

    name: str = "robot"
    serial: SerialConfig = SerialConfig()
    sheet: SheetPlacement = SheetPlacement()
    motion: MotionConfig = MotionConfig()
    safety: SafetyConfig = SafetyConfig()
    camera: CameraConfig = CameraConfig()
    lift_after_estop: bool = True
    """After an e-stop, unlock the controller and raise the brush to pen-up height."""
    log_dir: str = ""
    """When set, each execution's program and serial transcript are written there
    (``hardware.serial_log``); empty: no wire log."""
    twin_brush: str = ""
    """The brush twin fitted to this robot's brush (``robodraw calibrate --fit-tuft``
    writes it and sets this); relative to the profile's folder. Empty: none yet."""

    def __post_init__(self) -> None:
        s, m = self.safety, self.motion
        ax = self.serial.axes.upper()
        if not ax or any(a not in "XYZABC" for a in ax) or not all(a in ax for a in "XYZ"):
            raise ConfigError(f"serial.axes: expected the letters X Y Z and optionally A B (as in "
                              f"[AXS:5:XYZAB]), got {self.serial.axes!r}")
        for axis in "xyzab":
            r: AxisRange = getattr(s, axis)
            if not r.min < r.max:
                raise ConfigError(f"safety.{axis}: min ({r.min}) must be below max ({r.max})")
        if m.pen_up_z_mm <= m.pen_down_z_mm:
            raise ConfigError(f"motion.pen_up_z_mm ({m.pen_up_z_mm}) must be above "
                              f"motion.pen_down_z_mm ({m.pen_down_z_mm})")
        if not s.z.min <= m.pen_up_z_mm <= s.z.max:
            raise ConfigError(f"motion.pen_up_z_mm ({m.pen_up_z_mm}) lies outside safety.z "
                              f"[{s.z.min}, {s.z.max}]")
        if not s.z.min <= m.pen_down_z_mm <= s.z.max:
            raise ConfigError(f"motion.pen_down_z_mm ({m.pen_down_z_mm}) lies outside safety.z "
                              f"[{s.z.min}, {s.z.max}]")
        if (m.park_x_mm is None) != (m.park_y_mm is None):
            raise ConfigError("motion.park_x_mm and motion.park_y_mm: give both or neither")
        if (m.park_x_mm is not None and m.park_y_mm is not None
                and not (s.x.min <= m.park_x_mm <= s.x.max and s.y.min <= m.park_y_mm <= s.y.max)):
            raise ConfigError(f"motion park position ({m.park_x_mm}, {m.park_y_mm}) lies "
                              f"outside the safety envelope")
        for name in ("travel_feed_mm_min", "draw_feed_mm_min"):
            if getattr(m, name) > s.max_feed_xy_mm_min:
                raise ConfigError(f"motion.{name} ({getattr(m, name)}) exceeds "
                                  f"safety.max_feed_xy_mm_min ({s.max_feed_xy_mm_min})")
        if m.plunge_feed_mm_min > s.max_feed_z_mm_min:
            raise ConfigError(f"motion.plunge_feed_mm_min ({m.plunge_feed_mm_min}) exceeds "
                              f"safety.max_feed_z_mm_min ({s.max_feed_z_mm_min})")

    @property
    def deepest_z_mm(self) -> float:
        """Lowest machine Z any command may reach: the axis limit or the depth limit."""
        return max(self.safety.z.min, self.motion.pen_down_z_mm - self.safety.max_depth_mm)


def load_profile(path: str | Path) -> HardwareProfile:
    """Read a hardware profile YAML (unknown keys, wrong types and bad ranges are errors)."""
    from dataclasses import replace

    prof = load_config(HardwareProfile, path)
    if prof.twin_brush and not Path(prof.twin_brush).is_absolute():
        prof = replace(prof, twin_brush=str(Path(path).resolve().parent / prof.twin_brush))
    return prof
