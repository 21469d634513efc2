#!/usr/bin/env python3
"""A numba reference of the Rust core's thesis Euler solver on the baseline circuit.

The same equations, in the same order, in IEEE doubles, as the Rust core runs them for
`circuit = "soft-switch"` with every rig option off (presets/baseline.toml):

* one step (`crates/core/src/solver/euler.rs`, `step_into`; thesis section 2.3): the spool
  position (Eq 4.3), then every restriction's open area and flow from the new spool position
  and the start-of-step pressures and body positions (Eqs 2.3-2.8, 2.14-2.24, 4.2), then each
  body's v += a dt, x += v dt and its stops (Eqs 2.25-2.35), then the bulk moduli from the old
  pressures (Eq 2.10) and the new pressures from the new volumes and displacement flows
  (Eqs 2.9-2.13), with the cavitation clamp;
* the period's sums (`crates/core/src/metrics.rs`, `PeriodAccumulator::add/finish`): the
  tank-referenced energy ledger behind the efficiency of Eq 4.1, the volumes behind the flow
  duty, the stored energy, peaks, the piston's unlock and reseat;
* the cyclic steady-state rule (`crates/core/src/steady.rs`, `judge`) on consecutive periods;
* the step check (`euler.rs`, `euler_step_error`): the reported period rerun from its start
  state at twice the step, error estimate max(|d efficiency|, |d flow duty|) (first-order
  Richardson: eta(2 dt) - eta(dt) ~ the error of eta(dt)).

The transcendental functions are the ones the core calls, not the platform's: `exp` and `ln`
are fdlibm's algorithms as `crates/core/src/math.rs` inlines them, `acos` and `cos` are ported
from the `libm` crate (FreeBSD msun, fdlibm) the core calls; `sqrt` is correctly rounded on
both sides, and numba does not contract to FMA. So the figures agree with the Rust binary's
bit for bit (README.md: with the platform's exp and log they drift by 0.03 points).

Usage:
    thesis_euler.py [--case DIR/case.toml | --preset presets/baseline.toml [--set KEY=VALUE]]
                    [--binary BIN] [--no-check] [--compare]

Parameters are read from the resolved `case.toml` a Rust run writes (`softswitch simulate
PRESET --out DIR`), every key in its preset unit, and converted to SI as
`crates/core/src/params.rs` does (SI = value * scale).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import tomllib

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

# ---------------------------------------------------------------------------------------------
# Bit casts (the fdlibm ports below read and build doubles from their bits, as the Rust does)
# ---------------------------------------------------------------------------------------------


@intrinsic
def _f64_bits(typingctx, x):
    """The bits of a double as a signed 64-bit integer (an LLVM bitcast: no instruction)."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


@intrinsic
def _bits_f64(typingctx, b):
    """The double whose bits are `b` (an LLVM bitcast)."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


def _from_bits(b: int) -> float:
    """A double from its bits, in plain Python (for constants)."""
    return float(np.array([b], dtype=np.uint64).view(np.float64)[0])


def _bits(x: float) -> int:
    return int(np.array([x], dtype=np.float64).view(np.uint64)[0])


# ---------------------------------------------------------------------------------------------
# exp, ln (crates/core/src/math.rs: fdlibm's e_exp.c / e_log.c as inlined there)
# ---------------------------------------------------------------------------------------------

LN2_HI = _from_bits(0x3FE62E42FEE00000)
LN2_LO = _from_bits(0x3DEA39EF35793C76)
INV_LN2 = _from_bits(0x3FF71547652B82FE)
EXP_P0 = _from_bits(0x3FC555555555553E)
EXP_P1 = _from_bits(0xBF66C16C16BEBD93)
EXP_P2 = _from_bits(0x3F11566AAF25DE2C)
EXP_P3 = _from_bits(0xBEBBBD41C5D26BF1)
EXP_P4 = _from_bits(0x3E66376972BEA4D0)
LG1 = _from_bits(0x3FE5555555555593)
LG2 = _from_bits(0x3FD999999997FA04)
LG3 = _from_bits(0x3FD2492494229359)
LG4 = _from_bits(0x3FCC71C51D8E78AF)
LG5 = _from_bits(0x3FC7466496CB03DE)
LG6 = _from_bits(0x3FC39A09D078C69F)
LG7 = _from_bits(0x3FC2F112DF3E5244)
F64_MIN_POSITIVE = sys.float_info.min


@njit(inline="always")
def fd_exp(x):
    """e^x as math.rs `exp` computes it (fdlibm's reduction and rational form). Outside
    2^-28 < |x| < 708.39 the Rust calls `libm::exp`; the model never gets there, and this falls
    back to the platform's exp (which may differ in the last bit)."""
    hx = (_f64_bits(x) >> 32) & 0x7FFFFFFF
    if hx < 0x3E300001 or hx >= 0x4086232B:
        return math.exp(x)
    negative = x < 0.0
    if hx > 0x3FD62E42:
        # |x| > ln 2 / 2
        if hx >= 0x3FF0A2B2:
            # round x / ln 2 half away from zero (truncating conversion)
            k = int(INV_LN2 * x + (-0.5 if negative else 0.5))
        elif negative:
            k = -1
        else:
            k = 1
        kf = float(k)
        hi = x - kf * LN2_HI
        lo = kf * LN2_LO
    else:
        k = 0
        hi = x
        lo = 0.0
    r = hi - lo
    rr = r * r
    c = r - rr * (EXP_P0 + rr * (EXP_P1 + rr * (EXP_P2 + rr * (EXP_P3 + rr * EXP_P4))))
    y = 1.0 + (r * c / (2.0 - c) - lo + hi)
    if k == 0:
        return y
    # 2^k from its biased exponent (the result is normal on this path)
    return y * _bits_f64((k + 1023) << 52)


@njit(inline="always")
def fd_ln(x):
    """ln x as math.rs `ln` computes it (fdlibm's reduction to [sqrt(2)/2, sqrt(2)) and its
    polynomial); outside the positive normal doubles the platform's log."""
    if not (x >= F64_MIN_POSITIVE and x < math.inf):
        return math.log(x)
    ui = _f64_bits(x)
    hx = (ui >> 32) + (0x3FF00000 - 0x3FE6A09E)
    k = (hx >> 20) - 0x3FF
    hx = (hx & 0x000FFFFF) + 0x3FE6A09E
    m = _bits_f64((hx << 32) | (ui & 0xFFFFFFFF))
    f = m - 1.0
    hfsq = 0.5 * f * f
    s = f / (2.0 + f)
    z = s * s
    w = z * z
    t1 = w * (LG2 + w * (LG4 + w * LG6))
    t2 = z * (LG1 + w * (LG3 + w * (LG5 + w * LG7)))
    r = t2 + t1
    dk = float(k)
    return s * (hfsq + r) + dk * LN2_LO - hfsq + f + dk * LN2_HI


# ---------------------------------------------------------------------------------------------
# acos (libm 0.2.16 acos.rs, FreeBSD e_acos.c): circular segments, Eqs 2.6 and 2.8
# ---------------------------------------------------------------------------------------------

PIO2_HI = 1.57079632679489655800e00
PIO2_LO = 6.12323399573676603587e-17
PS0 = 1.66666666666666657415e-01
PS1 = -3.25565818622400915405e-01
PS2 = 2.01212532134862925881e-01
PS3 = -4.00555345006794114027e-02
PS4 = 7.91534994289814532176e-04
PS5 = 3.47933107596021167570e-05
QS1 = -2.40339491173441421878e00
QS2 = 2.02094576023350569471e00
QS3 = -6.88283971605453293030e-01
QS4 = 7.70381505559019352791e-02
X1P_120 = _from_bits(0x3870000000000000)


@njit(inline="always")
def _acos_r(z):
    p = z * (PS0 + z * (PS1 + z * (PS2 + z * (PS3 + z * (PS4 + z * PS5)))))
    q = 1.0 + z * (QS1 + z * (QS2 + z * (QS3 + z * QS4)))
    return p / q


@njit(inline="always")
def fd_acos(x):
    """acos x as `libm::acos` computes it."""
    bits = _f64_bits(x)
    hx = (bits >> 32) & 0xFFFFFFFF
    ix = hx & 0x7FFFFFFF
    if ix >= 0x3FF00000:
        lx = bits & 0xFFFFFFFF
        if ((ix - 0x3FF00000) | lx) == 0:
            if (hx >> 31) != 0:
                return 2.0 * PIO2_HI + X1P_120
            return 0.0
        return math.nan
    if ix < 0x3FE00000:
        if ix <= 0x3C600000:
            return PIO2_HI + X1P_120
        return PIO2_HI - (x - (PIO2_LO - x * _acos_r(x * x)))
    if (hx >> 31) != 0:
        z = (1.0 + x) * 0.5
        s = math.sqrt(z)
        w = _acos_r(z) * s - PIO2_LO
        return 2.0 * (PIO2_HI - (s + w))
    z = (1.0 - x) * 0.5
    s = math.sqrt(z)
    df = _bits_f64((_f64_bits(s) >> 32) << 32)
    c = (z - df * df) / (s + df)
    w = _acos_r(z) * s + c
    return 2.0 * (df + w)


# ---------------------------------------------------------------------------------------------
# cos (libm cos.rs, k_cos.rs, k_sin.rs, rem_pio2.rs): once per run, in plain Python
# ---------------------------------------------------------------------------------------------


def _k_cos(x: float, y: float) -> float:
    C1, C2, C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
    C4, C5, C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
    z = x * x
    w = z * z
    r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6))
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * r - x * y))


def _k_sin(x: float, y: float) -> float:
    # iy = 1 (a reduced argument with its tail y)
    S1, S2, S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
    S4, S5, S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
    z = x * x
    w = z * z
    r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6)
    v = z * x
    return x - ((z * (0.5 * y - v * r) - y) - v * S1)


def fd_cos(x: float) -> float:
    """cos x as `libm::cos` computes it for |x| <= 3 pi / 4 (the tank port's half angle); other
    arguments fall back to the platform's cos, which may differ in the last bit."""
    ix = (_bits(x) >> 32) & 0x7FFFFFFF
    if ix <= 0x3FE921FB:
        if ix < 0x3E46A09E and int(x) == 0:
            return 1.0
        return _k_cos(x, 0.0)
    pio2_1 = 1.57079632673412561417e00
    pio2_1t = 6.07710050650619224932e-11
    if ix <= 0x4002D97C and (ix & 0xFFFFF) != 0x921FB:
        # rem_pio2's first case: n = +-1, one round of reduction
        if x > 0.0:
            z = x - pio2_1
            y0 = z - pio2_1t
            y1 = (z - y0) - pio2_1t
            return -_k_sin(y0, y1)  # n = 1
        z = x + pio2_1
        y0 = z + pio2_1t
        y1 = (z - y0) + pio2_1t
        return _k_sin(y0, y1)  # n = -1 (n & 3 = 3)
    return math.cos(x)


# ---------------------------------------------------------------------------------------------
# Parameters: case.toml (preset units) -> SI (params.rs: SI = value * scale)
# ---------------------------------------------------------------------------------------------

# The scale of every key the baseline circuit reads (params.rs, PARAM_SPECS).
SCALES = {
    "period_s": 1.0, "duty": 1.0, "load_pressure_mpa": 1e6, "tank_pressure_kpa": 1e3,
    "pump_flow_lpm": 1e-3 / 60.0, "load_port_height_um": 1e-6, "tank_port_height_um": 1e-6,
    "port_overlap_um": 1e-6, "tank_port_angle_rad": 1.0, "load_port_base_mm": 1e-3,
    "tank_port_radius_mm": 1e-3, "load_transition_ms": 1e-3, "tank_transition_ms": 1e-3,
    "load_delay_ms": 1e-3, "tank_delay_ms": 1e-3, "load_line_cv_cda_mm2": 1e-6,
    "load_line_cv_crack_kpa": 1e3, "discharge_coefficient": 1.0, "density_kg_m3": 1.0,
    "viscosity_pa_s": 1.0, "bulk_modulus_gpa": 1e9, "gamma_air": 1.0, "atmospheric_kpa": 1e3,
    "air_switch_pct": 1e-2, "air_back_pct": 1e-2, "switch_volume_cm3": 1e-6,
    "dead_volume_cm3": 1e-6, "piston_diameter_mm": 1e-3, "piston_area_mm2": 1e-6,
    "piston_surface_mm2": 1e-6, "piston_mass_g": 1e-3, "gap_um": 1e-6, "preload_n": 1.0,
    "spring_rate_kn_m": 1e3, "max_displacement_mm": 1e-3, "front_land_mm": 1e-3,
    "rear_land_mm": 1e-3, "groove_width_mm": 1e-3, "lock_open_travel_mm": 1e-3,
    "sleeve_shim_mm": 1e-3, "sleeve_hole_diameter_mm": 1e-3, "sleeve_hole_count": 1.0,
    "internal_port_area_mm2": 1e-6,
    "load_cv_diameter_mm": 1e-3, "load_cv_face_mm2": 1e-6, "load_cv_surface_mm2": 1e-6,
    "load_cv_mass_mg": 1e-6, "load_cv_clearance_mm": 1e-3, "load_cv_crack_kpa": 1e3,
    "load_cv_spring_n_m": 1.0, "load_cv_max_lift_mm": 1e-3,
    "tank_cv_diameter_mm": 1e-3, "tank_cv_face_mm2": 1e-6, "tank_cv_surface_mm2": 1e-6,
    "tank_cv_mass_mg": 1e-6, "tank_cv_clearance_mm": 1e-3, "tank_cv_crack_kpa": 1e3,
    "tank_cv_spring_n_m": 1.0, "tank_cv_max_lift_mm": 1e-3,
    "min_leak_length_um": 1e-6, "pressure_floor_kpa": 1e3, "pressure_limit_mpa": 1e6,
    "time_step_s": 1.0, "max_periods": 1.0, "steady_tolerance": 1.0,
    "steady_state_tolerance": 1.0, "steady_energy_tolerance": 1.0,
}

# Keys that must be off (0 / false): the rig options and extensions this reference leaves out.
MUST_BE_OFF = [
    "hose_volume_cm3", "hose_wall_modulus_gpa", "pump_outlet_volume_cm3", "pump_leakage_lpm_mpa",
    "instrument", "check_valve_flow_force_coefficient", "load_line", "spool_flow_force_coefficient",
]


def load_case(path: str) -> dict:
    """The SI parameters of a resolved case.toml; refuses a case this reference does not cover."""
    with open(path, "rb") as f:
        raw = tomllib.load(f)
    if raw.get("circuit") != "soft-switch" or raw.get("solver", "euler") != "euler":
        sys.exit(f"{path}: this reference covers circuit = \"soft-switch\" with the Euler solver only")
    if raw.get("lock_port_series") is not True:
        sys.exit(f"{path}: this reference covers lock_port_series = true (Eq 4.2) only")
    for k in MUST_BE_OFF:
        if raw.get(k) not in (0, 0.0, False):
            sys.exit(f"{path}: {k} = {raw[k]}: rig options are not in this reference")
    return {k: float(raw[k]) * s for k, s in SCALES.items()}


# Indices into the coefficient vector the jitted period reads (built by `coefficients`).
_C_NAMES = """
period t_off t_off_plus_td load_delay carry stroke v_load v_tank
p_tank p_load cd k_rho floor limit
lp_height lp_base ll_cda ll_crack
tp_start tp_dpt tp_radius tp_area_stroke
a_p aom_p rom_p pom_p fom_p travel_p mass_p friction_p preload_p rate_p
aom_l rom_l pom_l fom_l travel_l pi_d_l crack_l
aom_t rom_t pom_t fom_t travel_t pi_d_t crack_t
g_leak front_land shim close_travel open_travel rear_land half_rear min_len
unlock hole_r hole_d groove_w hole_n max_disp lock_area_stop cda_in
base_s base_b q_pump
beta_s inv_beta_s inv_gamma_s p0_s inv_p0_s air_s abg_s
beta_b inv_beta_b inv_gamma_b p0_b inv_p0_b air_b abg_b
""".split()
C = {name: i for i, name in enumerate(_C_NAMES)}


def coefficients(p: dict) -> np.ndarray:
    """Everything the hot loop reads, computed as the Rust builds it once per run (model.rs
    `Coeffs::new`, circuit.rs `Circuit::system`, the components' constructors): the same
    expressions in the same order, so the same bits."""
    pi = math.pi
    c = {}
    c["period"] = p["period_s"]
    c["t_off"] = p["duty"] * p["period_s"]
    c["load_delay"] = p["load_delay_ms"]
    # valve.rs Schedule::motion recomputes these two sums each call: the same bits every time
    c["t_off_plus_td"] = c["t_off"] + p["tank_delay_ms"]
    c["carry"] = c["t_off"] + p["tank_delay_ms"] - c["period"]
    # params.rs spool_stroke: x_t + x_l + x_tt
    stroke = p["tank_port_height_um"] + p["load_port_height_um"] + p["port_overlap_um"]
    c["stroke"] = stroke
    c["v_load"] = stroke / p["load_transition_ms"]
    c["v_tank"] = stroke / p["tank_transition_ms"]
    c["p_tank"] = p["tank_pressure_kpa"]
    c["p_load"] = p["load_pressure_mpa"]
    c["cd"] = p["discharge_coefficient"]
    c["k_rho"] = math.sqrt(2.0 / p["density_kg_m3"])
    c["floor"] = p["pressure_floor_kpa"]
    c["limit"] = p["pressure_limit_mpa"]
    # load path (Eqs 2.4-2.5, 2.15-2.16)
    c["lp_height"] = p["load_port_height_um"]
    c["lp_base"] = p["load_port_base_mm"]
    c["ll_cda"] = p["load_line_cv_cda_mm2"]
    c["ll_crack"] = p["load_line_cv_crack_kpa"]
    # tank port (Eqs 2.4, 2.6): start x_l + x_tt, depth per travel r_t (1 - cos(theta/2)) / x_t
    c["tp_start"] = p["load_port_height_um"] + p["port_overlap_um"]
    r_t = p["tank_port_radius_mm"]
    c["tp_dpt"] = r_t * (1.0 - fd_cos(p["tank_port_angle_rad"] / 2.0)) / p["tank_port_height_um"]
    c["tp_radius"] = r_t
    # tank_port.rs TankPort::new: the area at the tank stop, computed once (the same bits)
    c["tp_area_stroke"] = circular_segment(r_t, tank_port_depth_py(stroke, c["tp_start"], c["tp_dpt"]))
    # locking piston (locking_piston.rs, Eq 2.25)
    m_p = p["piston_mass_g"]
    friction = p["viscosity_pa_s"] * p["piston_surface_mm2"] / p["gap_um"]
    c["a_p"] = p["piston_area_mm2"]
    c["aom_p"] = p["piston_area_mm2"] / m_p
    c["rom_p"] = p["spring_rate_kn_m"] / m_p
    c["pom_p"] = p["preload_n"] / m_p
    c["fom_p"] = friction / m_p
    c["travel_p"] = p["max_displacement_mm"]
    c["mass_p"] = m_p
    c["friction_p"] = friction
    c["preload_p"] = p["preload_n"]
    c["rate_p"] = p["spring_rate_kn_m"]
    # check-valve discs (check_valve.rs `disc`, Eqs 2.29-2.35) and their areas (Eq 2.7)
    for tag, pre in (("l", "load_cv_"), ("t", "tank_cv_")):
        mass = p[pre + "mass_mg"]
        face = p[pre + "face_mm2"]
        crack = p[pre + "crack_kpa"]
        c["aom_" + tag] = face / mass
        c["rom_" + tag] = p[pre + "spring_n_m"] / mass
        c["pom_" + tag] = crack * face / mass
        c["fom_" + tag] = p["viscosity_pa_s"] * p[pre + "surface_mm2"] / (p[pre + "clearance_mm"] * mass)
        c["travel_" + tag] = p[pre + "max_lift_mm"]
        c["pi_d_" + tag] = pi * p[pre + "diameter_mm"]
        c["crack_" + tag] = crack
    # leakage (leakage.rs, Eqs 2.20-2.24): annulus conductance 2 pi d h^3 / (3 mu), h = c / 2
    h = 0.5 * p["gap_um"]
    c["g_leak"] = 2.0 * pi * p["piston_diameter_mm"] * h * h * h / (3.0 * p["viscosity_pa_s"])
    c["front_land"] = p["front_land_mm"]
    c["shim"] = p["sleeve_shim_mm"]
    c["close_travel"] = p["lock_open_travel_mm"] + p["groove_width_mm"]  # params.rs lock_close_travel
    c["open_travel"] = p["lock_open_travel_mm"]
    c["rear_land"] = p["rear_land_mm"]
    c["half_rear"] = 0.5 * p["rear_land_mm"]
    c["min_len"] = p["min_leak_length_um"]
    # lock port (lock_port.rs, Eqs 2.8, 4.2)
    unlock = p["sleeve_shim_mm"] + p["lock_open_travel_mm"]  # params.rs unlock_distance
    c["unlock"] = unlock
    c["hole_d"] = p["sleeve_hole_diameter_mm"]
    c["hole_r"] = 0.5 * p["sleeve_hole_diameter_mm"]
    c["groove_w"] = p["groove_width_mm"]
    c["hole_n"] = p["sleeve_hole_count"]
    c["max_disp"] = p["max_displacement_mm"]
    c["lock_area_stop"] = lock_port_area_py(
        p["max_displacement_mm"] - unlock, p["sleeve_hole_diameter_mm"], p["groove_width_mm"], p["sleeve_hole_count"]
    )
    c["cda_in"] = p["discharge_coefficient"] * p["internal_port_area_mm2"]
    # nodes (circuit.rs `switched_volume`: V_switch + 0 + 0 with the options off; the back volume)
    c["base_s"] = p["switch_volume_cm3"] + 0.0 + 0.0
    c["base_b"] = p["dead_volume_cm3"]
    c["q_pump"] = p["pump_flow_lpm"]  # the pump (pump.rs): a constant flow source
    # Eq 2.10's constants (fluid.rs BulkModulus::new)
    for tag, air in (("s", p["air_switch_pct"]), ("b", p["air_back_pct"])):
        beta, gamma, p0 = p["bulk_modulus_gpa"], p["gamma_air"], p["atmospheric_kpa"]
        c["beta_" + tag] = beta
        c["inv_beta_" + tag] = 1.0 / beta
        c["inv_gamma_" + tag] = 1.0 / gamma
        c["p0_" + tag] = p0
        c["inv_p0_" + tag] = 1.0 / p0
        c["air_" + tag] = air
        c["abg_" + tag] = air / gamma * beta
    vec = np.zeros(len(_C_NAMES))
    for name, i in C.items():
        vec[i] = c[name]
    return vec


def tank_port_depth_py(s, start, dpt):
    """Eq 2.4: the tank port's opening depth at spool position s (tank_port.rs)."""
    d = (s - start) * dpt
    return d if d > 0.0 else 0.0


def lock_port_area_py(u, d, w, n):
    """Eq 2.8 from the hole diameter (lock_port.rs `lock_port_area` halves it itself)."""
    return lock_port_area(u, 0.5 * d, d, w, n)


# ---------------------------------------------------------------------------------------------
# The component laws (valve.rs, lock_port.rs)
# ---------------------------------------------------------------------------------------------


@njit(inline="always")
def circular_segment(r, h):
    """Eqs 2.6 and 2.8: area of a circle of radius r cut at depth h (valve.rs)."""
    if h <= 0.0:
        return 0.0
    if h >= 2.0 * r:
        return math.pi * r * r
    return r * r * fd_acos(1.0 - h / r) - (r - h) * math.sqrt((2.0 * r - h) * h)


@njit(inline="always")
def lock_port_area(u, r, d, w, n):
    """Eq 2.8: the sleeve holes' open area at travel u past the unlock point (lock_port.rs)."""
    if u <= 0.0:
        return 0.0
    lead = u if u < d else d
    trail = u - w
    open_ = circular_segment(r, lead) - circular_segment(r, trail)
    return n * open_ if open_ > 0.0 else 0.0


@njit(inline="always")
def signed_sqrt(x):
    """sqrt(|x|) sgn(x): the orifice law's root (math.rs; the laminar core is 0 for Euler)."""
    return math.sqrt(x) if x >= 0.0 else -math.sqrt(-x)


@njit(inline="always")
def series(a, b):
    """Eqs 2.16, 4.2: Cd*A of two orifices in series (orifice.rs)."""
    den = math.sqrt(a * a + b * b)
    return a * b / den if den > 0.0 else 0.0


@njit(inline="always")
def bulk_modulus(p, floor, beta, inv_beta, inv_gamma, p0, inv_p0, air, abg):
    """Eq 2.10 at max(p, floor), one exp of ln(P/P0)/gamma + (P0-P)/beta (fluid.rs)."""
    if not (p > floor):
        p = floor
    x = fd_exp(fd_ln(p * inv_p0) * inv_gamma + (p0 - p) * inv_beta)
    return beta * (x + air) / (abg / p + x)


@njit(inline="always")
def apply_stops(x, v, xmax):
    """Eqs 2.28, 2.35: clamp to [0, xmax], zero a velocity into a stop (body.rs)."""
    if x < 0.0:
        x = 0.0
    elif x > xmax:
        x = xmax
    if (v < 0.0 and x <= 0.0) or (v > 0.0 and x >= xmax):
        return x, 0.0, True
    return x, v, False


# ---------------------------------------------------------------------------------------------
# One period (euler.rs EulerRun::period + metrics.rs PeriodAccumulator::add)
# ---------------------------------------------------------------------------------------------

# The state layout (components/mod.rs): spool, p_switch, p_back, then each body's x and v
# in the system's order: the piston, the load check valve's disc, the tank check valve's disc.
N_STATE = 9
# Sums the period returns (indices into its `acc` array).
_A_NAMES = """
pump load load_via_back_cv valve_load_path valve_tank_port back_check_valves lock_port
piston_leakage viscous_friction piston_stops fluid_storage cavitation
pump_abs load_abs v_pump v_load v_back_load lock_cubed duration load_open_time
peak_s peak_b max_x hit_stop unlock_phase reseat_phase last_seat cavitation_steps steps error
tank_close load_open load_close tank_open open_load open_tank
""".split()
A = {name: i for i, name in enumerate(_A_NAMES)}
N_ACC = len(_A_NAMES)


@njit(cache=False)
def run_period(y, c, dt, n_steps, prev_load_open, prev_tank_open):
    """Step state `y` through one period of `n_steps` steps of `dt` from phase 0, as the Rust's
    EulerRun::period does, the valve's ports open or not in the step before as given; returns
    the end state and the period's sums (`A`). A non-finite state or a runaway pressure stops
    the period with acc[error] = 1 (model.rs `check`)."""
    # coefficients into locals (registers), once per period
    t_off = c[1]; t_off_td = c[2]; load_delay = c[3]; carry = c[4]
    stroke = c[5]; v_load = c[6]; v_tank = c[7]
    PT = c[8]; PL = c[9]; cd = c[10]; k_rho = c[11]; floor = c[12]; limit = c[13]
    lp_height = c[14]; lp_base = c[15]; ll_cda = c[16]; ll_crack = c[17]
    tp_start = c[18]; tp_dpt = c[19]; tp_radius = c[20]; tp_area_stroke = c[21]
    a_p = c[22]; aom_p = c[23]; rom_p = c[24]; pom_p = c[25]; fom_p = c[26]; travel_p = c[27]
    mass_p = c[28]; friction_p = c[29]; preload_p = c[30]; rate_p = c[31]
    aom_l = c[32]; rom_l = c[33]; pom_l = c[34]; fom_l = c[35]; travel_l = c[36]; pi_d_l = c[37]
    crack_l = c[38]
    aom_t = c[39]; rom_t = c[40]; pom_t = c[41]; fom_t = c[42]; travel_t = c[43]; pi_d_t = c[44]
    crack_t = c[45]
    g_leak = c[46]; front_land = c[47]; shim = c[48]; close_travel = c[49]; open_travel = c[50]
    rear_land = c[51]; half_rear = c[52]; min_len = c[53]
    unlock = c[54]; hole_r = c[55]; hole_d = c[56]; groove_w = c[57]; hole_n = c[58]
    max_disp = c[59]; lock_area_stop = c[60]; cda_in = c[61]
    base_s = c[62]; base_b = c[63]; q_pump = c[64]
    beta_s = c[65]; inv_beta_s = c[66]; inv_gamma_s = c[67]; p0_s = c[68]; inv_p0_s = c[69]
    air_s = c[70]; abg_s = c[71]
    beta_b = c[72]; inv_beta_b = c[73]; inv_gamma_b = c[74]; p0_b = c[75]; inv_p0_b = c[76]
    air_b = c[77]; abg_b = c[78]
    period = c[0]

    s = y[0]; ps = y[1]; pb = y[2]
    xp = y[3]; vp = y[4]; xl = y[5]; vl = y[6]; xt = y[7]; vt = y[8]

    # sums (metrics.rs PeriodAccumulator), tank-referenced energies
    e_pump = 0.0; e_load = 0.0; e_lvb = 0.0; e_vlp = 0.0; e_vtp = 0.0; e_bcv = 0.0
    e_lock = 0.0; e_leak = 0.0; e_vf = 0.0; e_stops = 0.0; fluid_storage = 0.0; cav_j = 0.0
    pump_abs = 0.0; load_abs = 0.0; vol_pump = 0.0; vol_load = 0.0; vol_back = 0.0
    lock_cubed = 0.0; duration = 0.0; load_open_time = 0.0
    peak_s = ps; peak_b = pb; max_x = xp; hit_stop = 0.0
    unlocked = False; unlock_phase = -1.0; reseat_phase = -1.0; last_seat = -1.0
    cav_steps = 0; error = 0.0
    # the valve events t1-t4 of Fig 4.1 (phases; -1: not seen)
    ev_tank_close = -1.0; ev_load_open = -1.0; ev_load_close = -1.0; ev_tank_open = -1.0
    gT = PT - PT  # the tank line's gauge pressure (Env::gauge): exactly 0
    gL = PL - PT
    steps = 0

    for i in range(n_steps):
        phase = float(i) * dt
        # 1. spool (Eq 4.3: valve.rs Schedule::motion, spool_step); 0 load, 1 hold, 2 tank
        if carry > 0.0 and phase < carry:
            motion = 1
        elif phase < load_delay:
            motion = 2
        elif phase < t_off:
            motion = 0
        elif phase < t_off_td:
            motion = 1
        else:
            motion = 2
        if motion == 0:
            s1 = s - v_load * dt
            if s1 <= 0.0:
                s1 = 0.0
        elif motion == 2:
            s1 = s + v_tank * dt
            if s1 >= stroke:
                s1 = stroke
        else:
            s1 = s
        # 2-3. areas (new spool, old bodies) and flows (old pressures), in the system's order
        # pump (TANK -> switch)
        f0 = q_pump
        # load path (switch -> LOAD), Eq 2.16
        open_l = lp_height - s1
        a_load = lp_base * open_l if open_l > 0.0 else 0.0
        dp = ps - (PL + ll_crack)
        cda = cd * a_load
        if dp > 0.0 and cda > 0.0:
            f1 = series(cda, ll_cda) * k_rho * math.sqrt(dp)
        else:
            f1 = 0.0
        # tank port (switch -> TANK), Eqs 2.4, 2.6, 2.14
        if s1 == stroke:
            a_tank = tp_area_stroke
        else:
            depth = (s1 - tp_start) * tp_dpt
            if not (depth > 0.0):
                depth = 0.0
            a_tank = circular_segment(tp_radius, depth)
        f2 = cd * a_tank * k_rho * signed_sqrt(ps - PT)
        # tank check valve (TANK -> back), Eqs 2.7, 2.17-2.18
        f3 = cd * (pi_d_t * xt) * k_rho * signed_sqrt(PT - pb - crack_t)
        # front leakage (switch -> back), Eqs 2.21, 2.23
        if xp < shim:
            lf = front_land - shim + xp
        elif xp < close_travel + shim:
            lf = front_land
        else:
            lf = front_land + close_travel + shim - xp
        if not (lf > min_len):
            lf = min_len
        f4 = g_leak * (ps - pb) / lf
        # load check valve (back -> LOAD)
        f5 = cd * (pi_d_l * xl) * k_rho * signed_sqrt(pb - PL - crack_l)
        # lock port (back -> TANK), Eqs 2.8, 4.2
        if xp == max_disp:
            a_lock = lock_area_stop
        else:
            a_lock = lock_port_area(xp - unlock, hole_r, hole_d, groove_w, hole_n)
        f6 = series(cda_in, cd * a_lock) * k_rho * signed_sqrt(pb - PT)
        # back leakage (back -> TANK), Eqs 2.22, 2.24
        if xp < half_rear + shim:
            right = half_rear - shim + xp
        else:
            right = rear_land
        if not (right > min_len):
            right = min_len
        if xp < open_travel + shim:
            left = open_travel + shim - xp
            if not (left > min_len):
                left = min_len
            f7 = g_leak * (pb - PT) * (left + right) / (right * left)
        else:
            f7 = g_leak * (pb - PT) / right
        # 4. bodies from the old state (Eqs 2.25-2.35): v += a dt, x += v dt, stops
        a = (ps - pb) * aom_p - rom_p * xp - pom_p - fom_p * vp
        v1p = vp + a * dt
        x1p, v1p, stop_p = apply_stops(xp + v1p * dt, v1p, travel_p)
        stop_energy = 0.0
        if stop_p:
            stop_energy += 0.5 * mass_p * vp * vp
        a = (pb - PL) * aom_l - rom_l * xl - pom_l - fom_l * vl
        v1l = vl + a * dt
        x1l, v1l, _ = apply_stops(xl + v1l * dt, v1l, travel_l)
        a = (PT - pb) * aom_t - rom_t * xt - pom_t - fom_t * vt
        v1t = vt + a * dt
        x1t, v1t, _ = apply_stops(xt + v1t * dt, v1t, travel_t)
        # 5. bulk moduli (old pressures), volumes (new positions), net inflows (new velocity)
        b_s = bulk_modulus(ps, floor, beta_s, inv_beta_s, inv_gamma_s, p0_s, inv_p0_s, air_s, abg_s)
        b_b = bulk_modulus(pb, floor, beta_b, inv_beta_b, inv_gamma_b, p0_b, inv_p0_b, air_b, abg_b)
        vol_s = base_s + a_p * x1p
        vol_b = base_b + a_p * (travel_p - x1p)
        qd = a_p * v1p
        q_s = f0 - f1 - f2 - f4 - qd
        q_b = f3 + f4 - f5 - f6 - f7 + qd
        dp_s = b_s / vol_s * q_s * dt
        dp_b = b_b / vol_b * q_b * dt
        comp_s = vol_s / b_s
        comp_b = vol_b / b_b
        p1s = ps + dp_s
        p1b = pb + dp_b
        clamped = p1s < floor or p1b < floor
        if p1s < floor:
            p1s = floor
        if p1b < floor:
            p1b = floor
        # model.rs check: a non-finite state or a runaway pressure ends the run
        if not (math.isfinite(s1) and math.isfinite(p1s) and math.isfinite(p1b) and math.isfinite(x1p)
                and math.isfinite(v1p) and math.isfinite(x1l) and math.isfinite(v1l)
                and math.isfinite(x1t) and math.isfinite(v1t)) or p1s > limit or p1b > limit:
            error = 1.0
            break
        # the period's sums (metrics.rs PeriodAccumulator::add): each line's power at the step's
        # start (old pressures, the step's flows), times dt
        pump_abs += (ps * f0) * dt
        vol_pump += f0 * dt
        e_pump += ((ps - PT) * f0) * dt
        e_vlp += (((ps - PT) - gL) * f1) * dt
        e_load += (gL * f1) * dt
        load_abs += (PL * f1) * dt
        vol_load += f1 * dt
        e_vtp += (((ps - PT) - gT) * f2) * dt
        e_bcv += ((gT - (pb - PT)) * f3 + ((pb - PT) - gL) * f5) * dt
        e_leak += (((ps - PT) - (pb - PT)) * f4 + ((pb - PT) - gT) * f7) * dt
        e_lvb += (gL * f5) * dt
        vol_back += f5 * dt
        e_lock += (((pb - PT) - gT) * f6) * dt
        lock_cubed += abs(f6 * f6 * f6) * dt
        e_vf += (friction_p * vp * v1p) * dt
        # (the Rust adds this line's per-step power, 0, times dt first: no bit changes)
        e_stops += stop_energy
        pn_s = ps - PT
        pn_b = pb - PT
        d_s = p1s - ps
        d_b = p1b - pb
        fluid_storage += pn_s * comp_s * d_s + pn_b * comp_b * d_b
        cav_j += pn_s * comp_s * (dp_s - d_s) + pn_b * comp_b * (dp_b - d_b)
        # duties, peaks, the piston's travel, unlock and reseat (metrics.rs `track`)
        duration += dt
        steps += 1
        load_open = a_load > 0.0
        tank_open = a_tank > 0.0
        if load_open:
            load_open_time += dt
        ph = float(i + 1) * dt if i + 1 < n_steps else period
        if prev_tank_open and not tank_open and ev_tank_close < 0.0:
            ev_tank_close = ph
        if not prev_load_open and load_open and ev_load_open < 0.0:
            ev_load_open = ph
        if prev_load_open and not load_open and ev_load_close < 0.0:
            ev_load_close = ph
        if not prev_tank_open and tank_open and ev_tank_open < 0.0:
            ev_tank_open = ph
        prev_load_open = load_open
        prev_tank_open = tank_open
        if p1s > peak_s:
            peak_s = p1s
        if p1b > peak_b:
            peak_b = p1b
        if x1p > max_x:
            max_x = x1p
        if x1p >= travel_p:
            hit_stop = 1.0
        if not unlocked and xp < unlock and x1p >= unlock:
            unlocked = True
            unlock_phase = ph
        if xp > 0.0 and x1p <= 0.0:
            last_seat = ph
            if unlocked and reseat_phase < 0.0:
                reseat_phase = ph
        if clamped:
            cav_steps += 1
        # the step's end state is the next step's start
        s = s1; ps = p1s; pb = p1b
        xp = x1p; vp = v1p; xl = x1l; vl = v1l; xt = x1t; vt = v1t

    out = np.empty(N_STATE)
    out[0] = s; out[1] = ps; out[2] = pb; out[3] = xp; out[4] = vp
    out[5] = xl; out[6] = vl; out[7] = xt; out[8] = vt
    acc = np.zeros(N_ACC)
    acc[0] = e_pump; acc[1] = e_load; acc[2] = e_lvb; acc[3] = e_vlp; acc[4] = e_vtp
    acc[5] = e_bcv; acc[6] = e_lock; acc[7] = e_leak; acc[8] = e_vf; acc[9] = e_stops
    acc[10] = fluid_storage; acc[11] = cav_j; acc[12] = pump_abs; acc[13] = load_abs
    acc[14] = vol_pump; acc[15] = vol_load; acc[16] = vol_back; acc[17] = lock_cubed
    acc[18] = duration; acc[19] = load_open_time; acc[20] = peak_s; acc[21] = peak_b
    acc[22] = max_x; acc[23] = hit_stop; acc[24] = unlock_phase; acc[25] = reseat_phase
    acc[26] = last_seat; acc[27] = cav_steps; acc[28] = steps; acc[29] = error
    acc[30] = ev_tank_close; acc[31] = ev_load_open; acc[32] = ev_load_close; acc[33] = ev_tank_open
    acc[34] = 1.0 if prev_load_open else 0.0; acc[35] = 1.0 if prev_tank_open else 0.0
    return out, acc


# ---------------------------------------------------------------------------------------------
# Period reports, the steady-state rule and the step check
# ---------------------------------------------------------------------------------------------


def mechanical_energy(c: np.ndarray, y: np.ndarray) -> float:
    """The piston's kinetic and spring energy (metrics.rs `mechanical_energy`, body.rs); the
    discs are not in the ledger."""
    m, pre, k = c[C["mass_p"]], c[C["preload_p"]], c[C["rate_p"]]
    x, v = y[3], y[4]
    return 0.0 + (0.5 * m * v * v + pre * x + 0.5 * k * x * x)


def finish(c: np.ndarray, y_start: np.ndarray, y_end: np.ndarray, acc: np.ndarray) -> dict:
    """The period's report (metrics.rs PeriodAccumulator::finish): efficiency Eq 4.1
    (tank-referenced load-path energy over pump energy), flow duty (load-path volume over pump
    volume), the ledger's stored change and closure error, and the events."""
    g = {k: float(acc[i]) for k, i in A.items()}

    def ratio(a, b):
        return a / b if b != 0.0 else 0.0

    stored = g["fluid_storage"] + mechanical_energy(c, y_end) - mechanical_energy(c, y_start)
    closure = g["pump"] - (
        g["load"] + g["load_via_back_cv"] + g["valve_load_path"] + g["valve_tank_port"]
        + g["back_check_valves"] + g["lock_port"] + g["piston_leakage"] + g["viscous_friction"]
        + g["piston_stops"] + 0.0 + 0.0 + 0.0 + stored + g["cavitation"]
    )
    return {
        "efficiency": ratio(g["load"], g["pump"]),
        "efficiency_absolute": ratio(g["load_abs"], g["pump_abs"]),
        "flow_duty": ratio(g["v_load"], g["v_pump"]),
        "control_valve_duty": ratio(g["load_open_time"], g["duration"]),
        "energy_pump_j": g["pump"],
        "energy_load_j": g["load"],
        "stored_change_j": stored,
        "closure_error_j": closure,
        "peak_switch_pressure_pa": g["peak_s"],
        "peak_back_pressure_pa": g["peak_b"],
        "max_piston_displacement_m": g["max_x"],
        "unlock_time_s": g["unlock_phase"] if g["unlock_phase"] >= 0.0 else None,
        "reseat_time_s": (g["reseat_phase"] if g["unlock_phase"] >= 0.0 else g["last_seat"]),
        "cavitation_steps": int(g["cavitation_steps"]),
        "period_steps": int(g["steps"]),
        "error": g["error"] != 0.0,
        "valve_events": {k + "_s": (g[k] if g[k] >= 0.0 else None)
                         for k in ("tank_close", "load_open", "load_close", "tank_open")},
        "open": (g["open_load"] != 0.0, g["open_tank"] != 0.0),
    }


def nominal_scales(c: np.ndarray) -> np.ndarray:
    """model.rs `nominal_scales`: the spool's stroke, the load pressure for every pressure, each
    body's travel and travel per millisecond."""
    ms = 1e-3
    tp, tl, tt = c[C["travel_p"]], c[C["travel_l"]], c[C["travel_t"]]
    return np.array([c[C["stroke"]], c[C["p_load"]], c[C["p_load"]], tp, tp / ms, tl, tl / ms, tt, tt / ms])


def steady(c, p, start, end, rep, prev) -> bool:
    """steady.rs `judge`: every state component's change over the period under
    `steady_state_tolerance` of its scale, the stored-energy change under
    `steady_energy_tolerance` of the pump energy, and efficiency and flow duty within
    `steady_tolerance` of the previous period's (the first period is never steady)."""
    scales = nominal_scales(c)
    worst = 0.0
    for x0, x1, s in zip(start, end, scales):
        d = abs(x1 - x0) / s
        if not (d <= worst):  # validity.rs `exceeds`: NaN is the worst
            worst = d
    pump, stored = rep["energy_pump_j"], rep["stored_change_j"]
    if pump != 0.0:
        e = abs(stored / pump)
    else:
        e = 0.0 if stored == 0.0 else math.inf
    de = abs(rep["efficiency"] - prev["efficiency"]) if prev else math.inf
    df = abs(rep["flow_duty"] - prev["flow_duty"]) if prev else math.inf
    rep["steady_state"] = {"state": worst, "stored_energy": e, "efficiency": de, "flow_duty": df}
    return (worst < p["steady_state_tolerance"] and e < p["steady_energy_tolerance"]
            and de < p["steady_tolerance"] and df < p["steady_tolerance"])


def steps_per_period(period: float, dt: float) -> int:
    """euler.rs `Clock::new`: a period must be a whole number N of steps (to 1e-9), so each
    period is exactly N steps from phase 0 (the only clock this reference implements)."""
    r = period / dt
    n = math.floor(r + 0.5)
    if not (n >= 1 and abs(r - n) <= 1e-9 * n):
        sys.exit(f"period {period} s is not a whole number of steps of {dt} s: not covered")
    return int(n)


def initial_state(c: np.ndarray) -> np.ndarray:
    """model.rs `initial_state`: spool at tank, every pressure at tank, bodies seated at rest."""
    y = np.zeros(N_STATE)
    y[0] = c[C["stroke"]]
    y[1] = y[2] = c[C["p_tank"]]
    return y


def ports_open(c: np.ndarray, y: np.ndarray) -> tuple[bool, bool]:
    """model.rs `ports_open` of the state's areas: whether the valve's load and tank ports are
    open (a run starts with these as the step before its first)."""
    s = y[0]
    open_l = c[C["lp_height"]] - s
    a_load = c[C["lp_base"]] * open_l if open_l > 0.0 else 0.0
    if s == c[C["stroke"]]:
        a_tank = c[C["tp_area_stroke"]]
    else:
        a_tank = circular_segment(c[C["tp_radius"]], tank_port_depth_py(s, c[C["tp_start"]], c[C["tp_dpt"]]))
    return a_load > 0.0, a_tank > 0.0


def simulate(p: dict, c: np.ndarray, check: bool = True, on_period=None) -> dict:
    """periodic.rs `run_periods` with the Euler stepper, then (with `check`) euler.rs
    `euler_step_error`. Returns the last period's report with the run's counts and walls."""
    dt = p["time_step_s"]
    n = steps_per_period(p["period_s"], dt)
    max_periods = int(p["max_periods"])
    y = initial_state(c)
    open_ = ports_open(c, y)
    prev = None
    t0 = time.perf_counter()
    for k in range(max_periods):
        start = y
        y, acc = run_period(start, c, dt, n, open_[0], open_[1])
        rep = finish(c, start, y, acc)
        open_ = rep["open"]
        if rep["error"]:
            sys.exit(f"period {k + 1}: non-finite state or runaway pressure")
        done = steady(c, p, start, y, rep, prev)
        rep["periods_simulated"] = k + 1
        rep["steady_state_reached"] = done
        if on_period:
            on_period(k + 1, rep)
        if done or k + 1 >= max_periods:
            break
        prev = rep
    rep["wall_periods_s"] = time.perf_counter() - t0
    rep["steps"] = rep["periods_simulated"] * n
    rep["euler_step_error"] = None
    rep["check_steps"] = 0
    if check:
        t1 = time.perf_counter()
        n2 = steps_per_period(p["period_s"], 2.0 * dt)
        # a new run (euler.rs EulerRun::new): the ports' state before it from its start state
        o = ports_open(c, start)
        y2, acc2 = run_period(start, c, 2.0 * dt, n2, o[0], o[1])
        coarse = finish(c, start, y2, acc2)
        if coarse["error"]:
            rep["euler_step_error"] = math.inf
        else:
            e = abs(coarse["efficiency"] - rep["efficiency"])
            f = abs(coarse["flow_duty"] - rep["flow_duty"])
            rep["euler_step_error"] = math.nan if (e != e or f != f) else max(e, f)
        rep["check_steps"] = n2
        rep["wall_check_s"] = time.perf_counter() - t1
    return rep


def warm_up(c: np.ndarray) -> float:
    """Compile the jitted period (one tiny call); its wall, s."""
    t0 = time.perf_counter()
    run_period(initial_state(c), c, 1e-6, 2, False, True)
    return time.perf_counter() - t0


# ---------------------------------------------------------------------------------------------
# The Rust binary, for the side-by-side figures
# ---------------------------------------------------------------------------------------------


def rust_case(binary: str, preset: str, workdir: str, sets=()) -> str:
    """Resolve a preset (with `--set` overrides) with the Rust binary: it writes every key to
    DIR/case.toml."""
    cmd = [binary, "simulate", preset, "--out", workdir, "--sample-interval-us", "1000"]
    for s in sets:
        cmd += ["--set", s]
    # a run that ends invalid (e.g. not steady at the cap) exits nonzero but writes its case
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    path = os.path.join(workdir, "case.toml")
    if not os.path.exists(path):
        sys.exit(f"{' '.join(cmd)} wrote no case.toml")
    return path


def rust_json(binary: str, preset: str, *sets: str) -> dict:
    cmd = [binary, "simulate", preset, "--json"]
    for s in sets:
        cmd += ["--set", s]
    # a capped run that is not steady exits nonzero (the report is then not valid as a
    # result) but still prints its report, which is all the comparison needs
    out = subprocess.run(cmd, capture_output=True, text=True)
    try:
        return json.loads(out.stdout)
    except json.JSONDecodeError:
        sys.exit(f"{' '.join(cmd)} failed ({out.returncode}): {out.stderr.strip()}")


def compare(binary: str, preset: str, p: dict, c: np.ndarray, sets=()) -> float:
    """Per period, efficiency and flow duty (percent) next to the Rust binary's. The CLI reports
    the last period only, so period N is the run capped at `max_periods = N` (N >= 2, the key's
    minimum); period 1 is checked through period 2's steady-state test, which reports
    |efficiency_2 - efficiency_1| and |flow duty_2 - flow duty_1|. The step check's
    estimate of each capped run is compared too. Returns the largest |diff| in points."""
    reps = {}
    simulate(p, c, check=False, on_period=lambda k, r: reps.__setitem__(k, dict(r)))
    last = max(reps)
    worst = 0.0
    print(f"{'period':>6} {'eff numba %':>20} {'eff rust %':>20} {'|diff| pts':>10} "
          f"{'flow duty numba %':>20} {'flow duty rust %':>20} {'|diff| pts':>10} {'step error: numba / rust':>26}")
    for k in range(1, last + 1):
        ours = reps[k]
        if k == 1:
            r2 = rust_json(binary, preset, *sets, "max_periods=2")
            de = abs(abs(reps[2]["efficiency"] - ours["efficiency"]) - r2["steady_state"]["efficiency"]["value"])
            df = abs(abs(reps[2]["flow_duty"] - ours["flow_duty"]) - r2["steady_state"]["flow_duty"]["value"])
            worst = max(worst, 100 * de, 100 * df)
            print(f"{1:>6} {100 * ours['efficiency']:>20.15f} {'(via period 2)':>20} {100 * de:>10.2e} "
                  f"{100 * ours['flow_duty']:>20.15f} {'(via period 2)':>20} {100 * df:>10.2e}")
            continue
        r = rust_json(binary, preset, *sets, f"max_periods={k}")
        assert r["periods_simulated"] == k, (k, r["periods_simulated"])
        # the reported period's check, from its start state (as the Rust does for run k)
        start_rep = simulate(dict(p, max_periods=float(k)), c, check=True)
        de = abs(ours["efficiency"] - r["efficiency"])
        df = abs(ours["flow_duty"] - r["flow_duty"])
        worst = max(worst, 100 * de, 100 * df)
        print(f"{k:>6} {100 * ours['efficiency']:>20.15f} {100 * r['efficiency']:>20.15f} {100 * de:>10.2e} "
              f"{100 * ours['flow_duty']:>20.15f} {100 * r['flow_duty']:>20.15f} {100 * df:>10.2e} "
              f"{start_rep['euler_step_error']:>12.6e} / {r['euler_step_error']:.6e}"
              + (" (same bits)" if start_rep["euler_step_error"] == r["euler_step_error"] else ""))
        for crit in ("state", "stored_energy", "efficiency", "flow_duty"):
            a, b = ours["steady_state"][crit], r["steady_state"][crit]["value"]
            if a != b:
                print(f"       steady-state criterion {crit}: numba {a!r}, rust {b!r}")
    final = rust_json(binary, preset, *sets)
    print(f"steady state: numba after {last} periods, Rust after {final['periods_simulated']} "
          f"(reached: {reps[last].get('steady_state_reached', 'n/a')} / {final['steady_state_reached']})")
    for key in ("efficiency_absolute", "control_valve_duty", "peak_switch_pressure_pa", "peak_back_pressure_pa",
                "max_piston_displacement_m", "unlock_time_s", "reseat_time_s", "energy_pump_j", "energy_load_j",
                "cavitation_steps", "valve_events"):
        a, b = reps[last][key], final[key]
        same = "same bits" if a == b else f"diff {abs(a - b):.3e}"
        print(f"  {key:<28} numba {a!r:<24} rust {b!r:<24} {same}")
    a, b = float(reps[last]["closure_error_j"]), final["ledger"]["closure_error_j"]
    print(f"  {'ledger closure_error_j':<28} numba {a!r:<24} rust {b!r:<24} {'same bits' if a == b else f'diff {abs(a - b):.3e}'}")
    print(f"max |diff| per period, efficiency and flow duty: {worst:.3e} percentage points")
    return worst


def numba_version() -> str:
    import numba

    return numba.__version__


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", help="a resolved case.toml (default: resolve --preset with --binary)")
    ap.add_argument("--preset", default="presets/baseline.toml")
    ap.add_argument("--binary", default="target/release/softswitch", help="the Rust CLI")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a preset key, as the Rust CLI's --set (repeatable)")
    ap.add_argument("--no-check", action="store_true", help="leave out the step check (the rerun at twice the step)")
    ap.add_argument("--compare", action="store_true",
                    help="print every period's efficiency and flow duty next to the Rust binary's")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        case = a.case or rust_case(a.binary, a.preset, tmp, a.set)
        p = load_case(case)
    c = coefficients(p)
    jit = warm_up(c)
    print(f"JIT warm-up (compile): {jit:.2f} s")
    if a.compare:
        if a.case:
            sys.exit("--compare resolves the case itself: give --preset (and --set), not --case")
        compare(a.binary, a.preset, p, c, a.set)
        return 0
    rep = simulate(p, c, check=not a.no_check)
    k = rep["periods_simulated"]
    print(f"periods simulated: {k} (steady: {rep['steady_state_reached']})")
    print(f"efficiency (Eq 4.1): {100 * rep['efficiency']:.12f} %")
    print(f"flow duty:           {100 * rep['flow_duty']:.12f} %")
    if rep["euler_step_error"] is not None:
        print(f"step error estimate (rerun at 2 dt): {rep['euler_step_error']:.6e} ({rep['check_steps']} check steps)")
    print(f"wall: periods {rep['wall_periods_s']:.3f} s ({1e3 * rep['wall_periods_s'] / k:.2f} ms per period)"
          + (f", check {rep['wall_check_s']:.3f} s" if "wall_check_s" in rep else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
