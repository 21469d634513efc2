//! The two pressure equations: switched volume (Eq 2.12) and back volume (Eq 2.13).

/// Eq 2.12: net inflow to the switched volume, Q_pump - Q_HSV,l - Q_HSV,t - Q_leak,f - A_p v_p.
#[inline]
pub fn switch_net_inflow(q_pump: f64, q_load: f64, q_tank: f64, q_leak_front: f64, a_p: f64, v_p: f64) -> f64 {
    q_pump - q_load - q_tank - q_leak_front - a_p * v_p
}

/// Eq 2.13: net inflow to the back volume, Q_t + Q_leak,f - Q_l - Q_lock - Q_leak,b + A_p v_p.
#[inline]
pub fn back_net_inflow(
    q_tank_cv: f64,
    q_leak_front: f64,
    q_load_cv: f64,
    q_lock: f64,
    q_leak_back: f64,
    a_p: f64,
    v_p: f64,
) -> f64 {
    q_tank_cv + q_leak_front - q_load_cv - q_lock - q_leak_back + a_p * v_p
}

/// Eq 2.12's volume: V_switch + A_p x_p.
#[inline]
pub fn switch_volume(v_switch: f64, a_p: f64, x_p: f64) -> f64 {
    v_switch + a_p * x_p
}

/// Eq 2.13's volume: V_dead + A_p (x_p,max - x_p) (model-notes).
#[inline]
pub fn back_volume(v_dead: f64, a_p: f64, x_max: f64, x_p: f64) -> f64 {
    v_dead + a_p * (x_max - x_p)
}

/// Eqs 2.9 and 2.11 combined: dP/dt = beta_e / V * Q_net.
#[inline]
pub fn rate(beta_e: f64, volume: f64, q_net: f64) -> f64 {
    beta_e / volume * q_net
}
