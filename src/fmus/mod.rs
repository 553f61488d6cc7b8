//! The FMI glue of each FMU: variable tables, units, and the mapping onto the models.
//! The cdylib crates under `fmu/` only call [`crate::export_fmi2!`] on these types.

pub mod artery1d;
pub mod circulation0d;
pub mod docs;
pub mod network1d;
pub mod windkessel;

pub use artery1d::Artery1D;
pub use circulation0d::Circulation0D;
pub use network1d::Network1D;
pub use windkessel::Windkessel;

/// Model description of every FMU of the project, by model identifier.
pub fn all_model_infos() -> Vec<crate::fmi2::ModelInfo> {
    use crate::fmi2::CoSimModel;
    vec![Circulation0D::info(), Artery1D::info(), Windkessel::info(), Network1D::info()]
}

/// A fresh in-process instance of the project's model with this model identifier, behind the
/// object-safe [`crate::fmi2::direct::DirectModel`] (the same Rust code an FMU runs, without the C
/// boundary). Used by the benchmark `benches/cosim_overhead.rs`; add each new FMU here.
pub fn direct_model(model_identifier: &str) -> Option<Box<dyn crate::fmi2::direct::DirectModel>> {
    use crate::fmi2::CoSimModel;
    match model_identifier {
        "Circulation0D" => Some(Box::new(Circulation0D::new())),
        "Windkessel" => Some(Box::new(Windkessel::new())),
        "Artery1D" => Some(Box::new(Artery1D::new())),
        "Network1D" => Some(Box::new(Network1D::new())),
        _ => None,
    }
}

/// The first-order input derivatives of an FMU with N Real inputs (fmi2SetRealInputDerivatives),
/// kept by the glue with the inputs (part of the FMU state). Semantics (docs/fmus.md): a derivative
/// set before fmi2DoStep(t, h) makes that input follow u(t + s) = u + u' s over the step, u being the
/// input's value then; after the step the input holds u + u' h (what fmi2GetReal returns) and the
/// derivative is cleared, so a following step without a new one holds the input (Artery1D: ramps
/// it as without derivatives). fmi2SetReal of the input does not clear a derivative already set.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(bound(serialize = "[Option<f64>; N]: serde::Serialize, [f64; N]: serde::Serialize"))]
#[serde(bound(deserialize = "[Option<f64>; N]: serde::Deserialize<'de>, [f64; N]: serde::Deserialize<'de>"))]
pub struct InputSlopes<const N: usize = 2> {
    /// Set for the next step, per input (None: no derivative).
    pub pending: [Option<f64>; N],
    /// The slopes of the last completed step (0 for an input without derivative); None before the
    /// first step.
    pub last: Option<[f64; N]>,
}

impl<const N: usize> Default for InputSlopes<N> {
    fn default() -> Self {
        InputSlopes { pending: [None; N], last: None }
    }
}

impl<const N: usize> InputSlopes<N> {
    /// fmi2SetRealInputDerivatives of the Real input `vr` (order 1) of a model with `n_inputs` inputs.
    pub fn set(&mut self, vr: u32, n_inputs: usize, value: f64) -> Result<(), String> {
        self.pending[input_index(vr, n_inputs)?] = Some(value);
        Ok(())
    }

    /// Is any derivative set for the next step?
    pub fn any_pending(&self) -> bool {
        self.pending.iter().any(Option::is_some)
    }

    /// The slopes the next step uses, 0 for an input without derivative.
    pub fn next(&self) -> [f64; N] {
        self.pending.map(|d| d.unwrap_or(0.0))
    }

    /// The slope of each input at the FMU's current time, for the output derivatives: that of the
    /// last completed step (the left derivative, along the trajectory just computed); before the
    /// first step, the derivative set for it.
    pub fn current(&self) -> [f64; N] {
        self.last.unwrap_or_else(|| self.next())
    }

    /// After a completed step of length `h`: each input with a derivative moves to u + u' h, the
    /// slopes are remembered, the derivatives cleared.
    pub fn complete_step(&mut self, inputs: &mut [f64; N], h: f64) {
        for (u, d) in inputs.iter_mut().zip(self.pending) {
            if let Some(d) = d {
                *u += d * h;
            }
        }
        self.last = Some(self.next());
        self.pending = [None; N];
    }
}

/// The index of the Real input `vr` of a model whose Real value references start with its inputs.
pub(crate) fn input_index(vr: u32, n_inputs: usize) -> Result<usize, String> {
    let i = vr as usize;
    if i < n_inputs { Ok(i) } else { Err(format!("value reference {vr} is not a Real input")) }
}
