"""The OpenNI2 backend against fakes of the openni binding: depth, NiTE2's user map, missing pieces."""

from __future__ import annotations

import logging
import sys
from typing import Any

import numpy as np
import pytest

from drivers.kinect import KinectUnavailable, OpenNI2Source
from drivers.kinect.openni2_source import player_index_of


def depth_stream_lib(fakes: Any, pad_px: int = 0) -> Any:
    stream = fakes.FakeStream(lambda n: fakes.FakeVideoFrame(fakes.depth_image(2000 + n, n), pad_px))
    return fakes.FakeOpenNI(fakes.FakeOpenNI2(fakes.FakeDevice(stream)))


def test_depth_stream_in_mm_with_padded_rows(fakes: Any) -> None:
    lib = depth_stream_lib(fakes, pad_px=8)
    source = OpenNI2Source(redist="/opt/OpenNI2/Redist", nite="off", library=lib, first_frame_s=2.0)
    with source:
        assert not source.has_player_index
        frames = [source.read(1.0) for _ in range(3)]
    stream = lib.openni2._device.stream
    assert stream.started and stream.stopped
    assert stream.modes == [{"pixelFormat": lib.openni2.PIXEL_FORMAT_DEPTH_1_MM, "resolutionX": 640,
                             "resolutionY": 480, "fps": 30}]
    assert lib.openni2.initialized_with == ["/opt/OpenNI2/Redist"] and lib.openni2.unloaded
    for frame in frames:
        assert frame.depth_mm.shape == (480, 640) and frame.player_index is None
        assert frame.depth_mm[5, 639] == frame.depth_mm[5, 0]  # padding bytes are not pixels
        assert 2000 <= frame.depth_mm[5, 5] < 2100


def test_nite2_user_map_becomes_the_player_index(fakes: Any) -> None:
    ids = np.zeros((480, 640), dtype=np.int16)
    ids[100:200, 50:90] = 1
    ids[300:350, 400:420] = 7  # NiTE ids grow without bound; the SDK layout has 1-6

    def frame(n: int) -> Any:
        return fakes.FakeUserTrackerFrame(fakes.FakeVideoFrame(fakes.depth_image(1800, n)), ids, pad_px=4)

    stream = fakes.FakeStream(lambda n: pytest.fail("with NiTE2 the depth comes from the user tracker frame"))
    lib = fakes.FakeOpenNI(fakes.FakeOpenNI2(fakes.FakeDevice(stream)), fakes.FakeNiTE2(frame))
    with OpenNI2Source(library=lib, first_frame_s=2.0) as source:
        assert source.has_player_index
        got = source.read(1.0)
    assert got.player_index is not None and got.player_index.dtype == np.uint8
    assert (got.player_index[100:200, 50:90] == 1).all()
    assert (got.player_index[300:350, 400:420] == 1).all()
    assert np.count_nonzero(got.player_index) == 100 * 40 + 50 * 20
    assert got.depth_mm[10, 10] == 1800
    assert lib.nite2.unloaded


def test_without_nite2_auto_falls_back_to_depth_and_says_so(fakes: Any, caplog: pytest.LogCaptureFixture) -> None:
    lib = depth_stream_lib(fakes)
    lib.nite2 = fakes.FakeNiTE2(lambda n: None, tracker_error=RuntimeError("NiTE2 data (s.dat, h.dat) not found"))
    with caplog.at_level(logging.WARNING), OpenNI2Source(library=lib, first_frame_s=2.0) as source:
        assert not source.has_player_index
        assert source.read(1.0).player_index is None
    assert "NiTE2 is not available" in caplog.text


def test_nite2_required_but_missing_fails(fakes: Any) -> None:
    lib = depth_stream_lib(fakes)
    source = OpenNI2Source(nite="require", library=lib, first_frame_s=1.0)
    with pytest.raises(KinectUnavailable, match="install NiTE2"):
        source.open()
    assert lib.openni2.unloaded and lib.openni2._device.closed


def test_missing_binding_says_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "openni", None)
    with pytest.raises(KinectUnavailable, match=r"pip install openni"):
        OpenNI2Source().open()


def test_runtime_not_found_and_no_device(fakes: Any) -> None:
    broken = fakes.FakeOpenNI(fakes.FakeOpenNI2(None, init_error=OSError("OpenNI2 could not be loaded")))
    with pytest.raises(KinectUnavailable, match="OPENNI2_REDIST"):
        OpenNI2Source(library=broken).open()
    empty = fakes.FakeOpenNI(fakes.FakeOpenNI2(None))
    with pytest.raises(KinectUnavailable, match="OpenNI2-FreenectDriver"):
        OpenNI2Source(library=empty, nite="off").open()
    assert empty.openni2.unloaded


def test_user_map_size_must_match_depth(fakes: Any) -> None:
    struct, _keep = fakes.user_map(np.ones((240, 320), dtype=np.int16))
    with pytest.raises(ValueError, match="320x240"):
        player_index_of(struct, (480, 640))
