//! The hand-written part of each FMU's `documentation/index.html` (see [`crate::fmi2::doc`]); the
//! variables come from the tables. Keep in step with docs/fmus.md.

use crate::fmi2::doc::ModelDoc;

const DISCARD: &str = "A step the solver cannot complete returns fmi2Discard: the state stays at the last good internal time, fmi2GetRealStatus(fmi2LastSuccessfulTime) answers it and fmi2GetBooleanStatus(fmi2Terminated) is true; restore an FMU state saved before and retry with other inputs or parameters.";
const ERROR: &str = "After any fmi2Error the instance is in state Error: only fmi2Reset, fmi2FreeInstance, fmi2SetFMUstate (a state saved before) and the other FMU-state functions, the getters and the status queries are accepted.";
const STATE: &str = "FMU states can be saved, restored and serialised (a pointer-free buffer with a format version, the GUID and a CRC-32, restorable in another process).";
const DERIVATIVES: &str = "Input derivatives (canInterpolateInputs): a first-order derivative set with fmi2SetRealInputDerivatives makes the input follow u + u' s over the next step; afterwards the input holds u + u' h and the derivative is cleared. Higher orders are ignored with fmi2Warning. Output derivatives (maxOutputDerivativeOrder = 1): fmi2GetRealOutputDerivatives gives dy/dt at the current time, the left derivative along the step just computed.";

/// The documentation of the FMU `model_identifier`.
pub fn model_doc(model_identifier: &str) -> Option<ModelDoc> {
    Some(match model_identifier {
        "Artery1D" => ModelDoc {
            models: &[
                "A quasi-1D segment of the descending aorta: cross-section averaged flow (momentum and mass, eqs. 2.1-2.4) in a massless axisymmetric membrane with the Zhou-Fung strain energy (2.6)-(2.10) that moves radially and axially; u and R evolve in time, the wall equilibrium (2.7) fixes p and S at each instant. Solved implicitly: variable-step BDF2, Newton with an analytic Jacobian, a block-tridiagonal solve, O(n) a step.",
                "Inputs: the inlet pressure p_u (the total pressure p + rho u^2/2 of an inflow) and the outlet flow Q_d, from the 0D side. Outputs: the inlet flow Q_u and outlet pressure p_d for the 0D side, and the mid-length velocity, pressure, radius, wall coordinate and the segment volume. At the end of initialisation mode the segment takes the static equilibrium for the inputs set then.",
            ],
            limits: &[
                "Communication step: the segment sub-steps any step into equal internal steps of at most dt_max (default 1e-4 s, the paper's step); a step within a relative 1e-9 of k dt_max is exactly k internal steps. Inputs are held within a step, or ramped over min(input_ramp, h), or follow the line of their derivative (each internal step applies it at its end): keep the communication step at or below about 13 ms, a longer one with piecewise-constant inputs excites ringing that can stop the solver.",
                "Output derivatives: the BDF2 backward derivative over the last three internal states (first order after one internal step, 0 at the static equilibrium); dV_segment/dt = Q_u - Q_d exactly.",
                DERIVATIVES,
                "No output depends directly on an input (dependencies=\"\"): every output is computed from the state at the last communication point.",
                "Stents (c_s > c0 around x_star): with the paper's L_star = L the axial tension is negative inside the stent and the membrane equations are ill-posed; use an axial prestretch L_star = L/1.2 and, with a reflecting (closed-loop) partner, a small wall viscosity eta_w = 1e-4 s.",
                DISCARD,
                ERROR,
                STATE,
                "logEvents: step rejections and Newton trouble (at most one message a communication step and 20 in all) and a solver summary at fmi2Terminate.",
            ],
            reference: "The segment alone with n_cells = 100 (other parameters at their defaults) for one beat, 0.8 s, driven by fmpy's simulate_fmu at a 2 ms communication step with the inlet pressure 80 + 40 sin^2(pi t / 0.3) mmHg in systole (t < 0.3 s) and 80 mmHg after, and a closed outlet (Q_d = 0): the pulse fills the segment, then the wave rings between the ends.",
        },
        "Circulation0D" => ModelDoc {
            models: &[
                "The six-compartment closed-loop lumped circulation with two beating ventricles (time-varying elastance, eqs. 4.1-4.4, four ideal-diode valves), coupled to a 1D segment at the descending aorta by (5.1)-(5.2): the inputs Q_u (the segment's inlet flow) and p_d (its outlet pressure) replace the C2 and L2 equations, and the outputs p_u = x3 and Q_d = x4 drive the segment. With coupled = false it is the standalone closed loop (inputs ignored).",
                "Classical RK4 with steps of at most dt_max (1e-4 s) that never straddle a kink of the activation and stop at every located valve switch; the blood volume is conserved to round-off. The default parameters give 118/77 mmHg, 5.5 l/min, EF 60 % (this project's calibration, not the paper's unlisted table).",
            ],
            limits: &[
                "Communication step: any; the model sub-steps at dt_max and locates valve switches, inputs are held over a step, or linear in time with a derivative (evaluated at every RK4 stage). Coupled to Artery1D, step at 1e-4 s (the paper's).",
                "Output derivatives: exact from the right-hand side at the current state and inputs; ventricular pressures and valve flows with the valves frozen in their current states.",
                DERIVATIVES,
                "No output depends directly on an input (dependencies=\"\").",
                DISCARD,
                ERROR,
                STATE,
                "logEvents: each valve opening and closing (a few a beat, reported at the communication point after it) and a summary at fmi2Terminate.",
            ],
            reference: "The standalone closed loop (coupled = false, other parameters at their defaults) over the default experiment, 10 beats in 8 s, driven by fmpy's simulate_fmu at a 10 ms communication step.",
        },
        "Windkessel" => ModelDoc {
            models: &[
                "A drop-in replacement for the 0D side with the same four variables as Circulation0D: a prescribed periodic inlet pressure p_u (p_dia + (p_sys - p_dia) sin^2(pi t'/t_s) in systole) and a three-element Windkessel outlet (R_c, C, R_p) driven by the partner's outlet pressure p_d, whose flow Q_d goes back to the partner. The input Q_u does not act on the model; it is integrated into V_in.",
            ],
            limits: &[
                "Communication step: any; the outlet is integrated exactly over a step with p_d held, or linear in time with a derivative. Q_d uses p_d at the end of the last completed step, so no output depends directly on an input. Output derivatives are exact.",
                DERIVATIVES,
                "A step whose input p_d exceeds p_d_max (a plausibility limit) is refused with fmi2Discard, the state kept at the start of the step.",
                DISCARD,
                ERROR,
                STATE,
            ],
            reference: "The unit alone with its default parameters and start inputs (p_d held at its start value p_c0) over the default experiment, 8 s, driven by fmpy's simulate_fmu at a 10 ms communication step.",
        },
        "Network1D" => ModelDoc {
            models: &[
                "A tree of 1D vessels of the standard model (the tube law P = P_dia + beta/A_d (sqrt(A) - sqrt(A_d)), beta = (4/3) sqrt(pi) E h, friction -2 (zeta + 2) pi mu U, momentum-flux coefficient alpha), with a prescribed inflow at the root, three-element Windkessel outlets and junctions that conserve mass exactly and continue the total pressure. The network is the JSON file compiled in (default: the aortic bifurcation of Boileau et al. 2015); its vessels name the variables NAME.P_mid, NAME.Q_mid, ... and the parameters NAME.E, NAME.n_cells, ...",
                "Each vessel is the Artery1D solver with the tube law (BDF2, Newton, block-tridiagonal solve); the Windkessels are solved with their vessels and the junction pressures by Newton with the vessels at every step, so the whole tree is one implicit scheme.",
            ],
            limits: &[
                "Communication step: a whole number of the network's steps dt (parameter; default 0.5 ms), else fmi2Error naming both. With inflow = 0 the input Q_in is held over a communication step; with inflow = 1 (default) the file's inflow is evaluated at every network step.",
                "No input or output derivatives. The initial state is P = P_dia, Q = 0 in every vessel (the benchmark's start); the periodic state takes about 20 periods of the default network.",
                DISCARD,
                ERROR,
                STATE,
                "logEvents: a summary at fmi2Terminate (steps, junction evaluations).",
            ],
            reference: "The default network (the aortic bifurcation) for two periods from rest, 2.2 s, with the file's inflow, driven by fmpy's simulate_fmu at a 1 ms communication step.",
        },
        _ => return None,
    })
}
