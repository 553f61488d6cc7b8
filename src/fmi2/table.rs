//! Declarative variable tables for the FMU glue: each model lists its inputs, outputs and
//! parameters once, with their units, and the value references follow from the order
//! (Real: inputs, then outputs, then parameters; Booleans numbered separately).

use super::model::{Causality, Value, Variability, Variable};

/// A Real input: stored by the glue, handed to the model at each step.
pub struct InputSpec {
    pub name: &'static str,
    pub unit: &'static str,
    pub display: Option<&'static str>,
    pub description: &'static str,
}

/// A Real output computed from the model state `S`.
pub struct OutputSpec<S> {
    pub name: &'static str,
    pub unit: &'static str,
    pub display: Option<&'static str>,
    pub description: &'static str,
    pub get: fn(&S) -> f64,
}

/// A Real parameter, a field of the parameter struct `P` (the model's own defaults are the start values).
pub struct ParamSpec<P> {
    pub name: &'static str,
    pub unit: &'static str,
    pub display: Option<&'static str>,
    pub description: &'static str,
    pub get: fn(&P) -> f64,
    pub set: fn(&mut P, f64),
}

/// A Boolean parameter.
pub struct BoolParamSpec<P> {
    pub name: &'static str,
    pub description: &'static str,
    pub get: fn(&P) -> bool,
    pub set: fn(&mut P, bool),
}

/// An Integer parameter.
pub struct IntParamSpec<P> {
    pub name: &'static str,
    pub description: &'static str,
    pub min: Option<i32>,
    pub get: fn(&P) -> i32,
    pub set: fn(&mut P, i32),
}

/// Where a Real value reference points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RealSlot {
    Input(usize),
    Output(usize),
    Param(usize),
}

/// Maps a Real value reference to its slot, given the table sizes.
pub fn real_slot(vr: u32, n_inputs: usize, n_outputs: usize, n_params: usize) -> Option<RealSlot> {
    let i = vr as usize;
    if i < n_inputs {
        Some(RealSlot::Input(i))
    } else if i < n_inputs + n_outputs {
        Some(RealSlot::Output(i - n_inputs))
    } else if i < n_inputs + n_outputs + n_params {
        Some(RealSlot::Param(i - n_inputs - n_outputs))
    } else {
        None
    }
}

/// A Real parameter whose value is the place `$place` of the settings `$s: $ty` (read and written
/// there): `real_param!(Settings, |s| s.params.c0, "c0", "N/m", Some("dyn/cm"), "Stiffness c0")`.
macro_rules! real_param {
    ($ty:ty, |$s:ident| $place:expr, $name:literal, $unit:literal, $disp:expr, $desc:expr $(,)?) => {
        $crate::fmi2::table::ParamSpec::<$ty> {
            name: $name,
            unit: $unit,
            display: $disp,
            description: $desc,
            get: |$s: &$ty| $place,
            set: |$s: &mut $ty, v| $place = v,
        }
    };
}
pub(crate) use real_param;

/// A Real output computed from the model state `$s: $ty`:
/// `output!(Artery, |a| a.q_u(), "Q_u", "m3/s", Some("ml/s"), "Inlet flow")`.
macro_rules! output {
    ($ty:ty, |$s:ident| $value:expr, $name:literal, $unit:literal, $disp:expr, $desc:expr $(,)?) => {
        $crate::fmi2::table::OutputSpec::<$ty> { name: $name, unit: $unit, display: $disp, description: $desc, get: |$s: &$ty| $value }
    };
}
pub(crate) use output;

/// Every variable table of one FMU: Real inputs (values kept by the glue), Real outputs of the model
/// state `S`, and the Real, Integer and Boolean parameters of the settings `P`. The value references
/// follow from the order (Real: inputs, outputs, parameters; Integers and Booleans from 0 in their
/// own spaces), and get and set by type work on the tables alone.
pub struct Tables<P: 'static, S: 'static> {
    pub inputs: &'static [InputSpec],
    pub outputs: &'static [OutputSpec<S>],
    pub reals: &'static [ParamSpec<P>],
    pub ints: &'static [IntParamSpec<P>],
    pub bools: &'static [BoolParamSpec<P>],
}

impl<P, S> Tables<P, S> {
    /// Where a Real value reference points.
    pub fn real_slot(&self, vr: u32) -> Option<RealSlot> {
        real_slot(vr, self.inputs.len(), self.outputs.len(), self.reals.len())
    }

    /// The number of Real variables in the tables (inputs, outputs, parameters): the first value
    /// reference free for [`locals`].
    pub fn n_reals(&self) -> u32 {
        (self.inputs.len() + self.outputs.len() + self.reals.len()) as u32
    }

    /// The output table's index of a Real output's value reference, or an error naming it.
    pub fn output_index(&self, vr: u32) -> Result<usize, String> {
        match self.real_slot(vr) {
            Some(RealSlot::Output(i)) => Ok(i),
            _ => Err(format!("value reference {vr} is not a Real output")),
        }
    }

    /// The `ScalarVariable` list: inputs with the start values `input_starts`, outputs, parameters with
    /// start values from `defaults`.
    pub fn variables(&self, input_starts: &[f64], defaults: &P) -> Vec<Variable> {
        variables_with_integers(self.inputs, input_starts, self.outputs, self.reals, self.ints, self.bools, defaults)
    }

    /// `CoSimModel::get_real`: an input (from `inputs`), an output of the model state (`None` before
    /// initialisation) or a parameter of `p`.
    pub fn get_real(&self, vr: u32, inputs: &[f64], state: Option<&S>, p: &P) -> Result<f64, String> {
        match self.real_slot(vr) {
            Some(RealSlot::Input(i)) => Ok(inputs[i]),
            Some(RealSlot::Output(i)) => Ok((self.outputs[i].get)(state.ok_or("the model is not initialised")?)),
            Some(RealSlot::Param(i)) => Ok((self.reals[i].get)(p)),
            None => Err(format!("no Real variable with value reference {vr}")),
        }
    }

    /// `CoSimModel::set_real`: an input or a parameter (outputs are not settable).
    pub fn set_real(&self, vr: u32, value: f64, inputs: &mut [f64], p: &mut P) -> Result<(), String> {
        match self.real_slot(vr) {
            Some(RealSlot::Input(i)) => inputs[i] = value,
            Some(RealSlot::Param(i)) => (self.reals[i].set)(p, value),
            _ => return Err(format!("no settable Real variable with value reference {vr}")),
        }
        Ok(())
    }

    /// `CoSimModel::get_integer`.
    pub fn get_integer(&self, vr: u32, p: &P) -> Result<i32, String> {
        self.ints.get(vr as usize).map(|v| (v.get)(p)).ok_or_else(|| format!("no Integer variable with value reference {vr}"))
    }

    /// `CoSimModel::set_integer`.
    pub fn set_integer(&self, vr: u32, value: i32, p: &mut P) -> Result<(), String> {
        let v = self.ints.get(vr as usize).ok_or_else(|| format!("no Integer variable with value reference {vr}"))?;
        (v.set)(p, value);
        Ok(())
    }

    /// `CoSimModel::get_boolean`.
    pub fn get_boolean(&self, vr: u32, p: &P) -> Result<bool, String> {
        self.bools.get(vr as usize).map(|b| (b.get)(p)).ok_or_else(|| format!("no Boolean variable with value reference {vr}"))
    }

    /// `CoSimModel::set_boolean`.
    pub fn set_boolean(&self, vr: u32, value: bool, p: &mut P) -> Result<(), String> {
        let b = self.bools.get(vr as usize).ok_or_else(|| format!("no Boolean variable with value reference {vr}"))?;
        (b.set)(p, value);
        Ok(())
    }
}

/// Real variables with causality `local` computed from the model state `S` (not outputs: the output
/// interface and the ModelStructure do not change), with value references from `first_vr` on (after
/// every other Real). The Circulation0D FMU shows its state x1..x12 so (the master's periodic-state
/// search reads a state `NAME` and restarts it through the parameter `NAME_0`: docs/cosim.md).
pub fn locals<S>(specs: &[OutputSpec<S>], first_vr: u32) -> Vec<Variable> {
    specs
        .iter()
        .enumerate()
        .map(|(i, l)| Variable {
            name: l.name,
            value_reference: first_vr + i as u32,
            causality: Causality::Local,
            variability: Variability::Continuous,
            start: Value::Real(0.0),
            has_start: false,
            unit: Some(l.unit),
            display_unit: l.display,
            description: l.description,
            min: None,
            max: None,
        })
        .collect()
}

/// The `ScalarVariable` list of a model: inputs (start from `input_starts`), outputs, Real
/// parameters with start values from `defaults`, Boolean parameters.
pub fn variables<P, S>(
    inputs: &[InputSpec],
    input_starts: &[f64],
    outputs: &[OutputSpec<S>],
    params: &[ParamSpec<P>],
    bools: &[BoolParamSpec<P>],
    defaults: &P,
) -> Vec<Variable> {
    variables_with_integers(inputs, input_starts, outputs, params, &[], bools, defaults)
}

/// As [`variables`], with Integer parameters (numbered from 0 in their own value-reference space)
/// after the Real ones.
fn variables_with_integers<P, S>(
    inputs: &[InputSpec],
    input_starts: &[f64],
    outputs: &[OutputSpec<S>],
    params: &[ParamSpec<P>],
    ints: &[IntParamSpec<P>],
    bools: &[BoolParamSpec<P>],
    defaults: &P,
) -> Vec<Variable> {
    use Causality::{Input, Output, Parameter};
    use Variability::{Continuous, Fixed};
    let var = |name, value_reference, causality, variability, start, has_start, unit, display_unit, description, min| Variable {
        name,
        value_reference,
        causality,
        variability,
        start,
        has_start,
        unit,
        display_unit,
        description,
        min,
        max: None,
    };
    let mut vars = Vec::new();
    // Real value references: inputs, then outputs, then parameters
    for (inp, start) in inputs.iter().zip(input_starts) {
        vars.push(var(inp.name, 0, Input, Continuous, Value::Real(*start), true, Some(inp.unit), inp.display, inp.description, None));
    }
    for out in outputs {
        vars.push(var(out.name, 0, Output, Continuous, Value::Real(0.0), false, Some(out.unit), out.display, out.description, None));
    }
    for p in params {
        vars.push(var(p.name, 0, Parameter, Fixed, Value::Real((p.get)(defaults)), true, Some(p.unit), p.display, p.description, None));
    }
    for (vr, v) in vars.iter_mut().enumerate() {
        v.value_reference = vr as u32;
    }
    // Integer and Boolean value references are numbered in their own spaces
    for (i, p) in ints.iter().enumerate() {
        let start = Value::Integer((p.get)(defaults));
        vars.push(var(p.name, i as u32, Parameter, Fixed, start, true, None, None, p.description, p.min.map(f64::from)));
    }
    for (i, b) in bools.iter().enumerate() {
        vars.push(var(b.name, i as u32, Parameter, Fixed, Value::Boolean((b.get)(defaults)), true, None, None, b.description, None));
    }
    vars
}
