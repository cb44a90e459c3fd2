"""The EKF on real Create data (UTIAS MRCLAM) against the surveyed landmarks, and the intel parse time.

Both associations on MRCLAM_Dataset1 robots 1-5 and ds1_MRCLAM9_Robot3 (about 20 s a run with ours).

Marked `accuracy` (long); skipped with a reason when ../shared/data is not beside the checkout.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.cli import main
from drivers.logs.carmen import CarmenReader

pytestmark = pytest.mark.accuracy
DATA = Path(__file__).resolve().parents[3].parent / "shared" / "data"
MRCLAM = DATA / "utias-mrclam"
RUNS = [("MRCLAM_Dataset1", r) for r in (1, 2, 3, 4, 5)] + [("ds1_MRCLAM9_Robot3", None)]


@pytest.mark.skipif(not MRCLAM.is_dir(), reason=f"{MRCLAM} not found")
@pytest.mark.parametrize(("folder", "robot"), RUNS)
# Issue 9's targets: the dataset's ids within 0.20 m, our own association (core/sighting_slam.py) within 0.30 m,
# both at most half the RMSE of landmarks placed by dead reckoning alone.
@pytest.mark.parametrize(("association", "limit_m"), [("ids", 0.20), ("ours", 0.30)])
def test_landmark_rmse_on_real_creates(tmp_path: Path, folder: str, robot: int | None, association: str,
                                       limit_m: float) -> None:
    args = ["log", str(MRCLAM / folder), "--association", association, "--quiet", "--out", str(tmp_path)]
    assert main(args + (["--robot", str(robot)] if robot else [])) == 0
    rmse = json.loads((tmp_path / "metrics.json").read_text())["landmark_rmse_m"]
    assert rmse["slam"] <= limit_m
    assert rmse["slam"] <= 0.5 * rmse["odom"]


@pytest.mark.skipif(not (DATA / "radish" / "intel.clf.bz2").is_file(), reason="intel.clf.bz2 not found")
def test_intel_parses_start_to_end() -> None:
    """The whole log reads; its parse time is `log_parse_intel_s` in `slamdesk bench`, not a timed test."""
    with CarmenReader(DATA / "radish" / "intel.clf.bz2") as reader:
        scans = sum(1 for _ in reader.messages())
    assert scans > 13000
