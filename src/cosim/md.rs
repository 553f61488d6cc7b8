//! The parts of an FMI 2.0 `modelDescription.xml` a co-simulation master needs, read tolerantly:
//! unknown elements and attributes are ignored; a missing required element or attribute (or one that
//! does not parse) is an error with its line.

use std::collections::HashMap;

use super::error::{CosimError, Result};
use super::xmltree::{self, Element};

/// FMI 2.0 causality.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

impl Causality {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "parameter" => Causality::Parameter,
            "calculatedParameter" => Causality::CalculatedParameter,
            "input" => Causality::Input,
            "output" => Causality::Output,
            "local" => Causality::Local,
            "independent" => Causality::Independent,
            _ => return None,
        })
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

/// The base type of a scalar variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl VarType {
    pub fn as_str(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration => "Enumeration",
        }
    }
}

#[derive(Clone, Debug)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub causality: Causality,
    pub variability: String,
    pub ty: VarType,
    pub start: Option<String>,
    /// The unit, from the type element or its declared type.
    pub unit: Option<String>,
    /// The `nominal` attribute of a Real, when the FMU declares it.
    pub nominal: Option<f64>,
    pub line: usize,
}

/// A `<Unit>`: exponents of the SI base units, factor and offset.
#[derive(Clone, Debug, PartialEq)]
pub struct BaseUnit {
    pub exponents: [i32; 8],
    pub factor: f64,
    pub offset: f64,
}

#[derive(Clone, Debug, Default)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub step_size: Option<f64>,
}

#[derive(Clone, Debug)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub model_identifier: String,
    pub can_get_and_set_fmu_state: bool,
    pub can_handle_variable_step: bool,
    /// `canInterpolateInputs`: the FMU takes first-order input derivatives (fmi2SetRealInputDerivatives).
    pub can_interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder`: the highest order fmi2GetRealOutputDerivatives answers (0: none).
    pub max_output_derivative_order: u32,
    pub units: HashMap<String, BaseUnit>,
    pub variables: Vec<ScalarVariable>,
    pub default_experiment: DefaultExperiment,
}

impl ModelDescription {
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    pub fn with_causality(&self, c: Causality) -> impl Iterator<Item = &ScalarVariable> {
        self.variables.iter().filter(move |v| v.causality == c)
    }

    /// Reads a model description from its text; `file` names it in messages.
    pub fn parse(text: &str, file: &str) -> Result<ModelDescription> {
        let root = xmltree::parse(text, file)?;
        if root.name != "fmiModelDescription" {
            return Err(root.err(file, format!("the root element is <{}>, not <fmiModelDescription>", root.name)));
        }
        let fmi_version = root.req("fmiVersion", file)?.to_string();
        if !fmi_version.starts_with("2.") {
            return Err(root.err(file, format!("fmiVersion is {fmi_version}: this master runs FMI 2.0 co-simulation FMUs only")));
        }
        let model_name = root.req("modelName", file)?.to_string();
        let guid = root.req("guid", file)?.to_string();
        let cs = root.child("CoSimulation").ok_or_else(|| {
            root.err(file, "no <CoSimulation> element: this is not a co-simulation FMU (model exchange is not supported)")
        })?;
        let model_identifier = cs.req("modelIdentifier", file)?.to_string();
        let flag = |e: &Element, k: &str| -> Result<bool> {
            match e.attr(k) {
                None | Some("false") | Some("0") => Ok(false),
                Some("true") | Some("1") => Ok(true),
                Some(v) => Err(e.err(file, format!("attribute {k}=\"{v}\" is not a boolean"))),
            }
        };
        let can_get_and_set_fmu_state = flag(cs, "canGetAndSetFMUstate")?;
        let can_handle_variable_step = flag(cs, "canHandleVariableCommunicationStepSize")?;
        let can_interpolate_inputs = flag(cs, "canInterpolateInputs")?;
        let max_output_derivative_order = match cs.attr("maxOutputDerivativeOrder") {
            None => 0,
            Some(v) => v
                .trim()
                .parse::<u32>()
                .map_err(|_| cs.err(file, format!("attribute maxOutputDerivativeOrder=\"{v}\" is not an unsigned integer")))?,
        };

        let mut units = HashMap::new();
        if let Some(ud) = root.child("UnitDefinitions") {
            for u in ud.children_named("Unit") {
                let name = u.req("name", file)?.to_string();
                let mut exponents = [0i32; 8];
                let (mut factor, mut offset) = (1.0, 0.0);
                if let Some(b) = u.child("BaseUnit") {
                    for (i, k) in ["kg", "m", "s", "A", "K", "mol", "cd", "rad"].iter().enumerate() {
                        if let Some(v) = b.attr(k) {
                            exponents[i] = v.trim().parse().map_err(|_| b.err(file, format!("BaseUnit {k}=\"{v}\" is not an integer")))?;
                        }
                    }
                    factor = parse_f64(b, "factor", file)?.unwrap_or(1.0);
                    offset = parse_f64(b, "offset", file)?.unwrap_or(0.0);
                }
                units.insert(name, BaseUnit { exponents, factor, offset });
            }
        }

        // Units of declared types, for variables that refer to one.
        let mut type_units: HashMap<String, String> = HashMap::new();
        if let Some(td) = root.child("TypeDefinitions") {
            for st in td.children_named("SimpleType") {
                if let (Some(name), Some(real)) = (st.attr("name"), st.child("Real"))
                    && let Some(u) = real.attr("unit")
                {
                    type_units.insert(name.to_string(), u.to_string());
                }
            }
        }

        let mut default_experiment = DefaultExperiment::default();
        if let Some(de) = root.child("DefaultExperiment") {
            default_experiment.start_time = parse_f64(de, "startTime", file)?;
            default_experiment.stop_time = parse_f64(de, "stopTime", file)?;
            default_experiment.step_size = parse_f64(de, "stepSize", file)?;
        }

        let mv = root.child("ModelVariables").ok_or_else(|| root.err(file, "no <ModelVariables> element"))?;
        let mut variables = Vec::new();
        for sv in mv.children_named("ScalarVariable") {
            let name = sv.req("name", file)?.to_string();
            let vr_text = sv.req("valueReference", file)?;
            let value_reference: u32 = vr_text
                .trim()
                .parse()
                .map_err(|_| sv.err(file, format!("variable {name}: valueReference=\"{vr_text}\" is not an unsigned integer")))?;
            let causality = match sv.attr("causality") {
                None => Causality::Local,
                Some(c) => Causality::parse(c).ok_or_else(|| sv.err(file, format!("variable {name}: unknown causality \"{c}\"")))?,
            };
            let variability = sv.attr("variability").unwrap_or("continuous").to_string();
            let (ty, te) = [
                ("Real", VarType::Real),
                ("Integer", VarType::Integer),
                ("Boolean", VarType::Boolean),
                ("String", VarType::String),
                ("Enumeration", VarType::Enumeration),
            ]
            .iter()
            .find_map(|(tag, t)| sv.child(tag).map(|e| (*t, e)))
            .ok_or_else(|| {
                sv.err(file, format!("variable {name} has no type element (<Real>, <Integer>, <Boolean>, <String> or <Enumeration>)"))
            })?;
            let unit = te.attr("unit").map(str::to_string).or_else(|| te.attr("declaredType").and_then(|d| type_units.get(d).cloned()));
            let nominal = if ty == VarType::Real { parse_f64(te, "nominal", file)?.filter(|v| v.is_finite() && *v > 0.0) } else { None };
            variables.push(ScalarVariable {
                name,
                value_reference,
                causality,
                variability,
                ty,
                start: te.attr("start").map(str::to_string),
                unit,
                nominal,
                line: sv.line,
            });
        }
        Ok(ModelDescription {
            fmi_version,
            model_name,
            guid,
            model_identifier,
            can_get_and_set_fmu_state,
            can_handle_variable_step,
            can_interpolate_inputs,
            max_output_derivative_order,
            units,
            variables,
            default_experiment,
        })
    }

    /// (factor, offset) of a unit: value in SI base units = factor * value + offset (FMI 2.0
    /// BaseUnit); (1, 0) for a unit without a definition.
    pub fn to_si(&self, unit: Option<&str>) -> (f64, f64) {
        unit.and_then(|u| self.units.get(u)).map(|b| (b.factor, b.offset)).unwrap_or((1.0, 0.0))
    }

    /// Do two units (of this FMU and of `other`) measure the same quantity on the same scale? Units
    /// defined in both `UnitDefinitions` are compared by base units, factor and offset (so `Pa` and
    /// `N/m2` agree); otherwise by name. A variable without a unit matches anything.
    pub fn same_unit(&self, a: Option<&str>, other: &ModelDescription, b: Option<&str>) -> bool {
        match (a, b) {
            (Some(a), Some(b)) => match (self.units.get(a), other.units.get(b)) {
                (Some(ua), Some(ub)) => ua == ub,
                _ => a == b,
            },
            _ => true,
        }
    }
}

fn parse_f64(e: &Element, k: &str, file: &str) -> Result<Option<f64>> {
    match e.attr(k) {
        None => Ok(None),
        Some(v) => v.trim().parse::<f64>().map(Some).map_err(|_| CosimError::Xml {
            file: file.into(),
            line: e.line,
            message: format!("<{}> attribute {k}=\"{v}\" is not a number", e.name),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MD: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{g}" vendorThing="ignored">
  <CoSimulation modelIdentifier="M" canGetAndSetFMUstate="true"><SourceFiles/></CoSimulation>
  <UnitDefinitions>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/></Unit>
    <Unit name="N/m2"><BaseUnit kg="1" m="-1" s="-2"/></Unit>
    <Unit name="kPa"><BaseUnit kg="1" m="-1" s="-2" factor="1000"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions><SimpleType name="Pressure"><Real unit="Pa"/></SimpleType></TypeDefinitions>
  <VendorAnnotations><Tool name="x"><anything/></Tool></VendorAnnotations>
  <ModelVariables>
    <ScalarVariable name="p" valueReference="3" causality="output"><Real declaredType="Pressure"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="fixed"><Real start="2" unit="kPa" extra="1"/><Annotations/></ScalarVariable>
    <ScalarVariable name="b" valueReference="0" causality="parameter" variability="fixed"><Boolean start="true"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#;

    #[test]
    fn reads_what_it_needs_and_ignores_the_rest() {
        let md = ModelDescription::parse(MD, "t.xml").unwrap();
        assert_eq!(md.guid, "{g}");
        assert!(md.can_get_and_set_fmu_state);
        assert_eq!(md.variables.len(), 3);
        let p = md.variable("p").unwrap();
        assert_eq!((p.value_reference, p.causality, p.unit.as_deref()), (3, Causality::Output, Some("Pa")));
        assert_eq!(md.variable("b").unwrap().ty, VarType::Boolean);
        assert!(md.same_unit(Some("Pa"), &md, Some("N/m2")));
        assert!(!md.same_unit(Some("Pa"), &md, Some("kPa")));
    }

    #[test]
    fn missing_required_attributes_are_errors_with_the_line() {
        let bad = MD.replace(r#"name="k" valueReference="0""#, r#"name="k""#);
        let e = ModelDescription::parse(&bad, "t.xml").unwrap_err().to_string();
        assert_eq!(e, "t.xml:13: <ScalarVariable> has no required attribute valueReference");
        let bad = MD.replace(r#" guid="{g}""#, "");
        assert_eq!(
            ModelDescription::parse(&bad, "t.xml").unwrap_err().to_string(),
            "t.xml:2: <fmiModelDescription> has no required attribute guid"
        );
        let bad = MD.replace(r#"<CoSimulation modelIdentifier="M""#, "<CoSimulation");
        assert!(
            ModelDescription::parse(&bad, "t.xml")
                .unwrap_err()
                .to_string()
                .starts_with("t.xml:3: <CoSimulation> has no required attribute modelIdentifier")
        );
        let bad = MD.replace("</ModelVariables>", "");
        assert!(ModelDescription::parse(&bad, "t.xml").unwrap_err().to_string().contains("malformed XML"));
    }
}
