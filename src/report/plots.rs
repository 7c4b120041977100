//! The report's SVG plots (plotters, SVG backend, no fonts needed).

use plotters::prelude::*;

/// A named polyline for a line plot.
pub struct Line<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
}

fn range(points: impl Iterator<Item = (f64, f64)>) -> (f64, f64, f64, f64) {
    let mut r = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in points {
        if x.is_finite() && y.is_finite() {
            r = (r.0.min(x), r.1.max(x), r.2.min(y), r.3.max(y));
        }
    }
    if !r.0.is_finite() {
        return (0.0, 1.0, 0.0, 1.0);
    }
    let pad = |a: f64, b: f64| if b > a { 0.03 * (b - a) } else { 1.0 };
    let (px, py) = (pad(r.0, r.1), pad(r.2, r.3));
    (r.0 - px, r.1 + px, r.2 - py, r.3 + py)
}

/// The chart type every plot draws on.
type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Draws one chart of `size` over the given ranges into SVG text: caption,
/// mesh with axis descriptions, then `draw`, then the legend if `legend`.
fn chart(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
    size: (u32, u32),
    legend: bool,
    draw: impl FnOnce(&mut Chart),
) -> String {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        let _ = root.fill(&WHITE);
        let Ok(mut c) = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
        else {
            drop(root);
            return out_fallback(title);
        };
        let _ = c.configure_mesh().x_desc(x_desc).y_desc(y_desc).draw();
        draw(&mut c);
        if legend {
            let _ = c
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw();
        }
        let _ = root.present();
    }
    out
}

/// Line chart as SVG text; `equal` keeps x and y at the same scale (maps).
pub fn lines(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Line],
    size: (u32, u32),
    equal: bool,
) -> String {
    lines_marked(title, x_desc, y_desc, series, None, size, equal)
}

/// [`lines`] with labelled marks (e.g. the stops on a speed plot): red
/// circles drawn over the lines.
pub fn lines_marked(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Line],
    marks: Option<(&str, &[(f64, f64)])>,
    size: (u32, u32),
    equal: bool,
) -> String {
    let (mut x0, mut x1, mut y0, mut y1) =
        range(series.iter().flat_map(|s| s.points.iter().copied()));
    if equal {
        let (w, h) = (x1 - x0, y1 - y0);
        let aspect = f64::from(size.0 - 60) / f64::from(size.1 - 60);
        if w / h > aspect {
            let extra = w / aspect - h;
            y0 -= extra / 2.0;
            y1 += extra / 2.0;
        } else {
            let extra = h * aspect - w;
            x0 -= extra / 2.0;
            x1 += extra / 2.0;
        }
    }
    chart(title, x_desc, y_desc, (x0, x1, y0, y1), size, true, |c| {
        for s in series {
            let color = s.color;
            if let Ok(a) = c.draw_series(LineSeries::new(
                s.points.iter().copied(),
                color.stroke_width(2),
            )) {
                a.label(s.label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
                });
            }
        }
        if let Some((label, points)) = marks
            && let Ok(a) = c.draw_series(
                points
                    .iter()
                    .map(|&p| Circle::new(p, 5, RED.stroke_width(2))),
            )
        {
            a.label(label)
                .legend(|(x, y)| Circle::new((x + 8, y), 5, RED.stroke_width(2)));
        }
    })
}

/// Scatter plot with one highlighted point.
pub fn scatter(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    points: &[(f64, f64)],
    chosen: Option<(f64, f64)>,
    size: (u32, u32),
) -> String {
    let r = range(points.iter().copied().chain(chosen));
    chart(title, x_desc, y_desc, r, size, false, |c| {
        let _ = c.draw_series(points.iter().map(|&p| Circle::new(p, 4, BLUE.filled())));
        if let Some(p) = chosen {
            let _ = c.draw_series(std::iter::once(Circle::new(p, 7, RED.stroke_width(3))));
        }
    })
}

/// A labelled, coloured point class.
pub type Class<'a> = (&'a str, RGBColor, Vec<(f64, f64)>);

/// Points coloured by a class (e.g. the trace's regime), each class a series.
pub fn classed(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    classes: &[Class],
    size: (u32, u32),
) -> String {
    let r = range(classes.iter().flat_map(|c| c.2.iter().copied()));
    chart(title, x_desc, y_desc, r, size, true, |c| {
        for (label, color, pts) in classes {
            let color = *color;
            if let Ok(a) = c.draw_series(pts.iter().map(|&p| Circle::new(p, 2, color.filled()))) {
                a.label(*label)
                    .legend(move |(x, y)| Circle::new((x + 8, y), 4, color.filled()));
            }
        }
    })
}

fn out_fallback(title: &str) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"400\" height=\"40\"><text x=\"10\" y=\"25\">{title}: no data</text></svg>"
    )
}
