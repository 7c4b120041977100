//! Atomic output: write a temporary file beside the target, then rename.
//!
//! A run that fails half-way never leaves a half-written output, and the
//! previous result stays intact until the new one is complete. Also a fast
//! fixed-point number writer for large CSV files.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Writes `bytes` to `path` atomically, creating the parent directory.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let tmp = temp_path(path);
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

/// The temporary name used while `path` is written: `.NAME.PID.tmp` beside it.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Appends `x` with `decimals` digits after the point, the same text as
/// `format!("{x:.decimals$}")` at a tenth of its cost: the value is scaled
/// and rounded in integers, and the standard formatter takes over where that
/// could differ (non-finite or large values, and the rare product that lands
/// within 0.01 of a rounding tie, where the exact decimal value decides).
pub fn push_fixed(out: &mut String, x: f64, decimals: usize) {
    const POW10: [f64; 10] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9];
    let exact = |out: &mut String| {
        use std::fmt::Write as _;
        let _ = write!(out, "{x:.decimals$}");
    };
    let Some(&scale) = POW10.get(decimals) else {
        return exact(out);
    };
    let scaled = x.abs() * scale;
    // Below 2^46 the product's rounding error (≤ 2^-7) cannot cross a tie
    // that is more than 0.01 away.
    if !(scaled < (1u64 << 46) as f64) || ((scaled - scaled.floor()) - 0.5).abs() < 0.01 {
        return exact(out);
    }
    let units = scaled.round() as u64;
    if x.is_sign_negative() {
        out.push('-');
    }
    let p = 10u64.pow(decimals as u32);
    push_u64(out, units / p);
    if decimals > 0 {
        out.push('.');
        let frac = units % p;
        let digits = if frac == 0 {
            1
        } else {
            frac.ilog10() as usize + 1
        };
        for _ in digits..decimals {
            out.push('0');
        }
        push_u64(out, frac);
    }
}

/// Appends the decimal digits of `n`.
fn push_u64(out: &mut String, mut n: u64) {
    let mut buf = [0u8; 20];
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    out.push_str(std::str::from_utf8(&buf[i..]).expect("ASCII digits"));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_point_text_matches_the_standard_formatter() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let mut values = vec![
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            0.5,
            -0.5,
            0.125,
            2.5,
            1e13,
            -1e13,
            1e20,
            0.00005,
            0.000049999,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.045,
            1.005,
            999.9999999,
        ];
        for _ in 0..200_000 {
            let mantissa = (next() >> 11) as f64 / (1u64 << 53) as f64;
            let exponent = (next() % 24) as i32 - 8;
            let sign = if next() % 2 == 0 { 1.0 } else { -1.0 };
            values.push(sign * mantissa * 10f64.powi(exponent));
        }
        for &x in &values {
            for decimals in [0usize, 1, 2, 3, 4, 5, 9, 12] {
                let mut fast = String::new();
                push_fixed(&mut fast, x, decimals);
                assert_eq!(fast, format!("{x:.decimals$}"), "{x:e} to {decimals}");
            }
        }
    }

    #[test]
    fn writes_and_replaces() {
        let dir = std::env::temp_dir().join(format!("evroute-io-{}", std::process::id()));
        let target = dir.join("sub/a.txt");
        atomic_write(&target, b"one").unwrap();
        atomic_write(&target, b"two").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"two");
        assert!(!temp_path(&target).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
