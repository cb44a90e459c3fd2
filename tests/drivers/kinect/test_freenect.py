"""The libfreenect backend against a fake binding: frames, missing library or device, a camera that hangs."""

from __future__ import annotations

import sys
import time
from typing import Any

import numpy as np
import pytest

from drivers.kinect import FreenectSource, KinectError, KinectStalled, KinectUnavailable, hardware_source


def test_delivers_depth_in_mm_without_player_index(fakes: Any) -> None:
    lib = fakes.FakeFreenect(lambda n: fakes.depth_image(1500, n))
    with FreenectSource(library=lib, first_frame_s=2.0) as source:
        assert not source.has_player_index
        assert source.intrinsics.width_px == 640
        frames = [source.read(1.0) for _ in range(3)]
    assert set(lib.formats) == {lib.DEPTH_MM}
    for frame in frames:
        assert frame.depth_mm.dtype == np.uint16 and frame.depth_mm.shape == (480, 640)
        assert frame.player_index is None
        assert not frame.depth_mm.flags.writeable
        assert frame.depth_mm[1, 1] == 1500
    seqs = [int(f.depth_mm[0, 0]) for f in frames]
    assert seqs == sorted(seqs) and len(set(seqs)) == 3  # newest frames, never the same one twice
    assert [f.stamp_s for f in frames] == sorted(f.stamp_s for f in frames)
    assert lib.stopped.is_set()


def test_missing_binding_says_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "freenect", None)  # makes `import freenect` fail as if not installed
    with pytest.raises(KinectUnavailable, match=r"pip install freenect needs libfreenect-dev"):
        hardware_source("freenect").open()


def test_no_device_fails_on_open_with_a_hint(fakes: Any) -> None:
    lib = fakes.FakeFreenect(lambda n: None)  # sync_get_depth returns None: no Kinect
    source = FreenectSource(library=lib, first_frame_s=0.3)
    with pytest.raises(KinectUnavailable, match="found no Kinect"):
        source.open()
    assert not source.is_open


def test_a_hung_camera_raises_stalled_within_a_second(fakes: Any, hung_freenects: list[Any]) -> None:
    lib = fakes.FakeFreenect(lambda n: fakes.depth_image(1200, n) if n < 5 else "hang")
    hung_freenects.append(lib)
    source = FreenectSource(library=lib, first_frame_s=2.0).open()
    delivered = 0
    start = time.monotonic()
    with pytest.raises(KinectStalled, match="unplugged"):
        while True:
            source.read()
            delivered += 1
            start = time.monotonic()
    assert time.monotonic() - start < 1.0
    assert 1 <= delivered <= 5
    closing = time.monotonic()
    source.close()  # the grabbing thread is stuck in the library: close must not wait for it
    assert time.monotonic() - closing < 1.5


def test_a_library_error_reaches_the_reader(fakes: Any) -> None:
    lib = fakes.FakeFreenect(lambda n: fakes.depth_image(900, n) if n < 2 else OSError("LIBUSB_ERROR_NO_DEVICE"))
    with (FreenectSource(library=lib, first_frame_s=2.0) as source,
          pytest.raises(KinectError, match="LIBUSB_ERROR_NO_DEVICE")):
        for _ in range(10):
            source.read(1.0)


def test_wrong_image_size_is_an_error(fakes: Any) -> None:
    lib = fakes.FakeFreenect(lambda n: np.zeros((240, 320), dtype=np.uint16))
    with pytest.raises(KinectUnavailable, match=r"\(240, 320\)"):
        FreenectSource(library=lib, first_frame_s=1.0).open()
