//! `cosim run --accuracy TOL` (issue 10, item 4): the cheapest measured setting of the default
//! coupled system (Circulation0D + Artery1D, default parameters) whose last beat's mid-length
//! waveforms are within TOL of the periodic steady state (max |error| / peak-to-peak of p_mid and
//! R_mid; ten times TOL for u_mid and Q_u), from the work-precision measurements
//! (`cargo bench --bench work_precision`, docs/results.md "Time to a stated accuracy").
//!
//! A setting is the segment's grid and internal stepping, the communication step and the
//! algorithm, and the periodic-state search: the run first goes to its periodic state
//! (`--periodic`, plain beats, until the estimated distance of p_mid and R_mid to their periodic
//! state is below TOL/3), then records its beats. The error budget: the setting's measured
//! discretisation error (each run periodic to an estimated 1e-5, against a reference at
//! n = 1600, dt = 2.5e-5 s, periodic to an estimated 6e-6) plus the periodic search's TOL/3 must be
//! within TOL for p_mid and R_mid, and within 10 TOL for u_mid and Q_u, whose distance to the
//! periodic state is taken as 3 TOL when that of p_mid and R_mid is TOL/3 (their beat-to-beat
//! changes are 6-9 times larger, n = 100, beats 10-20). The bench's `--accuracy` rows check the
//! whole chain against the reference.

/// One measured setting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setting {
    /// the segment's cells
    pub n_cells: i64,
    /// the segment's largest internal step and the communication step (s)
    pub dt_max: f64,
    pub step: f64,
    /// the segment's relative tolerance (0: fixed internal steps of dt_max)
    pub rtol: f64,
    /// measured discretisation error of p_mid, R_mid, u_mid, Q_u (max |error| / peak-to-peak)
    pub error: [f64; 4],
    /// measured wall time a beat (s) on the 2-core machine of the measurements
    pub wall_per_beat: f64,
}

/// The measured settings, cheapest first (`cargo bench --bench work_precision` with
/// WP_PERIODIC=1e-5, 2026-12-15; docs/results.md).
pub const SETTINGS: &[Setting] = &[
    Setting { n_cells: 50, dt_max: 8e-4, step: 8e-4, rtol: 0.0, error: [4.0e-4, 3.8e-4, 3.9e-3, 2.7e-3], wall_per_beat: 0.009 },
    Setting { n_cells: 50, dt_max: 4e-4, step: 4e-4, rtol: 0.0, error: [1.8e-4, 1.8e-4, 1.7e-3, 1.2e-3], wall_per_beat: 0.014 },
    Setting { n_cells: 50, dt_max: 2e-4, step: 2e-4, rtol: 0.0, error: [1.0e-4, 9.8e-5, 9.7e-4, 7.4e-4], wall_per_beat: 0.023 },
    Setting { n_cells: 100, dt_max: 2e-4, step: 2e-4, rtol: 0.0, error: [4.4e-5, 4.3e-5, 4.3e-4, 3.6e-4], wall_per_beat: 0.045 },
    Setting { n_cells: 200, dt_max: 2e-4, step: 2e-4, rtol: 0.0, error: [3.1e-5, 3.1e-5, 3.1e-4, 2.6e-4], wall_per_beat: 0.063 },
    Setting { n_cells: 200, dt_max: 1e-4, step: 1e-4, rtol: 0.0, error: [1.0e-5, 1.1e-5, 1.0e-4, 8.9e-5], wall_per_beat: 0.106 },
];

/// The smallest TOL `--accuracy` accepts: below it the reference (periodic to an estimated 6e-6,
/// its own discretisation error not measured) cannot tell the settings apart.
pub const SMALLEST: f64 = 3e-5;

/// The share of TOL given to the periodic-state search (its tolerance on p_mid and R_mid).
pub const PERIODIC_SHARE: f64 = 1.0 / 3.0;
/// The estimated distance of u_mid and Q_u to their periodic state, in units of TOL, when that of
/// p_mid and R_mid is TOL/3.
const VELOCITY_PERIODIC: f64 = 3.0;

impl Setting {
    /// Does the setting meet TOL (with the periodic search's share)?
    pub fn meets(&self, tol: f64) -> bool {
        let p = tol * PERIODIC_SHARE;
        self.error[0] + p <= tol
            && self.error[1] + p <= tol
            && self.error[2] + VELOCITY_PERIODIC * tol <= 10.0 * tol
            && self.error[3] + VELOCITY_PERIODIC * tol <= 10.0 * tol
    }

    /// The measured accuracy of p_mid and R_mid of a run with this setting and TOL.
    pub fn expected(&self, tol: f64) -> [f64; 4] {
        let p = tol * PERIODIC_SHARE;
        [self.error[0] + p, self.error[1] + p, self.error[2] + VELOCITY_PERIODIC * tol, self.error[3] + VELOCITY_PERIODIC * tol]
    }
}

/// The cheapest measured setting that meets `tol`, or an error that says why there is none.
pub fn choose(tol: f64) -> Result<Setting, String> {
    if !(tol.is_finite() && tol > 0.0) {
        return Err(format!("--accuracy {tol}: must be a positive number"));
    }
    if tol < SMALLEST {
        return Err(format!(
            "--accuracy {tol:e}: below the smallest measured accuracy {SMALLEST:e} (the work-precision reference, n = 1600, dt = 2.5e-5 s, is periodic to an estimated 6e-6 and cannot tell settings apart below it); choose the grid yourself (--set artery.n_cells=..., --set artery.dt_max=..., --step, --periodic)"
        ));
    }
    SETTINGS.iter().find(|s| s.meets(tol)).copied().ok_or_else(|| format!("--accuracy {tol:e}: no measured setting meets it"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chosen_setting_meets_the_accuracy_and_is_the_cheapest_that_does() {
        for tol in [1e-1, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5] {
            let s = choose(tol).unwrap();
            let e = s.expected(tol);
            assert!(e[0] <= tol && e[1] <= tol && e[2] <= 10.0 * tol && e[3] <= 10.0 * tol, "{tol}: {s:?}");
            for cheaper in SETTINGS.iter().filter(|c| c.wall_per_beat < s.wall_per_beat) {
                assert!(!cheaper.meets(tol), "{tol}: {cheaper:?} is cheaper and meets it");
            }
        }
        // the paper's default resolution is not needed for 1e-3
        assert_eq!(choose(1e-3).unwrap().n_cells, 50);
    }

    #[test]
    fn bad_accuracies_are_refused_naming_why() {
        for bad in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
            assert!(choose(bad).unwrap_err().contains("must be a positive number"));
        }
        assert!(choose(1e-5).unwrap_err().contains("below the smallest measured accuracy"));
    }

    #[test]
    fn the_table_is_ordered_by_cost() {
        assert!(SETTINGS.windows(2).all(|w| w[0].wall_per_beat <= w[1].wall_per_beat));
    }
}
