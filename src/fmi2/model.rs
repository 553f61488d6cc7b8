//! What a model must provide to be exported as an FMI 2.0 co-simulation FMU.
//!
//! A model implements [`CoSimModel`]: it describes its variables once ([`ModelInfo`]), and that one
//! description drives both the C export layer (value references, which variables may be set in which
//! state) and the generated `modelDescription.xml`. The model never sees a C pointer.

use serde::Serialize;
use serde::de::DeserializeOwned;

/// FMI 2.0 variable causality (only the ones these FMUs use).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    Local,
}

impl Causality {
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

/// FMI 2.0 variability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// The value type of a scalar variable and its start value (if it has one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// The FMI base type of a variable; value references are numbered per type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
}

impl Value {
    pub fn var_type(&self) -> VarType {
        match self {
            Value::Real(_) => VarType::Real,
            Value::Integer(_) => VarType::Integer,
            Value::Boolean(_) => VarType::Boolean,
        }
    }
}

/// One `ScalarVariable` of the model description.
#[derive(Clone, Debug)]
pub struct Variable {
    pub name: &'static str,
    pub value_reference: u32,
    pub causality: Causality,
    pub variability: Variability,
    /// Start value; for outputs (initial = calculated) this carries only the type.
    pub start: Value,
    /// Whether `start` is written to the XML (parameters and inputs).
    pub has_start: bool,
    /// Unit name (a key of [`crate::fmi2::units::UNITS`]), SI.
    pub unit: Option<&'static str>,
    pub display_unit: Option<&'static str>,
    pub description: &'static str,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

impl Variable {
    pub fn var_type(&self) -> VarType {
        self.start.var_type()
    }

    /// May the variable be set in the given lifecycle phase (FMI 2.0 CS rules)?
    pub fn settable_in(&self, phase: Phase) -> bool {
        match (self.causality, phase) {
            (Causality::Output | Causality::Local, _) => false,
            (_, Phase::Instantiated | Phase::InitializationMode) => true,
            (Causality::Input, Phase::StepComplete) => true,
            (Causality::Parameter, Phase::StepComplete) => self.variability == Variability::Tunable,
            _ => false,
        }
    }
}

/// Lifecycle states of an FMI 2.0 co-simulation instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    /// After an fmi2Error: only fmi2SetFMUstate, fmi2Reset, queries and fmi2FreeInstance help.
    Error,
}

impl Phase {
    pub fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "Instantiated",
            Phase::InitializationMode => "InitializationMode",
            Phase::StepComplete => "StepComplete",
            Phase::StepFailed => "StepFailed",
            Phase::Terminated => "Terminated",
            Phase::Error => "Error",
        }
    }
}

/// The `DefaultExperiment` element.
#[derive(Clone, Debug)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
    pub tolerance: Option<f64>,
}

/// The optional co-simulation capabilities a model declares in its `<CoSimulation>` element; the
/// export layer accepts the matching optional functions only when they are declared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capabilities {
    /// `canInterpolateInputs`: fmi2SetRealInputDerivatives is provided ([`CoSimModel::set_input_derivative`]).
    pub can_interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder`: fmi2GetRealOutputDerivatives answers orders 1 ..= this
    /// ([`CoSimModel::get_output_derivative`]); 0: not provided.
    pub max_output_derivative_order: u32,
}

impl Capabilities {
    /// No input derivatives, no output derivatives.
    pub const NONE: Capabilities = Capabilities { can_interpolate_inputs: false, max_output_derivative_order: 0 };
    /// First-order input derivatives (inputs extrapolated linearly over a step) and first-order
    /// output derivatives.
    pub const FIRST_ORDER: Capabilities = Capabilities { can_interpolate_inputs: true, max_output_derivative_order: 1 };
}

/// Everything the model description says about a model. Built by the model itself from its own
/// defaults, so the XML, the value references and the start values cannot drift apart.
#[derive(Clone, Debug)]
pub struct ModelInfo {
    pub model_name: &'static str,
    pub model_identifier: &'static str,
    pub guid: &'static str,
    pub description: &'static str,
    pub version: &'static str,
    pub default_experiment: DefaultExperiment,
    pub variables: Vec<Variable>,
    /// `canInterpolateInputs` and `maxOutputDerivativeOrder` of the model description.
    pub capabilities: Capabilities,
}

impl ModelInfo {
    pub fn find(&self, ty: VarType, vr: u32) -> Option<&Variable> {
        self.variables.iter().find(|v| v.var_type() == ty && v.value_reference == vr)
    }

    pub fn by_name(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }
}

/// Why a communication step did not complete.
#[derive(Clone, Debug, PartialEq)]
pub enum StepFailure {
    /// The solver could not reach the communication point; the model state is consistent at
    /// `last_good_time` (returned as fmi2Discard, `fmi2LastSuccessfulTime` answers it).
    Discard { last_good_time: f64, message: String },
    /// The model cannot go on (returned as fmi2Error).
    Error(String),
}

/// The log category of model events (valve switches, solver trouble, the summary at terminate),
/// declared in the model description ([`crate::fmi2::xml::LOG_CATEGORIES`]).
pub const LOG_EVENTS: &str = "logEvents";

/// A message a model hands to the export layer, which passes it to the importer's logger under
/// `category` if logging is on for that category (fmi2Instantiate's loggingOn, fmi2SetDebugLogging)
/// and drops it otherwise. The model knows nothing of the C logger.
#[derive(Clone, Debug, PartialEq)]
pub struct LogEvent {
    /// One of the declared categories, normally [`LOG_EVENTS`].
    pub category: &'static str,
    pub message: String,
}

impl LogEvent {
    /// A `logEvents` message.
    pub fn event(message: String) -> Self {
        LogEvent { category: LOG_EVENTS, message }
    }
}

/// A model exported as an FMI 2.0 co-simulation FMU.
///
/// Contract with the export layer:
/// - [`CoSimModel::new`] gives an instance with every start value of [`CoSimModel::info`] applied;
/// - the layer checks value references, types, lifecycle rules (which variable may be set when)
///   and NaN/inf before calling the setters, so `set_*` only stores (or refuses a value that is
///   finite but out of range for the model);
/// - [`CoSimModel::initialize`] is called when values changed in initialisation mode before a getter
///   and at `fmi2ExitInitializationMode`: it validates the parameters (naming the bad one) and
///   builds the initial state from the start values and inputs;
/// - [`CoSimModel::do_step`] advances from `t` by `h`, sub-stepping as it needs;
/// - after each call of `initialize`, `do_step` and `terminate` the layer takes the model's pending
///   messages with [`CoSimModel::take_log`] and logs them (the model keeps the rate reasonable:
///   events, not one line per internal step);
/// - with [`Capabilities::can_interpolate_inputs`] declared, the layer hands first-order input
///   derivatives to [`CoSimModel::set_input_derivative`] (a Real input, finite, in a state where the
///   input may be set; higher orders are ignored with a warning); with
///   [`Capabilities::max_output_derivative_order`] >= 1 it asks [`CoSimModel::get_output_derivative`]
///   for Real outputs, in the states where fmi2GetReal answers, after initialising the model.
pub trait CoSimModel: Clone + Serialize + DeserializeOwned + 'static {
    fn info() -> ModelInfo;
    fn new() -> Self;
    fn get_real(&mut self, vr: u32) -> Result<f64, String>;
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String>;
    fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        Err(format!("no Integer variable with value reference {vr}"))
    }
    fn set_integer(&mut self, vr: u32, _value: i32) -> Result<(), String> {
        Err(format!("no Integer variable with value reference {vr}"))
    }
    fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        Err(format!("no Boolean variable with value reference {vr}"))
    }
    fn set_boolean(&mut self, vr: u32, _value: bool) -> Result<(), String> {
        Err(format!("no Boolean variable with value reference {vr}"))
    }
    fn initialize(&mut self, start_time: f64) -> Result<(), String>;
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure>;
    /// The messages produced since the last call (none by default).
    fn take_log(&mut self) -> Vec<LogEvent> {
        Vec::new()
    }
    /// fmi2Terminate: the model may queue a summary of the run for [`CoSimModel::take_log`].
    fn terminate(&mut self) {}
    /// fmi2SetRealInputDerivatives of order 1 for the Real input `vr`: over the next fmi2DoStep(t, h)
    /// the input follows u(t + s) = u + `value` s (u its value at t). Only called when the model
    /// declares [`Capabilities::can_interpolate_inputs`].
    fn set_input_derivative(&mut self, vr: u32, _value: f64) -> Result<(), String> {
        Err(format!("no input derivatives for the Real variable with value reference {vr}"))
    }
    /// fmi2GetRealOutputDerivatives of order 1 for the Real output `vr`: its time derivative at the
    /// model's current time. Only called when the model declares
    /// [`Capabilities::max_output_derivative_order`] >= 1.
    fn get_output_derivative(&mut self, vr: u32) -> Result<f64, String> {
        Err(format!("no output derivative for the Real variable with value reference {vr}"))
    }
    /// fmi2SetupExperiment's tolerance (`Some` when toleranceDefined; finite and > 0, the layer
    /// refuses others): a model with error control may use it. Ignored by default.
    fn set_experiment_tolerance(&mut self, _tolerance: Option<f64>) {}
}
