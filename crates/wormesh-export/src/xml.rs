//! What the MJCF and URDF writers share: an XML writer (quick-xml, two-space indentation,
//! text and attribute values escaped) and the way numbers and vectors are printed.

use crate::ExportError;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};
use quick_xml::Writer;

/// An XML document being written into memory.
pub(crate) struct Xml {
    writer: Writer<Vec<u8>>,
}

impl Xml {
    /// An empty document, indented by two spaces per level.
    pub(crate) fn new() -> Self {
        Self {
            writer: Writer::new_with_indent(Vec::new(), b' ', 2),
        }
    }

    fn write(&mut self, event: Event) {
        // `Write` for `Vec<u8>` cannot fail.
        self.writer
            .write_event(event)
            .expect("writing XML into memory");
    }

    /// The declaration `<?xml version="1.0"?>`.
    pub(crate) fn decl(&mut self) {
        self.write(Event::Decl(BytesDecl::new("1.0", None, None)));
    }

    /// A comment `<!--text-->` (a `--` in `text`, which a comment cannot hold, is split).
    pub(crate) fn comment(&mut self, text: &str) {
        let mut text = text.to_string();
        while text.contains("--") {
            text = text.replace("--", "- -");
        }
        self.write(Event::Comment(BytesText::from_escaped(text)));
    }

    fn tag<'a>(name: &'a str, attributes: &[(&str, &str)]) -> BytesStart<'a> {
        // `(&str, &str)` attributes are escaped by quick-xml.
        BytesStart::new(name).with_attributes(attributes.iter().copied())
    }

    /// Opens element `name`.
    pub(crate) fn start(&mut self, name: &str, attributes: &[(&str, &str)]) {
        self.write(Event::Start(Self::tag(name, attributes)));
    }

    /// Closes element `name`.
    pub(crate) fn end(&mut self, name: &str) {
        self.write(Event::End(BytesEnd::new(name)));
    }

    /// An empty element `<name .../>`.
    pub(crate) fn empty(&mut self, name: &str, attributes: &[(&str, &str)]) {
        self.write(Event::Empty(Self::tag(name, attributes)));
    }

    /// The document's text, ending in a newline.
    pub(crate) fn finish(self) -> String {
        let mut text = String::from_utf8(self.writer.into_inner()).expect("XML written from str");
        text.push('\n');
        text
    }
}

/// Checks that a name from the user (a formation's) can go into an XML attribute: escaping
/// takes care of `"`, `<`, `&`, but control characters have no place in XML 1.0 text.
pub(crate) fn check_name(format: &str, name: &str) -> Result<(), ExportError> {
    match name
        .chars()
        .find(|&c| c.is_control() || c == '\u{FFFE}' || c == '\u{FFFF}')
    {
        Some(c) => Err(ExportError::Unsupported(format!(
            "formation name {name:?} holds the character {c:?}, which {format} (XML) cannot"
        ))),
        None => Ok(()),
    }
}

/// A 3-vector as MJCF/URDF text.
pub(crate) fn v3(v: [f64; 3]) -> String {
    format!("{} {} {}", fmt(v[0]), fmt(v[1]), fmt(v[2]))
}

/// A number with enough digits and no noise (rounded to 1e-9, and -0 printed as 0).
pub(crate) fn fmt(x: f64) -> String {
    let r = (x * 1e9).round() / 1e9;
    let s = format!("{r}");
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// `v` times `k`.
pub(crate) fn scale(v: [f64; 3], k: f64) -> [f64; 3] {
    [v[0] * k, v[1] * k, v[2] * k]
}
