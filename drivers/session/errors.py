"""Errors of session files: ValueError subclasses, so the command line prints their one-line reason."""

from __future__ import annotations


class SessionError(ValueError):
    """A session file that cannot be used; the message says which file and why."""


class NotASessionError(SessionError):
    """Not an MCAP file, not a ROS 2 bag, or a bag without the topics a replay needs."""


class SessionDamagedError(SessionError):
    """A finished session with a damaged chunk: the frames before it were read, the rest cannot be."""
