"""Vehicle parameters and the note's units.

The note's unit system (Staufenbiel 1978, Nomenclature): unit of speed
``v_n = sqrt((W/S)/(rho/2))``, of time ``t_n = v_n/g``, of length
``s_n = v_n * t_n``; the relative mass parameter ``mu = s_n/c = 2W/(rho S g c)``.
Given ``mu`` and the wing loading, the mean chord follows from those, so the
physical scale can never disagree with the nondimensional model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from .table import TABLE1

# (C_La, C_ma) at the Table 1 columns, for the elevator-authority check.
_TABLE_LA_MA = tuple(zip(TABLE1["CLa"], TABLE1["Cma"], strict=True))


def _check_range(name: str, value: object, lo: float, hi: float, *, lo_open: bool = False,
                 hi_open: bool = False) -> None:
    """Raise ``ValueError`` naming ``name`` unless ``lo (<|<=) value (<|<=) hi``."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if ok:
        ok = (value > lo if lo_open else value >= lo) and (value < hi if hi_open else value <= hi)
    if not ok:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        raise ValueError(
            f"{name} must be a finite number in {left}{lo:g}, {hi:g}{right}, got {value!r}"
        )


@dataclass(frozen=True)
class VehicleParams:
    """Parameters of a WIG vehicle in longitudinal flight.

    The aerodynamic derivatives as functions of height come from Table 1
    (:mod:`wig_gym.physics.table`); these fields are what the note leaves open.
    Angles are radians, derivatives per radian, heights in chords.

    Attributes:
        mu: relative mass parameter ``2W/(rho S g c)``.
        iy_over_c: pitch radius of gyration over mean chord.
        cl_design: lift coefficient of the Table 1 reference trim (``C_L0``).
        alpha_trim_inf: angle of attack of the body reference line at the
            reference trim out of ground effect (sets where zero ``alpha`` is).
        cl_de: lift due to elevator ``C_L,delta_eta``.
        cm_de: pitching moment due to elevator ``C_m,delta_eta``.
        elevator_limit: elevator deflection limit, symmetric (rad).
        thrust_max: thrust-to-weight ratio at full throttle at ``v_ref``.
        thrust_speed_slope: ``k`` in ``T/W = throttle * thrust_max * (1 - k (v - v_ref))``;
            0 is thrust independent of speed (the default), about ``1/v_ref`` mimics a
            constant-power propeller near ``v_ref``. ``v_ref = sqrt(1/cl_design)``.
        alpha_stall: angle of attack at which the lift curve peaks (rad).
        stall_width: half-width of the smooth stall break (rad); the stall terms
            are exactly zero below ``alpha_stall - stall_width``.
        stall_drag: post-stall drag rise per radian beyond ``alpha_stall``.
        cm_alpha_scale: factor on Table 1's ``C_m,alpha`` row at every height (1 is the
            table; 0.9 and 1.1 are the +-10 % model errors the baselines are tested
            against). The trim curve follows it; ``C_m,h`` is left as tabulated.
        tail_lift_slope: lift-curve slope of the horizontal tail, per rad.
        tail_area_ratio: horizontal-tail to wing area ``S_t/S_w``.
        tail_arm_over_c: tail arm over mean chord ``l_t/c`` (gust delay and tail share).
        cg_to_trailing_edge_over_c: horizontal distance from c.g. to the wing
            trailing edge / hull step, in chords (for surface-contact geometry).
        wing_loading: ``W/S`` in N/m^2 (physical scale only).
        rho: air density, kg/m^3.
        g: gravity, m/s^2.
    """

    mu: float = 30.0
    iy_over_c: float = 1.0
    cl_design: float = 0.9
    alpha_trim_inf: float = 0.12
    cl_de: float = 0.25
    cm_de: float = -0.625
    elevator_limit: float = math.radians(20.0)
    thrust_max: float = 0.25
    thrust_speed_slope: float = 0.0
    alpha_stall: float = 0.35
    stall_width: float = 0.03
    stall_drag: float = 1.0
    cm_alpha_scale: float = 1.0
    tail_lift_slope: float = 2.5
    tail_area_ratio: float = 0.2
    tail_arm_over_c: float = 2.5
    cg_to_trailing_edge_over_c: float = 0.75
    wing_loading: float = 336.0
    rho: float = 1.225
    g: float = 9.80665

    def __post_init__(self) -> None:
        inf = math.inf
        _check_range("mu", self.mu, 0.0, 1e4, lo_open=True)
        _check_range("iy_over_c", self.iy_over_c, 0.0, 100.0, lo_open=True)
        _check_range("cl_design", self.cl_design, 0.05, 3.0)
        _check_range("alpha_trim_inf", self.alpha_trim_inf, -0.5, 0.5)
        _check_range("cl_de", self.cl_de, -5.0, 5.0)
        _check_range("cm_de", self.cm_de, -10.0, 0.0, hi_open=True)
        _check_range("elevator_limit", self.elevator_limit, 0.0, math.pi / 2, lo_open=True)
        _check_range("thrust_max", self.thrust_max, 0.0, 5.0, lo_open=True)
        _check_range("thrust_speed_slope", self.thrust_speed_slope, 0.0, 5.0)
        _check_range("alpha_stall", self.alpha_stall, 0.05, 1.0)
        _check_range("stall_width", self.stall_width, 0.0, 0.2, lo_open=True)
        _check_range("stall_drag", self.stall_drag, 0.0, 20.0)
        _check_range("cm_alpha_scale", self.cm_alpha_scale, 0.5, 2.0)
        _check_range("tail_lift_slope", self.tail_lift_slope, 0.0, 10.0)
        _check_range("tail_area_ratio", self.tail_area_ratio, 0.0, 2.0)
        _check_range("tail_arm_over_c", self.tail_arm_over_c, 0.0, 20.0)
        _check_range("cg_to_trailing_edge_over_c", self.cg_to_trailing_edge_over_c, 0.0, 20.0)
        _check_range("wing_loading", self.wing_loading, 0.0, inf, lo_open=True, hi_open=True)
        _check_range("rho", self.rho, 0.0, inf, lo_open=True, hi_open=True)
        _check_range("g", self.g, 0.0, inf, lo_open=True, hi_open=True)
        # The trim curve solves [C_La cl_de; C_ma cm_de]: the elevator's moment per unit
        # lift must differ from the wing's (elevator aft of the aerodynamic centre).
        worst = max(self.cl_de * c_ma * self.cm_alpha_scale / c_la
                    for c_la, c_ma in _TABLE_LA_MA)
        if not self.cm_de < worst - 0.02:
            raise ValueError(
                f"cm_de must be < cl_de*C_ma/C_La - 0.02 = {worst - 0.02:g} at every Table 1 "
                f"height (elevator aft of the aerodynamic centre), got {self.cm_de!r}"
            )
        if self.alpha_stall <= self.alpha_trim_inf + 2 * self.stall_width:
            raise ValueError(
                f"alpha_stall must exceed alpha_trim_inf + 2*stall_width "
                f"= {self.alpha_trim_inf + 2 * self.stall_width:g}, got {self.alpha_stall!r}"
            )

    # The note's units, derived so that they cannot disagree with ``mu``.
    @property
    def v_n(self) -> float:
        """Unit of speed ``sqrt((W/S)/(rho/2))``, m/s."""
        return math.sqrt(self.wing_loading / (0.5 * self.rho))

    @property
    def t_n(self) -> float:
        """Unit of time ``v_n/g``, s."""
        return self.v_n / self.g

    @property
    def s_n(self) -> float:
        """Unit of length ``v_n t_n``, m."""
        return self.v_n * self.t_n

    @property
    def chord(self) -> float:
        """Mean aerodynamic chord ``s_n/mu``, m."""
        return self.s_n / self.mu

    @property
    def v_ref(self) -> float:
        """Nondimensional speed of the reference trim, ``sqrt(1/cl_design)``."""
        return math.sqrt(1.0 / self.cl_design)

    @property
    def tail_cl_alpha(self) -> float:
        """Tail share of the lift-curve slope, ``a_t S_t/S`` (referred to the wing)."""
        return self.tail_lift_slope * self.tail_area_ratio

    @property
    def tail_cm_alpha(self) -> float:
        """Tail share of ``C_m,alpha``, ``-a_t (S_t/S)(l_t/c)``."""
        return -self.tail_cl_alpha * self.tail_arm_over_c

    def as_dict(self) -> dict[str, float]:
        """The fields as a plain dict (for logs and docs)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


#: The default vehicle: an X-113-like ram-wing, identified in ``docs/model.md``.
X113 = VehicleParams()

#: The same craft with propeller-like thrust falling with speed (``k = 0.5``): its
#: fixed-control limit cycle stays inside the transition regime as the note's Fig. 2a
#: describes, at the price of a narrower linear instability band (docs/paper.md).
X113_PROPELLER = VehicleParams(thrust_speed_slope=0.5)
