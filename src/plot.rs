//! Velocity graphs as SVG, and an HTML page that shows them with the
//! summary table, for a CI job to publish. Deterministic: the same report
//! gives the same bytes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::error::{Error, ErrorKind, Result};
use crate::report::{ChannelReport, Report};

const WIDTH: u32 = 900;
const HEIGHT: u32 = 380;
const PRIMARY: RGBColor = RGBColor(31, 102, 181);
const OTHER: RGBColor = RGBColor(214, 96, 28);
const KEY: RGBColor = RGBColor(170, 170, 170);

/// The SVG file name of a channel's graph.
pub fn svg_name(c: &ChannelReport) -> String {
    format!("anim{}-channel{}.svg", c.animation, c.channel)
}

/// One channel's angular speed against time, key times marked, the other
/// space overlaid when the report compares.
pub fn channel_svg(report: &Report, c: &ChannelReport) -> Result<String> {
    svg_in(report.space, c)
}

/// [`channel_svg`] of a report in `space` (`euclidean` or `minkowski`).
fn svg_in(space: &str, c: &ChannelReport) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        draw(&root, space, c).map_err(|e| Error::new(ErrorKind::Usage(format!("cannot draw {}: {e}", c.pointer))))?;
        root.present()
            .map_err(|e| Error::new(ErrorKind::Usage(format!("cannot draw {}: {e}", c.pointer))))?;
    }
    Ok(svg)
}

type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

fn draw(root: &DrawingArea<SVGBackend, plotters::coord::Shift>, space: &str, c: &ChannelReport) -> DrawResult {
    root.fill(&WHITE)?;
    let (t0, t1) = (
        c.time_range[0].min(c.times.first().copied().unwrap_or(0.0)),
        c.time_range[1],
    );
    let (x0, x1) = if t1 > t0 { (t0, t1) } else { (t0 - 0.5, t0 + 0.5) };
    let mut ymax = c.speed_stats.max;
    if let Some(cmp) = &c.compare {
        ymax = ymax.max(cmp.speed_stats.max);
    }
    let ymax = if ymax > 0.0 { ymax * 1.1 } else { 1.0 };
    let node = c.node_name.as_ref().map(|n| format!(" \"{n}\"")).unwrap_or_default();
    let caption = format!("{} node {}{node} {}", c.pointer, c.node, c.interpolation);
    let mut chart = ChartBuilder::on(root)
        .caption(caption, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, 0.0..ymax)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("angular speed (°/s)")
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    // A key's line lands on a pixel column: keys that share one would draw
    // the same line over it again (thousands of them in a long clip's
    // graph), so each column's line is drawn once.
    let mut column = None;
    for &t in &c.key_times {
        let x = chart.backend_coord(&(t, 0.0)).0;
        if column.replace(x) != Some(x) {
            chart.draw_series(LineSeries::new([(t, 0.0), (t, ymax)], KEY.stroke_width(1)))?;
        }
    }
    let primary = if space == "minkowski" {
        format!("Minkowski (axis {})", c.minkowski.as_ref().map_or("-", |m| m.axis))
    } else {
        "Euclidean".to_string()
    };
    let points = envelope(&c.times, &c.speed_deg_per_s, (x0, x1));
    chart
        .draw_series(LineSeries::new(points, PRIMARY.stroke_width(4)))?
        .label(primary)
        .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], PRIMARY.stroke_width(4)));
    if let Some(cmp) = &c.compare {
        let label = if cmp.space == "minkowski" {
            "Minkowski (auto axis)"
        } else {
            "Euclidean"
        };
        let points = envelope(&c.times, &cmp.speed_deg_per_s, (x0, x1));
        chart
            .draw_series(LineSeries::new(points, OTHER.stroke_width(1)))?
            .label(label)
            .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], OTHER.stroke_width(1)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(200, 200, 200))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

/// The points of a line through `(times[i], values[i])` that a graph
/// [`WIDTH`] pixels wide over `range` can show: all of them when there are
/// at most four per pixel column, otherwise, in each column, the first, the
/// lowest, the highest and the last, in time order. The line drawn through
/// them covers the same pixels, and a clip of millions of frames makes a
/// graph of a few thousand points.
fn envelope(times: &[f64], values: &[f64], range: (f64, f64)) -> Vec<(f64, f64)> {
    let columns = WIDTH as usize;
    let points = times.iter().copied().zip(values.iter().copied());
    if times.len() <= 4 * columns {
        return points.collect();
    }
    let scale = columns as f64 / (range.1 - range.0);
    let column = |t: f64| (((t - range.0) * scale) as usize).min(columns - 1);
    let mut out = Vec::with_capacity(4 * columns);
    let mut points = points.peekable();
    while let Some(first) = points.next() {
        let col = column(first.0);
        let (mut low, mut high, mut last) = (first, first, first);
        while let Some(&p) = points.peek().filter(|p| column(p.0) == col) {
            if p.1 < low.1 {
                low = p;
            }
            if p.1 > high.1 {
                high = p;
            }
            last = p;
            points.next();
        }
        let mut kept = [first, low, high, last];
        kept.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (i, p) in kept.iter().enumerate() {
            if i == 0 || p.0 != kept[i - 1].0 {
                out.push(*p);
            }
        }
    }
    out
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// An HTML page with the summary table and every graph.
pub fn index_html(title: &str, report: &Report) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>keyslerp report: {t}</title>\n<style>\nbody {{ font-family: sans-serif; margin: 2em; color: #222; }}\ntable {{ border-collapse: collapse; margin-bottom: 2em; font-size: 13px; }}\nth, td {{ border: 1px solid #ccc; padding: 3px 6px; text-align: right; }}\nth {{ background: #f3f3f3; }}\nth:first-child, td:first-child, td.l {{ text-align: left; }}\ntr.warn td {{ background: #fff4e0; }}\nfigure {{ margin: 0 0 2em 0; }}\n</style>\n</head>\n<body>\n<h1>keyslerp report: {t}</h1>\n<p>{n} rotation channel(s) at {fps} fps, {space} space.</p>\n",
        t = escape(title),
        n = report.channels.len(),
        fps = escape(&report.fps),
        space = report.space
    );
    h.push_str("<table>\n<tr><th>channel</th><th>node</th><th>interpolation</th><th>keys</th><th>sign flips</th><th>largest key step (°)</th><th>half turns</th><th>frames</th><th>speed min (°/s)</th><th>mean</th><th>max</th><th>max/min</th></tr>\n");
    for c in &report.channels {
        let node = match &c.node_name {
            Some(n) => format!("{} {}", c.node, escape(n)),
            None => c.node.to_string(),
        };
        let class = if c.sign_flips > 0 || c.half_turn_segments > 0 {
            " class=\"warn\""
        } else {
            ""
        };
        let ratio = c
            .speed_stats
            .max_over_min
            .map_or("-".to_string(), |r| format!("{r:.3}"));
        let _ = writeln!(
            h,
            "<tr{class}><td><a href=\"#{id}\">{p}</a></td><td class=\"l\">{node}</td><td class=\"l\">{i}</td><td>{k}</td><td>{f}</td><td>{s:.2}</td><td>{ht}</td><td>{fr}</td><td>{a:.2}</td><td>{b:.2}</td><td>{c2:.2}</td><td>{ratio}</td></tr>",
            id = svg_name(c).trim_end_matches(".svg"),
            p = escape(&c.pointer.to_string()),
            i = c.interpolation,
            k = c.keys,
            f = c.sign_flips,
            s = c.max_key_step_deg,
            ht = c.half_turn_segments,
            fr = c.frames,
            a = c.speed_stats.min,
            b = c.speed_stats.mean,
            c2 = c.speed_stats.max,
        );
    }
    h.push_str("</table>\n");
    for c in &report.channels {
        let name = svg_name(c);
        let _ = writeln!(
            h,
            "<figure id=\"{id}\"><img src=\"{name}\" width=\"{WIDTH}\" height=\"{HEIGHT}\" alt=\"angular speed of {p}\"><figcaption>{p}</figcaption></figure>",
            id = name.trim_end_matches(".svg"),
            p = escape(&c.pointer.to_string())
        );
    }
    h.push_str("</body>\n</html>\n");
    h
}

/// Writes one SVG per rotation channel and `index.html` into `dir`
/// (created if needed). Returns the number of graphs written.
pub fn write_plots(title: &str, report: &Report, dir: &Path) -> Result<usize> {
    let mut plots = Plots::new(dir);
    for c in &report.channels {
        plots.add(Graph::draw(report.space, c)?)?;
    }
    let head = Report {
        fps: report.fps.clone(),
        space: report.space,
        minkowski: report.minkowski,
        channels: Vec::new(),
        reduction: report.reduction.clone(),
    };
    let report = plots.finish(title, head)?;
    Ok(report.channels.len())
}

/// One channel's graph, drawn ([`Graph::draw`]), and the channel's
/// [`ChannelReport::summary`] for the page's table.
#[derive(Debug, Clone)]
pub struct Graph {
    svg: String,
    channel: ChannelReport,
}

impl Graph {
    /// The graph of channel `c` of a report in `space` (`euclidean` or
    /// `minkowski`, as [`Report::space`] names it): [`channel_svg`]. The
    /// channel must hold its profile ([`crate::report::Detail::Full`]): a
    /// summary's graph has keys and axes but no curve.
    pub fn draw(space: &str, c: &ChannelReport) -> Result<Graph> {
        Ok(Graph {
            svg: svg_in(space, c)?,
            channel: c.summary(),
        })
    }
}

/// The graphs of a report written into a folder as they come, each
/// whole or not at all (through a temporary file renamed into place), and
/// the page that shows them, written last ([`Plots::finish`]): a report
/// made a channel at a time ([`crate::report::report_each`]) is drawn
/// without holding every channel's frames. The folder is made when the
/// first file is written.
#[derive(Debug)]
pub struct Plots {
    dir: PathBuf,
    made: bool,
    /// The summaries of the channels drawn, in order.
    channels: Vec<ChannelReport>,
}

impl Plots {
    /// Graphs to be written into `dir`.
    pub fn new(dir: &Path) -> Plots {
        Plots {
            dir: dir.to_path_buf(),
            made: false,
            channels: Vec::new(),
        }
    }

    fn write(&mut self, name: &str, text: &str) -> Result<()> {
        if !self.made {
            std::fs::create_dir_all(&self.dir).map_err(|e| Error::new(ErrorKind::Io(e)).in_file(&self.dir))?;
            self.made = true;
        }
        crate::gltf_io::write_atomically(&self.dir.join(name), text.as_bytes())
    }

    /// Writes the next channel's graph.
    pub fn add(&mut self, graph: Graph) -> Result<()> {
        self.write(&svg_name(&graph.channel), &graph.svg)?;
        self.channels.push(graph.channel);
        Ok(())
    }

    /// Writes `index.html` for `report`, whose channels are those drawn,
    /// and returns the report with their summaries as its channels.
    pub fn finish(mut self, title: &str, mut report: Report) -> Result<Report> {
        report.channels = std::mem::take(&mut self.channels);
        self.write("index.html", &index_html(title, &report))?;
        Ok(report)
    }
}

#[cfg(test)]
// The standard library's functions are the independent reference here.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;

    /// A LINEAR channel whose graph has `keys` keys spread over 10 s, and
    /// frames at 30 fps with a made-up speed.
    fn channel(keys: usize) -> ChannelReport {
        let key_times: Vec<f64> = (0..keys).map(|i| 10.0 * i as f64 / (keys - 1) as f64).collect();
        let times: Vec<f64> = (0..=300).map(|i| i as f64 / 30.0).collect();
        let speed: Vec<f64> = times.iter().map(|t| 90.0 + 30.0 * t.sin()).collect();
        ChannelReport {
            animation: 0,
            animation_name: None,
            channel: 0,
            pointer: crate::json_path::JsonPath::item("animations", 0)
                .field("channels")
                .index(0),
            node: 0,
            node_name: None,
            sampler: 0,
            interpolation: "LINEAR",
            keys,
            time_range: [0.0, 10.0],
            key_times,
            sign_flips: 0,
            max_key_step_deg: 1.0,
            half_turn_segments: 0,
            frames: times.len(),
            times: times.into(),
            velocity: vec![0.1; speed.len()],
            velocity_stats: crate::analysis::Stats::of(&vec![0.1; speed.len()]),
            speed_stats: crate::analysis::Stats::of(&speed),
            speed_deg_per_s: speed,
            minkowski: None,
            compare: None,
        }
    }

    /// The x of every key line of a graph, in order.
    fn key_lines(svg: &str) -> Vec<i64> {
        svg.lines()
            .filter(|l| l.contains("<polyline") && l.contains(r##"stroke="#AAAAAA""##))
            .map(|l| {
                let points = l.split("points=\"").nth(1).unwrap();
                let (x, _) = points.split_once(',').unwrap();
                x.parse().unwrap()
            })
            .collect()
    }

    #[test]
    fn a_key_line_is_drawn_once_per_pixel_column() {
        // Few keys: one line each, as far apart as their times.
        let few = key_lines(&svg_in("euclidean", &channel(6)).unwrap());
        assert_eq!(few.len(), 6, "{few:?}");
        let gaps: Vec<i64> = few.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(gaps.iter().all(|g| (g - gaps[0]).abs() <= 1), "{gaps:?}");
        // Many more keys than columns: every column from the first key's
        // to the last key's has its line, once.
        let many = key_lines(&svg_in("euclidean", &channel(20_000)).unwrap());
        let span = (few[5] - few[0] + 1) as usize;
        assert!(span > 500 && span < WIDTH as usize, "{span} columns");
        assert_eq!(many, (few[0]..=few[5]).collect::<Vec<_>>(), "one line per column");
    }

    #[test]
    fn envelope_keeps_small_series_and_every_column_extreme() {
        let times: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let values: Vec<f64> = times.iter().map(|t| t.sin()).collect();
        let all: Vec<(f64, f64)> = times.iter().copied().zip(values.iter().copied()).collect();
        assert_eq!(envelope(&times, &values, (0.0, 99.0)), all);

        let n = 1_000_000;
        let times: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
        let values: Vec<f64> = times.iter().map(|t| (t * 977.0).sin() + (t * 31.0).cos()).collect();
        let kept = envelope(&times, &values, (0.0, 1.0));
        assert!(kept.len() <= 4 * WIDTH as usize && kept.len() >= WIDTH as usize);
        assert!(kept.windows(2).all(|w| w[0].0 < w[1].0), "in time order");
        assert_eq!(kept[0], (times[0], values[0]));
        assert_eq!(*kept.last().unwrap(), (times[n - 1], values[n - 1]));
        // Every column's lowest and highest value is among the points kept.
        let column = |t: f64| ((t * WIDTH as f64) as usize).min(WIDTH as usize - 1);
        let mut extremes = vec![(f64::INFINITY, f64::NEG_INFINITY); WIDTH as usize];
        for (&t, &v) in times.iter().zip(&values) {
            let e = &mut extremes[column(t)];
            *e = (e.0.min(v), e.1.max(v));
        }
        for (col, &(low, high)) in extremes.iter().enumerate() {
            let shown: Vec<f64> = kept.iter().filter(|p| column(p.0) == col).map(|p| p.1).collect();
            assert!(shown.contains(&low) && shown.contains(&high), "column {col}");
        }
    }
}
