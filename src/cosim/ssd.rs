//! The subset of SSP 1.0 system structure descriptions (`.ssd`) the master reads: the components
//! (FMUs) of the top-level system, their connections, and parameter values bound to them (inline
//! `ssv:ParameterValues` or a referenced `.ssv` file). Everything else is ignored.

use std::path::{Path, PathBuf};

use super::error::{CosimError, Result};
use super::xmltree::{self, Element};

#[derive(Clone, Debug, Default)]
pub struct SsdSystem {
    /// (component name, FMU path resolved against the .ssd's folder).
    pub components: Vec<(String, PathBuf)>,
    /// (start element, start connector, end element, end connector).
    pub connections: Vec<(String, String, String, String)>,
    /// (component, parameter, value as text).
    pub parameters: Vec<(String, String, String)>,
}

fn read(path: &Path) -> Result<(String, String)> {
    if !path.exists() {
        return Err(CosimError::MissingFile { path: path.to_path_buf() });
    }
    let text = std::fs::read_to_string(path).map_err(|e| CosimError::Io { path: path.to_path_buf(), message: e.to_string() })?;
    Ok((text, path.display().to_string()))
}

/// `ssv:Parameter` elements (under `ParameterSet/Parameters`) as (name, value text).
fn parameter_values(set: &Element, file: &str) -> Result<Vec<(String, String)>> {
    let mut out = Vec::new();
    let params = set.child("Parameters").map(|p| p.children.as_slice()).unwrap_or(&[]);
    for p in params.iter().filter(|p| p.name == "Parameter") {
        let name = p.req("name", file)?;
        let v = p
            .children
            .iter()
            .find(|c| matches!(c.name.as_str(), "Real" | "Integer" | "Boolean" | "String" | "Enumeration"))
            .ok_or_else(|| p.err(file, format!("parameter {name} has no value element (<ssv:Real value=...> etc.)")))?;
        out.push((name.to_string(), v.req("value", file)?.to_string()));
    }
    Ok(out)
}

pub fn read_ssd(path: &Path) -> Result<SsdSystem> {
    let (text, file) = read(path)?;
    let root = xmltree::parse(&text, &file)?;
    if root.name != "SystemStructureDescription" {
        return Err(root.err(&file, format!("the root element is <{}>, not <ssd:SystemStructureDescription>", root.name)));
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let system = root.child("System").ok_or_else(|| root.err(&file, "no <ssd:System> element"))?;
    let mut out = SsdSystem::default();
    if let Some(elements) = system.child("Elements") {
        for comp in elements.children_named("Component") {
            let name = comp.req("name", &file)?.to_string();
            let source = comp.req("source", &file)?;
            let source = source.strip_prefix("file:").unwrap_or(source);
            out.components.push((name.clone(), base.join(source)));
            for binding in comp.child("ParameterBindings").map(|b| b.children.as_slice()).unwrap_or(&[]) {
                if binding.name != "ParameterBinding" {
                    continue;
                }
                let prefix = binding.attr("prefix").unwrap_or("");
                let mut values = Vec::new();
                if let Some(pv) = binding.child("ParameterValues") {
                    for set in pv.children_named("ParameterSet") {
                        values.extend(parameter_values(set, &file)?);
                    }
                } else if let Some(src) = binding.attr("source") {
                    let ssv = base.join(src);
                    let (t, f) = read(&ssv)?;
                    let set = xmltree::parse(&t, &f)?;
                    values.extend(parameter_values(&set, &f)?);
                }
                for (n, v) in values {
                    let n = n.strip_prefix(prefix).unwrap_or(&n).to_string();
                    out.parameters.push((name.clone(), n, v));
                }
            }
        }
    }
    if let Some(conns) = system.child("Connections") {
        for c in conns.children_named("Connection") {
            let (Some(se), Some(ee)) = (c.attr("startElement"), c.attr("endElement")) else {
                return Err(c.err(&file, "connections to the system's own connectors (no startElement or endElement) are not supported"));
            };
            out.connections.push((
                se.to_string(),
                c.req("startConnector", &file)?.to_string(),
                ee.to_string(),
                c.req("endConnector", &file)?.to_string(),
            ));
        }
    }
    Ok(out)
}
