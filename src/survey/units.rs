//! Length units of a point cloud's coordinates, horizontal and vertical, as
//! its CRS VLRs declare them: GeoTIFF ProjLinearUnitsGeoKey (3076, with
//! ProjLinearUnitSizeGeoKey 3077 when user-defined) and VerticalUnitsGeoKey
//! (4099), or the `UNIT`/`LENGTHUNIT` of a WKT's horizontal and vertical parts
//! (WKT1 `COMPD_CS`, WKT2 `COMPOUNDCRS`).
//!
//! A declared horizontal unit overrides the EPSG CRS's own: PDAL's
//! mvk-thin.las says ProjectedCSType 26995 (metres) with ProjLinearUnits
//! 9003, and its numbers are US survey feet (GDAL and PDAL read it so).

use std::collections::HashMap;

use super::crs::{Crs, CrsError};
use super::wkt;

/// A length unit: its name and metres per unit.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearUnit {
    /// Name, e.g. "US survey foot".
    pub name: String,
    /// Metres per unit.
    pub m_per_unit: f64,
}

/// Metres per US survey foot (1200/3937, exact by definition).
pub const US_SURVEY_FOOT_M: f64 = 1200.0 / 3937.0;
/// Metres per international foot (exact).
pub const FOOT_M: f64 = 0.3048;

impl LinearUnit {
    fn new(name: &str, m_per_unit: f64) -> LinearUnit {
        LinearUnit {
            name: name.to_string(),
            m_per_unit,
        }
    }

    /// The metre.
    pub fn metre() -> LinearUnit {
        LinearUnit::new("metre", 1.0)
    }

    /// A unit by EPSG unit code (9001 metre, 9002 foot, 9003 US survey
    /// foot, 9005 Clarke's foot, 9036 kilometre).
    pub fn from_epsg(code: u16) -> Option<LinearUnit> {
        Some(match code {
            9001 => LinearUnit::metre(),
            9002 => LinearUnit::new("foot", FOOT_M),
            9003 => LinearUnit::new("US survey foot", US_SURVEY_FOOT_M),
            9005 => LinearUnit::new("Clarke's foot", 0.304_797_265_4),
            9036 => LinearUnit::new("kilometre", 1000.0),
            _ => return None,
        })
    }

    /// The unit with this factor, named when it is a known one.
    pub fn from_factor(m_per_unit: f64) -> LinearUnit {
        for code in [9001, 9002, 9003, 9005, 9036] {
            let u = LinearUnit::from_epsg(code).expect("known code");
            if (u.m_per_unit - m_per_unit).abs() <= 1e-9 * m_per_unit.abs() {
                return u;
            }
        }
        LinearUnit::new(&format!("unit of {m_per_unit} m"), m_per_unit)
    }

    /// A `survey.z_unit` value: "m", "ft" or "us_ft" ("auto" is `None`).
    pub fn from_key(key: &str) -> Option<LinearUnit> {
        match key {
            "m" => LinearUnit::from_epsg(9001),
            "ft" => LinearUnit::from_epsg(9002),
            "us_ft" => LinearUnit::from_epsg(9003),
            _ => None,
        }
    }

    /// A factor a CRS declares: finite and between a millimetre and a
    /// kilometre per unit (anything else is a corrupt or unusable unit).
    fn checked(self, what: &str) -> Result<LinearUnit, CrsError> {
        if self.m_per_unit.is_finite() && (1e-3..=1e3).contains(&self.m_per_unit) {
            Ok(self)
        } else {
            Err(CrsError(format!(
                "{what} gives {} m per unit, not a length unit (expected about 1 for metres, 0.3048 for feet): set survey.crs and survey.z_unit",
                self.m_per_unit
            )))
        }
    }
}

/// What a file's CRS VLRs declare.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Declared {
    /// The horizontal CRS (EPSG).
    pub crs: Option<Crs>,
    /// The horizontal unit, when declared apart from the EPSG CRS (a
    /// GeoTIFF key or a WKT `UNIT`).
    pub xy_unit: Option<LinearUnit>,
    /// The vertical unit, when declared.
    pub z_unit: Option<LinearUnit>,
    /// Where they came from, e.g. "WKT COMPD_CS" or "GeoTIFF keys".
    pub source: String,
}

/// The CRS and units of a WKT (plain or compound, WKT1 or WKT2).
pub fn from_wkt(text: &str) -> Result<Declared, CrsError> {
    let root = wkt::parse(text).ok_or_else(|| {
        CrsError("the WKT cannot be parsed (unbalanced brackets or quotes)".into())
    })?;
    let parts = wkt::parts(&root);
    let h = parts.horizontal.ok_or_else(|| {
        CrsError(format!(
            "the WKT ({}) has no horizontal (projected or geographic) CRS: set survey.crs",
            root.key
        ))
    })?;
    let crs = Crs::from_wkt_node(h)?;
    let xy_unit = if crs.is_geographic() {
        None
    } else {
        h.length_unit()
            .map(|u| LinearUnit::from_factor(u.m_per_unit).checked("the WKT's horizontal UNIT"))
            .transpose()?
    };
    let z_unit = parts
        .vertical
        .and_then(|v| v.length_unit())
        .map(|u| LinearUnit::from_factor(u.m_per_unit).checked("the WKT's vertical UNIT"))
        .transpose()?;
    Ok(Declared {
        crs: Some(crs),
        xy_unit,
        z_unit,
        source: format!("WKT {}", root.key),
    })
}

/// A GeoTIFF key's value.
#[derive(Debug, Clone, PartialEq)]
pub enum GeoValue {
    /// A short stored in the key directory.
    Short(u16),
    /// Doubles from GeoDoubleParamsTag.
    Doubles(Vec<f64>),
    /// Text from GeoAsciiParamsTag.
    Text(String),
}

/// GeoTIFF keys by id.
pub type GeoKeys = HashMap<u16, GeoValue>;

const PROJECTED_CS_TYPE: u16 = 3072;
const GEOGRAPHIC_TYPE: u16 = 2048;
const PROJ_LINEAR_UNITS: u16 = 3076;
const PROJ_LINEAR_UNIT_SIZE: u16 = 3077;
const VERTICAL_UNITS: u16 = 4099;
/// GeoTIFF's "user-defined" code.
const USER_DEFINED: u16 = 32767;

fn short(keys: &GeoKeys, id: u16) -> Option<u16> {
    match keys.get(&id) {
        Some(GeoValue::Short(v)) if *v != 0 => Some(*v),
        _ => None,
    }
}

/// A unit key: an EPSG unit code, or user-defined with its size key.
fn unit_key(
    keys: &GeoKeys,
    id: u16,
    name: &str,
    size: Option<(u16, &str)>,
) -> Result<Option<LinearUnit>, CrsError> {
    let Some(code) = short(keys, id) else {
        return Ok(None);
    };
    if code == USER_DEFINED {
        let Some((size_id, size_name)) = size else {
            return Err(CrsError(format!(
                "{name} ({id}) is user-defined (32767), and GeoTIFF has no key giving its size: set survey.z_unit (\"m\", \"ft\" or \"us_ft\")"
            )));
        };
        return match keys.get(&size_id) {
            Some(GeoValue::Doubles(d)) if !d.is_empty() => LinearUnit::from_factor(d[0])
                .checked(&format!("{size_name} ({size_id})"))
                .map(Some),
            _ => Err(CrsError(format!(
                "{name} ({id}) is user-defined (32767) but {size_name} ({size_id}) is missing: set survey.crs (and survey.z_unit)"
            ))),
        };
    }
    LinearUnit::from_epsg(code).map(Some).ok_or_else(|| {
        CrsError(format!(
            "{name} ({id}) = {code} is not a length unit evroute knows (9001 metre, 9002 foot, 9003 US survey foot, 9005 Clarke's foot, 9036 kilometre): set survey.crs and survey.z_unit"
        ))
    })
}

/// The CRS and units of GeoTIFF keys: ProjectedCSTypeGeoKey (3072), else
/// GeographicTypeGeoKey (2048) (32767, user-defined, is not usable), with
/// ProjLinearUnitsGeoKey and VerticalUnitsGeoKey.
pub fn from_geotiff(keys: &GeoKeys) -> Result<Declared, CrsError> {
    let mut crs = None;
    for id in [PROJECTED_CS_TYPE, GEOGRAPHIC_TYPE] {
        if let Some(code) = short(keys, id).filter(|c| *c != USER_DEFINED) {
            crs = Some(Crs::from_epsg(code)?);
            break;
        }
    }
    let projected = crs.as_ref().is_some_and(|c| !c.is_geographic());
    let xy_unit = if projected {
        unit_key(
            keys,
            PROJ_LINEAR_UNITS,
            "ProjLinearUnitsGeoKey",
            Some((PROJ_LINEAR_UNIT_SIZE, "ProjLinearUnitSizeGeoKey")),
        )?
    } else {
        None
    };
    let z_unit = unit_key(keys, VERTICAL_UNITS, "VerticalUnitsGeoKey", None)?;
    Ok(Declared {
        crs,
        xy_unit,
        z_unit,
        source: "GeoTIFF keys".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(list: &[(u16, GeoValue)]) -> GeoKeys {
        list.iter().cloned().collect()
    }

    #[test]
    fn geotiff_linear_units_override_the_epsg_unit() {
        // mvk-thin.las: 26995 is a metre CRS, the keys say US survey feet.
        let d = from_geotiff(&keys(&[
            (3072, GeoValue::Short(26995)),
            (3076, GeoValue::Short(9003)),
            (4099, GeoValue::Short(9003)),
        ]))
        .unwrap();
        assert_eq!(d.crs.unwrap().epsg, 26995);
        assert_eq!(d.xy_unit.unwrap().m_per_unit, US_SURVEY_FOOT_M);
        assert_eq!(d.z_unit.unwrap().name, "US survey foot");
        // User-defined with its size.
        let d = from_geotiff(&keys(&[
            (3072, GeoValue::Short(26995)),
            (3076, GeoValue::Short(32767)),
            (3077, GeoValue::Doubles(vec![0.3048])),
        ]))
        .unwrap();
        assert_eq!(d.xy_unit.unwrap().name, "foot");
        // Without it, or with a nonsense size or code: named errors.
        for bad in [
            vec![(3076, GeoValue::Short(32767))],
            vec![
                (3076, GeoValue::Short(32767)),
                (3077, GeoValue::Doubles(vec![0.0])),
            ],
            vec![(3076, GeoValue::Short(9102))],
            vec![(4099, GeoValue::Short(32767))],
        ] {
            let mut k = keys(&bad);
            k.insert(3072, GeoValue::Short(26995));
            let e = from_geotiff(&k).unwrap_err().0;
            assert!(e.contains("GeoKey") && e.contains("survey."), "{e}");
        }
    }

    #[test]
    fn wkt_units_of_both_parts() {
        let wkt = r#"COMPD_CS["a + b",PROJCS["NAD83 / Mississippi West",GEOGCS["NAD83"],UNIT["US survey foot",0.3048006096012192],AUTHORITY["EPSG","26995"]],VERT_CS["NAVD88 height (ftUS)",UNIT["US survey foot",0.3048006096012192]]]"#;
        let d = from_wkt(wkt).unwrap();
        assert_eq!(d.crs.unwrap().epsg, 26995);
        assert!((d.xy_unit.unwrap().m_per_unit - US_SURVEY_FOOT_M).abs() < 1e-15);
        assert_eq!(d.z_unit.unwrap().name, "US survey foot");
        assert_eq!(d.source, "WKT COMPD_CS");
        assert!(from_wkt(r#"VERT_CS["h",UNIT["metre",1]]"#).is_err());
        assert!(from_wkt(r#"PROJCS["x",UNIT["m",0],AUTHORITY["EPSG","25830"]]"#).is_err());
    }

    #[test]
    fn unit_names_and_keys() {
        assert_eq!(
            LinearUnit::from_factor(0.3048006096012192).name,
            "US survey foot"
        );
        assert_eq!(LinearUnit::from_key("ft").unwrap().m_per_unit, 0.3048);
        assert!(LinearUnit::from_key("auto").is_none());
    }
}
