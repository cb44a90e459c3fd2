"""Errors of the laser sources: each says what went wrong and what to do about it."""

from __future__ import annotations


class LaserError(RuntimeError):
    """A laser source failed; the message is fit for the window's status bar."""


class LaserUnavailable(LaserError):  # noqa: N818 - read as states, like the Kinect errors
    """The port cannot be opened, or the device on it does not answer as this scanner."""


class LaserTimeout(LaserError):  # noqa: N818
    """No scan arrived in time while the link is up."""


class LaserLinkLost(LaserError):  # noqa: N818
    """The serial link failed (unplugged); the source is reconnecting."""
