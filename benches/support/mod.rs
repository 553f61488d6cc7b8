//! Shared by the benches: time series (`coupling`, `work_precision`) and the thread's CPU time
//! (`artery_step`, `network`). Each bench uses a part.
#![allow(dead_code)]

/// Linear interpolation of the samples (t, y) at x, held constant outside them.
pub fn interp(t: &[f64], y: &[f64], x: f64) -> f64 {
    let i = t.partition_point(|&v| v < x);
    if i == 0 {
        return y[0];
    }
    if i >= t.len() {
        return y[t.len() - 1];
    }
    let w = (x - t[i - 1]) / (t[i] - t[i - 1]);
    y[i - 1] + w * (y[i] - y[i - 1])
}

/// On-CPU time of this thread (ns), the first field of /proc/thread-self/schedstat; None where absent.
pub fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}
