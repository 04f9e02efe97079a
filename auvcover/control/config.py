"""Mission section ``control``: gains and tolerances of the followers (METHOD.md §4)."""

from __future__ import annotations

from dataclasses import dataclass

from ..config import field

__all__ = ["HorizontalConfig", "VerticalConfig", "DepthConfig", "ControlConfig"]


@dataclass(frozen=True)
class HorizontalConfig:
    offset_m: float = field(5.0, doc="δh, desired frontal distance to the profile", gt=0.0)
    sway_speed_mps: float = field(0.3, doc="Vy, constant sway speed to starboard", gt=0.0)
    distance_tolerance_m: float = field(0.5, doc="|e_hf| below which the vehicle sways", gt=0.0)
    slope_tolerance_deg: float = field(10.0, doc="|atan a| below which the vehicle sways", gt=0.0)
    surge_kp: float = field(0.4, doc="surge PI proportional gain [1/s]", ge=0.0)
    surge_ki: float = field(0.02, doc="surge PI integral gain [1/s²]", ge=0.0)
    yaw_kp: float = field(0.8, doc="yaw PI proportional gain [1/s]", ge=0.0)
    yaw_ki: float = field(0.02, doc="yaw PI integral gain [1/s²]", ge=0.0)
    turn_rate_degps: float = field(15.0, doc="yaw rate of the 90° concave-corner turn", gt=0.0)
    recovery_min_sector_deg: float = field(30.0, doc="minimum arc of the lost-profile recovery circle", ge=0.0)


@dataclass(frozen=True)
class VerticalConfig:
    offset_m: float = field(2.0, doc="δv, desired distance to the bottom, cliff or ceiling", gt=0.0)
    advance_speed_mps: float = field(0.3, doc="speed along the profile", gt=0.0)
    x_kp: float = field(0.4, doc="x PI proportional gain [1/s]", ge=0.0)
    x_ki: float = field(0.02, doc="x PI integral gain [1/s²]", ge=0.0)
    z_kp: float = field(0.4, doc="z PI proportional gain [1/s]", ge=0.0)
    z_ki: float = field(0.02, doc="z PI integral gain [1/s²]", ge=0.0)


@dataclass(frozen=True)
class DepthConfig:
    kp: float = field(0.5, doc="depth PI proportional gain [1/s]", ge=0.0)
    ki: float = field(0.02, doc="depth PI integral gain [1/s²]", ge=0.0)
    heading_kp: float = field(0.8, doc="heading hold proportional gain [1/s]", ge=0.0)


@dataclass(frozen=True)
class ControlConfig:
    horizontal: HorizontalConfig = field(default_factory=HorizontalConfig, doc="horizontal follower")
    vertical: VerticalConfig = field(default_factory=VerticalConfig, doc="vertical follower")
    depth: DepthConfig = field(default_factory=DepthConfig, doc="depth and heading hold")
