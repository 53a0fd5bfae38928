//! Hand-written SVG figures in the layout of the paper's Fig. 2–3.
//!
//! Consumes: a [`SimResult`] (its trace columns) and, for the plan view, regions projected on
//! the plan-view axes. Produces: SVG text with axes, ticks, labels and a legend; coordinates are
//! printed with two decimals, so the output is deterministic.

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
const PALETTE: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];

struct Series {
    name: String,
    points: Vec<(f64, f64)>,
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

fn time_series(res: &SimResult, label: &str, col: &str) -> Series {
    let t = column(res, "time");
    Series {
        name: label.to_owned(),
        points: t.into_iter().zip(column(res, col)).collect(),
    }
}

fn line_chart(
    title: &str,
    ylabel: &str,
    series: &[Series],
    hline: Option<(String, f64)>,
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
    open(&mut svg, title, &frame, "time (s)", ylabel);
    let mut entries = Vec::new();
    for (k, s) in series.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        polyline(&mut svg, &frame, s, color, false);
        entries.push((s.name.clone(), color, false));
    }
    if let Some((name, v)) = hline {
        let line = Series {
            name: name.clone(),
            points: vec![(frame.x.lo, v), (frame.x.hi, v)],
        };
        polyline(&mut svg, &frame, &line, "black", true);
        entries.push((name, "black", true));
    }
    legend(&mut svg, &entries);
    svg.push_str("</svg>\n");
    svg
}

/// Figure (a): every relay input over time.
pub(crate) fn inputs_figure(res: &SimResult) -> String {
    let series: Vec<Series> = res
        .meta
        .relay_inputs
        .iter()
        .map(|u| time_series(res, &format!("u.{u}"), &format!("relay.u.{u}")))
        .collect();
    line_chart("(a) relay inputs", "u₀", &series, None)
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
        .map(|(e, _)| time_series(res, e, &format!("{e}.{suffix}")))
        .collect();
    let title = if suffix == "e1" { "(c) " } else { "(d) " };
    line_chart(
        &format!("{title}{label}"),
        label,
        &series,
        level.map(|v| ("V_T".to_owned(), v)),
    )
}

fn plane_series(res: &SimResult, name: &str, prefix: &str, outputs: &[String]) -> Series {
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
    }
}

/// Figure (b): the plan view, with equal scales on both axes.
pub(crate) fn plan_figure(res: &SimResult, regions: &[PlotRegion]) -> String {
    let meta = &res.meta;
    let mut series = vec![plane_series(res, "relay", "relay", &meta.relay_outputs)];
    for (e, outs) in &meta.explorers {
        series.push(plane_series(res, e, e, outs));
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
    xs.extend([g[0] - rf, g[0] + rf]);
    ys.extend([g[1] - rf, g[1] + rf]);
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
    let xl = meta
        .relay_outputs
        .get(meta.plane_axes[0])
        .cloned()
        .unwrap_or_default();
    let yl = meta
        .relay_outputs
        .get(meta.plane_axes[1])
        .cloned()
        .unwrap_or_default();
    let mut svg = String::new();
    open(&mut svg, "(b) plan view", &frame, &xl, &yl);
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
                (frame.px(lo[0]) + 3.0, frame.py(hi[1]) + 12.0)
            }
            PlotShape::Circle { center, radius } => {
                let _ = writeln!(
                    svg,
                    "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"{:.2}\" fill=\"#dddddd\" fill-opacity=\"0.5\" stroke=\"gray\"/>",
                    frame.px(center[0]),
                    frame.py(center[1]),
                    frame.scale_x(radius)
                );
                (frame.px(center[0]), frame.py(center[1] + radius) - 3.0)
            }
        };
        let _ = writeln!(
            svg,
            "<text x=\"{lx:.2}\" y=\"{ly:.2}\" fill=\"gray\">{}</text>",
            escape(&r.name)
        );
    }
    let _ = writeln!(
        svg,
        "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"{:.2}\" fill=\"none\" stroke=\"black\" stroke-dasharray=\"6 4\"/>",
        frame.px(g[0]),
        frame.py(g[1]),
        frame.scale_x(rf)
    );
    let mut entries = Vec::new();
    for (k, s) in series.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        polyline(&mut svg, &frame, s, color, false);
        if let Some(&(px, py)) = s.points.first() {
            let _ = writeln!(
                svg,
                "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"3\" fill=\"{color}\"/>",
                frame.px(px),
                frame.py(py)
            );
        }
        entries.push((s.name.clone(), color, false));
    }
    entries.push(("goal".to_owned(), "black", true));
    legend(&mut svg, &entries);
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
