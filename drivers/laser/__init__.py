"""Planar laser scanners: Hokuyo URG (SCIP 2.0) and RPLIDAR A1, and their simulated devices."""

from drivers.laser.errors import LaserError, LaserLinkLost, LaserTimeout, LaserUnavailable
from drivers.laser.rplidar import RplidarLaser
from drivers.laser.source import LaserSource, LaserStatus, Link
from drivers.laser.urg import UrgLaser

__all__ = ["LaserError", "LaserLinkLost", "LaserSource", "LaserStatus", "LaserTimeout", "LaserUnavailable", "Link",
           "RplidarLaser", "UrgLaser"]
