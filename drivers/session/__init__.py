"""Sessions: record what the robot saw to one ROS 2 MCAP file, and read it back as live-looking records.

    with SessionRecorder("lab.mcap", source="simulated lab (seed 3)", app_version="0.1.0",
                         params=params, intrinsics=lab.intrinsics) as recorder:
        recorder.record_frame(tick.frame, tick.odom, None, tick.truth)   # from any thread, never blocks

    with open_session("lab.mcap") as session:
        for item in session.frames(start_s=12.0):                        # item.frame, .odom, .intrinsics, .truth
            ...

The file layout (topics, types, what each field means) is in `topics`.
"""

from drivers.session.errors import NotASessionError, SessionDamagedError, SessionError
from drivers.session.pacing import ReplayClock, paced
from drivers.session.reader import ParamChange, SessionEvent, SessionFrame, SessionReader, TopicInfo, open_session
from drivers.session.recorder import SessionRecorder
from drivers.session.source import EndOfSessionError, SessionSource

__all__ = [
    "EndOfSessionError", "NotASessionError", "ParamChange", "ReplayClock", "SessionDamagedError", "SessionError",
    "SessionEvent", "SessionFrame", "SessionReader", "SessionRecorder", "SessionSource", "TopicInfo",
    "open_session", "paced",
]
