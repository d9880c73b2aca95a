//! Line plots written as SVG and PNG (plotters, with an embedded DejaVu Sans font so no system
//! font library is needed).

use std::path::{Path, PathBuf};
use std::sync::Once;

use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../../assets/DejaVuSans.ttf");
        // Registration only fails on a malformed font, which the embedded one is not.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

/// One line on a panel.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Draw as unconnected markers (a scatter) instead of a line.
    pub points: bool,
}

impl Series {
    /// A series from x and y slices (copied, and thinned to at most ~8000 points by keeping the
    /// minimum and maximum of each bucket, so peaks stay visible).
    pub fn new(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        let (x, y) = thin(x, y, 4000);
        Self {
            label: label.into(),
            x,
            y,
            points: false,
        }
    }

    /// A scatter series: one marker per (x, y) pair, not thinned and not connected.
    pub fn points(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        let n = x.len().min(y.len());
        Self {
            label: label.into(),
            x: x[..n].to_vec(),
            y: y[..n].to_vec(),
            points: true,
        }
    }
}

/// One panel: axes, labels and series.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub series: Vec<Series>,
}

impl Panel {
    /// A panel with a title and axis labels.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Self::default()
        }
    }

    /// Logarithmic x axis.
    pub fn log_x(mut self) -> Self {
        self.log_x = true;
        self
    }

    /// Logarithmic y axis.
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }

    /// Add a series.
    pub fn with(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// A vertical line at `x` across the y range of the series so far, labelled (an event: a
    /// trip). Nothing when no series has finite values.
    pub fn with_marker(self, label: impl Into<String>, x: f64) -> Self {
        let ys = self
            .series
            .iter()
            .flat_map(|s| s.y.iter())
            .filter(|v| v.is_finite());
        let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(*v), hi.max(*v))
        });
        if !(lo.is_finite() && hi.is_finite() && x.is_finite()) {
            return self;
        }
        self.with(Series::new(label, &[x, x], &[lo, hi]))
    }
}

/// Write panels stacked vertically to `stem.svg` and `stem.png`; returns the two paths.
pub fn save(panels: &[Panel], stem: &Path) -> anyhow::Result<[PathBuf; 2]> {
    register_font();
    let width = 1000u32;
    let height = 380 * panels.len().max(1) as u32;
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    {
        let root = SVGBackend::new(&svg, (width, height)).into_drawing_area();
        draw(&root, panels).with_context(|| format!("cannot draw {}", svg.display()))?;
        root.present()
            .map_err(|e| anyhow!("cannot write {}: {e}", svg.display()))?;
    }
    {
        let root = BitMapBackend::new(&png, (width, height)).into_drawing_area();
        draw(&root, panels).with_context(|| format!("cannot draw {}", png.display()))?;
        root.present()
            .map_err(|e| anyhow!("cannot write {}: {e}", png.display()))?;
    }
    Ok([svg, png])
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(90, 90, 90),
];

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, panels: &[Panel]) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        draw_panel(area, panel)?;
    }
    Ok(())
}

fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if log { (0.1, 10.0) } else { (-1.0, 1.0) };
    }
    if log {
        if hi <= lo * 1.0001 {
            return (lo / 2.0, hi * 2.0);
        }
        (lo, hi)
    } else {
        let pad = if hi > lo {
            0.05 * (hi - lo)
        } else {
            lo.abs().max(1e-12) * 0.1
        };
        (lo - pad, hi + pad)
    }
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let (x0, x1) = range(p.series.iter().flat_map(|s| s.x.iter().copied()), p.log_x);
    let (y0, y1) = range(p.series.iter().flat_map(|s| s.y.iter().copied()), p.log_y);
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(&p.title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70);
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    macro_rules! finish {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(p.x_label.as_str())
                .y_desc(p.y_label.as_str())
                .label_style(("sans-serif", 14))
                .x_label_formatter(&|v| tick_label(*v))
                .y_label_formatter(&|v| tick_label(*v))
                .draw()
                .map_err(e)?;
            for (k, s) in p.series.iter().enumerate() {
                let color = COLORS[k % COLORS.len()];
                let points = s
                    .x
                    .iter()
                    .zip(&s.y)
                    .filter(|(x, y)| {
                        x.is_finite() && y.is_finite() && (!p.log_x || **x > 0.0) && (!p.log_y || **y > 0.0)
                    })
                    .map(|(x, y)| (*x, *y));
                if s.points {
                    chart
                        .draw_series(points.map(|p| Circle::new(p, 3, color.filled())))
                        .map_err(e)?
                        .label(s.label.as_str())
                        .legend(move |(x, y)| Circle::new((x + 10, y), 3, color.filled()));
                } else {
                    chart
                        .draw_series(LineSeries::new(points, color.stroke_width(2)))
                        .map_err(e)?
                        .label(s.label.as_str())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                        });
                }
            }
            if p.series.len() > 1 || p.series.iter().any(|s| !s.label.is_empty()) {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 14))
                    .draw()
                    .map_err(e)?;
            }
        }};
    }
    match (p.log_x, p.log_y) {
        (false, false) => finish!(builder.build_cartesian_2d(x0..x1, y0..y1).map_err(e)?),
        (true, false) => finish!(
            builder
                .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                .map_err(e)?
        ),
        (false, true) => finish!(
            builder
                .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                .map_err(e)?
        ),
        (true, true) => finish!(
            builder
                .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                .map_err(e)?
        ),
    }
    Ok(())
}

/// An axis tick label: four significant digits at most, trailing zeros dropped, and powers of
/// ten for magnitudes below 1e-3 or from 1e5 on (so a log axis reads `1e-5`, not
/// `9.999999e-6`).
fn tick_label(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.3e}");
        return match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", trim_zeros(m)),
            None => s,
        };
    }
    let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
    trim_zeros(&format!("{v:.decimals$}")).to_string()
}

/// `s` without the trailing zeros of its fraction (and without a bare trailing point).
fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// Keep at most about `2 * buckets` points: the first point, then the minimum and maximum (in
/// order) of each bucket.
fn thin(x: &[f64], y: &[f64], buckets: usize) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    if n <= 2 * buckets {
        return (x[..n].to_vec(), y[..n].to_vec());
    }
    let size = n.div_ceil(buckets);
    let mut xs = Vec::with_capacity(2 * buckets + 1);
    let mut ys = Vec::with_capacity(2 * buckets + 1);
    for start in (0..n).step_by(size) {
        let end = (start + size).min(n);
        let (mut imin, mut imax) = (start, start);
        for i in start..end {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (a, b) = if imin <= imax { (imin, imax) } else { (imax, imin) };
        xs.push(x[a]);
        ys.push(y[a]);
        if b != a {
            xs.push(x[b]);
            ys.push(y[b]);
        }
    }
    (xs, ys)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short_and_rounded() {
        assert_eq!(tick_label(9.999_999_999e-6), "1e-5");
        assert_eq!(tick_label(0.1 + 0.2), "0.3");
        assert_eq!(tick_label(0.001), "0.001");
        assert_eq!(tick_label(-2.5), "-2.5");
        assert_eq!(tick_label(1234.56), "1235");
        assert_eq!(tick_label(250_000.0), "2.5e5");
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(10.0), "10");
    }

    #[test]
    fn thinning_keeps_the_extremes() {
        let x: Vec<f64> = (0..100_000).map(|i| i as f64).collect();
        let mut y = vec![0.0; x.len()];
        y[12_345] = 5.0;
        y[67_890] = -7.0;
        let (xs, ys) = thin(&x, &y, 1000);
        assert!(xs.len() <= 2001);
        assert!(ys.contains(&5.0) && ys.contains(&-7.0));
    }

    #[test]
    fn writes_svg_and_png() {
        let dir = std::env::temp_dir().join(format!("shaketable-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let x: Vec<f64> = (1..200).map(|i| i as f64 * 0.5).collect();
        let y: Vec<f64> = x.iter().map(|v| v.sin()).collect();
        let panels = [
            Panel::new("sine", "t [s]", "y").with(Series::new("sin", &x, &y)),
            Panel::new("log", "f [Hz]", "|H|")
                .log_x()
                .log_y()
                .with(Series::new("x", &x, &x)),
            Panel::new("scatter", "x", "y").with(Series::points("pts", &x, &y)),
        ];
        let [svg, png] = save(&panels, &dir.join("test")).unwrap();
        assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
        assert!(std::fs::metadata(&png).unwrap().len() > 1000);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
