"""What a session file holds: one ROS 2 topic per kind of record, all with standard message types.

Custom data (the session header, parameters, events, the per-frame commit
record) is `std_msgs/msg/String` holding one JSON object, so any ROS 2 tool
opens the file with its standard type store and no SlamDesk type is needed.
"""

from __future__ import annotations

from dataclasses import dataclass

FORMAT_NAME = "slamdesk-session"
FORMAT_VERSION = 1
ROS_DISTRO_TYPES = "ros2_humble"  # the type store whose definitions are embedded as schemas


@dataclass(frozen=True, slots=True)
class Topic:
    name: str
    msgtype: str
    doc: str


DEPTH = Topic("/camera/depth/image_raw", "sensor_msgs/msg/Image",
              "16UC1, little-endian, Kinect SDK layout: depth_mm << 3 | player_index (0 none, 1-6 a person); "
              "divide by 8 (shift right by 3) for millimetres; 0 is no reading")
CAMERA_INFO = Topic("/camera/depth/camera_info", "sensor_msgs/msg/CameraInfo",
                    "pinhole intrinsics of the depth image, one per frame, same header stamp")
ODOM_DELTA = Topic("/odom/delta", "geometry_msgs/msg/TwistStamped",
                   "raw odometry: the motion since the previous delta (not a velocity), in the robot frame at the "
                   "previous time: twist.linear.x = dx_m, twist.linear.y = dy_m, twist.angular.z = dyaw_rad, "
                   "as float64 exactly as the driver reported them")
ODOM = Topic("/odom", "nav_msgs/msg/Odometry",
             "integrated odometry pose in the odom frame (start pose at the origin); twist: mean velocity over the "
             "last frame")
CMD_VEL = Topic("/cmd_vel", "geometry_msgs/msg/Twist", "teleop commands: linear.x m/s, angular.z rad/s")
EVENTS = Topic("/robot/events", "std_msgs/msg/String",
               'robot sensor and safety events, JSON {"stamp_s", "kind", "text"}')
PARAMS = Topic("/slamdesk/params", "std_msgs/msg/String",
               'SLAM parameters in force from stamp_s on, JSON {"stamp_s", "params": {section: {name: value}}}')
SESSION = Topic("/slamdesk/session", "std_msgs/msg/String",
                "session header (first message), JSON: format, version, app_version, source, intrinsics, metadata")
FRAME = Topic("/slamdesk/frame", "std_msgs/msg/String",
              'per-frame commit record written after the frame\'s messages, JSON {"seq", "frame_stamp_s", '
              '"odom_stamp_s", "truth_stamp_s", "image", "player_index"}: the exact float64 stamps (header stamps '
              "are rounded to nanoseconds), whether the depth image was recorded (false: dropped, odometry kept) "
              "and whether its low 3 bits are a player index (false: the camera gave none, they are 0)")
TRUTH = Topic("/sim/truth", "geometry_msgs/msg/PoseStamped", "simulator ground truth pose of the robot, world frame")
PEOPLE = Topic("/sim/people", "geometry_msgs/msg/PoseArray", "simulator ground truth positions of people, world frame")
SLAM_POSE = Topic("/slam/pose", "geometry_msgs/msg/PoseWithCovarianceStamped",
                  "optional SLAM estimate: pose in the map frame, covariance over x, y and yaw")
SLAM_LANDMARKS = Topic("/slam/landmarks", "visualization_msgs/msg/MarkerArray",
                       "optional SLAM landmarks as cylinders whose footprint is the 2-sigma covariance ellipse")
SCAN = Topic("/scan", "sensor_msgs/msg/LaserScan",
             "laser scans in the laser frame (REP-103, counter-clockwise, evenly spaced beams), REP 117: NaN "
             "invalid, +inf nothing within range_max, -inf nearer than range_min; ranges float32")

# Declared at the start of every session (so even a file cut off early lists them); the rest on first use.
CORE = (SESSION, PARAMS, DEPTH, CAMERA_INFO, ODOM_DELTA, ODOM, FRAME, CMD_VEL, EVENTS)
OPTIONAL = (TRUTH, PEOPLE, SLAM_POSE, SLAM_LANDMARKS, SCAN)
ALL = CORE + OPTIONAL
REQUIRED = (SESSION, PARAMS, DEPTH, CAMERA_INFO, ODOM_DELTA, FRAME)  # what a replay cannot do without
BY_NAME = {t.name: t for t in ALL}
