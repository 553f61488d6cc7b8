//! Generates `modelDescription.xml` from a [`ModelInfo`]: the one source of truth for the variables.
//!
//! `cargo run --bin gen-model-description` writes `modelDescription/<modelIdentifier>.xml`, and the
//! test `tests/model_description.rs` fails if the committed files differ from what this produces.

use std::fmt::Write;

use quick_xml::escape::escape;

use super::model::{Causality, ModelInfo, Value};
use super::units;

/// Log categories understood by `fmi2SetDebugLogging`.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logEvents", "Valve openings and closings, step rejections and Newton trouble, a run summary at fmi2Terminate"),
    (
        "logStatusWarning",
        "Warnings: input derivatives of order 2 or higher, which are ignored (only first-order ones are used); a defined fmi2SetupExperiment tolerance that is not > 0, which is ignored",
    ),
    ("logStatusDiscard", "Steps that could not be completed"),
    ("logStatusError", "Errors (always logged)"),
];

fn num(x: f64) -> String {
    format!("{x:?}")
}

fn value_str(v: &Value) -> String {
    match v {
        Value::Real(x) => num(*x),
        Value::Integer(i) => i.to_string(),
        Value::Boolean(b) => b.to_string(),
    }
}

/// The model description of `info`, as the bytes that go into the FMU archive.
pub fn model_description(info: &ModelInfo) -> String {
    let mut s = String::new();
    let w = &mut s;
    writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#).unwrap();
    writeln!(w, "<!-- Generated from the Rust variable tables by the gen-model-description binary. Do not edit. -->").unwrap();
    writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" version="{}" author="artery-cosim developers" generationTool="artery-cosim {}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        escape(info.model_name),
        escape(info.guid),
        escape(info.description),
        escape(info.version),
        env!("CARGO_PKG_VERSION"),
    )
    .unwrap();
    writeln!(
        w,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="{}" maxOutputDerivativeOrder="{}" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#,
        escape(info.model_identifier),
        info.capabilities.can_interpolate_inputs,
        info.capabilities.max_output_derivative_order,
    )
    .unwrap();

    // Units actually used, in the order of the unit table.
    writeln!(w, "  <UnitDefinitions>").unwrap();
    for u in units::UNITS {
        if !info.variables.iter().any(|v| v.unit == Some(u.name)) {
            continue;
        }
        write!(w, r#"    <Unit name="{}"><BaseUnit"#, escape(u.name)).unwrap();
        for (base, e) in [("kg", u.kg), ("m", u.m), ("s", u.s)] {
            if e != 0 {
                write!(w, r#" {base}="{e}""#).unwrap();
            }
        }
        write!(w, "/>").unwrap();
        for (d, factor) in u.display {
            write!(w, r#"<DisplayUnit name="{}" factor="{}"/>"#, escape(*d), num(*factor)).unwrap();
        }
        writeln!(w, "</Unit>").unwrap();
    }
    writeln!(w, "  </UnitDefinitions>").unwrap();

    writeln!(w, "  <LogCategories>").unwrap();
    for (name, d) in LOG_CATEGORIES {
        writeln!(w, r#"    <Category name="{name}" description="{}"/>"#, escape(*d)).unwrap();
    }
    writeln!(w, "  </LogCategories>").unwrap();

    let de = &info.default_experiment;
    write!(
        w,
        r#"  <DefaultExperiment startTime="{}" stopTime="{}" stepSize="{}""#,
        num(de.start_time),
        num(de.stop_time),
        num(de.step_size)
    )
    .unwrap();
    if let Some(tol) = de.tolerance {
        write!(w, r#" tolerance="{}""#, num(tol)).unwrap();
    }
    writeln!(w, "/>").unwrap();

    writeln!(w, "  <ModelVariables>").unwrap();
    for (i, v) in info.variables.iter().enumerate() {
        writeln!(w, "    <!-- {} -->", i + 1).unwrap();
        writeln!(
            w,
            r#"    <ScalarVariable name="{}" valueReference="{}" causality="{}" variability="{}" description="{}">"#,
            escape(v.name),
            v.value_reference,
            v.causality.as_str(),
            v.variability.as_str(),
            escape(v.description)
        )
        .unwrap();
        let tag = match v.start {
            Value::Real(_) => "Real",
            Value::Integer(_) => "Integer",
            Value::Boolean(_) => "Boolean",
        };
        write!(w, "      <{tag}").unwrap();
        if v.has_start {
            write!(w, r#" start="{}""#, value_str(&v.start)).unwrap();
        }
        if let Some(u) = v.unit {
            write!(w, r#" unit="{}""#, escape(u)).unwrap();
        }
        if let Some(d) = v.display_unit {
            write!(w, r#" displayUnit="{}""#, escape(d)).unwrap();
        }
        if tag == "Real"
            && matches!(v.causality, Causality::Input | Causality::Output)
            && let Some(nominal) = v.unit.and_then(units::unit).and_then(|u| u.nominal)
        {
            write!(w, r#" nominal="{}""#, num(nominal)).unwrap();
        }
        let bound = |m: f64| if tag == "Integer" { format!("{}", m as i64) } else { num(m) };
        if let Some(m) = v.min {
            write!(w, r#" min="{}""#, bound(m)).unwrap();
        }
        if let Some(m) = v.max {
            write!(w, r#" max="{}""#, bound(m)).unwrap();
        }
        writeln!(w, "/>").unwrap();
        writeln!(w, "    </ScalarVariable>").unwrap();
    }
    writeln!(w, "  </ModelVariables>").unwrap();

    // Outputs are computed from the state at the last communication point: no direct feedthrough.
    writeln!(w, "  <ModelStructure>").unwrap();
    let outputs: Vec<usize> =
        info.variables.iter().enumerate().filter(|(_, v)| v.causality == Causality::Output).map(|(i, _)| i + 1).collect();
    writeln!(w, "    <Outputs>").unwrap();
    for i in &outputs {
        writeln!(w, r#"      <Unknown index="{i}" dependencies=""/>"#).unwrap();
    }
    writeln!(w, "    </Outputs>").unwrap();
    writeln!(w, "    <InitialUnknowns>").unwrap();
    for i in &outputs {
        writeln!(w, r#"      <Unknown index="{i}"/>"#).unwrap();
    }
    writeln!(w, "    </InitialUnknowns>").unwrap();
    writeln!(w, "  </ModelStructure>").unwrap();
    writeln!(w, "</fmiModelDescription>").unwrap();
    s
}
