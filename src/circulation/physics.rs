//! Physics of the closed loop: pure functions of (parameters, time, state). The equations are
//! ../shared/DESIGN.md section 3 (the corrected (4.1)), the ventricle law (4.3)-(4.4) and the coupled lines
//! (5.1)-(5.2). Nothing here knows about time stepping.

use super::CirculationParams;

/// Number of states x1..x12.
pub const N: usize = 12;
/// State vector in the paper's numbering (`x[0]` = x1).
pub type State = [f64; N];

/// Valve order used everywhere: aortic (z1), tricuspid (z2), pulmonary (z3), mitral (z4).
pub const VALVE_NAMES: [&str; 4] = ["aortic", "tricuspid", "pulmonary", "mitral"];

/// Where in the beat a time lies: which phase and the local time t' within the beat.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phase {
    /// true in systole, t' in [0, t_s); false in diastole, t' in [t_s, t_c).
    pub systole: bool,
    /// Start of the current beat (a multiple of t_c).
    pub beat_start: f64,
}

/// Activation a(t) of (4.4) at local time `tau` = t' = t - beat_start, on the given branch. The
/// branch is passed explicitly so that a whole integration step uses one smooth branch.
#[inline]
pub fn activation(p: &CirculationParams, systole: bool, tau: f64) -> f64 {
    if systole { 0.5 * (1.0 - (2.0 * std::f64::consts::PI * tau / p.t_s).cos()) } else { 0.0 }
}

/// Phase of an arbitrary time t (t' = t mod t_c, systole if t' < t_s).
pub fn phase_of(p: &CirculationParams, t: f64) -> Phase {
    let n = (t / p.t_c).floor();
    let beat_start = n * p.t_c;
    let tau = t - beat_start;
    Phase { systole: tau < p.t_s, beat_start }
}

/// Isovolumic ventricular pressures (P_l, P_r): P_v = U0_v a + (Ed_v + Es_v a)(V_v - V0_v).
#[inline]
pub fn isovolumic_pressures(p: &CirculationParams, a: f64, x: &State) -> (f64, f64) {
    let pl = p.u0_l * a + (p.ed_l + p.es_l * a) * (x[11] - p.v0_l);
    let pr = p.u0_r * a + (p.ed_r + p.es_r * a) * (x[5] - p.v0_r);
    (pl, pr)
}

/// Valve pressure differences z1..z4 (positive means the valve is pushed open):
/// z1 = P_l - x1 (aortic), z2 = x5 - P_r (tricuspid), z3 = P_r - x7 (pulmonary), z4 = x11 - P_l
/// (mitral).
#[inline]
pub fn valve_drives(p: &CirculationParams, a: f64, x: &State) -> [f64; 4] {
    let (pl, pr) = isovolumic_pressures(p, a, x);
    [pl - x[0], x[4] - pr, pr - x[6], x[10] - pl]
}

/// Valve states from the drives, (4.2): s_i = 1 if z_i > 0 else 0.
#[inline]
pub fn valve_states(z: &[f64; 4]) -> [bool; 4] {
    [z[0] > 0.0, z[1] > 0.0, z[2] > 0.0, z[3] > 0.0]
}

/// Resistances seen by the valve flows: R_l + R1, R4, R_r + R5, R8.
#[inline]
pub fn valve_resistances(p: &CirculationParams) -> [f64; 4] {
    [p.r_l + p.r1, p.r4, p.r_r + p.r5, p.r8]
}

/// Right-hand side of the corrected (4.1) with the valve states `s` frozen (so that it is smooth
/// within an integration step) and, in coupled mode, the C2 and L2 lines replaced by (5.1)-(5.2).
/// Returns dx/dt and the rate of the exchanged volume (q_u - x4, zero standalone).
///
/// `coupling` = `Some((q_u, p_d))`: C2 x3' = x2 - q_u, L2 x4' = p_d - R3 x4 - x5.
#[inline]
pub fn rhs(p: &CirculationParams, a: f64, s: &[bool; 4], coupling: Option<(f64, f64)>, x: &State) -> (State, f64) {
    let z = valve_drives(p, a, x);
    let r = valve_resistances(p);
    let q = |i: usize| if s[i] { z[i] / r[i] } else { 0.0 };
    let (q_ao, q_tv, q_pv, q_mv) = (q(0), q(1), q(2), q(3));
    let (q_u, p_d) = coupling.unwrap_or((x[3], x[2]));
    let dx = [
        (q_ao - x[1]) / p.c1,
        (x[0] - p.r2 * x[1] - x[2]) / p.l1,
        (x[1] - q_u) / p.c2,
        (p_d - p.r3 * x[3] - x[4]) / p.l2,
        (x[3] - q_tv) / p.c3,
        q_tv - q_pv,
        (q_pv - x[7]) / p.c4,
        (x[6] - p.r6 * x[7] - x[8]) / p.l3,
        (x[7] - x[9]) / p.c5,
        (x[8] - p.r7 * x[9] - x[10]) / p.l4,
        (x[9] - q_mv) / p.c6,
        q_mv - q_ao,
    ];
    (dx, q_u - x[3])
}

/// The volume V_total = C1 x1 + C2 x3 + C3 x5 + C4 x7 + C5 x9 + C6 x11 + x6 + x12 (m^3), invariant
/// standalone.
#[inline]
pub fn total_volume(p: &CirculationParams, x: &State) -> f64 {
    p.c1 * x[0] + p.c2 * x[2] + p.c3 * x[4] + p.c4 * x[6] + p.c5 * x[8] + p.c6 * x[10] + x[5] + x[11]
}
