//! A small element tree read with xml-rs, for the LandXML and OpenDRIVE
//! readers: element local names (namespaces dropped, so any prefix or
//! default namespace reads alike), attributes by name in any order, text
//! trimmed; comments, processing instructions and whitespace skipped.

use std::path::Path;

use xml::common::Position;
use xml::reader::{EventReader, ParserConfig, XmlEvent};

use super::{Alignment, PlanElement, StartPose, VerticalElement};
use crate::error::{Error, Result};

/// One element: its local name, attributes, child elements and text.
#[derive(Debug, Clone, Default)]
pub(crate) struct Element {
    pub name: String,
    pub attributes: Vec<(String, String)>,
    pub children: Vec<Element>,
    pub text: String,
    /// 1-based line of the start tag, for error messages.
    pub line: u64,
}

impl Element {
    /// The value of attribute `key`, if present.
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.trim())
    }

    /// The first child named `name`.
    pub fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    /// Every child named `name`, in document order.
    pub fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }

    /// The first descendant (depth first) named `name`.
    pub fn find(&self, name: &str) -> Option<&Element> {
        self.children.iter().find_map(|c| {
            if c.name == name {
                Some(c)
            } else {
                c.find(name)
            }
        })
    }
}

/// Parses `bytes` (the contents of `path`) into its root element.
pub(crate) fn parse(path: &Path, bytes: &[u8]) -> Result<Element> {
    let mut config = ParserConfig::new();
    config.trim_whitespace = true;
    config.ignore_comments = true;
    config.cdata_to_characters = true;
    config.coalesce_characters = true;
    let mut reader = EventReader::new_with_config(bytes, config);
    let mut stack: Vec<Element> = Vec::new();
    loop {
        let line = reader.position().row + 1;
        let event = reader.next().map_err(|e| Error::Table {
            path: path.to_path_buf(),
            location: format!(
                "line {}, column {}: ",
                e.position().row + 1,
                e.position().column + 1
            ),
            message: format!("not well-formed XML ({})", e.msg()),
        })?;
        match event {
            XmlEvent::StartElement {
                name, attributes, ..
            } => stack.push(Element {
                name: name.local_name,
                attributes: attributes
                    .into_iter()
                    .map(|a| (a.name.local_name, a.value))
                    .collect(),
                line,
                ..Element::default()
            }),
            XmlEvent::Characters(text) => {
                if let Some(top) = stack.last_mut() {
                    top.text.push_str(text.trim());
                }
            }
            XmlEvent::EndElement { .. } => {
                let done = stack.pop().expect("xml-rs balances elements");
                match stack.last_mut() {
                    Some(parent) => parent.children.push(done),
                    None => return Ok(done),
                }
            }
            XmlEvent::EndDocument => {
                return Err(Error::Table {
                    path: path.to_path_buf(),
                    location: String::new(),
                    message: "the XML document has no root element".into(),
                });
            }
            _ => {}
        }
    }
}

/// Escapes text for an attribute value or element content.
pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for ch in text.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// A malformed-file error at `element`'s line.
/// The alignment a file's plan and profile describe; no profile reads as
/// level at z = 0 (`what`: "alignment" or "road", for the message).
pub(crate) fn assemble(
    path: &Path,
    start: StartPose,
    plan: Vec<PlanElement>,
    profile: Option<Vec<VerticalElement>>,
    what: &str,
) -> Result<Alignment> {
    let profile = profile.unwrap_or_else(|| {
        vec![VerticalElement {
            s_ini_m: 0.0,
            length_m: plan.last().map_or(0.0, PlanElement::s_final_m),
            z_ini_m: 0.0,
            grade_ini: 0.0,
            grade_final: 0.0,
        }]
    });
    Alignment::new(start, plan, profile).map_err(|e| Error::Table {
        path: path.to_path_buf(),
        location: String::new(),
        message: format!("the {what} it describes is not valid: {e}"),
    })
}

pub(crate) fn bad(path: &Path, element: &Element, message: String) -> Error {
    Error::Table {
        path: path.to_path_buf(),
        location: format!("line {}, <{}>: ", element.line, element.name),
        message,
    }
}

/// Attribute `key` of `element` as a finite number.
pub(crate) fn number(path: &Path, element: &Element, key: &str) -> Result<f64> {
    let text = element.attr(key).ok_or_else(|| {
        bad(
            path,
            element,
            format!("attribute `{key}` is missing (expected a number)"),
        )
    })?;
    parse_number(text).ok_or_else(|| {
        bad(
            path,
            element,
            format!("attribute `{key}` = \"{text}\" is not a finite number"),
        )
    })
}

/// A finite number from text.
pub(crate) fn parse_number(text: &str) -> Option<f64> {
    text.trim().parse::<f64>().ok().filter(|v| v.is_finite())
}

/// The date and time ("YYYY-MM-DD", "HH:MM:SS", UTC) to stamp a file
/// with: `SOURCE_DATE_EPOCH` when set (the reproducible-builds convention,
/// for byte-identical outputs), else now.
pub(crate) fn stamp() -> (String, String) {
    let secs = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|v| v.trim().parse::<i64>().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs() as i64)
        });
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let (y, m, d) = civil_from_days(days);
    (
        format!("{y:04}-{m:02}-{d:02}"),
        format!("{:02}:{:02}:{:02}", rem / 3600, rem % 3600 / 60, rem % 60),
    )
}

/// The proleptic Gregorian date of a day count from 1970-01-01: shift the
/// era to start on 0000-03-01 so leap days fall at the end of each year,
/// then split into 400-year eras, years of the era and days of the year.
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

#[cfg(test)]
mod tests {
    #[test]
    fn calendar_dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(20_805), (2026, 12, 18));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
    }

    use super::*;

    #[test]
    fn tolerant_of_namespaces_comments_order_and_whitespace() {
        let text = br#"<?xml version="1.0"?>
            <!-- a comment -->
            <a:Root xmlns:a="urn:x" two = "2" one="1">
              <Child   z="3"/> <!-- another -->
              <Child>  text &amp; more <![CDATA[<raw>]]> </Child>
            </a:Root>"#;
        let root = parse(Path::new("t.xml"), text).unwrap();
        assert_eq!(root.name, "Root");
        assert_eq!((root.attr("one"), root.attr("two")), (Some("1"), Some("2")));
        let kids: Vec<_> = root.children_named("Child").collect();
        assert_eq!(kids.len(), 2);
        assert_eq!(kids[0].attr("z"), Some("3"));
        assert!(kids[1].text.contains("text & more") && kids[1].text.contains("<raw>"));
        assert_eq!(escape("a<\"&'>"), "a&lt;&quot;&amp;&apos;&gt;");
    }

    #[test]
    fn malformed_files_name_the_line() {
        let e = parse(Path::new("bad.xml"), b"<a>\n<b></a>")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("bad.xml: line 2"), "{e}");
        let e = parse(Path::new("empty.xml"), b"").unwrap_err().to_string();
        assert!(e.contains("empty.xml"), "{e}");
    }
}
