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
pub fn variables_with_integers<P, S>(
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

/// `CoSimModel::get_real` of a glue whose Real variables are the tables' `inputs` (values in
/// `inputs`), `outputs` of the model state (`None` before initialisation) and `params` of `p`.
pub fn get_real<P, S>(
    vr: u32,
    inputs: &[f64],
    outputs: &[OutputSpec<S>],
    state: Option<&S>,
    params: &[ParamSpec<P>],
    p: &P,
) -> Result<f64, String> {
    match real_slot(vr, inputs.len(), outputs.len(), params.len()) {
        Some(RealSlot::Input(i)) => Ok(inputs[i]),
        Some(RealSlot::Output(i)) => Ok((outputs[i].get)(state.ok_or("the model is not initialised")?)),
        Some(RealSlot::Param(i)) => Ok((params[i].get)(p)),
        None => Err(format!("no Real variable with value reference {vr}")),
    }
}

/// `CoSimModel::set_real` of the same layout: an input or a parameter (outputs are not settable).
pub fn set_real<P>(vr: u32, value: f64, inputs: &mut [f64], n_outputs: usize, params: &[ParamSpec<P>], p: &mut P) -> Result<(), String> {
    match real_slot(vr, inputs.len(), n_outputs, params.len()) {
        Some(RealSlot::Input(i)) => inputs[i] = value,
        Some(RealSlot::Param(i)) => (params[i].set)(p, value),
        _ => return Err(format!("no settable Real variable with value reference {vr}")),
    }
    Ok(())
}
