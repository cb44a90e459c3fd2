"""Backend choice by name, for the command line (--kinect) and the connect dialog."""

from __future__ import annotations

from dataclasses import dataclass

from drivers.kinect.source import DEFAULT_STALL_S, KinectSource

HARDWARE_BACKENDS = ("freenect", "openni2")
BACKENDS = ("sim", *HARDWARE_BACKENDS)
BACKEND_LABELS = {
    "sim": "Simulated Kinect",
    "freenect": "Kinect v1 via libfreenect (depth only: people by segmentation)",
    "openni2": "Kinect v1 via OpenNI2 (player index with NiTE2)",
}


@dataclass(frozen=True, slots=True)
class HardwareOptions:
    device_index: int = 0  # libfreenect
    openni2_redist: str | None = None  # folder with OpenNI2.dll / libOpenNI2.so
    nite: str = "auto"  # auto | require | off
    nite2_redist: str | None = None
    stall_s: float = DEFAULT_STALL_S


def hardware_source(kind: str, options: HardwareOptions | None = None) -> KinectSource:
    """An unopened hardware source; its library is imported only by open(), which says what to install."""
    options = options or HardwareOptions()
    if kind == "freenect":
        from drivers.kinect.freenect_source import FreenectSource

        return FreenectSource(options.device_index, stall_s=options.stall_s)
    if kind == "openni2":
        from drivers.kinect.openni2_source import OpenNI2Source

        return OpenNI2Source(options.openni2_redist, options.nite, options.nite2_redist, stall_s=options.stall_s)
    raise ValueError(f"unknown Kinect backend {kind!r} (hardware backends: {', '.join(HARDWARE_BACKENDS)}; "
                     "the simulator is built from its world)")
