//! The cost of the Boileau 2015 cases (issue 11; docs/benchmark.md): wall and on-CPU time a period
//! of the committed network files (scripts/benchmark/networks/, the default grids of
//! scripts/benchmark/boileau.py), after the periodic state is reached, on one core (one thread).
//! `cargo bench --bench network` prints, per case: grid, dt, steps a period, junction evaluations
//! a step, and the time a period (median of 5 periods, least of them, on-CPU time).
//! Target of the issue: a CCA period in at most 15 ms of wall time (openBF's recorded cost).

use std::time::Instant;

use artery_cosim::network::Network;

mod support;
use support::cpu_ns;

fn main() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/benchmark/networks");
    println!("| case | cells | dt (s) | steps a period | evaluations a step | wall a period (ms), median | least | on-CPU a period (ms) |");
    println!("|---|---|---|---|---|---|---|---|");
    for case in ["cca", "uta", "aortic_bifurcation"] {
        let text = std::fs::read_to_string(root.join(format!("{case}.json"))).expect("network file");
        let mut net = Network::from_json(&text).expect("network");
        let period = net.spec.inflow.period().expect("periodic inflow");
        let per = (period / net.spec.dt).round() as usize;
        // to the periodic state (the published runs take 10-27 periods; these converge in 5-21)
        for _ in 0..25 * per {
            net.step().expect("step");
        }
        let (e0, s0) = (net.evals, net.steps);
        let mut walls = Vec::new();
        let mut cpus = Vec::new();
        for _ in 0..5 {
            let (t, c) = (Instant::now(), cpu_ns());
            for _ in 0..per {
                net.step().expect("step");
            }
            walls.push(t.elapsed().as_secs_f64() * 1e3);
            if let (Some(a), Some(b)) = (c, cpu_ns()) {
                cpus.push((b - a) as f64 * 1e-6);
            }
        }
        walls.sort_by(f64::total_cmp);
        cpus.sort_by(f64::total_cmp);
        let cells: Vec<String> = net.spec.vessels.iter().map(|v| v.n_cells.to_string()).collect();
        let evals = (net.evals - e0) as f64 / (net.steps - s0) as f64;
        let cpu = cpus.get(2).map(|c| format!("{c:.1}")).unwrap_or_else(|| "n/a".into());
        println!("| {case} | {} | {} | {per} | {evals:.2} | {:.1} | {:.1} | {cpu} |", cells.join(", "), net.spec.dt, walls[2], walls[0]);
    }
}
