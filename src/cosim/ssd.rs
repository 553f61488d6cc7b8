//! The subset of SSP 1.0 system structure descriptions (`.ssd`) the master reads: the components
//! (FMUs) of the top-level system, their connections, and parameter values bound to them (inline
//! `ssv:ParameterValues` or a referenced `.ssv` file). Everything else is ignored. An `.ssp` archive
//! (a zip with `SystemStructure.ssd` at its root and the FMUs, usually under `resources/`) is unpacked
//! with the FMU reader's checks ([`super::fmu::unpack`]: no path traversal, no absolute names, no
//! symbolic link out) and its components must lie inside it. [`write_ssp`] writes a built system
//! back as an `.ssp` that fmpy (`fmpy.ssp`) or another SSP tool can load.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::error::{CosimError, Result};
use super::fmu::{Unpack, enclosed, unpack};
use super::md::{Causality, VarType};
use super::system::{SetValue, System};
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

/// Does the file start like a zip archive (an `.ssp`, not a bare `.ssd`)?
pub fn is_archive(path: &Path) -> bool {
    let mut magic = [0u8; 4];
    std::fs::File::open(path).and_then(|mut f| std::io::Read::read_exact(&mut f, &mut magic)).is_ok() && magic == *b"PK\x03\x04"
}

/// Unpacks an `.ssp` archive and reads its `SystemStructure.ssd`; the components' FMU paths point
/// into the returned folder, which must live until the FMUs are loaded.
pub fn read_ssp(path: &Path) -> Result<(SsdSystem, tempfile::TempDir)> {
    let bad = |message: String| CosimError::NotAnSsp { path: path.to_path_buf(), message };
    let dir = unpack(path, "cosim-ssp-").map_err(|e| match e {
        Unpack::Io(e) => e,
        Unpack::Bad(m) => bad(m),
    })?;
    let ssd = dir.path().join("SystemStructure.ssd");
    if !ssd.is_file() {
        return Err(bad("the archive has no SystemStructure.ssd at its root".into()));
    }
    let (text, _) = read(&ssd)?;
    let system = parse_ssd(&text, &format!("{}!SystemStructure.ssd", path.display()), dir.path(), Some(path))?;
    Ok((system, dir))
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
    parse_ssd(&text, &file, path.parent().unwrap_or(Path::new(".")), None)
}

/// Reads the text of an .ssd (named `file` in messages) whose relative references start at `base`;
/// `archive`: the .ssp it came from, whose folder every reference must stay in.
fn parse_ssd(text: &str, file: &str, base: &Path, archive: Option<&Path>) -> Result<SsdSystem> {
    let file = file.to_string();
    let root = xmltree::parse(text, &file)?;
    if root.name != "SystemStructureDescription" {
        return Err(root.err(&file, format!("the root element is <{}>, not <ssd:SystemStructureDescription>", root.name)));
    }
    let inside = |e: &Element, what: &str, rel: &str| -> Result<PathBuf> {
        if archive.is_some() && enclosed(Path::new("SystemStructure.ssd"), rel).is_none() {
            return Err(e.err(&file, format!("{what} `{rel}` lies outside the archive: refused (an .ssp refers only to its own files)")));
        }
        Ok(base.join(rel))
    };
    let system = root.child("System").ok_or_else(|| root.err(&file, "no <ssd:System> element"))?;
    let mut out = SsdSystem::default();
    if let Some(elements) = system.child("Elements") {
        for comp in elements.children_named("Component") {
            let name = comp.req("name", &file)?.to_string();
            let source = comp.req("source", &file)?;
            let source = source.strip_prefix("file:").unwrap_or(source);
            out.components.push((name.clone(), inside(comp, &format!("component {name}: source"), source)?));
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
                    let ssv = inside(binding, &format!("component {name}: parameter values"), src)?;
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

/// Writes `system` as an SSP 1.0 archive at `path`: `SystemStructure.ssd` with every component (its
/// FMU copied to `resources/`), its inputs and outputs as connectors, the resolved connections
/// (explicit, from an .ssd, or by name), the parameter and start values set (in SI, as `--set`
/// takes them) and the experiment's start and stop time and step.
pub fn write_ssp(system: &System, start: f64, stop: f64, step: f64, path: &Path) -> Result<()> {
    use quick_xml::escape::escape;
    let io = |e: String| CosimError::Io { path: path.to_path_buf(), message: format!("cannot write the SSP archive: {e}") };
    // resources/<file name>, or <component>-<file name> when two different FMUs share a file name
    let mut sources: Vec<(PathBuf, String)> = Vec::new();
    let mut component_source = Vec::new();
    for (i, fmu) in system.fmus.iter().enumerate() {
        let file = fmu.path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_else(|| format!("{}.fmu", system.names[i]));
        let rel = match sources.iter().find(|(p, _)| *p == fmu.path) {
            Some((_, r)) => r.clone(),
            None => {
                let mut r = format!("resources/{file}");
                if sources.iter().any(|(_, x)| *x == r) {
                    r = format!("resources/{}-{file}", system.names[i]);
                }
                sources.push((fmu.path.clone(), r.clone()));
                r
            }
        };
        component_source.push(rel);
    }
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str("<ssd:SystemStructureDescription xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"cosim\" generationTool=\"cosim (artery-cosim)\">\n");
    x.push_str("  <ssd:System name=\"cosim\">\n    <ssd:Elements>\n");
    for (i, fmu) in system.fmus.iter().enumerate() {
        x.push_str(&format!(
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"{}\">\n",
            escape(system.names[i].as_str()),
            escape(component_source[i].as_str())
        ));
        let ports: Vec<_> = fmu.md.variables.iter().filter(|v| matches!(v.causality, Causality::Input | Causality::Output)).collect();
        if !ports.is_empty() {
            x.push_str("        <ssd:Connectors>\n");
            for v in ports {
                let ty = match v.ty {
                    VarType::Real => "<ssc:Real/>",
                    VarType::Integer => "<ssc:Integer/>",
                    VarType::Boolean => "<ssc:Boolean/>",
                    VarType::String => "<ssc:String/>",
                    VarType::Enumeration => "",
                };
                if ty.is_empty() {
                    continue; // an enumeration connector would need the enumeration's definition
                }
                x.push_str(&format!(
                    "          <ssd:Connector name=\"{}\" kind=\"{}\">{ty}</ssd:Connector>\n",
                    escape(v.name.as_str()),
                    v.causality.as_str()
                ));
            }
            x.push_str("        </ssd:Connectors>\n");
        }
        let sets: Vec<_> = system.settings.iter().filter(|s| s.fmu == i).collect();
        if !sets.is_empty() {
            x.push_str("        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n");
            x.push_str("              <ssv:ParameterSet version=\"1.0\" name=\"cosim\">\n                <ssv:Parameters>\n");
            for s in sets {
                let value = match s.value {
                    SetValue::Real(v) => {
                        let var = fmu.md.variable(&s.var);
                        let (f, o) = fmu.md.to_si(var.and_then(|v| v.unit.as_deref()));
                        format!("<ssv:Real value=\"{:?}\"/>", f * v + o)
                    }
                    SetValue::Integer(v) => format!("<ssv:Integer value=\"{v}\"/>"),
                    SetValue::Boolean(v) => format!("<ssv:Boolean value=\"{v}\"/>"),
                };
                x.push_str(&format!("                  <ssv:Parameter name=\"{}\">{value}</ssv:Parameter>\n", escape(s.var.as_str())));
            }
            x.push_str("                </ssv:Parameters>\n              </ssv:ParameterSet>\n");
            x.push_str("            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n");
        }
        x.push_str("      </ssd:Component>\n");
    }
    x.push_str("    </ssd:Elements>\n");
    if !system.connections.is_empty() {
        x.push_str("    <ssd:Connections>\n");
        for c in &system.connections {
            x.push_str(&format!(
                "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>\n",
                escape(system.names[c.from].as_str()),
                escape(c.from_var.as_str()),
                escape(system.names[c.to].as_str()),
                escape(c.to_var.as_str())
            ));
        }
        x.push_str("    </ssd:Connections>\n");
    }
    x.push_str(&format!(
        "  </ssd:System>\n  <ssd:DefaultExperiment startTime=\"{start:?}\" stopTime=\"{stop:?}\">\n    <ssd:Annotations>\n      <ssc:Annotation type=\"org.artery-cosim.cosim\"><cosim stepSize=\"{step:?}\"/></ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>\n</ssd:SystemStructureDescription>\n"
    ));

    let file = std::fs::File::create(path).map_err(|e| io(e.to_string()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated).unix_permissions(0o644);
    zip.start_file("SystemStructure.ssd", opts).map_err(|e| io(e.to_string()))?;
    zip.write_all(x.as_bytes()).map_err(|e| io(e.to_string()))?;
    for (src, rel) in &sources {
        let bytes = std::fs::read(src).map_err(|e| io(format!("{}: {e}", src.display())))?;
        // the FMU is a zip already: stored, not compressed again
        zip.start_file(rel.as_str(), opts.compression_method(zip::CompressionMethod::Stored)).map_err(|e| io(e.to_string()))?;
        zip.write_all(&bytes).map_err(|e| io(e.to_string()))?;
    }
    zip.finish().map_err(|e| io(e.to_string()))?;
    Ok(())
}
