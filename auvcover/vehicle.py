"""The vehicle's description: hull, speed and acceleration limits, response times, transit
speed and safety margin (the ``vehicle`` mission section). A real vehicle has these too, so
this module is neutral: the simulator, the followers, the estimator and the planner read it,
and it imports nothing of theirs."""

from __future__ import annotations

from dataclasses import dataclass

from .config import field

__all__ = ["VehicleConfig", "velocity_response"]


def velocity_response(cur: float, ref: float, vmax: float, decay: float, dmax: float) -> float:
    """One DOF's velocity after a step under setpoint ``ref``: the low-level velocity loop
    as a first-order response with speed and acceleration limits (COLA2's controller seen
    from outside). ``decay`` = exp(−dt/τ), ``dmax`` = max acceleration × dt. The simulator
    flies it; the safety filter predicts with it (to tell the current from the DVL's ground
    velocity)."""
    r = min(max(ref, -vmax), vmax)
    target = r + (cur - r) * decay
    return cur + min(max(target - cur, -dmax), dmax)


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
