"""Victoria Park (Guivant & Nebot, ACFR): a utility car's dead reckoning and its pre-extracted tree sightings.

Read from the ufastslam copy (folder `ufastslam_preextracted/`, MATLAB ascii
matrices, times in ms): `time.txt`, `speed.txt`, `steering.txt` (dead
reckoning), `lasersampling.txt` (one time per laser frame) and
`ObservationDistance.txt` / `ObservationAngle.txt` (per laser frame, the
trees found, padded with zero distances).
Car model (info.txt, car.bmp): the speed is measured at the rear left wheel,
H = 0.76 m from the centre line; axle distance L = 2.83 m; the laser is
a = 0.95 m ahead of the front axle and b = 0.5 m to the side. The robot frame
is the centre of the rear axle: v_c = v_e / (1 - tan(steer) H / L), yaw rate
v_c tan(steer) / L. Tree angles run 0..pi from the laser's right, so the
bearing is angle - pi/2; sightings are handed on in the robot frame.
Trees carry no identity: `landmark_id` is -1 (use our association).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from core.records import OdomDelta, Pose2D
from drivers.logs.mrclam import read_table
from drivers.logs.records import LandmarkSighting, LaserMount, LogRecord

L_M, H_M, A_M, B_M = 2.83, 0.76, 0.95, 0.5
LASER_MOUNT = Pose2D(L_M + A_M, B_M, 0.0)


def _folder(path: Path) -> Path:
    path = Path(path)
    sub = path / "ufastslam_preextracted"
    return sub if sub.is_dir() else path


class VictoriaParkReader:
    def __init__(self, folder: Path, lenient: bool = False) -> None:
        self.folder = _folder(folder)
        for name in ("time.txt", "speed.txt", "steering.txt", "lasersampling.txt",
                     "ObservationDistance.txt", "ObservationAngle.txt"):
            if not (self.folder / name).is_file():
                raise FileNotFoundError(f"{self.folder / name}: missing (a Victoria Park ufastslam folder?)")
        self.path = self.folder
        self.lenient = lenient
        self.skipped = 0

    def _column(self, name: str) -> np.ndarray:
        table, skipped = read_table(self.folder / name, 1, self.lenient)
        self.skipped += skipped
        return table[:, 0]

    def _matrix(self, name: str) -> np.ndarray:
        first = (self.folder / name).read_text(encoding="latin-1").split("\n", 1)[0]
        table, skipped = read_table(self.folder / name, len(first.split()), self.lenient)
        self.skipped += skipped
        return table

    def messages(self) -> Iterator[LogRecord]:
        self.skipped = 0
        t_dr = self._column("time.txt") * 1e-3
        speed, steer = self._column("speed.txt"), self._column("steering.txt")
        t_laser = self._column("lasersampling.txt") * 1e-3
        dist, ang = self._matrix("ObservationDistance.txt"), self._matrix("ObservationAngle.txt")
        if not (len(t_dr) == len(speed) == len(steer)) or not (len(t_laser) == len(dist) == len(ang)):
            raise ValueError(f"{self.folder}: the dead-reckoning or laser tables differ in length "
                             "(use --lenient only if each file skips the same rows)")
        t = float(min(t_dr[0], t_laser[0]))
        yield LaserMount(t, LASER_MOUNT)
        v = w = 0.0
        i = j = 0
        while i < len(t_dr) or j < len(t_laser):
            take_laser = j < len(t_laser) and (i >= len(t_dr) or t_laser[j] <= t_dr[i])
            t_next = float(t_laser[j] if take_laser else t_dr[i])
            if t_next > t:
                yield OdomDelta.from_arc(t_next, v * (t_next - t), w * (t_next - t))
                t = t_next
            if take_laser:
                for r, a in zip(dist[j], ang[j], strict=True):
                    if r > 0.0:
                        yield _sighting(t, float(r), float(a) - 0.5 * math.pi)
                j += 1
            else:
                tan = math.tan(float(steer[i]))
                v = float(speed[i]) / (1.0 - tan * H_M / L_M)
                w = v * tan / L_M
                i += 1

    def close(self) -> None:
        """Nothing stays open: the tables are read whole in messages()."""

    def __enter__(self) -> VictoriaParkReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _sighting(stamp_s: float, range_m: float, bearing_rad: float) -> LandmarkSighting:
    x, y = LASER_MOUNT.transform_point(range_m * math.cos(bearing_rad), range_m * math.sin(bearing_rad))
    return LandmarkSighting(stamp_s, math.hypot(x, y), math.atan2(y, x), -1)
