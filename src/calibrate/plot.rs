//! out/calibration.svg: measured and simulated speed against distance
//! (above) and the residuals of the fit (below).

use plotters::prelude::*;

/// A labelled polyline: label, points, colour, stroke width.
type Series<'a> = (&'a str, &'a Vec<(f64, f64)>, RGBColor, u32);

/// The two panels as SVG text; speeds in m/s, drawn in km/h.
pub fn svg(stations_m: &[f64], measured: &[f64], start: &[f64], fitted: &[f64]) -> String {
    let kmh = |v: &[f64]| -> Vec<(f64, f64)> {
        stations_m
            .iter()
            .zip(v)
            .map(|(&s, &v)| (s, v * 3.6))
            .collect()
    };
    let (m, s0, f) = (kmh(measured), kmh(start), kmh(fitted));
    let residuals: Vec<(f64, f64)> = stations_m
        .iter()
        .zip(measured.iter().zip(fitted))
        .map(|(&s, (m, f))| (s, (m - f) * 3.6))
        .collect();
    let x = bounds(stations_m.iter().copied());
    let y = bounds(m.iter().chain(&s0).chain(&f).map(|p| p.1));
    let r = bounds(residuals.iter().map(|p| p.1));
    let r_abs = r.0.abs().max(r.1.abs()).max(0.1);
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (900, 620)).into_drawing_area();
        let _ = root.fill(&WHITE);
        let (top, bottom) = root.split_vertically(420);
        if let Ok(mut c) = ChartBuilder::on(&top)
            .caption("Calibration: speed against distance", ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(x.0..x.1, (y.0.min(0.0))..(y.1 * 1.05 + 1.0))
        {
            let _ = c
                .configure_mesh()
                .x_desc("distance (m)")
                .y_desc("speed (km/h)")
                .draw();
            let series: [Series; 3] = [
                ("measured", &m, RGBColor(120, 120, 120), 1),
                ("simulated, configured", &s0, RGBColor(230, 150, 60), 1),
                ("simulated, fitted", &f, RGBColor(30, 90, 200), 2),
            ];
            for (label, pts, color, width) in series {
                if let Ok(a) = c.draw_series(LineSeries::new(
                    pts.iter().copied(),
                    color.stroke_width(width),
                )) {
                    a.label(label).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
                    });
                }
            }
            let _ = c
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw();
        }
        if let Ok(mut c) = ChartBuilder::on(&bottom)
            .caption("residual: measured − fitted", ("sans-serif", 14))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(x.0..x.1, (-1.1 * r_abs)..(1.1 * r_abs))
        {
            let _ = c
                .configure_mesh()
                .x_desc("distance (m)")
                .y_desc("km/h")
                .draw();
            let _ = c.draw_series(LineSeries::new(
                [(x.0, 0.0), (x.1, 0.0)],
                BLACK.stroke_width(1),
            ));
            let _ = c.draw_series(
                residuals
                    .iter()
                    .map(|&p| Circle::new(p, 1, RGBColor(30, 90, 200).filled())),
            );
        }
        let _ = root.present();
    }
    out
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (lo - 1.0, lo + 1.0)
    } else {
        (0.0, 1.0)
    }
}
