//! Generates the `documentation/index.html` that travels inside each FMU archive, from the same
//! [`ModelInfo`] as the model description (every variable with causality, variability, unit,
//! display unit, start value and description) and the model's prose ([`ModelDoc`]).
//! `cargo run --bin gen-fmu-docs OUTDIR` writes `OUTDIR/<modelIdentifier>/index.html`;
//! `scripts/build-fmus.sh` packs it with the reference result (`docs/reference/`).

use std::fmt::Write;

use quick_xml::escape::escape;

use super::model::{ModelInfo, Value};
use super::xml::LOG_CATEGORIES;

/// The hand-written part of an FMU's documentation page (plain text; it is escaped here).
pub struct ModelDoc {
    /// What the unit models, one paragraph each.
    pub models: &'static [&'static str],
    /// What a user must know before using it, one item each.
    pub limits: &'static [&'static str],
    /// How the reference result (`reference.csv`, `reference.png`) was made.
    pub reference: &'static str,
}

/// The paper the units implement.
pub const PAPER: &str = "\"A Multiscale Approach for Modelling Wave Propagation in an Arterial Segment\": a quasi-1D model of an arterial segment with a Zhou-Fung membrane wall moving radially and axially, coupled to a six-compartment closed-loop lumped circulation (equation numbers on this page are the paper's)";

fn start_text(v: &super::model::Variable) -> String {
    if !v.has_start {
        return String::new();
    }
    match v.start {
        Value::Real(x) => format!("{x:?}"),
        Value::Integer(i) => i.to_string(),
        Value::Boolean(b) => b.to_string(),
    }
}

/// The documentation page of one FMU.
pub fn index_html(info: &ModelInfo, doc: &ModelDoc) -> String {
    let mut s = String::new();
    let w = &mut s;
    let e = |t: &str| escape(t).into_owned();
    writeln!(w, "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">").unwrap();
    writeln!(w, "<title>{} (FMI 2.0 co-simulation)</title>", e(info.model_name)).unwrap();
    writeln!(
        w,
        "<style>body{{font-family:sans-serif;max-width:70em;margin:auto;padding:1em}} table{{border-collapse:collapse}} td,th{{border:1px solid #ccc;padding:2px 6px;text-align:left;vertical-align:top}}</style>\n</head>\n<body>"
    )
    .unwrap();
    writeln!(w, "<!-- Generated from the Rust variable tables by the gen-fmu-docs binary. Do not edit. -->").unwrap();
    writeln!(w, "<h1>{}</h1>", e(info.model_name)).unwrap();
    writeln!(w, "<p>{}</p>", e(info.description)).unwrap();
    writeln!(
        w,
        "<p>FMI 2.0 co-simulation FMU (linux64), version {}, GUID <code>{}</code>, built by artery-cosim. It implements the paper {}.</p>",
        e(info.version),
        e(info.guid),
        e(PAPER)
    )
    .unwrap();
    writeln!(w, "<h2>What it models</h2>").unwrap();
    for p in doc.models {
        writeln!(w, "<p>{}</p>", e(p)).unwrap();
    }
    let de = &info.default_experiment;
    writeln!(
        w,
        "<h2>Default experiment</h2>\n<p>From {} s to {} s with a communication step of {} s.</p>",
        de.start_time, de.stop_time, de.step_size
    )
    .unwrap();
    writeln!(w, "<h2>Limits</h2>\n<ul>").unwrap();
    for l in doc.limits {
        writeln!(w, "<li>{}</li>", e(l)).unwrap();
    }
    writeln!(w, "</ul>").unwrap();
    writeln!(w, "<h2>Variables</h2>").unwrap();
    writeln!(w, "<p>Values are SI; the display unit is what a tool may show. Outputs have no start value (computed).</p>").unwrap();
    writeln!(
        w,
        "<table id=\"variables\">\n<tr><th>name</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>display unit</th><th>start</th><th>description</th></tr>"
    )
    .unwrap();
    for v in &info.variables {
        let ty = match v.start {
            Value::Real(_) => "Real",
            Value::Integer(_) => "Integer",
            Value::Boolean(_) => "Boolean",
        };
        writeln!(
            w,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{ty}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            e(v.name),
            v.causality.as_str(),
            v.variability.as_str(),
            e(v.unit.unwrap_or("")),
            e(v.display_unit.unwrap_or("")),
            e(&start_text(v)),
            e(v.description)
        )
        .unwrap();
    }
    writeln!(w, "</table>").unwrap();
    writeln!(w, "<h2>Log categories</h2>\n<ul>").unwrap();
    for (name, d) in LOG_CATEGORIES {
        writeln!(w, "<li><code>{name}</code>: {}</li>", e(d)).unwrap();
    }
    writeln!(w, "</ul>").unwrap();
    writeln!(
        w,
        "<h2>Reference result</h2>\n<p>{} Values in <a href=\"reference.csv\">reference.csv</a> (SI units).</p>\n<p><img src=\"reference.png\" alt=\"reference result of {}\"></p>",
        e(doc.reference),
        e(info.model_name)
    )
    .unwrap();
    writeln!(w, "</body>\n</html>").unwrap();
    s
}
