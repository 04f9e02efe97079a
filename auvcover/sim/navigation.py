"""Dead-reckoning navigation estimate (paper §6: GPS at the surface, AHRS, DVL).

Mapping, estimation and control see only this estimate; the truth drives physics, ray
casting and scoring. Sensor models, sampled at ``rate_hz`` and held in between:

- AHRS heading: ``psi_m = psi + bias + N(0, heading_noise)``; the yaw rate is the gyro's,
  taken as exact.
- DVL: velocity over ground in the body frame, ``(1 + scale_error) · v_b + N(0, dvl_noise)``
  per axis; a dropout (probability ``dvl_dropout_prob``) keeps the last valid sample.
- Depth sensor: ``d + N(0, depth_noise)``, absolute, so depth does not drift.
- GPS: when the true depth is below ``gps_max_depth_m``, every ``gps_period_s`` a fix
  ``(n, e) + N(0, gps_noise)`` is fused with the dead-reckoned position by a Kalman update
  (one variance P for both axes): ``K = P / (P + gps_noise²)``, ``p += K·(fix − p)``,
  ``P ← (1 − K)·P``. P starts at ``initial_position_std_m²`` (the launch point); while
  dead-reckoning its standard deviation grows linearly with the distance travelled since
  the last fix, by ``sqrt(scale_error² + bias² + heading_noise²)`` per metre (the bias and
  scale errors are systematic, so the drift grows linearly, not as a random walk). Fixes at
  the surface are thus averaged (error ~ gps_noise/√N while holding station) instead of
  each replacing the position with its full noise, and the first fix after a long dive
  corrects nearly all of the drift.

Position is integrated as ``p += R(psi_m) · v_dvl · dt``. The drift therefore grows with the
distance travelled: a heading bias b gives a cross-track error ``dist · sin b``, the scale
error ``dist · scale_error`` along track, and the white noises random walks of standard
deviation ``sigma · dt · sqrt(steps)`` (tests check these numbers).
"""

from __future__ import annotations

import math

import numpy as np

from ..sensors import NavigationConfig
from .vehicle import VehicleState, wrap_angle

__all__ = ["Navigation"]


class Navigation:
    """The navigation filter.

    Parameters
    ----------
    cfg : NavigationConfig
        Sensor noise, bias, dropout and GPS parameters.
    rng : numpy.random.Generator
        The navigation component's generator.
    initial_eta : (4,) float
        Initial pose: the estimate starts there (exactly; ``initial_position_std_m`` is
        its assumed uncertainty, which weighs the first GPS fixes against it).

    Attributes
    ----------
    eta : (4,) float
        Current estimate n, e, d [m], psi [rad].
    nu : (4,) float
        Estimated body velocity over ground u, v, w [m/s] (DVL), r [rad/s].
    dvl_valid : bool
        Whether the last DVL sample was valid (False on a dropout).
    gps_fixes : int
        Number of GPS fixes received so far.
    """

    def __init__(self, cfg: NavigationConfig, rng: np.random.Generator, initial_eta: np.ndarray):
        self.cfg = cfg
        self.rng = rng
        self.eta = np.asarray(initial_eta, dtype=float).copy()
        self.nu = np.zeros(4)
        self.dvl_valid = True
        self.gps_fixes = 0
        self._period = 1.0 / cfg.rate_hz
        self._next_sample = -math.inf
        self._next_gps = -math.inf
        self._bias = math.radians(cfg.heading_bias_deg)
        self._sig_psi = math.radians(cfg.heading_noise_deg)
        self._dvl = (0.0, 0.0, 0.0)
        self._psi_m = float(self.eta[3])
        self._depth_m = float(self.eta[2])
        #: variance of the horizontal position estimate per axis at the last fix [m²]
        self._fix_var = cfg.initial_position_std_m**2
        self._dr_m = 0.0  # dead-reckoned distance since the last fix [m]
        self._drift_per_m = math.sqrt(cfg.dvl_scale_error**2 + self._bias**2 + self._sig_psi**2)

    @property
    def pos_var(self) -> float:
        """Variance of the horizontal position estimate per axis [m²] (see module doc)."""
        sd = math.sqrt(self._fix_var) + self._drift_per_m * self._dr_m
        return sd * sd

    def step(
        self, true: VehicleState, ground_vel_ned: np.ndarray, dt: float, t: float
    ) -> np.ndarray:
        """Update the estimate over one step.

        Parameters
        ----------
        true : VehicleState
            True state at the end of the step.
        ground_vel_ned : (3,) float or tuple of 3 float
            True NED velocity over ground during the step [m/s].
        dt : float
            Step [s].
        t : float
            Time at the end of the step [s].

        Returns
        -------
        (4,) float
            The new estimate, a fresh array (also :attr:`eta`); earlier estimates are not
            modified, so the caller can keep the previous one for interpolation.
        """
        cfg = self.cfg
        tn, te, td, psi = true.eta.tolist()
        if t + 1e-9 >= self._next_sample:
            self._next_sample = max(self._next_sample + self._period, t)
            z = self.rng.standard_normal(5).tolist()
            drop = self.rng.random() < cfg.dvl_dropout_prob
            self._psi_m = wrap_angle(psi + self._bias + self._sig_psi * z[0])
            self._depth_m = td + cfg.depth_noise_m * z[4]
            if not drop:
                c, s = math.cos(psi), math.sin(psi)
                if isinstance(ground_vel_ned, tuple):
                    vn, ve, vd = ground_vel_ned
                else:
                    vn, ve, vd = (float(x) for x in ground_vel_ned)
                k = 1.0 + cfg.dvl_scale_error
                sig = cfg.dvl_noise_mps
                self._dvl = (
                    k * (c * vn + s * ve) + sig * z[1],
                    k * (-s * vn + c * ve) + sig * z[2],
                    k * vd + sig * z[3],
                )
            self.dvl_valid = not drop
        u, v, w = self._dvl
        c, s = math.cos(self._psi_m), math.sin(self._psi_m)
        n0, e0 = float(self.eta[0]), float(self.eta[1])
        dn, de = (c * u - s * v) * dt, (s * u + c * v) * dt
        n1, e1 = n0 + dn, e0 + de
        self._dr_m += math.sqrt(dn * dn + de * de)
        if td < cfg.gps_max_depth_m and t + 1e-9 >= self._next_gps:
            self._next_gps = t + cfg.gps_period_s
            g = self.rng.standard_normal(2) * cfg.gps_noise_m
            p = self.pos_var
            r2 = cfg.gps_noise_m**2
            k = p / (p + r2) if p + r2 > 0.0 else 1.0
            n1 += k * (tn + float(g[0]) - n1)
            e1 += k * (te + float(g[1]) - e1)
            self._fix_var = (1.0 - k) * p
            self._dr_m = 0.0
            self.gps_fixes += 1
        eta = np.array([n1, e1, self._depth_m, self._psi_m])
        self.eta = eta
        self.nu = np.array([u, v, w, float(true.nu[3])])
        return eta
