//! A small, tolerant XML element tree over quick-xml, shared by the modelDescription.xml and the
//! SSP .ssd readers: element and attribute names without namespace prefixes, each element with
//! the line it starts on, so that a missing required attribute can be reported with its line.
//! Unknown elements and attributes are simply carried along and ignored by the readers.

use quick_xml::XmlVersion;
use quick_xml::events::{BytesStart, Event};

use super::error::{CosimError, Result};

#[derive(Clone, Debug)]
pub struct Element {
    pub name: String,
    pub attrs: Vec<(String, String)>,
    pub children: Vec<Element>,
    pub line: usize,
}

impl Element {
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    /// A required attribute, or an error naming the element, the attribute and the line.
    pub fn req(&self, key: &str, file: &str) -> Result<&str> {
        self.attr(key).ok_or_else(|| CosimError::Xml {
            file: file.to_string(),
            line: self.line,
            message: format!("<{}> has no required attribute {key}", self.name),
        })
    }

    pub fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    pub fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }

    pub fn err(&self, file: &str, message: impl Into<String>) -> CosimError {
        CosimError::Xml { file: file.to_string(), line: self.line, message: message.into() }
    }
}

fn line_of(text: &str, pos: u64) -> usize {
    let pos = (pos as usize).min(text.len());
    1 + text.as_bytes()[..pos].iter().filter(|b| **b == b'\n').count()
}

fn element(e: &BytesStart, text: &str, pos: u64, file: &str) -> Result<Element> {
    let line = line_of(text, pos);
    let mut attrs = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|err| CosimError::Xml { file: file.into(), line, message: format!("malformed attribute: {err}") })?;
        let value = a.normalized_value(XmlVersion::Implicit1_0).map_err(|err| CosimError::Xml {
            file: file.into(),
            line,
            message: format!("bad attribute value: {err}"),
        })?;
        attrs.push((a.key.local_name().as_ref().to_string(), value.into_owned()));
    }
    Ok(Element { name: e.name().local_name().as_ref().to_string(), attrs, children: Vec::new(), line })
}

/// Parses `text` (the contents of `file`, used in messages) into its root element.
pub fn parse(text: &str, file: &str) -> Result<Element> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    loop {
        let pos = reader.buffer_position();
        let ev = reader.read_event().map_err(|err| CosimError::Xml {
            file: file.into(),
            line: line_of(text, reader.error_position()),
            message: format!("malformed XML: {err}"),
        })?;
        match ev {
            Event::Start(e) => stack.push(element(&e, text, pos, file)?),
            Event::Empty(e) => {
                let el = element(&e, text, pos, file)?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(el),
                    None if root.is_none() => root = Some(el),
                    None => {}
                }
            }
            Event::End(_) => {
                let Some(el) = stack.pop() else {
                    return Err(CosimError::Xml { file: file.into(), line: line_of(text, pos), message: "unexpected closing tag".into() });
                };
                match stack.last_mut() {
                    Some(parent) => parent.children.push(el),
                    None if root.is_none() => root = Some(el),
                    None => {}
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if let Some(open) = stack.last() {
        return Err(open.err(file, format!("<{}> is never closed", open.name)));
    }
    root.ok_or_else(|| CosimError::Xml { file: file.into(), line: 1, message: "no root element".into() })
}
