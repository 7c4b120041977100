//! WKT (OGC 01-009 "WKT1" and ISO 19162 "WKT2") read as a tree, for what
//! ingest needs of it: the horizontal part of a compound CRS, its EPSG
//! authority or name, and the length units of the horizontal and vertical
//! axes. Nothing is projected from the WKT itself; the EPSG definition does that.

/// One bracketed WKT node: `KEY[item, item, …]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// The keyword, upper-cased (`PROJCS`, `COMPOUNDCRS`, `UNIT`, …).
    pub key: String,
    /// Its items in order.
    pub items: Vec<Item>,
}

/// An item inside a node.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// A quoted string.
    Text(String),
    /// A number.
    Number(f64),
    /// A bare word (WKT2 enumerations such as `east`, `Cartesian`).
    Word(String),
    /// A nested node.
    Node(Node),
}

/// A length unit as a WKT states it: its name and metres per unit.
#[derive(Debug, Clone, PartialEq)]
pub struct WktUnit {
    /// Name, e.g. "US survey foot".
    pub name: String,
    /// Metres per unit (the conversion factor of the UNIT node).
    pub m_per_unit: f64,
}

/// Parses a WKT string (either bracket style); `None` when it is not one.
pub fn parse(wkt: &str) -> Option<Node> {
    let chars: Vec<char> = wkt.trim().trim_end_matches('\0').chars().collect();
    let mut at = 0;
    let node = parse_node(&chars, &mut at, 0)?;
    Some(node)
}

/// Deepest nesting accepted (real CRSs use under 10; a corrupt VLR must not
/// overflow the stack).
const MAX_DEPTH: usize = 64;

fn skip_space(c: &[char], at: &mut usize) {
    while *at < c.len() && c[*at].is_whitespace() {
        *at += 1;
    }
}

fn parse_word(c: &[char], at: &mut usize) -> String {
    let start = *at;
    while *at < c.len() && (c[*at].is_alphanumeric() || "_.+-".contains(c[*at])) {
        *at += 1;
    }
    c[start..*at].iter().collect()
}

fn parse_node(c: &[char], at: &mut usize, depth: usize) -> Option<Node> {
    if depth > MAX_DEPTH {
        return None;
    }
    skip_space(c, at);
    let key = parse_word(c, at).to_ascii_uppercase();
    skip_space(c, at);
    if key.is_empty() || *at >= c.len() || !matches!(c[*at], '[' | '(') {
        return None;
    }
    *at += 1;
    let mut items = Vec::new();
    loop {
        skip_space(c, at);
        let ch = *c.get(*at)?;
        match ch {
            ']' | ')' => {
                *at += 1;
                return Some(Node { key, items });
            }
            ',' => *at += 1,
            '"' => items.push(Item::Text(parse_text(c, at)?)),
            _ => {
                let save = *at;
                let word = parse_word(c, at);
                if word.is_empty() {
                    // A stray character (a damaged byte): skip it.
                    *at += 1;
                    continue;
                }
                skip_space(c, at);
                if matches!(c.get(*at), Some('[' | '(')) {
                    *at = save;
                    items.push(Item::Node(parse_node(c, at, depth + 1)?));
                } else if let Ok(v) = word.parse::<f64>() {
                    items.push(Item::Number(v));
                } else {
                    items.push(Item::Word(word));
                }
            }
        }
    }
}

/// A quoted string; `""` inside is one quote (WKT2's escape).
fn parse_text(c: &[char], at: &mut usize) -> Option<String> {
    *at += 1;
    let mut s = String::new();
    loop {
        let ch = *c.get(*at)?;
        *at += 1;
        if ch == '"' {
            if c.get(*at) == Some(&'"') {
                s.push('"');
                *at += 1;
            } else {
                return Some(s);
            }
        } else {
            s.push(ch);
        }
    }
}

/// Keywords of a horizontal (projected or geographic) CRS node.
const HORIZONTAL: [&str; 10] = [
    "PROJCS",
    "GEOGCS",
    "PROJCRS",
    "PROJECTEDCRS",
    "GEOGCRS",
    "GEOGRAPHICCRS",
    "GEODCRS",
    "GEODETICCRS",
    "BASEGEOGCRS",
    "GEOCCS",
];
/// Keywords of a vertical CRS node.
const VERTICAL: [&str; 3] = ["VERT_CS", "VERTCRS", "VERTICALCRS"];
/// Keywords of a compound CRS node.
const COMPOUND: [&str; 2] = ["COMPD_CS", "COMPOUNDCRS"];

impl Node {
    /// The node's name: its first quoted string.
    pub fn name(&self) -> Option<&str> {
        self.items.iter().find_map(|i| match i {
            Item::Text(t) => Some(t.as_str()),
            _ => None,
        })
    }

    /// The nodes directly inside this one.
    pub fn children(&self) -> impl Iterator<Item = &Node> {
        self.items.iter().filter_map(|i| match i {
            Item::Node(n) => Some(n),
            _ => None,
        })
    }

    fn child(&self, keys: &[&str]) -> Option<&Node> {
        self.children().find(|n| keys.contains(&n.key.as_str()))
    }

    /// The EPSG code of this node itself: a direct `AUTHORITY["EPSG","n"]`
    /// (WKT1) or `ID["EPSG",n]` (WKT2); those of nested nodes (datum, unit,
    /// base CRS) do not count.
    pub fn epsg(&self) -> Option<u16> {
        self.children()
            .filter(|n| n.key == "AUTHORITY" || n.key == "ID")
            .filter(|n| n.name().is_some_and(|a| a.eq_ignore_ascii_case("EPSG")))
            .find_map(|n| match n.items.get(1)? {
                Item::Text(t) => t.trim().parse().ok(),
                Item::Number(v) if *v >= 1.0 && *v <= f64::from(u16::MAX) => Some(*v as u16),
                _ => None,
            })
    }

    /// The length unit of this CRS node's axes: a direct `UNIT`/`LENGTHUNIT`
    /// (WKT1, and WKT2 for all axes), else the first one inside an `AXIS`
    /// (WKT2 per axis). Units inside the conversion's parameters or the base
    /// CRS are not the axes' and do not count.
    pub fn length_unit(&self) -> Option<WktUnit> {
        let direct = self.child(&["UNIT", "LENGTHUNIT"]);
        let in_axis = || {
            self.children()
                .filter(|n| n.key == "AXIS")
                .find_map(|a| a.child(&["UNIT", "LENGTHUNIT"]))
        };
        let unit = direct.or_else(in_axis)?;
        let factor = unit.items.iter().find_map(|i| match i {
            Item::Number(v) => Some(*v),
            _ => None,
        })?;
        Some(WktUnit {
            name: unit.name().unwrap_or("").to_string(),
            m_per_unit: factor,
        })
    }

    /// True for a projected or geographic CRS node.
    pub fn is_horizontal(&self) -> bool {
        HORIZONTAL.contains(&self.key.as_str())
    }
}

/// The parts of a (possibly compound) CRS.
#[derive(Debug, Clone, PartialEq)]
pub struct Parts<'a> {
    /// The horizontal CRS node.
    pub horizontal: Option<&'a Node>,
    /// The vertical CRS node.
    pub vertical: Option<&'a Node>,
}

/// Splits a CRS node into its horizontal and vertical parts: a compound's
/// children, or the node itself.
pub fn parts(root: &Node) -> Parts<'_> {
    if COMPOUND.contains(&root.key.as_str()) {
        Parts {
            horizontal: root.child(&HORIZONTAL),
            vertical: root.child(&VERTICAL),
        }
    } else if VERTICAL.contains(&root.key.as_str()) {
        Parts {
            horizontal: None,
            vertical: Some(root),
        }
    } else {
        Parts {
            horizontal: Some(root).filter(|n| n.is_horizontal()),
            vertical: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wkt1_compound_gives_both_parts_and_units() {
        let wkt = r#"COMPD_CS["NAD83 / Oregon LCC (m) + NAVD88 height (ftUS)",PROJCS["NAD83 / Oregon LCC (m)",GEOGCS["NAD83",UNIT["degree",0.0174532925199433]],PROJECTION["Lambert_Conformal_Conic_2SP"],PARAMETER["false_easting",400000],UNIT["metre",1,AUTHORITY["EPSG","9001"]],AUTHORITY["EPSG","2991"]],VERT_CS["NAVD88 height (ftUS)",VERT_DATUM["North American Vertical Datum 1988",2005],UNIT["US survey foot",0.304800609601219],AXIS["Gravity-related height",UP]]]"#;
        let root = parse(wkt).unwrap();
        let p = parts(&root);
        let h = p.horizontal.unwrap();
        assert_eq!(h.epsg(), Some(2991));
        assert_eq!(h.length_unit().unwrap().m_per_unit, 1.0);
        let v = p.vertical.unwrap().length_unit().unwrap();
        assert!((v.m_per_unit - 1200.0 / 3937.0).abs() < 1e-12, "{v:?}");
        assert_eq!(root.epsg(), None);
    }

    #[test]
    fn wkt2_units_per_axis_and_ids_as_numbers() {
        let wkt = r#"COMPOUNDCRS["x + y",PROJCRS["NAD83 / Mississippi West (ftUS)",BASEGEOGCRS["NAD83",ID["EPSG",4269]],CONVERSION["SPCS83",PARAMETER["False easting",2296583.333,LENGTHUNIT["US survey foot",0.304800609601219]]],CS[Cartesian,2],AXIS["easting (X)",east,ORDER[1],LENGTHUNIT["US survey foot",0.304800609601219]],AXIS["northing (Y)",north,ORDER[2],LENGTHUNIT["US survey foot",0.304800609601219]],ID["EPSG",2255]],VERTCRS["NAVD88 height",VDATUM["NAVD88"],CS[vertical,1],AXIS["up",up,LENGTHUNIT["metre",1]]]]"#;
        let root = parse(wkt).unwrap();
        let p = parts(&root);
        let h = p.horizontal.unwrap();
        assert_eq!(h.epsg(), Some(2255));
        assert!((h.length_unit().unwrap().m_per_unit - 0.3048006096).abs() < 1e-9);
        assert_eq!(p.vertical.unwrap().length_unit().unwrap().m_per_unit, 1.0);
    }

    #[test]
    fn multibyte_names_and_damage_do_not_break_it() {
        let root = parse("PROJCS[\"Zürich ∂\",\u{FFFD},ID[\"EPSG\",2056]]").unwrap();
        assert_eq!(root.epsg(), Some(2056));
        assert_eq!(root.name(), Some("Zürich ∂"));
        assert!(parse("PROJCS[\"unterminated").is_none());
        assert!(parse(&"A[".repeat(1000)).is_none());
        assert!(parse("").is_none());
    }
}
