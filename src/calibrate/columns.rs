//! Which telemetry column is which: header spellings and their units.
//!
//! A header cell is a name and a unit: `Speed (km/h)`, `Distance [m]`,
//! `v_ms`, `speed_kmh`, or a bare name with the unit in the row under the
//! header (MoTeC and AiM CSV exports put the units there). Names are matched
//! case-insensitively with `_`, `-` and `.` read as spaces:
//!
//! * distance: any name containing `distance` or `odometer`, or `dist`, `s`;
//! * time: any name containing `time` or `elapsed`, or `t`;
//! * speed: any name containing `speed` or `velocity`, or `v`, `spd`, `vel`;
//! * lateral acceleration: any name containing `lateral`, or `lat` with
//!   `acc` or `g` (`LatAcc`, `Lat G`, `G Force Lat`), or `ay`, `a y`,
//!   `acc y`, `accel y` (never `latitude`);
//! * elevation: any name containing `elev` or `altitude`, or `alt`, `z`,
//!   `height`.
//!
//! Units: m, km, mi (distance); s, ms, min, unix time (time); m/s, km/h, mph, kn
//! (speed); m/s², g (lateral acceleration); m, ft (elevation).

/// What a column holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Distance along the road.
    Distance,
    /// Time.
    Time,
    /// Speed.
    Speed,
    /// Lateral acceleration.
    LateralAccel,
    /// Elevation.
    Elevation,
}

impl Kind {
    /// The kind's name in messages.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Distance => "distance",
            Kind::Time => "time",
            Kind::Speed => "speed",
            Kind::LateralAccel => "lateral acceleration",
            Kind::Elevation => "elevation",
        }
    }

    /// The units accepted for the kind, for messages.
    pub fn units(self) -> &'static str {
        match self {
            Kind::Distance => "m, km or mi",
            Kind::Time => "s, ms or min",
            Kind::Speed => "m/s, km/h, mph or kn",
            Kind::LateralAccel => "m/s² or g",
            Kind::Elevation => "m or ft",
        }
    }

    /// An example header cell, for messages.
    pub fn example(self) -> &'static str {
        match self {
            Kind::Distance => "Distance (m)",
            Kind::Time => "Time (s)",
            Kind::Speed => "Speed (km/h)",
            Kind::LateralAccel => "Lateral acceleration (g)",
            Kind::Elevation => "Elevation (m)",
        }
    }
}

/// A header cell split into its normalized name and its unit text.
#[derive(Debug, Clone, PartialEq)]
pub struct HeaderCell {
    /// Lower-case name, separators as single spaces.
    pub name: String,
    /// Lower-case unit text as written (`km/h`, `kmh`), if any.
    pub unit: Option<String>,
}

/// Unit tokens recognized as a `_suffix` of a name (`speed_kmh`, `s_m`).
const SUFFIX_UNITS: &[&str] = &[
    "m", "km", "mi", "s", "min", "ms", "mps", "kmh", "kph", "mph", "kn", "g", "ms2", "mss", "ft",
];

/// Splits a header cell: the unit in trailing brackets, or a known unit
/// suffix after the last `_`.
pub fn split_header(cell: &str) -> HeaderCell {
    let text = cell.trim().trim_matches('"').trim().to_lowercase();
    let bracket = text
        .rfind(['(', '['])
        .filter(|&i| text.ends_with([')', ']']) && i > 0);
    if let Some(i) = bracket {
        let unit = text[i + 1..text.len() - 1].trim().to_string();
        return HeaderCell {
            name: normalize(&text[..i]),
            unit: (!unit.is_empty()).then_some(unit),
        };
    }
    if let Some(i) = text.rfind('_') {
        let suffix = &text[i + 1..];
        if i > 0 && SUFFIX_UNITS.contains(&suffix) {
            return HeaderCell {
                name: normalize(&text[..i]),
                unit: Some(suffix.to_string()),
            };
        }
    }
    HeaderCell {
        name: normalize(&text),
        unit: None,
    }
}

fn normalize(name: &str) -> String {
    name.split(|c: char| c.is_whitespace() || matches!(c, '_' | '-' | '.' | ':' | '/'))
        .filter(|w| !w.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

/// The kind a normalized name denotes, if any.
pub fn kind_of(name: &str) -> Option<Kind> {
    let words: Vec<&str> = name.split(' ').collect();
    let has = |w: &str| words.contains(&w);
    if name.contains("latitude") || name.contains("longitude") {
        return None;
    }
    if name.contains("lateral")
        || (words.iter().any(|w| w.starts_with("lat"))
            && (name.contains("acc") || has("g") || name.contains("latg")))
        || matches!(
            name,
            "ay" | "a y" | "acc y" | "accel y" | "g lat" | "gforce lat"
        )
    {
        return Some(Kind::LateralAccel);
    }
    if name.contains("distance") || name.contains("odometer") || matches!(name, "dist" | "s") {
        return Some(Kind::Distance);
    }
    if name.contains("speed") || name.contains("velocity") || matches!(name, "v" | "spd" | "vel") {
        return Some(Kind::Speed);
    }
    if name.contains("elev") || name.contains("altitude") || matches!(name, "alt" | "z" | "height")
    {
        return Some(Kind::Elevation);
    }
    if name.contains("time") || name.contains("elapsed") || name == "t" {
        return Some(Kind::Time);
    }
    None
}

/// The factor to SI (m, s, m/s, m/s²) of `unit` for `kind`, if accepted.
pub fn si_factor(kind: Kind, unit: &str) -> Option<f64> {
    let u: String = unit
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect();
    let u = u.replace('²', "2").replace("^2", "2");
    let f = match kind {
        Kind::Distance => match u.as_str() {
            "m" | "meter" | "meters" | "metre" | "metres" => 1.0,
            "km" => 1000.0,
            "mi" | "mile" | "miles" => 1609.344,
            _ => return None,
        },
        Kind::Time => match u.as_str() {
            // Unix time is seconds too (a log's times count from its first).
            "s" | "sec" | "secs" | "second" | "seconds" | "unixtime" => 1.0,
            "ms" | "msec" => 1e-3,
            "min" => 60.0,
            _ => return None,
        },
        Kind::Speed => match u.as_str() {
            "m/s" | "ms" | "mps" | "m/sec" | "ms-1" => 1.0,
            "km/h" | "kmh" | "kph" | "km/hr" | "kmph" => 1.0 / 3.6,
            "mph" | "mi/h" => 0.447_04,
            "kn" | "kt" | "kts" | "knots" => 1852.0 / 3600.0,
            _ => return None,
        },
        Kind::LateralAccel => match u.as_str() {
            "m/s2" | "ms2" | "mss" | "m/s/s" | "ms-2" => 1.0,
            "g" => crate::vehicle::G,
            _ => return None,
        },
        Kind::Elevation => match u.as_str() {
            "m" | "meter" | "meters" | "metre" | "metres" => 1.0,
            "ft" | "feet" => 0.3048,
            _ => return None,
        },
    };
    Some(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn common_logger_headers_are_recognized_with_their_units() {
        let cases = [
            ("Distance (m)", Kind::Distance, Some(1.0)),
            ("Distance [km]", Kind::Distance, Some(1000.0)),
            ("s_m", Kind::Distance, Some(1.0)),
            ("Time (s)", Kind::Time, Some(1.0)),
            ("t_s", Kind::Time, Some(1.0)),
            ("Speed (km/h)", Kind::Speed, Some(1.0 / 3.6)),
            ("GPS Speed [mph]", Kind::Speed, Some(0.447_04)),
            ("v_ms", Kind::Speed, Some(1.0)),
            ("speed_kmh", Kind::Speed, Some(1.0 / 3.6)),
            (
                "Lateral acceleration (G)",
                Kind::LateralAccel,
                Some(crate::vehicle::G),
            ),
            (
                "GPS LatAcc (g)",
                Kind::LateralAccel,
                Some(crate::vehicle::G),
            ),
            ("a_y (m/s²)", Kind::LateralAccel, Some(1.0)),
            ("Altitude (ft)", Kind::Elevation, Some(0.3048)),
            ("elevation_m", Kind::Elevation, Some(1.0)),
        ];
        for (cell, kind, factor) in cases {
            let h = split_header(cell);
            assert_eq!(kind_of(&h.name), Some(kind), "{cell}");
            let unit = h.unit.as_deref().unwrap_or("");
            assert_eq!(si_factor(kind, unit), factor, "{cell}");
        }
        assert_eq!(kind_of(&split_header("Latitude").name), None);
        assert_eq!(kind_of(&split_header("Lap number").name), None);
    }
}
