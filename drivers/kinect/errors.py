"""Errors of the Kinect sources: each says what went wrong and what to do about it."""

from __future__ import annotations


class KinectError(RuntimeError):
    """A Kinect source failed; the message is fit for the window's status bar."""


class KinectUnavailable(KinectError):  # noqa: N818 - names agreed for the issue: read as states
    """The backend's library or device is missing; the message says what to install or plug in."""


class KinectStalled(KinectError):  # noqa: N818
    """The camera stopped delivering frames (unplugged, or the driver hung)."""


class EndOfStream(KinectError):  # noqa: N818
    """A finite source (a replay) has no more frames."""
