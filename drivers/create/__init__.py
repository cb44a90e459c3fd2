"""iRobot Create driver over the Open Interface: codec, stream parser, robot, port discovery."""

from drivers.create.codec import OIMode
from drivers.create.models import CREATE1, CREATE2, RobotModel, robot_model
from drivers.create.ports import PortInfo, available_ports, find_create_port
from drivers.create.robot import CreateRobot
from drivers.create.status import Battery, Hazards, LinkState, RobotEvent, RobotStatus

__all__ = [
    "CREATE1", "CREATE2", "Battery", "CreateRobot", "Hazards", "LinkState", "OIMode", "PortInfo",
    "RobotEvent", "RobotModel", "RobotStatus", "available_ports", "find_create_port", "robot_model",
]
