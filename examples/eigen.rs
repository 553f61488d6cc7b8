//! Eigenvalues of the linearised semi-discrete segment (issue 14, docs/stability.md).
//!
//! usage: cargo run --release --example eigen -- [options]
//!   --n 50,100,200,400     cells
//!   --q 0,50,100           mean flow (ml/s)
//!   --closure held,lumped  ends: p_u, Q_d prescribed / linearised Circulation0D branches
//!   --cs 1                 c_s/c0 (stent; then L* = L/1.2 unless --lstar is given)
//!   --lstar 1              L*/L
//!   --eta-w 0              Kelvin-Voigt wall viscosity (s)
//!   --p 95                 steady inlet pressure (mmHg)
//!   --variant current      comma list, applied in order: current (= sbp, the closures of the fix) |
//!                          legacy (the scheme before issue 14) | sbp; then modifications: laplace |
//!                          natural (end rows), holds (no axial motion), lumpmass (lumped outlet
//!                          half-cell mass), nodalin (nodal inlet momentum), lumpin (lumped inlet
//!                          flux), weakout | strongout (weak or strong outlet), sat=G (its penalty, in
//!                          units of c/R^2), ptotal | phalf | pstatic (pressure seen by
//!                          L2), consmom (conservative momentum), lagrange (material-point stiffness)
//!   --lowest 6             how many of the lowest frequencies to print
//!   --sigma 0.5            shift (solver units)
//!   --tol 1e-6             growth rates above this (1/s) are listed as unstable
use artery_cosim::artery::stability::{self, Closure, EndRows, Lumped, Variant};
use artery_cosim::artery::{Artery, ArteryParams};

fn list<T: std::str::FromStr>(s: &str) -> Vec<T>
where
    T::Err: std::fmt::Debug,
{
    s.split(',').map(|v| v.trim().parse().unwrap()).collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get =
        |k: &str, d: &str| -> String { args.iter().position(|a| a == k).map(|i| args[i + 1].clone()).unwrap_or_else(|| d.to_string()) };
    let ns: Vec<usize> = list(&get("--n", "50,100,200,400"));
    let qs: Vec<f64> = list(&get("--q", "0,50,100"));
    let closures: Vec<String> = list(&get("--closure", "held,lumped"));
    let cs: f64 = get("--cs", "1").parse().unwrap();
    let lstar: f64 = get("--lstar", if cs != 1.0 { "0.8333333333333334" } else { "1" }).parse().unwrap();
    let eta_w: f64 = get("--eta-w", "0").parse().unwrap();
    let p_mmhg: f64 = get("--p", "95").parse().unwrap();
    let lowest: usize = get("--lowest", "6").parse().unwrap();
    let sigma: f64 = get("--sigma", "0.5").parse().unwrap();
    let tol: f64 = get("--tol", "1e-6").parse().unwrap();
    let mut variant = Variant::default();
    for v in get("--variant", "current").split(',') {
        match v {
            "current" => variant = Variant::default(),
            "legacy" => variant = Variant::legacy(),
            "laplace" => variant.end_rows = EndRows::Laplace,
            "natural" => variant.end_rows = EndRows::Natural,
            "holds" => variant.hold_s = true,
            "lumpmass" => variant.lumped_outlet_mass = true,
            "nodalin" => variant.nodal_inlet_momentum = true,
            "lumpin" => variant.lumped_inlet_flux = true,
            "sbp" => variant = Variant::sbp(),
            "weakout" => variant.weak_outlet = true,
            "strongout" => variant.weak_outlet = false,
            v if v.starts_with("sat=") => variant.sat_gamma = v[4..].parse().unwrap(),
            "ptotal" => variant.outlet_pressure = 1,
            "phalf" => variant.outlet_pressure = 2,
            "pstatic" => variant.outlet_pressure = 3,
            "pnoacc" => variant.outlet_pressure = 4,
            "pnode" => variant.outlet_pressure = 0,
            "pweak" => variant.outlet_pressure = 5,
            "naturalnode" => variant.end_rows = EndRows::NaturalNode,
            "naturalmid" => variant.end_rows = EndRows::NaturalMid,
            "consmom" => variant.conservative_momentum = true,
            "lagrange" => variant.lagrangian_stiffness = true,
            _ => panic!("unknown variant {v}"),
        }
    }
    println!("# p_u = {p_mmhg} mmHg, c_s/c0 = {cs}, L*/L = {lstar:.4}, eta_w = {eta_w} s, variant {variant:?}, sigma = {sigma}");
    for cl in &closures {
        let closure = match cl.as_str() {
            "held" => Closure::Held,
            "lumped" => Closure::Lumped(Lumped::default()),
            _ => panic!("closure held or lumped"),
        };
        for &q in &qs {
            for &n in &ns {
                let prm = ArteryParams { n_cells: n, c_s: 200.0 * cs, l_star: 0.08 * lstar, eta_w, ..Default::default() };
                let mut a = Artery::new(prm).unwrap();
                a.equilibrate(p_mmhg * artery_cosim::units::MMHG, q * 1e-6).unwrap();
                let (c, _) = a.params().laplace_wave_speed(a.p()[0]).unwrap();
                if args.iter().any(|a| a == "--check") {
                    println!(
                        "closure rows vs assemble: legacy {:.1e}, sbp {:.1e}",
                        stability::closure_mismatch(&a, Variant::legacy()).unwrap(),
                        stability::closure_mismatch(&a, Variant::sbp()).unwrap()
                    );
                }
                let t0 = std::time::Instant::now();
                let pen = stability::pencil(&a, closure, variant).unwrap();
                let e = stability::eigenvalues(&pen, sigma);
                let un = stability::unstable(&e, tol);
                let maxre = e.iter().map(|e| e.growth_per_s).fold(f64::NEG_INFINITY, f64::max);
                println!(
                    "\n## {cl}, Q = {q} ml/s, n = {n}: {} eigenvalues (Im >= 0), residual {:.1e} (given {:.1e}), max Re {maxre:+.4e} 1/s, {} with Re > {tol:e} 1/s ({:.1} s); c(95) = {c:.3} m/s, c/4L = {:.2} Hz, c/2L = {:.2} Hz",
                    e.len(),
                    pen.residual,
                    pen.residual_given,
                    un.len(),
                    t0.elapsed().as_secs_f64(),
                    c / 0.32,
                    c / 0.16
                );
                if args.iter().any(|a| a == "--dispersion") {
                    // standing quarter waves (p' = 0 at the inlet, Q' = 0 at the outlet) of the long-wave
                    // theory with the curvature term: w^2 = c^2 k^2 + (T1 R0/(2 rho)) k^4, k = (2j - 1) pi/(2L)
                    let pr = a.params();
                    let (c, t1) = pr.laplace_wave_speed(a.p()[0]).unwrap();
                    let r0 = pr.laplace_radius(a.p()[0]).unwrap();
                    print!("dispersion relation (Hz):");
                    for j in 1..=6 {
                        let kk = (2 * j - 1) as f64 * std::f64::consts::PI / (2.0 * pr.length);
                        let w = (c * c * kk * kk + t1 * r0 / (2.0 * pr.rho) * kk.powi(4)).sqrt();
                        print!(" {:.3}", w / (2.0 * std::f64::consts::PI));
                    }
                    println!();
                }
                print!("lowest (Hz, 1/s):");
                for x in e.iter().filter(|x| x.freq_hz > 1e-6).take(lowest) {
                    print!(" {:.3} ({:+.2e})", x.freq_hz, x.growth_per_s);
                }
                let real: Vec<_> = e.iter().filter(|x| x.freq_hz.abs() <= 1e-6).collect();
                print!("\nreal eigenvalues: {}, largest", real.len());
                for x in real.iter().rev().take(3) {
                    print!(" {:+.4e}", x.growth_per_s);
                }
                println!();
                if args.iter().any(|a| a == "--wall") && closure == Closure::Held {
                    let wo = stability::wall_operator(&pen);
                    let w = stability::trapezoid_weights(n);
                    let (ra, big, lo, hi) = stability::symmetry(&wo.g, &w);
                    println!(
                        "wall G (p = G r), trapezoid weights: |anti|/|sym| = {ra:.3e}, largest anti entry ({}, {}) = {:.3e}, sym eigenvalues [{lo:.4e}, {hi:.4e}]",
                        big.0, big.1, big.2
                    );
                    if eta_w > 0.0 {
                        let (ra, big, lo, hi) = stability::symmetry(&wo.h, &w);
                        println!(
                            "viscous H (p += H r_t): |anti|/|sym| = {ra:.3e}, largest anti ({}, {}) = {:.3e}, sym eigenvalues [{lo:.4e}, {hi:.4e}]",
                            big.0, big.1, big.2
                        );
                    }
                }
                let budget = args.iter().any(|a| a == "--budget") && closure == Closure::Held;
                if !un.is_empty() {
                    if budget {
                        println!(
                            "unstable: freq (Hz)  growth (1/s) | energy budget (1/s): total, wall: nodes 0-2, inner, n-2..n; fluid: node 0, 1..n-1, node n"
                        );
                    } else {
                        println!("unstable: freq (Hz)  growth (1/s)");
                    }
                    for x in &un {
                        print!("  {:10.3}  {:+.5e}", x.freq_hz, x.growth_per_s);
                        if budget {
                            let (z, lam) = stability::eigenvector(&pen, x.lambda);
                            let b = stability::energy_budget(&pen, lam, &z);
                            let sum = |v: &[f64]| v.iter().sum::<f64>();
                            print!(
                                " | {:+.3e}; wall {:+.3e} {:+.3e} {:+.3e} (check {:+.1e}); fluid {:+.3e} {:+.3e} {:+.3e}",
                                b.total_per_s,
                                b.wall_split[0],
                                b.wall_split[1],
                                b.wall_split[2],
                                sum(&b.wall) - b.wall_split.iter().sum::<f64>(),
                                b.fluid[0],
                                sum(&b.fluid[1..n]),
                                b.fluid[n]
                            );
                        }
                        println!();
                    }
                }
            }
        }
    }
}
