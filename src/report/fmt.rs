//! Numbers as the report prints them: a stated number of significant
//! digits or decimals, no `-0`, a dash for what is missing, and the unit
//! a config key's name carries.

/// What the report prints for a missing or non-finite number.
pub const MISSING: &str = "–";

/// `x` to `digits` decimals, with `-0.00` shown as `0.00`.
pub fn fixed(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return non_finite(x);
    }
    let s = format!("{x:.digits$}");
    // A negative number that rounds to zero is printed without its sign.
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// `x` with a sign (`+1.20`, `-0.36`, `0.00`), `digits` decimals.
pub fn signed(x: f64, digits: usize) -> String {
    let s = fixed(x, digits);
    if x.is_finite() && !s.starts_with('-') && s.chars().any(|c| c.is_ascii_digit() && c != '0') {
        format!("+{s}")
    } else {
        s
    }
}

/// `x` to `digits` significant digits (at least 1), without exponent for
/// magnitudes from 1e-4 to 1e9; integers keep all their digits
/// (`sig(5275.4, 3)` is `5275`).
pub fn sig(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return non_finite(x);
    }
    if x == 0.0 {
        return "0".into();
    }
    let magnitude = x.abs().log10().floor() as i32;
    if !(-4..9).contains(&magnitude) {
        return format!("{x:.prec$e}", prec = digits.saturating_sub(1));
    }
    // Decimals that leave `digits` significant ones; none past the point
    // for numbers with more integer digits than that.
    let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
    fixed(x, decimals)
}

/// A value as typed in a config (`475`, `0.015`, `12000`): the shortest
/// form that reads back the same, or 6 significant digits when that is
/// longer.
pub fn short(x: f64) -> String {
    let s = format!("{x}");
    let digits = s
        .trim_start_matches('-')
        .trim_start_matches(['0', '.'])
        .chars()
        .filter(char::is_ascii_digit)
        .count();
    if x.is_finite() && digits > 6 {
        sig(x, 6)
    } else if x.is_finite() {
        s
    } else {
        non_finite(x)
    }
}

/// [`sig`] without trailing zeros: `50`, `55.5`, `338.7` (radii as a
/// table gives them).
pub fn sig_trim(x: f64, digits: usize) -> String {
    let s = sig(x, digits);
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A fraction as a percentage: `pct(0.0601, 1)` is `6.0 %`.
pub fn pct(fraction: f64, digits: usize) -> String {
    if !fraction.is_finite() {
        return non_finite(fraction);
    }
    format!("{} %", fixed(100.0 * fraction, digits))
}

/// A fraction as a signed percentage: `-0.36 %`.
pub fn signed_pct(fraction: f64, digits: usize) -> String {
    if !fraction.is_finite() {
        return non_finite(fraction);
    }
    format!("{} %", signed(100.0 * fraction, digits))
}

/// An integer count with thousands separated by commas: `316,500`.
pub fn count(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

fn non_finite(x: f64) -> String {
    if x.is_nan() {
        MISSING.into()
    } else if x > 0.0 {
        "∞".into()
    } else {
        "−∞".into()
    }
}

/// The unit a config key's name carries (`battery.mass_kg` → `kg`), empty
/// for a dimensionless one (`powertrain.gear_ratio`).
pub fn key_unit(key: &str) -> &'static str {
    const SUFFIXES: &[(&str, &str)] = &[
        ("_wh_per_kg", "Wh/kg"),
        ("_kg_m3", "kg/m³"),
        ("_ms2", "m/s²"),
        ("_mps3", "m/s³"),
        ("_kmh", "km/h"),
        ("_rpm", "rpm"),
        ("_kw", "kW"),
        ("_nm", "N·m"),
        ("_kg", "kg"),
        ("_m2", "m²"),
        ("_m", "m"),
        ("_s", "s"),
    ];
    SUFFIXES
        .iter()
        .find(|(suffix, _)| key.ends_with(suffix))
        .map_or("", |(_, unit)| unit)
}

/// `value unit` with a space, or the value alone when there is no unit.
pub fn with_unit(value: &str, unit: &str) -> String {
    if unit.is_empty() || value == MISSING {
        value.to_string()
    } else {
        format!("{value} {unit}")
    }
}

/// A tick label: the value to at most 6 decimals without trailing zeros
/// (`4472000`, not `4472000.0`; `0.02`, not `0.020000000000000004`).
pub fn tick(value: f64) -> String {
    let s = fixed(value, 6);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digits_as_the_report_states_them() {
        assert_eq!(sig(0.8431372549019608, 3), "0.843");
        assert_eq!(sig(2.9774318690131145, 4), "2.977");
        assert_eq!(sig(168.50000233638679, 5), "168.50");
        assert_eq!(sig(5275.4, 3), "5275");
        assert_eq!(sig(-1449.63, 4), "-1450");
        assert_eq!(sig(0.000866, 2), "0.00087");
        assert_eq!(sig(1.5e-7, 2), "1.5e-7");
        assert_eq!(sig(0.0, 3), "0");
        assert_eq!(sig(f64::NAN, 3), MISSING);
        assert_eq!(fixed(-0.0001, 2), "0.00");
        assert_eq!(signed(-0.0036, 2), "0.00");
        assert_eq!(signed(0.012, 2), "+0.01");
        assert_eq!(signed(-0.36, 2), "-0.36");
        assert_eq!(pct(0.06016165227309713, 1), "6.0 %");
        assert_eq!(signed_pct(-0.0036471422265922926, 2), "-0.36 %");
        assert_eq!(count(316_500), "316,500");
        assert_eq!(count(999), "999");
        assert_eq!(count(1_000), "1,000");
        assert_eq!(sig_trim(50.0, 4), "50");
        assert_eq!(sig_trim(338.735, 4), "338.7");
        assert_eq!(sig_trim(-1449.63, 4), "-1450");
        assert_eq!(short(475.0), "475");
        assert_eq!(short(0.015), "0.015");
        assert_eq!(short(16.5), "16.5");
        assert_eq!(short(1.0 / 3.0), "0.333333");
        assert_eq!(short(f64::INFINITY), "∞");
    }

    #[test]
    fn units_from_key_names_and_ticks() {
        assert_eq!(key_unit("battery.mass_kg"), "kg");
        assert_eq!(key_unit("powertrain.max_power_kw"), "kW");
        assert_eq!(key_unit("battery.energy_density_wh_per_kg"), "Wh/kg");
        assert_eq!(key_unit("vehicle.air_density_kg_m3"), "kg/m³");
        assert_eq!(key_unit("powertrain.gear_ratio"), "");
        assert_eq!(with_unit("23.26", "kg"), "23.26 kg");
        assert_eq!(with_unit("7.221", ""), "7.221");
        assert_eq!(tick(4_472_000.0000001), "4472000");
        assert_eq!(tick(0.020000000000000004), "0.02");
        assert_eq!(tick(-1e-12), "0");
        assert_eq!(tick(2.5), "2.5");
    }
}
