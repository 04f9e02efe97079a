"""Mission sections owned by the simulator: ``world``, ``vehicle``, ``current``,
``navigation``, ``sonar``. Every default of these lives here, once."""

from __future__ import annotations

from dataclasses import dataclass

from ..config import field

__all__ = [
    "PriorConfig",
    "WorldConfig",
    "VehicleConfig",
    "CurrentConfig",
    "NavigationConfig",
    "SonarConfig",
    "AltimeterConfig",
]


@dataclass(frozen=True)
class PriorConfig:
    """How the prior used for planning differs from the true world (paper: inaccurate prior)."""

    coarsen_m: float = field(0.0, doc="resample the prior to this cell size; 0 keeps it", ge=0.0)
    offset_n_m: float = field(0.0, doc="prior shifted north by this much")
    offset_e_m: float = field(0.0, doc="prior shifted east by this much")
    offset_d_m: float = field(0.0, doc="prior shifted down by this much")
    noise_m: float = field(0.0, doc="std of Gaussian depth noise added to the prior", ge=0.0)

    @property
    def exact(self) -> bool:
        """The prior is the truth itself (no degradation asked)."""
        return self == PriorConfig()


@dataclass(frozen=True)
class WorldConfig:
    """The true world the simulator ray-casts against."""

    source: str = field(
        "builtin:seamount",
        doc="bathymetry or mesh file (relative to the mission file), or builtin:seamount|pool|c_object|pier",
    )
    z_is_depth: bool = field(False, doc="the world file's z is depth (positive down)")
    file_frame: str = field(
        "enu", doc="axes of the file: enu (x east, y north) or ned", choices=("enu", "ned")
    )
    prior: PriorConfig = field(default_factory=PriorConfig, doc="prior degradation")
    clearance_rays: int = field(
        256, doc="rays from the hull centre sampling the hull-to-world clearance", ge=6
    )
    clearance_search_m: float = field(
        5.0,
        doc="clearance is searched this far beyond the hull; farther reports this value",
        gt=0.0,
    )
    following_rays: int = field(
        37,
        doc="rays of the true-distance fan over ±90° (the vertical full circle uses twice as many)",
        ge=3,
    )


@dataclass(frozen=True)
class VehicleConfig:
    """GIRONA 500-like hovering vehicle, 4 DOF (surge, sway, heave, yaw)."""

    length_m: float = field(1.5, doc="hull length (x)", gt=0.0)
    width_m: float = field(1.0, doc="hull width (y)", gt=0.0)
    height_m: float = field(1.0, doc="hull height (z)", gt=0.0)
    max_surge_mps: float = field(1.0, doc="surge speed limit", gt=0.0)
    max_sway_mps: float = field(0.5, doc="sway speed limit", gt=0.0)
    max_heave_mps: float = field(0.5, doc="heave speed limit", gt=0.0)
    max_yaw_rate_degps: float = field(30.0, doc="yaw rate limit", gt=0.0)
    max_accel_mps2: float = field(0.3, doc="linear acceleration limit", gt=0.0)
    max_yaw_accel_degps2: float = field(30.0, doc="yaw acceleration limit", gt=0.0)
    surge_tau_s: float = field(1.0, doc="first-order time constant of surge response", gt=0.0)
    sway_tau_s: float = field(1.2, doc="first-order time constant of sway response", gt=0.0)
    heave_tau_s: float = field(1.0, doc="first-order time constant of heave response", gt=0.0)
    yaw_tau_s: float = field(0.8, doc="first-order time constant of yaw-rate response", gt=0.0)
    transit_speed_mps: float = field(0.5, doc="speed used for dive, transit and surfacing", gt=0.0)
    safety_margin_m: float = field(
        0.5,
        doc="true clearance below which a near-miss is logged and the vehicle backs off",
        ge=0.0,
    )


@dataclass(frozen=True)
class CurrentConfig:
    """Water current, NED: a constant part plus a slowly varying, seeded part."""

    north_mps: float = field(0.05, doc="constant current, north component")
    east_mps: float = field(0.03, doc="constant current, east component")
    gust_mps: float = field(0.03, doc="amplitude of the slowly varying part", ge=0.0)
    gust_period_s: float = field(120.0, doc="time scale of the slowly varying part", gt=0.0)


@dataclass(frozen=True)
class NavigationConfig:
    """Dead-reckoning navigation (AHRS + DVL + depth, GPS at the surface)."""

    rate_hz: float = field(10.0, doc="navigation filter rate", gt=0.0)
    heading_noise_deg: float = field(0.2, doc="AHRS heading noise std", ge=0.0)
    heading_bias_deg: float = field(0.3, doc="AHRS heading bias (constant)")
    dvl_noise_mps: float = field(0.005, doc="DVL velocity noise std per axis", ge=0.0)
    dvl_scale_error: float = field(0.002, doc="DVL scale-factor error (fraction)", ge=0.0)
    dvl_dropout_prob: float = field(
        0.01, doc="probability that a DVL sample is missing", ge=0.0, le=1.0
    )
    depth_noise_m: float = field(0.02, doc="depth sensor noise std", ge=0.0)
    initial_position_std_m: float = field(
        0.5,
        doc="standard deviation of the initial position estimate (the launch point, surveyed); it weighs the first GPS fixes against it",
        ge=0.0,
    )
    gps_noise_m: float = field(1.5, doc="GPS position noise std at the surface", ge=0.0)
    gps_max_depth_m: float = field(
        0.5, doc="GPS fixes are received only shallower than this", ge=0.0
    )
    gps_period_s: float = field(1.0, doc="time between GPS fixes at the surface", gt=0.0)


@dataclass(frozen=True)
class SonarConfig:
    """Mechanically scanning pencil-beam sonar (Tritech SeaKing-like), or a fast profiler."""

    model: str = field(
        "scanning",
        doc="scanning (one bearing at a time) or multibeam (all bearings at once)",
        choices=("scanning", "multibeam"),
    )
    plane: str = field(
        "horizontal", doc="scanned plane of the vehicle", choices=("horizontal", "vertical")
    )
    sector_deg: float = field(180.0, doc="scanned sector, centred ahead", gt=0.0, le=360.0)
    step_deg: float = field(1.8, doc="step angle (SeaKing: 0.45, 0.9, 1.8)", gt=0.0)
    sector_period_s: float = field(4.0, doc="time for one sweep of the sector", gt=0.0)
    multibeam_period_s: float = field(
        0.5, doc="multibeam model: time between pings, each firing all bearings at once", gt=0.0
    )
    min_range_m: float = field(0.3, doc="minimum range", ge=0.0)
    max_range_m: float = field(20.0, doc="maximum range", gt=0.0)
    beam_width_deg: float = field(3.0, doc="beam cone full angle", ge=0.0)
    rays_per_beam: int = field(5, doc="rays sampling the beam cone (first return counts)", ge=1)
    range_noise_m: float = field(0.05, doc="range noise std", ge=0.0)
    outlier_prob: float = field(
        0.01, doc="probability that a return is a random outlier", ge=0.0, le=1.0
    )
    dropout_prob: float = field(0.02, doc="probability that a beam has no return", ge=0.0, le=1.0)
    mount_x_m: float = field(0.5, doc="sensor position ahead of the vehicle origin")
    # at mid-height the scanned plane is the vehicle's own depth, where the plan keeps Ω: mounted
    # 0.3 m higher, on a seamount flank (~1 m out per 0.5 m of depth) the sonar saw the flank
    # ~0.3 m farther than it is at the vehicle's depth (measured bias of d̂, issue 4)
    mount_z_m: float = field(0.0, doc="sensor position below the vehicle origin (negative: above)")

    def validate(self, where: str) -> None:
        from ..errors import MissionError

        if self.min_range_m >= self.max_range_m:
            raise MissionError(
                "min_range_m must be smaller than max_range_m", where=f"{where}.min_range_m"
            )


@dataclass(frozen=True)
class AltimeterConfig:
    """The DVL's bottom-track beams as a bottom-looking range sensor (RDI Janus layout)."""

    enabled: bool = field(True, doc="the vehicle has the bottom-looking beams")
    beams: int = field(
        4, doc="number of beams, evenly spaced in azimuth from 45° off the bow", ge=1
    )
    beam_angle_deg: float = field(30.0, doc="beam angle off the vertical", ge=0.0, lt=90.0)
    rate_hz: float = field(5.0, doc="ping rate", gt=0.0)
    min_range_m: float = field(0.3, doc="blanking range", ge=0.0)
    max_range_m: float = field(30.0, doc="bottom-track range", gt=0.0)
    range_noise_m: float = field(0.02, doc="range noise std", ge=0.0)
    dropout_prob: float = field(0.05, doc="probability that a beam has no return", ge=0.0, le=1.0)
    mount_x_m: float = field(0.0, doc="sensor position ahead of the vehicle origin")
    mount_z_m: float = field(
        0.5, doc="sensor position below the vehicle origin (the hull's bottom)"
    )
