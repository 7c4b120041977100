//! The report's SVG plots (plotters, SVG backend, no fonts needed): text
//! sized to read at normal zoom, tick labels without spurious decimals, and
//! the legend in a corner the data leave free (or above the data when
//! none is).

use plotters::prelude::*;

use super::fmt;

/// A named polyline for a line plot.
pub struct Line<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
}

/// A plot's title, axis descriptions (with units) and size in pixels.
#[derive(Debug, Clone, Copy)]
pub struct Axes<'a> {
    /// Title above the plot.
    pub title: &'a str,
    /// x axis description, e.g. "chainage (m)".
    pub x_desc: &'a str,
    /// y axis description.
    pub y_desc: &'a str,
    /// Width and height (px).
    pub size: (u32, u32),
}

/// Labelled marks drawn over the lines (e.g. the stops on a speed plot).
#[derive(Debug, Clone, Copy)]
pub struct Marks<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Where.
    pub points: &'a [(f64, f64)],
}

/// A labelled, coloured point class.
pub type Class<'a> = (&'a str, RGBColor, Vec<(f64, f64)>);

// Font sizes in plotters' units: the SVG backend writes size / 1.24 px.
const PT_PER_PX: f64 = 1.24;
const TITLE_PX: f64 = 17.0;
const DESC_PX: f64 = 14.0;
const LABEL_PX: f64 = 13.0;
const MARGIN_PX: u32 = 12;
const X_AREA_PX: u32 = 48;
const Y_AREA_PX: u32 = 84;
const TITLE_AREA_PX: u32 = 30;

/// The plot area's size in pixels (inside the axes and title).
fn plot_area(size: (u32, u32)) -> (f64, f64) {
    let w = size.0.saturating_sub(2 * MARGIN_PX + Y_AREA_PX).max(1);
    let h = size
        .1
        .saturating_sub(2 * MARGIN_PX + X_AREA_PX + TITLE_AREA_PX)
        .max(1);
    (f64::from(w), f64::from(h))
}

type Ranges = (f64, f64, f64, f64);

fn range(points: impl Iterator<Item = (f64, f64)>) -> Ranges {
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

/// Widens the shorter side of `r` so that a unit of x and of y take the
/// same pixels (maps).
fn equal_scale((mut x0, mut x1, mut y0, mut y1): Ranges, size: (u32, u32)) -> Ranges {
    let (w, h) = (x1 - x0, y1 - y0);
    let (pw, ph) = plot_area(size);
    let aspect = pw / ph;
    if w / h > aspect {
        let extra = w / aspect - h;
        y0 -= extra / 2.0;
        y1 += extra / 2.0;
    } else {
        let extra = h * aspect - w;
        x0 -= extra / 2.0;
        x1 += extra / 2.0;
    }
    (x0, x1, y0, y1)
}

/// Where the legend goes, and the ranges widened when it needs room.
/// The legend box is estimated from its labels (about 0.6 em a
/// character); each corner is scored by the data points under it.
fn place_legend(
    labels: &[&str],
    points: &[(f64, f64)],
    r: Ranges,
    size: (u32, u32),
) -> (SeriesLabelPosition, Ranges) {
    let (pw, ph) = plot_area(size);
    let longest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0) as f64;
    let box_w = ((longest * 0.6 * LABEL_PX + 50.0) / pw).min(1.0);
    let box_h = ((labels.len() as f64 * (LABEL_PX + 8.0) + 16.0) / ph).min(0.9);
    let (x0, x1, y0, y1) = r;
    let under = |left: bool, top: bool| {
        points
            .iter()
            .filter(|&&(x, y)| {
                let (fx, fy) = ((x - x0) / (x1 - x0), (y - y0) / (y1 - y0));
                let in_x = if left { fx <= box_w } else { fx >= 1.0 - box_w };
                let in_y = if top { fy >= 1.0 - box_h } else { fy <= box_h };
                in_x && in_y
            })
            .count()
    };
    let corners = [
        (SeriesLabelPosition::UpperRight, false, true),
        (SeriesLabelPosition::UpperLeft, true, true),
        (SeriesLabelPosition::LowerRight, false, false),
        (SeriesLabelPosition::LowerLeft, true, false),
    ];
    for (pos, left, top) in corners {
        if under(left, top) == 0 {
            return (pos, r);
        }
    }
    // No free corner: raise the top so the data sit below the legend.
    let grown = (y1 - y0) * box_h / (1.0 - box_h);
    (SeriesLabelPosition::UpperRight, (x0, x1, y0, y1 + grown))
}

/// The chart type every plot draws on.
type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Draws one chart into SVG text: title, mesh with axis descriptions,
/// then `draw`, then the legend at `legend` if given.
fn chart(
    axes: &Axes,
    (x0, x1, y0, y1): Ranges,
    legend: Option<SeriesLabelPosition>,
    draw: impl FnOnce(&mut Chart),
) -> String {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, axes.size).into_drawing_area();
        let _ = root.fill(&WHITE);
        let Ok(mut c) = ChartBuilder::on(&root)
            .caption(axes.title, ("sans-serif", TITLE_PX * PT_PER_PX))
            .margin(MARGIN_PX)
            .x_label_area_size(X_AREA_PX)
            .y_label_area_size(Y_AREA_PX)
            .build_cartesian_2d(x0..x1, y0..y1)
        else {
            drop(root);
            return out_fallback(axes.title);
        };
        let tick = |v: &f64| fmt::tick(*v);
        let _ = c
            .configure_mesh()
            .x_desc(axes.x_desc)
            .y_desc(axes.y_desc)
            .x_labels(8)
            .y_labels(6)
            .max_light_lines(1)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style(("sans-serif", LABEL_PX * PT_PER_PX))
            .axis_desc_style(("sans-serif", DESC_PX * PT_PER_PX))
            .draw();
        draw(&mut c);
        if let Some(position) = legend {
            let _ = c
                .configure_series_labels()
                .position(position)
                .label_font(("sans-serif", LABEL_PX * PT_PER_PX))
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .draw();
        }
        let _ = root.present();
    }
    out
}

/// Line chart with optional marks (red circles over the lines); `equal`
/// keeps x and y at the same scale (maps).
pub fn lines(axes: &Axes, series: &[Line], marks: Option<Marks>, equal: bool) -> String {
    let all: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .chain(marks.iter().flat_map(|m| m.points.iter().copied()))
        .collect();
    let mut r = range(all.iter().copied());
    if equal {
        r = equal_scale(r, axes.size);
    }
    // A series with an empty label is drawn without a legend entry; one
    // entry alone needs no legend (the axis says what it is).
    let mut labels: Vec<&str> = series
        .iter()
        .filter(|s| !s.points.is_empty() && !s.label.is_empty())
        .map(|s| s.label)
        .collect();
    labels.extend(marks.map(|m| m.label));
    let (position, r) = if labels.len() > 1 {
        let (p, r) = place_legend(&labels, &all, r, axes.size);
        (Some(p), r)
    } else {
        (None, r)
    };
    chart(axes, r, position, |c| {
        for s in series.iter().filter(|s| !s.points.is_empty()) {
            let color = s.color;
            if let Ok(a) = c.draw_series(LineSeries::new(
                s.points.iter().copied(),
                color.stroke_width(2),
            )) && !s.label.is_empty()
            {
                a.label(s.label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(3))
                });
            }
        }
        if let Some(m) = marks
            && let Ok(a) = c.draw_series(
                m.points
                    .iter()
                    .map(|&p| Circle::new(p, 5, RED.stroke_width(2))),
            )
        {
            a.label(m.label)
                .legend(|(x, y)| Circle::new((x + 9, y), 5, RED.stroke_width(2)));
        }
    })
}

/// Scatter plot with one highlighted point (circled, in the legend).
pub fn scatter(axes: &Axes, points: &[(f64, f64)], chosen: Option<(f64, f64)>) -> String {
    let all: Vec<(f64, f64)> = points.iter().copied().chain(chosen).collect();
    let r = range(all.iter().copied());
    let labels = ["front member", "chosen design"];
    let (position, r) = place_legend(&labels, &all, r, axes.size);
    chart(axes, r, Some(position), |c| {
        if let Ok(a) = c.draw_series(points.iter().map(|&p| Circle::new(p, 4, BLUE.filled()))) {
            a.label(labels[0])
                .legend(|(x, y)| Circle::new((x + 9, y), 4, BLUE.filled()));
        }
        if let Some(p) = chosen
            && let Ok(a) = c.draw_series(std::iter::once(Circle::new(p, 8, RED.stroke_width(3))))
        {
            a.label(labels[1])
                .legend(|(x, y)| Circle::new((x + 9, y), 6, RED.stroke_width(3)));
        }
    })
}

/// Points coloured by a class (e.g. the trace's regime), each class a
/// series, over grey rectangle `outlines` ([x0, y0, x1, y1], e.g. tile
/// footprints, labelled `outline_label`); `equal` for maps.
pub fn classed(
    axes: &Axes,
    classes: &[Class],
    outlines: (&str, &[[f64; 4]]),
    equal: bool,
) -> String {
    let all: Vec<(f64, f64)> = classes.iter().flat_map(|c| c.2.iter().copied()).collect();
    let mut r = range(
        all.iter()
            .copied()
            .chain(outlines.1.iter().flat_map(|b| [(b[0], b[1]), (b[2], b[3])])),
    );
    if equal {
        r = equal_scale(r, axes.size);
    }
    let mut labels: Vec<&str> = classes
        .iter()
        .filter(|c| !c.2.is_empty())
        .map(|c| c.0)
        .collect();
    if !outlines.1.is_empty() {
        labels.push(outlines.0);
    }
    let (position, r) = place_legend(&labels, &all, r, axes.size);
    chart(axes, r, Some(position), |c| {
        let grey = RGBColor(170, 170, 170);
        if let Ok(a) = c.draw_series(
            outlines
                .1
                .iter()
                .map(|b| Rectangle::new([(b[0], b[1]), (b[2], b[3])], grey.stroke_width(1))),
        ) && !outlines.1.is_empty()
        {
            a.label(outlines.0).legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 18, y + 5)], grey.stroke_width(1))
            });
        }
        for (label, color, pts) in classes.iter().filter(|c| !c.2.is_empty()) {
            let color = *color;
            if let Ok(a) = c.draw_series(pts.iter().map(|&p| Circle::new(p, 2, color.filled()))) {
                a.label(*label)
                    .legend(move |(x, y)| Circle::new((x + 9, y), 5, color.filled()));
            }
        }
    })
}

fn out_fallback(title: &str) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"400\" height=\"40\"><text x=\"10\" y=\"25\">{}: no data</text></svg>",
        super::escape(title)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Data filling the upper right leave the legend another corner; data
    /// everywhere push the top up by the legend's height.
    #[test]
    fn the_legend_avoids_the_data() {
        let r = (0.0, 10.0, 0.0, 10.0);
        let rising: Vec<(f64, f64)> = (0..=100)
            .map(|i| (0.1 * i as f64, 0.1 * i as f64))
            .collect();
        let (pos, same) = place_legend(&["a"], &rising, r, (800, 400));
        assert!(matches!(pos, SeriesLabelPosition::UpperLeft), "{pos:?}");
        assert_eq!(same, r);
        let mut everywhere = Vec::new();
        for i in 0..=20 {
            for j in 0..=20 {
                everywhere.push((0.5 * f64::from(i), 0.5 * f64::from(j)));
            }
        }
        let (pos, grown) = place_legend(&["a", "b"], &everywhere, r, (800, 400));
        assert!(matches!(pos, SeriesLabelPosition::UpperRight));
        assert!(
            grown.3 > 10.5 && grown.0 == 0.0 && grown.2 == 0.0,
            "{grown:?}"
        );
    }

    /// A map keeps one metre the same on both axes.
    #[test]
    fn equal_scale_matches_the_plot_area() {
        let size = (900, 600);
        let (x0, x1, y0, y1) = equal_scale((0.0, 3000.0, 0.0, 100.0), size);
        let (pw, ph) = plot_area(size);
        assert!(((x1 - x0) / pw - (y1 - y0) / ph).abs() < 1e-9);
        assert_eq!((x0, x1), (0.0, 3000.0));
    }

    /// Tick labels and text sizes as the page shows them.
    #[test]
    fn ticks_without_spurious_decimals_and_readable_text() {
        let svg = lines(
            &Axes {
                title: "T",
                x_desc: "chainage (m)",
                y_desc: "z (m)",
                size: (600, 300),
            },
            &[Line {
                label: "z",
                points: vec![(4_472_000.0, 0.0), (4_474_000.0, 0.3)],
                color: BLUE,
            }],
            None,
            false,
        );
        assert!(
            svg.contains(">\n4472500\n<") || svg.contains(">4472500<"),
            "{svg}"
        );
        assert!(!svg.contains("4472500.0"));
        // 13 px tick labels at the least (plotters writes size / 1.24).
        for size in svg.split("font-size=\"").skip(1) {
            let px: f64 = size.split('"').next().unwrap().parse().unwrap();
            assert!(px >= 12.9, "text at {px} px");
        }
    }
}
