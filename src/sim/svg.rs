//! Hand-written SVG figures in the layout of the paper's Fig. 2–3.
//!
//! Consumes: a [`SimResult`] (its trace columns) and, for the plan view, regions projected on
//! the plan-view axes. Produces: SVG text with axes, ticks, labels and a legend; coordinates are
//! printed with two decimals, so the output is deterministic.
//!
//! Conventions: an explorer has the same colour in every panel ([`explorer_color`]), the relay
//! its own; inputs are drawn as the zero-order-hold steps they are (held over each sample);
//! service instants are marked on the plan view (the relay's position, the communication
//! radius R around it and the serviced explorer's position, in that explorer's colour) and on
//! the ‖e₁‖, ‖e₂‖ panels; time is in seconds and positions in metres (the paper's units: the
//! language itself carries none); region labels sit outside their shapes' top edges on a white
//! halo.

use std::fmt::Write as _;

use super::result::SimResult;

/// A region drawn in the plan view.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotRegion {
    /// Label written next to the shape.
    pub name: String,
    /// The shape on the plan-view axes.
    pub shape: PlotShape,
}

/// A 2-D shape of the plan view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlotShape {
    /// Axis-aligned rectangle.
    Rect {
        /// Lower-left corner.
        lo: [f64; 2],
        /// Upper-right corner.
        hi: [f64; 2],
    },
    /// Circle.
    Circle {
        /// Centre.
        center: [f64; 2],
        /// Radius.
        radius: f64,
    },
}

const W: f64 = 640.0;
const H: f64 = 420.0;
const LEFT: f64 = 70.0;
const RIGHT: f64 = 150.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 50.0;
/// The relay's colour.
const RELAY_COLOR: &str = "#1f77b4";
/// Explorer colours, by explorer index.
const EXPLORER_COLORS: [&str; 7] = [
    "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];
/// Input colours (shades apart from the explorers'), by input index.
const INPUT_COLORS: [&str; 4] = ["#1f77b4", "#7f7f7f", "#08306b", "#bcbd22"];

/// The colour of explorer `i` in every figure.
pub fn explorer_color(i: usize) -> &'static str {
    EXPLORER_COLORS[i % EXPLORER_COLORS.len()]
}

#[derive(Clone)]
struct Series {
    name: String,
    points: Vec<(f64, f64)>,
    color: &'static str,
    /// Points marked with a dot (service instants).
    marks: Vec<(f64, f64)>,
}

#[derive(Clone, Copy)]
struct Axis {
    lo: f64,
    hi: f64,
}

impl Axis {
    fn from_values(values: impl Iterator<Item = f64>) -> Self {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if !lo.is_finite() {
            return Self { lo: 0.0, hi: 1.0 };
        }
        if hi - lo < 1e-12 {
            let pad = lo.abs().max(1.0) * 0.5;
            return Self {
                lo: lo - pad,
                hi: hi + pad,
            };
        }
        let pad = 0.05 * (hi - lo);
        Self {
            lo: lo - pad,
            hi: hi + pad,
        }
    }

    fn ticks(self) -> Vec<f64> {
        let raw = (self.hi - self.lo) / 5.0;
        let mag = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .into_iter()
            .map(|m| m * mag)
            .find(|s| *s >= raw)
            .unwrap_or(10.0 * mag);
        let first = (self.lo / step).ceil() as i64;
        let last = (self.hi / step).floor() as i64;
        (first..=last).map(|k| k as f64 * step).collect()
    }
}

struct Frame {
    x: Axis,
    y: Axis,
}

impl Frame {
    fn px(&self, x: f64) -> f64 {
        LEFT + (x - self.x.lo) / (self.x.hi - self.x.lo) * (W - LEFT - RIGHT)
    }

    fn py(&self, y: f64) -> f64 {
        H - BOTTOM - (y - self.y.lo) / (self.y.hi - self.y.lo) * (H - TOP - BOTTOM)
    }

    fn scale_x(&self, d: f64) -> f64 {
        d / (self.x.hi - self.x.lo) * (W - LEFT - RIGHT)
    }

    fn scale_y(&self, d: f64) -> f64 {
        d / (self.y.hi - self.y.lo) * (H - TOP - BOTTOM)
    }
}

fn fmt_tick(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_owned()
    } else {
        s.to_owned()
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn open(svg: &mut String, title: &str, frame: &Frame, xlabel: &str, ylabel: &str) {
    let _ = writeln!(
        svg,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{H}\" viewBox=\"0 0 {W} {H}\" font-family=\"sans-serif\" font-size=\"12\">"
    );
    let _ = writeln!(svg, "<rect width=\"{W}\" height=\"{H}\" fill=\"white\"/>");
    let _ = writeln!(
        svg,
        "<text x=\"{:.2}\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">{}</text>",
        (LEFT + W - RIGHT) / 2.0,
        escape(title)
    );
    let (x0, x1, y0, y1) = (LEFT, W - RIGHT, TOP, H - BOTTOM);
    let _ = writeln!(
        svg,
        "<rect x=\"{x0:.2}\" y=\"{y0:.2}\" width=\"{:.2}\" height=\"{:.2}\" fill=\"none\" stroke=\"black\"/>",
        x1 - x0,
        y1 - y0
    );
    for t in frame.x.ticks() {
        let p = frame.px(t);
        let _ = writeln!(
            svg,
            "<line x1=\"{p:.2}\" y1=\"{y1:.2}\" x2=\"{p:.2}\" y2=\"{:.2}\" stroke=\"black\"/><text x=\"{p:.2}\" y=\"{:.2}\" text-anchor=\"middle\">{}</text>",
            y1 + 5.0,
            y1 + 18.0,
            fmt_tick(t)
        );
    }
    for t in frame.y.ticks() {
        let p = frame.py(t);
        let _ = writeln!(
            svg,
            "<line x1=\"{:.2}\" y1=\"{p:.2}\" x2=\"{x0:.2}\" y2=\"{p:.2}\" stroke=\"black\"/><text x=\"{:.2}\" y=\"{:.2}\" text-anchor=\"end\">{}</text>",
            x0 - 5.0,
            x0 - 8.0,
            p + 4.0,
            fmt_tick(t)
        );
    }
    let _ = writeln!(
        svg,
        "<text x=\"{:.2}\" y=\"{:.2}\" text-anchor=\"middle\">{}</text>",
        (x0 + x1) / 2.0,
        H - 12.0,
        escape(xlabel)
    );
    let _ = writeln!(
        svg,
        "<text x=\"16\" y=\"{:.2}\" text-anchor=\"middle\" transform=\"rotate(-90 16 {:.2})\">{}</text>",
        (y0 + y1) / 2.0,
        (y0 + y1) / 2.0,
        escape(ylabel)
    );
}

fn polyline(svg: &mut String, frame: &Frame, s: &Series, color: &str, dash: bool) {
    let pts: Vec<String> = s
        .points
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|&(x, y)| format!("{:.2},{:.2}", frame.px(x), frame.py(y)))
        .collect();
    let dash = if dash {
        " stroke-dasharray=\"6 4\""
    } else {
        ""
    };
    let _ = writeln!(
        svg,
        "<polyline fill=\"none\" stroke=\"{color}\" stroke-width=\"1.5\"{dash} points=\"{}\"/>",
        pts.join(" ")
    );
}

fn legend(svg: &mut String, entries: &[(String, &str, bool)]) {
    let x = W - RIGHT + 12.0;
    for (k, (name, color, dash)) in entries.iter().enumerate() {
        let y = TOP + 10.0 + 18.0 * k as f64;
        let d = if *dash {
            " stroke-dasharray=\"6 4\""
        } else {
            ""
        };
        let _ = writeln!(
            svg,
            "<line x1=\"{x:.2}\" y1=\"{y:.2}\" x2=\"{:.2}\" y2=\"{y:.2}\" stroke=\"{color}\" stroke-width=\"2\"{d}/><text x=\"{:.2}\" y=\"{:.2}\">{}</text>",
            x + 24.0,
            x + 30.0,
            y + 4.0,
            escape(name)
        );
    }
}

fn column(res: &SimResult, name: &str) -> Vec<f64> {
    res.trace.column(name).unwrap_or_default()
}

fn time_series(res: &SimResult, label: &str, col: &str, color: &'static str) -> Series {
    let t = column(res, "time");
    Series {
        name: label.to_owned(),
        points: t.into_iter().zip(column(res, col)).collect(),
        color,
        marks: Vec::new(),
    }
}

/// The samples of `points` at which the explorer's `serviced` column is set.
fn service_marks(res: &SimResult, explorer: &str, points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    column(res, &format!("{explorer}.serviced"))
        .into_iter()
        .zip(points)
        .filter(|(s, _)| *s > 0.5)
        .map(|(_, p)| *p)
        .collect()
}

fn dots(svg: &mut String, frame: &Frame, points: &[(f64, f64)], color: &str) {
    for &(x, y) in points
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
    {
        let _ = writeln!(
            svg,
            "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"3.5\" fill=\"white\" stroke=\"{color}\" stroke-width=\"1.5\"/>",
            frame.px(x),
            frame.py(y)
        );
    }
}

fn line_chart(
    title: &str,
    ylabel: &str,
    series: &[Series],
    hline: Option<(String, f64)>,
    marks_legend: Option<&str>,
) -> String {
    let xs = series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
    let ys = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .chain(hline.iter().map(|h| h.1));
    let frame = Frame {
        x: Axis::from_values(xs),
        y: Axis::from_values(ys),
    };
    let mut svg = String::new();
    open(&mut svg, title, &frame, "time t (s)", ylabel);
    let mut entries = Vec::new();
    for s in series {
        polyline(&mut svg, &frame, s, s.color, false);
        entries.push((s.name.clone(), s.color, false));
    }
    for s in series {
        dots(&mut svg, &frame, &s.marks, s.color);
    }
    if let Some((name, v)) = hline {
        let line = Series {
            name: name.clone(),
            points: vec![(frame.x.lo, v), (frame.x.hi, v)],
            color: "black",
            marks: Vec::new(),
        };
        polyline(&mut svg, &frame, &line, line.color, true);
        entries.push((name, "black", true));
    }
    legend(&mut svg, &entries);
    if let Some(text) = marks_legend {
        mark_legend(&mut svg, entries.len(), text);
    }
    svg.push_str("</svg>\n");
    svg
}

/// A legend row for the service markers, below `rows` line entries.
fn mark_legend(svg: &mut String, rows: usize, text: &str) {
    let x = W - RIGHT + 12.0;
    let y = TOP + 10.0 + 18.0 * rows as f64;
    let _ = writeln!(
        svg,
        "<circle cx=\"{:.2}\" cy=\"{y:.2}\" r=\"3.5\" fill=\"white\" stroke=\"black\" stroke-width=\"1.5\"/><text x=\"{:.2}\" y=\"{:.2}\">{}</text>",
        x + 12.0,
        x + 30.0,
        y + 4.0,
        escape(text)
    );
}

/// Figure (a): every relay input over time, as zero-order-hold steps (u₀ʲ held on
/// [jT_s, (j+1)T_s)).
pub(crate) fn inputs_figure(res: &SimResult) -> String {
    let ts = res.meta.ts;
    let series: Vec<Series> = res
        .meta
        .relay_inputs
        .iter()
        .enumerate()
        .map(|(k, u)| {
            let mut s = time_series(
                res,
                &format!("u.{u}"),
                &format!("relay.u.{u}"),
                INPUT_COLORS[k % INPUT_COLORS.len()],
            );
            s.points = s
                .points
                .iter()
                .flat_map(|&(t, v)| [(t, v), (t + ts, v)])
                .collect();
            s
        })
        .collect();
    line_chart(
        "(a) relay inputs (zero-order hold)",
        "u₀ (model units)",
        &series,
        None,
        None,
    )
}

/// Figures (c) and (d): `<explorer>.<suffix>` over time, with an optional dashed level.
pub(crate) fn norm_figure(
    res: &SimResult,
    suffix: &str,
    label: &str,
    level: Option<f64>,
) -> String {
    let series: Vec<Series> = res
        .meta
        .explorers
        .iter()
        .enumerate()
        .map(|(i, (e, _))| {
            let mut s = time_series(res, e, &format!("{e}.{suffix}"), explorer_color(i));
            s.marks = service_marks(res, e, &s.points);
            s
        })
        .collect();
    let title = if suffix == "e1" { "(c) " } else { "(d) " };
    line_chart(
        &format!("{title}{label} (state norm, before each reset)"),
        label,
        &series,
        level.map(|v| ("V_T".to_owned(), v)),
        Some("service"),
    )
}

fn plane_series(
    res: &SimResult,
    name: &str,
    prefix: &str,
    outputs: &[String],
    color: &'static str,
) -> Series {
    let [ax, ay] = res.meta.plane_axes;
    let get = |i: usize| {
        outputs
            .get(i)
            .map(|o| column(res, &format!("{prefix}.{o}")))
            .unwrap_or_default()
    };
    Series {
        name: name.to_owned(),
        points: get(ax).into_iter().zip(get(ay)).collect(),
        color,
        marks: Vec::new(),
    }
}

/// Figure (b): the plan view, with equal scales on both axes.
pub(crate) fn plan_figure(res: &SimResult, regions: &[PlotRegion]) -> String {
    let meta = &res.meta;
    let relay = plane_series(res, "relay", "relay", &meta.relay_outputs, RELAY_COLOR);
    let mut series = vec![relay.clone()];
    // Per explorer: its trajectory, with its positions at its service instants marked, and
    // the relay's positions at those instants.
    let mut services: Vec<(Vec<(f64, f64)>, &'static str)> = Vec::new();
    for (i, (e, outs)) in meta.explorers.iter().enumerate() {
        let mut s = plane_series(res, e, e, outs, explorer_color(i));
        s.marks = service_marks(res, e, &s.points);
        services.push((service_marks(res, e, &relay.points), s.color));
        series.push(s);
    }
    let mut xs: Vec<f64> = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .collect();
    let mut ys: Vec<f64> = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .collect();
    let g = meta.goal_plane;
    let rf = meta.goal_radius;
    let has_goal = !meta.explorers.is_empty();
    if has_goal {
        xs.extend([g[0] - rf, g[0] + rf]);
        ys.extend([g[1] - rf, g[1] + rf]);
    }
    for r in regions {
        match r.shape {
            PlotShape::Rect { lo, hi } => {
                xs.extend([lo[0], hi[0]]);
                ys.extend([lo[1], hi[1]]);
            }
            PlotShape::Circle { center, radius } => {
                xs.extend([center[0] - radius, center[0] + radius]);
                ys.extend([center[1] - radius, center[1] + radius]);
            }
        }
    }
    let (mut x, mut y) = (
        Axis::from_values(xs.into_iter()),
        Axis::from_values(ys.into_iter()),
    );
    let (pw, ph) = (W - LEFT - RIGHT, H - TOP - BOTTOM);
    let per_px = ((x.hi - x.lo) / pw).max((y.hi - y.lo) / ph);
    let (cx, cy) = ((x.lo + x.hi) / 2.0, (y.lo + y.hi) / 2.0);
    x = Axis {
        lo: cx - per_px * pw / 2.0,
        hi: cx + per_px * pw / 2.0,
    };
    y = Axis {
        lo: cy - per_px * ph / 2.0,
        hi: cy + per_px * ph / 2.0,
    };
    let frame = Frame { x, y };
    let axis_name = |k: usize| {
        let name = meta
            .relay_outputs
            .get(meta.plane_axes[k])
            .cloned()
            .unwrap_or_default();
        format!("{name} (m)")
    };
    let mut svg = String::new();
    open(
        &mut svg,
        "(b) plan view",
        &frame,
        &axis_name(0),
        &axis_name(1),
    );
    for r in regions {
        let (lx, ly) = match r.shape {
            PlotShape::Rect { lo, hi } => {
                let _ = writeln!(
                    svg,
                    "<rect x=\"{:.2}\" y=\"{:.2}\" width=\"{:.2}\" height=\"{:.2}\" fill=\"#dddddd\" fill-opacity=\"0.5\" stroke=\"gray\"/>",
                    frame.px(lo[0]),
                    frame.py(hi[1]),
                    frame.scale_x(hi[0] - lo[0]),
                    frame.scale_y(hi[1] - lo[1])
                );
                (frame.px(lo[0]), frame.py(hi[1]) - 4.0)
            }
            PlotShape::Circle { center, radius } => {
                let _ = writeln!(
                    svg,
                    "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"{:.2}\" fill=\"#dddddd\" fill-opacity=\"0.5\" stroke=\"gray\"/>",
                    frame.px(center[0]),
                    frame.py(center[1]),
                    frame.scale_x(radius)
                );
                (frame.px(center[0]), frame.py(center[1] + radius) - 4.0)
            }
        };
        let _ = writeln!(
            svg,
            "<text x=\"{lx:.2}\" y=\"{ly:.2}\" fill=\"dimgray\" stroke=\"white\" stroke-width=\"3\" paint-order=\"stroke\">{}</text>",
            escape(&r.name)
        );
    }
    if has_goal {
        let _ = writeln!(
            svg,
            "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"{:.2}\" fill=\"none\" stroke=\"black\" stroke-dasharray=\"6 4\"/>",
            frame.px(g[0]),
            frame.py(g[1]),
            frame.scale_x(rf)
        );
    }
    let mut entries = Vec::new();
    for s in &series {
        polyline(&mut svg, &frame, s, s.color, false);
        if let Some(&(px, py)) = s.points.first() {
            let _ = writeln!(
                svg,
                "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"3\" fill=\"{}\"/>",
                frame.px(px),
                frame.py(py),
                s.color
            );
        }
        entries.push((s.name.clone(), s.color, false));
    }
    let r_px = frame.scale_x(meta.comm_radius);
    for (at, color) in &services {
        for &(px, py) in at {
            let _ = writeln!(
                svg,
                "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"{r_px:.2}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"0.8\" stroke-dasharray=\"2 2\"/>",
                frame.px(px),
                frame.py(py)
            );
        }
        dots(&mut svg, &frame, at, color);
    }
    for s in &series {
        dots(&mut svg, &frame, &s.marks, s.color);
    }
    if has_goal {
        entries.push(("goal (R_f)".to_owned(), "black", true));
    }
    legend(&mut svg, &entries);
    if has_goal {
        mark_legend(
            &mut svg,
            entries.len(),
            &format!("service (R = {})", fmt_tick(meta.comm_radius)),
        );
    }
    svg.push_str("</svg>\n");
    svg
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside() {
        let a = Axis { lo: -3.2, hi: 44.0 };
        let t = a.ticks();
        assert_eq!(t, vec![0.0, 10.0, 20.0, 30.0, 40.0]);
        assert!(Axis::from_values([2.0, 2.0].into_iter()).hi > 2.0);
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(fmt_tick(0.5), "0.5");
        assert_eq!(fmt_tick(-0.0), "0");
        assert_eq!(fmt_tick(20.0), "20");
    }
}
