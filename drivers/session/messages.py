"""Records to ROS 2 messages (CDR bytes) and back, with rosbags' standard type store.

Stamps: ROS headers hold nanoseconds, which cannot hold every float64 second
exactly, so the exact stamps travel in the frame commit record (see topics.FRAME)
and the header stamps serve the other tools.
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore

from core.records import DepthFrame, Intrinsics, Landmark, OdomDelta, Pose2D, Scan, frozen_array
from drivers.session import topics

MAX_STAMP_NS = 2**63 - 1


@functools.cache
def typestore() -> Typestore:
    return get_typestore(Stores.ROS2_HUMBLE)


@functools.cache
def definition(msgtype: str) -> str:
    """The .msg text with its dependencies, as MCAP's ros2msg schema encoding wants it."""
    text, _ = typestore().generate_msgdef(msgtype, ros_version=2)
    return str(text)


def build(msgtype: str, **values: Any) -> Any:
    """A message with every field not given set to its zero value (rosbags' classes have no defaults)."""
    store = typestore()
    _, fields = store.fielddefs[msgtype]
    args = {name: values[name] if name in values else _zero(desc) for name, desc in fields}
    return store.types[msgtype](**args)


def _zero(desc: Any) -> Any:
    kind, spec = desc
    name = getattr(kind, "name", str(kind))
    if name == "BASE":
        base = spec[0]
        return "" if base == "string" else False if base == "bool" else 0.0 if base.startswith("float") else 0
    if name == "NAME":
        return build(spec)
    if name == "ARRAY":
        (inner_kind, inner), count = spec
        if getattr(inner_kind, "name", "") == "BASE":
            return np.zeros(count, dtype=_dtype(inner[0]))
        return [_zero((inner_kind, inner)) for _ in range(count)]
    if name == "SEQUENCE":
        (inner_kind, inner), _ = spec
        if getattr(inner_kind, "name", "") == "BASE" and inner[0] not in ("string", "bool"):
            return np.zeros(0, dtype=_dtype(inner[0]))
        return []
    raise TypeError(f"unsupported field kind {desc!r}")


def _dtype(base: str) -> np.dtype[Any]:
    return np.dtype(np.uint8 if base in ("byte", "char", "octet") else base)


def encode(msg: Any, msgtype: str) -> bytes:
    return bytes(typestore().serialize_cdr(msg, msgtype))


def decode(data: bytes | memoryview, msgtype: str) -> Any:
    # rosbags reads a memoryview in place: no copy of a 600 kB image out of its chunk.
    return typestore().deserialize_cdr(data, msgtype)


def stamp_ns(stamp_s: float) -> int:
    """A stamp in nanoseconds; a negative, NaN or huge stamp is a ValueError (MCAP times are unsigned)."""
    if not math.isfinite(stamp_s) or stamp_s < 0.0 or stamp_s * 1e9 > MAX_STAMP_NS:
        raise ValueError(f"stamp {stamp_s!r} s is not a finite time at or after 0")
    return round(stamp_s * 1e9)


def header(ns: int, frame_id: str) -> Any:
    return build("std_msgs/msg/Header", stamp=build("builtin_interfaces/msg/Time", sec=ns // 1_000_000_000,
                                                    nanosec=ns % 1_000_000_000), frame_id=frame_id)


def header_s(msg: Any) -> float:
    return float(msg.header.stamp.sec) + 1e-9 * float(msg.header.stamp.nanosec)


def quaternion(yaw_rad: float) -> Any:
    half = 0.5 * yaw_rad
    return build("geometry_msgs/msg/Quaternion", z=math.sin(half), w=math.cos(half))


def yaw_of(q: Any) -> float:
    """Yaw of a quaternion about z (the roll and pitch parts are ignored, as for a planar robot)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def pose_msg(pose: Pose2D) -> Any:
    return build("geometry_msgs/msg/Pose", position=build("geometry_msgs/msg/Point", x=pose.x_m, y=pose.y_m),
                 orientation=quaternion(pose.yaw_rad))


def pose_of(msg: Any) -> Pose2D:
    return Pose2D(float(msg.position.x), float(msg.position.y), yaw_of(msg.orientation))


def vector3(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Any:
    return build("geometry_msgs/msg/Vector3", x=x, y=y, z=z)


# --- depth -----------------------------------------------------------------------------------------
def depth_image(frame: DepthFrame, ns: int) -> bytes:
    raw = np.ascontiguousarray(frame.to_sdk(), dtype="<u2")
    height, width = raw.shape
    msg = build(topics.DEPTH.msgtype, header=header(ns, "camera_depth_optical_frame"), height=height, width=width,
                encoding="16UC1", is_bigendian=0, step=2 * width, data=raw.reshape(-1).view(np.uint8))
    return encode(msg, topics.DEPTH.msgtype)


def depth_frame(data: bytes | memoryview, stamp_s: float) -> DepthFrame:
    msg = decode(data, topics.DEPTH.msgtype)
    if msg.encoding not in ("16UC1", "mono16") or msg.is_bigendian or msg.step != 2 * msg.width:
        raise ValueError(f"depth image is {msg.encoding} (big-endian {bool(msg.is_bigendian)}, step {msg.step}); "
                         "expected little-endian 16UC1 in the Kinect SDK layout")
    raw: NDArray[np.uint16] = np.frombuffer(msg.data, dtype="<u2")
    if raw.size != msg.height * msg.width:
        raise ValueError(f"depth image holds {raw.size} pixels, its header says {msg.width}x{msg.height}")
    raw = raw.reshape(msg.height, msg.width)
    # As DepthFrame.from_sdk, in one pass each: the player index is the low 3 bits of each pixel's low byte.
    player = np.bitwise_and(raw.view(np.uint8)[:, ::2], np.uint8(7))
    return DepthFrame(stamp_s, frozen_array(raw >> np.uint16(3)), frozen_array(player))


def camera_info(k: Intrinsics, ns: int) -> bytes:
    fx, fy, cx, cy = k.fx_px, k.fy_px, k.cx_px, k.cy_px
    msg = build(topics.CAMERA_INFO.msgtype, header=header(ns, "camera_depth_optical_frame"),
                height=k.height_px, width=k.width_px, distortion_model="plumb_bob", d=np.zeros(5),
                k=np.array([fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]), r=np.eye(3).reshape(-1),
                p=np.array([fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]))
    return encode(msg, topics.CAMERA_INFO.msgtype)


def intrinsics_of(data: bytes | memoryview) -> Intrinsics:
    msg = decode(data, topics.CAMERA_INFO.msgtype)
    k = msg.k
    return Intrinsics(int(msg.width), int(msg.height), float(k[0]), float(k[4]), float(k[2]), float(k[5]))


def intrinsics_dict(k: Intrinsics) -> dict[str, float]:
    return {"width_px": k.width_px, "height_px": k.height_px, "fx_px": k.fx_px, "fy_px": k.fy_px,
            "cx_px": k.cx_px, "cy_px": k.cy_px}


# --- odometry --------------------------------------------------------------------------------------
def odom_delta(odom: OdomDelta, ns: int) -> bytes:
    msg = build(topics.ODOM_DELTA.msgtype, header=header(ns, "base_link"),
                twist=build("geometry_msgs/msg/Twist", linear=vector3(odom.dx_m, odom.dy_m),
                            angular=vector3(z=odom.dyaw_rad)))
    return encode(msg, topics.ODOM_DELTA.msgtype)


def odom_delta_of(data: bytes | memoryview, stamp_s: float) -> OdomDelta:
    twist = decode(data, topics.ODOM_DELTA.msgtype).twist
    return OdomDelta(stamp_s, float(twist.linear.x), float(twist.linear.y), float(twist.angular.z))


def odometry(pose: Pose2D, odom: OdomDelta, dt_s: float | None, ns: int) -> bytes:
    rate = 1.0 / dt_s if dt_s else 0.0
    twist = build("geometry_msgs/msg/Twist", linear=vector3(odom.dx_m * rate, odom.dy_m * rate),
                  angular=vector3(z=odom.dyaw_rad * rate))
    msg = build(topics.ODOM.msgtype, header=header(ns, "odom"), child_frame_id="base_link",
                pose=build("geometry_msgs/msg/PoseWithCovariance", pose=pose_msg(pose)),
                twist=build("geometry_msgs/msg/TwistWithCovariance", twist=twist))
    return encode(msg, topics.ODOM.msgtype)


def odometry_pose(data: bytes | memoryview) -> Pose2D:
    return pose_of(decode(data, topics.ODOM.msgtype).pose.pose)


def twist(v_mps: float, omega_radps: float) -> bytes:
    return encode(build(topics.CMD_VEL.msgtype, linear=vector3(v_mps), angular=vector3(z=omega_radps)),
                  topics.CMD_VEL.msgtype)


def twist_of(data: bytes | memoryview) -> tuple[float, float]:
    msg = decode(data, topics.CMD_VEL.msgtype)
    return float(msg.linear.x), float(msg.angular.z)


# --- laser scans -----------------------------------------------------------------------------------
LASER_FRAME = "laser"


def scan_increment(scan: Scan) -> float:
    """The beam spacing of an evenly spaced scan (0 for fewer than two beams); ValueError if uneven."""
    angles = np.asarray(scan.angles_rad, dtype=float)
    if len(angles) != len(scan.ranges_m):
        raise ValueError(f"scan has {len(angles)} angles but {len(scan.ranges_m)} ranges")
    if len(angles) < 2:
        return 0.0
    increment = float((angles[-1] - angles[0]) / (len(angles) - 1))
    if not np.allclose(np.diff(angles), increment, rtol=0.0, atol=1e-6):
        raise ValueError("a LaserScan needs evenly spaced beams; this scan's angles are not")
    return increment


def laser_scan(scan: Scan, ns: int, frame_id: str = LASER_FRAME, scan_time_s: float = 0.0) -> bytes:
    """A Scan as sensor_msgs/LaserScan: its beams must be evenly spaced (NaN and +-inf travel as they are)."""
    angles = np.asarray(scan.angles_rad, dtype=float)
    count = len(angles)
    increment = scan_increment(scan)
    msg = build(topics.SCAN.msgtype, header=header(ns, frame_id),
                angle_min=float(angles[0]) if count else 0.0, angle_max=float(angles[-1]) if count else 0.0,
                angle_increment=increment, scan_time=float(scan_time_s),
                range_min=float(scan.range_min_m), range_max=float(scan.range_max_m),
                ranges=np.asarray(scan.ranges_m, dtype=np.float32), intensities=np.zeros(0, dtype=np.float32))
    return encode(msg, topics.SCAN.msgtype)


def scan_of(data: bytes | memoryview, stamp_s: float | None = None) -> Scan:
    """A LaserScan as a Scan (float64 ranges from the float32 ones), stamped by its header unless given."""
    msg = decode(data, topics.SCAN.msgtype)
    ranges = np.asarray(msg.ranges, dtype=np.float64)
    angles = float(msg.angle_min) + float(msg.angle_increment) * np.arange(len(ranges), dtype=np.float64)
    stamp = header_s(msg) if stamp_s is None else stamp_s
    return Scan(stamp, frozen_array(angles), frozen_array(ranges), float(msg.range_min), float(msg.range_max))


# --- ground truth ----------------------------------------------------------------------------------
def truth_pose(pose: Pose2D, ns: int) -> bytes:
    msg = build(topics.TRUTH.msgtype, header=header(ns, "world"), pose=pose_msg(pose))
    return encode(msg, topics.TRUTH.msgtype)


def truth_pose_of(data: bytes | memoryview) -> Pose2D:
    return pose_of(decode(data, topics.TRUTH.msgtype).pose)


def people(xy_m: Sequence[tuple[float, float]], ns: int) -> bytes:
    poses = [pose_msg(Pose2D(x, y, 0.0)) for x, y in xy_m]
    return encode(build(topics.PEOPLE.msgtype, header=header(ns, "world"), poses=poses), topics.PEOPLE.msgtype)


def people_of(data: bytes | memoryview) -> tuple[tuple[float, float], ...]:
    return tuple((float(p.position.x), float(p.position.y)) for p in decode(data, topics.PEOPLE.msgtype).poses)


# --- SLAM outputs (for viewing in other tools) -----------------------------------------------------
def slam_pose(pose: Pose2D, cov: NDArray[np.float64], ns: int) -> bytes:
    cov3 = np.asarray(cov, dtype=float).reshape(3, 3)
    cov6 = np.zeros((6, 6))
    index = (0, 1, 5)  # x, y, rotation about z in ROS' (x, y, z, rx, ry, rz) order
    for i, a in enumerate(index):
        for j, b in enumerate(index):
            cov6[a, b] = cov3[i, j]
    msg = build(topics.SLAM_POSE.msgtype, header=header(ns, "map"),
                pose=build("geometry_msgs/msg/PoseWithCovariance", pose=pose_msg(pose), covariance=cov6.reshape(-1)))
    return encode(msg, topics.SLAM_POSE.msgtype)


def landmark_markers(landmarks: Sequence[Landmark], ns: int) -> bytes:
    markers = []
    for lm in landmarks:
        cov = np.array([[lm.cov_xx, lm.cov_xy], [lm.cov_xy, lm.cov_yy]])
        values, vectors = np.linalg.eigh(cov)
        sigma = np.sqrt(np.clip(values, 0.0, None))
        yaw = math.atan2(vectors[1, 1], vectors[0, 1])  # the major axis (largest eigenvalue last)
        markers.append(build(
            "visualization_msgs/msg/Marker", header=header(ns, "map"), ns="landmarks", id=lm.landmark_id,
            type=3, action=0, pose=pose_msg(Pose2D(lm.x_m, lm.y_m, yaw)),
            scale=vector3(max(4.0 * sigma[1], 0.02), max(4.0 * sigma[0], 0.02), 0.3),
            color=build("std_msgs/msg/ColorRGBA", r=1.0, g=0.6, b=0.1, a=0.8)))
    return encode(build(topics.SLAM_LANDMARKS.msgtype, markers=markers), topics.SLAM_LANDMARKS.msgtype)


# --- JSON on std_msgs/String -----------------------------------------------------------------------
def json_string(value: dict[str, Any]) -> bytes:
    # Python's float repr round-trips float64 exactly, so JSON keeps the stamps bit for bit.
    return encode(build("std_msgs/msg/String", data=json.dumps(value, allow_nan=False, separators=(",", ":"))),
                  "std_msgs/msg/String")


def json_of(data: bytes | memoryview) -> dict[str, Any]:
    text = decode(data, "std_msgs/msg/String").data
    value = json.loads(text)
    if not isinstance(value, dict):
        raise ValueError(f"expected a JSON object, got {text[:40]!r}")
    return value
