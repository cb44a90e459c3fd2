"""UTIAS MRCLAM (Leung, Barfoot, Liu, IJRR 2011): five iRobot Creates, range/bearing to barcoded landmarks.

A dataset folder holds, per robot N, `RobotN_Odometry.dat` (time, forward
velocity m/s, angular velocity rad/s) and `RobotN_Measurement.dat` (time,
barcode, range m, bearing rad), and once `Barcodes.dat` (subject, barcode)
and `Landmark_Groundtruth.dat` (subject, x, y, sx, sy). A folder with one
robot may hold plain `Odometry.dat` / `Measurement.dat`.

The stream is time ordered: each odometry velocity holds until the next
odometry row, and the interval is split at every measurement, so each
sighting sees the pose at its own time (`OdomDelta.from_arc` per piece).
The cameras stamp their frames late (Dataset1 by about 0.25 s): each
sighting is moved back by `sighting_delay_s`, by default the delay read off
the log (core/sighting_timing.py, from the bearing changes of consecutive
sightings against the odometry's turn; no landmark identities used).
Barcodes map to subjects through Barcodes.dat; subjects that are not
landmarks (the other robots, 1-5) and barcodes the dataset does not list
(misreads) are counted in `ignored`, never passed on.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from core.records import OdomDelta, Pose2D
from core.sighting_timing import estimate_delay
from drivers.logs.records import LandmarkSighting, LandmarkTruth, LaserMount, LogRecord
from drivers.logs.text import LineReader, LogFormatError, parse_floats

log = logging.getLogger(__name__)
ROBOT_SUBJECTS = range(1, 6)


def robot_files(folder: Path, robot: int | None) -> tuple[Path, Path]:
    """The odometry and measurement files of `robot` in a dataset folder."""
    folder = Path(folder)
    candidates = ([f"Robot{robot}_"] if robot is not None else []) + [""]
    for prefix in candidates:
        odom, meas = folder / f"{prefix}Odometry.dat", folder / f"{prefix}Measurement.dat"
        if odom.is_file() and meas.is_file():
            return odom, meas
    if robot is None and any(folder.glob("Robot*_Odometry.dat")):
        raise ValueError(f"{folder}: holds several robots; choose one with --robot N")
    which = f"Robot{robot}_Odometry.dat / Robot{robot}_Measurement.dat or " if robot is not None else ""
    raise FileNotFoundError(f"{folder}: no {which}Odometry.dat / Measurement.dat")


def read_table(path: Path, columns: int, lenient: bool = False) -> tuple[np.ndarray, int]:
    """Rows of `columns` numbers ('#' comments skipped) and how many malformed rows were skipped."""
    reader = LineReader(path, lenient)
    rows: list[np.ndarray] = []
    for line_no, text in reader.lines():
        if text.startswith("#"):
            continue
        tokens = text.split()
        try:
            if len(tokens) != columns:
                raise LogFormatError(path, line_no, f"expected {columns} numbers, got {len(tokens)}")
            rows.append(parse_floats(path, line_no, tokens, "row"))
        except LogFormatError as error:
            reader.reject(line_no, error.reason)
    return (np.array(rows) if rows else np.zeros((0, columns))), reader.skipped


def read_barcodes(path: Path) -> dict[int, int]:
    """barcode -> subject."""
    table, _ = read_table(path, 2)
    return {int(barcode): int(subject) for subject, barcode in table}


def read_landmark_truth(path: Path) -> tuple[LandmarkTruth, ...]:
    table, _ = read_table(path, 5)
    return tuple(LandmarkTruth(int(row[0]), float(row[1]), float(row[2])) for row in table)


class MrclamReader:
    """`MrclamReader(folder, robot=1).messages()`: OdomDelta and LandmarkSighting records in time order."""

    def __init__(self, folder: Path, robot: int | None = None, lenient: bool = False,
                 sighting_delay_s: float | None = None) -> None:
        self.folder = Path(folder)
        if not self.folder.is_dir():
            raise FileNotFoundError(f"{self.folder}: not a dataset folder")
        self.odometry_path, self.measurement_path = robot_files(self.folder, robot)
        self.path = self.measurement_path
        self.robot = robot
        self.lenient = lenient
        self.barcodes = read_barcodes(self.folder / "Barcodes.dat")
        truth_path = self.folder / "Landmark_Groundtruth.dat"
        self.truth = read_landmark_truth(truth_path) if truth_path.is_file() else ()
        self.skipped = 0
        self.ignored: dict[str, int] = {}
        # None: estimate it from the log in messages(); afterwards the delay used, in seconds.
        self.sighting_delay_s = sighting_delay_s

    def is_landmark(self, subject: int) -> bool:
        if self.truth:
            return any(t.landmark_id == subject for t in self.truth)
        return subject not in ROBOT_SUBJECTS

    def messages(self) -> Iterator[LogRecord]:
        odom, skipped_o = read_table(self.odometry_path, 3, self.lenient)
        meas, skipped_m = read_table(self.measurement_path, 4, self.lenient)
        self.skipped = skipped_o + skipped_m
        self.ignored = {}
        if len(odom) == 0:
            raise ValueError(f"{self.odometry_path}: no odometry rows")
        # Stable sorts: a log written slightly out of order still integrates forwards in time.
        odom = odom[np.argsort(odom[:, 0], kind="stable")]
        meas = meas[np.argsort(meas[:, 0], kind="stable")]
        landmark_of = {b: s for b, s in self.barcodes.items() if self.is_landmark(s)}
        meas = self._delayed(odom, meas, landmark_of)
        t = float(odom[0, 0])
        yield LaserMount(t, Pose2D(0.0, 0.0, 0.0))  # the camera sits on the robot's centre
        v = w = 0.0
        i, j = 0, 0
        while i < len(odom) or j < len(meas):
            # Measurements at the same time as an odometry row see the pose before that row's velocity.
            take_meas = j < len(meas) and (i >= len(odom) or meas[j, 0] <= odom[i, 0])
            t_next = float(meas[j, 0] if take_meas else odom[i, 0])
            if t_next > t:
                dt = t_next - t
                yield OdomDelta.from_arc(t_next, v * dt, w * dt)
                t = t_next
            if take_meas:
                _, barcode, r, b = meas[j]
                j += 1
                subject = landmark_of.get(int(barcode))
                if subject is None:
                    key = "robot" if self.barcodes.get(int(barcode)) is not None else "unknown_barcode"
                    self.ignored[key] = self.ignored.get(key, 0) + 1
                    continue
                yield LandmarkSighting(t, float(r), float(b), subject)
            else:
                _, v, w = (float(x) for x in odom[i])
                i += 1
        if self.ignored.get("unknown_barcode"):
            log.warning("%s: %d sightings of barcodes not in Barcodes.dat ignored", self.measurement_path,
                        self.ignored["unknown_barcode"])

    def _delayed(self, odom: np.ndarray, meas: np.ndarray, landmark_of: dict[int, int]) -> np.ndarray:
        """The measurements moved back by the sighting delay (estimated from the landmark sightings if unset)."""
        if self.sighting_delay_s is None:
            mine = np.array([int(b) in landmark_of for b in meas[:, 1]], dtype=bool)
            self.sighting_delay_s = estimate_delay(odom[:, 0], odom[:, 2], meas[mine, 0], meas[mine, 2], meas[mine, 3])
            log.info("%s: sightings stamped %.2f s late (estimated)", self.measurement_path, self.sighting_delay_s)
        if not self.sighting_delay_s:
            return meas
        moved = meas.copy()
        moved[:, 0] -= self.sighting_delay_s
        return moved

    def close(self) -> None:
        """Nothing stays open: the tables are read whole in messages()."""

    def __enter__(self) -> MrclamReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
