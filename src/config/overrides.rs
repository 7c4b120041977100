//! `--set key=value` overrides and the key/type check of a TOML tree.
//!
//! Overrides are applied to the untyped TOML tree, so a key set on the command
//! line is checked exactly like one in the file. The check walks the tree
//! against the tree of the default config: an unknown key is reported with its
//! full dotted name and the closest known key; a value of the wrong kind is
//! reported with its key and the kind expected.

use toml::{Table, Value};

use crate::error::{Error, Result};

/// Tables whose keys are free-form (user-chosen names).
/// (The `[uncertainty]` distributions are checked by their own parse.)
const FREE_FORM: &[&str] = &[
    "optimization.variables",
    "uncertainty.grip",
    "uncertainty.wind",
    "uncertainty.payload",
    "uncertainty.driver",
];
/// Optional keys that the default tree omits, with the kind they take.
const OPTIONAL: &[(&str, &str)] = &[
    ("powertrain.power_map_pij", "array"),
    ("track.stops", "array"),
    ("track.head_wind_ms", "number"),
    ("driving.final_speed_kmh", "number"),
    ("optimization.proxy", "string"),
    ("optimization.proxy_sections", "integer"),
    ("powertrain.motor_mass_coupling", "boolean"),
    ("powertrain.torque_density_nm_per_kg", "number"),
    ("powertrain.specific_power_kw_per_kg", "number"),
    ("battery.c_rate_limit", "boolean"),
    ("battery.max_discharge_c_rate_per_h", "number"),
    ("optimization.battery_covers", "string"),
    ("routes", "array"),
];

/// The dotted key of a `key=value` override (the whole spec if it has no `=`).
pub fn key_of(spec: &str) -> &str {
    spec.split_once('=').map_or(spec, |(k, _)| k).trim()
}

/// Applies one `key=value` override to `tree`.
///
/// The value is parsed as a TOML value (`3.5`, `"rear"`, `[2, 9]`,
/// `{ k_t = 1 }`); a bare word that is not valid TOML is taken as a string, so
/// `--set vehicle.drive=front` works without shell quoting.
pub fn apply(tree: &mut Table, spec: &str) -> Result<()> {
    let err = |message: String| Error::Override {
        spec: spec.to_string(),
        message,
    };
    let (key, raw) = spec
        .split_once('=')
        .ok_or_else(|| err("expected key=value, e.g. vehicle.cg_height_m=0.35".into()))?;
    let key = key.trim();
    let raw = raw.trim();
    if key.is_empty() {
        return Err(err("the key is empty".into()));
    }
    let value = parse_value(raw);
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(err(format!("`{key}` has an empty part")));
    }
    let mut node = tree;
    let mut i = 0;
    while i + 1 < parts.len() {
        let part = parts[i];
        let entry = node
            .entry(part.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        node = match entry {
            Value::Table(t) => t,
            // An array of tables (`[[routes]]`): the next part names one
            // of them, by its `name` or its 0-based index.
            Value::Array(items) if i + 2 < parts.len() => {
                let which = parts[i + 1];
                i += 1;
                element(items, which).map_err(|m| err(format!("`{part}`: {m}")))?
            }
            Value::Array(_) => {
                return Err(err(format!(
                    "`{part}` is an array of tables: name one and its key, e.g. {part}.NAME.reference_time_s=300"
                )));
            }
            _ => return Err(err(format!("`{part}` is a value, not a table"))),
        };
        i += 1;
    }
    node.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

/// The table of `items` whose `name` is `which`, else the one at index
/// `which`; the message lists the names when there is none.
fn element<'a>(items: &'a mut [Value], which: &str) -> std::result::Result<&'a mut Table, String> {
    let named = items
        .iter()
        .position(|v| v.get("name").and_then(Value::as_str) == Some(which));
    let at = named.or_else(|| which.parse::<usize>().ok().filter(|&k| k < items.len()));
    let names: Vec<String> = items
        .iter()
        .enumerate()
        .map(|(k, v)| {
            v.get("name")
                .and_then(Value::as_str)
                .map_or_else(|| k.to_string(), str::to_string)
        })
        .collect();
    match at.map(|k| &mut items[k]) {
        Some(Value::Table(t)) => Ok(t),
        Some(_) => Err(format!("element `{which}` is not a table")),
        None => Err(format!(
            "no element named `{which}` (there are {}: {}; or give a 0-based index)",
            names.len(),
            names.join(", ")
        )),
    }
}

fn parse_value(raw: &str) -> Value {
    #[derive(serde::Deserialize)]
    struct Holder {
        v: Value,
    }
    match toml::from_str::<Holder>(&format!("v = {raw}")) {
        Ok(h) => h.v,
        Err(_) => Value::String(raw.to_string()),
    }
}

/// Checks every key of `user` against `known` (the default config's tree) and
/// turns integers into floats where a float is expected.
pub fn check_keys(user: &mut Table, known: &Table) -> Result<()> {
    check_table(user, known, "")
}

fn check_table(user: &mut Table, known: &Table, prefix: &str) -> Result<()> {
    for (key, value) in user.iter_mut() {
        let dotted = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        let Some(expected) = known.get(key) else {
            if let Some((_, kind)) = OPTIONAL.iter().find(|(k, _)| *k == dotted) {
                // Numbers written as integers (`at_m = 1200`) are floats here;
                // an empty string is the "none" of an optional number.
                if *kind != "integer" {
                    integers_to_floats(value);
                }
                let empty = matches!(value, Value::String(t) if t.trim().is_empty());
                if kind_of(value) != *kind && !(*kind == "number" && empty) {
                    return Err(wrong_kind(&dotted, kind, value));
                }
                continue;
            }
            return Err(unknown_key(&dotted, key, known, prefix));
        };
        match (expected, &mut *value) {
            (Value::Table(k), Value::Table(u)) => {
                if !FREE_FORM.contains(&dotted.as_str()) {
                    check_table(u, k, &dotted)?;
                }
            }
            (Value::Float(_), Value::Integer(i)) => *value = Value::Float(*i as f64),
            (Value::Array(k), Value::Array(u)) => {
                if matches!(k.first(), Some(Value::Float(_))) {
                    for item in u.iter_mut() {
                        if let Value::Integer(i) = item {
                            *item = Value::Float(*i as f64);
                        }
                    }
                }
            }
            (e, u) => {
                if kind_of(e) != kind_of(u) {
                    return Err(wrong_kind(&dotted, kind_of(e), u));
                }
            }
        }
    }
    Ok(())
}

/// Turns every integer in `v` (and in its arrays and tables) into a float.
fn integers_to_floats(v: &mut Value) {
    match v {
        Value::Integer(i) => *v = Value::Float(*i as f64),
        Value::Array(items) => items.iter_mut().for_each(integers_to_floats),
        Value::Table(t) => t.iter_mut().for_each(|(_, x)| integers_to_floats(x)),
        _ => {}
    }
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "string",
        Value::Integer(_) => "integer",
        Value::Float(_) => "number",
        Value::Boolean(_) => "boolean",
        Value::Datetime(_) => "datetime",
        Value::Array(_) => "array",
        Value::Table(_) => "table",
    }
}

fn wrong_kind(dotted: &str, expected: &str, got: &Value) -> Error {
    Error::config(
        dotted,
        format!("expected a {expected}, got the {} {got}", kind_of(got)),
    )
}

fn unknown_key(dotted: &str, key: &str, known: &Table, prefix: &str) -> Error {
    let mut names: Vec<&str> = known.keys().map(String::as_str).collect();
    names.extend(
        OPTIONAL
            .iter()
            .filter_map(|(k, _)| k.strip_prefix(prefix)?.strip_prefix('.')),
    );
    let hint = names
        .iter()
        .map(|n| (edit_distance(key, n), *n))
        .filter(|(d, _)| *d <= 3)
        .min()
        .map(|(_, n)| format!("; did you mean `{n}`?"))
        .unwrap_or_default();
    let place = if prefix.is_empty() {
        "top level".to_string()
    } else {
        format!("[{prefix}]")
    };
    Error::config(
        dotted,
        format!(
            "unknown key in {place}{hint} (known keys: {})",
            names.join(", ")
        ),
    )
}

/// Levenshtein distance, for "did you mean" hints.
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let cost = usize::from(ca != *cb);
            cur[j + 1] = (prev[j] + cost).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bare_words_become_strings() {
        let mut t = Table::new();
        apply(&mut t, "vehicle.drive=front").unwrap();
        assert_eq!(t["vehicle"]["drive"].as_str(), Some("front"));
        apply(&mut t, "vehicle.cg_height_m=0.35").unwrap();
        assert_eq!(t["vehicle"]["cg_height_m"].as_float(), Some(0.35));
    }

    #[test]
    fn a_route_is_set_by_name_or_index() {
        let mut t: Table = toml::from_str(
            "[[routes]]\nname = \"town\"\nreference_time_s = 1400.0\n\
             [[routes]]\nname = \"rural\"\nreference_time_s = 1700.0\n",
        )
        .unwrap();
        apply(&mut t, "routes.rural.reference_time_s=1650").unwrap();
        apply(&mut t, "routes.0.trips_per_day=3").unwrap();
        let routes = t["routes"].as_array().unwrap();
        assert_eq!(routes[1]["reference_time_s"].as_integer(), Some(1650));
        assert_eq!(routes[0]["reference_time_s"].as_float(), Some(1400.0));
        assert_eq!(routes[0]["trips_per_day"].as_integer(), Some(3));
        let e = apply(&mut t, "routes.city.reference_time_s=1").unwrap_err();
        assert!(e.to_string().contains("town, rural"), "{e}");
        assert!(apply(&mut t, "routes.5.reference_time_s=1").is_err());
        let e = apply(&mut t, "routes.town=1").unwrap_err();
        assert!(e.to_string().contains("routes.NAME."), "{e}");
    }

    #[test]
    fn malformed_specs_are_errors() {
        let mut t = Table::new();
        assert!(apply(&mut t, "novalue").is_err());
        assert!(apply(&mut t, "=3").is_err());
        assert!(apply(&mut t, "a..b=3").is_err());
    }

    #[test]
    fn edit_distance_basics() {
        assert_eq!(edit_distance("mass_kg", "mass_kg"), 0);
        assert_eq!(edit_distance("masss_kg", "mass_kg"), 1);
        assert_eq!(edit_distance("", "abc"), 3);
    }
}
