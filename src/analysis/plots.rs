//! The report's figures (PNG, plotters): box plots with significance stars, trajectory
//! overlays, line plots.
use crate::error::Result;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();
const FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/FiraMono-subset.ttf");
pub(crate) const FAMILY: &str = "sans-serif";

pub(crate) fn register_font() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT_BYTES);
    });
}

pub(crate) fn err<E: std::fmt::Debug>(path: &Path) -> impl Fn(E) -> crate::error::Error + '_ {
    move |e| crate::error::Error::stopped(format!("drawing {}: {e:?}", path.display()))
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(90, 90, 90),
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(214, 39, 40),
];

/// Colour `i` of the report's palette.
pub(crate) fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// [`stats::quantile`], NaN (drawn as nothing) for an empty series.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    crate::analysis::stats::quantile(sorted, q).unwrap_or(f64::NAN)
}

/// Tukey's whiskers, as the paper draws them: the smallest and largest values within 1.5 IQR
/// of the box (points beyond are outliers). `sorted` must be sorted and non-empty.
fn whiskers(sorted: &[f64], q1: f64, q3: f64) -> (f64, f64) {
    let reach = 1.5 * (q3 - q1);
    let lo = sorted
        .iter()
        .copied()
        .find(|&v| v >= q1 - reach)
        .unwrap_or(q1);
    let hi = sorted
        .iter()
        .rev()
        .copied()
        .find(|&v| v <= q3 + reach)
        .unwrap_or(q3);
    (lo.min(q1), hi.max(q3))
}

/// One group's box, median, whiskers and points, in colour `i`.
fn draw_box(
    chart: &mut ChartContext<'_, BitMapBackend<'_>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    i: usize,
    v: &[f64],
    path: &Path,
) -> Result<()> {
    let e = err(path);
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return Ok(());
    }
    s.sort_by(f64::total_cmp);
    let x = i as f64;
    let (q1, med, q3) = (quantile(&s, 0.25), quantile(&s, 0.5), quantile(&s, 0.75));
    let c = colour(i);
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(x - 0.3, q1), (x + 0.3, q3)],
            c.mix(0.25).filled(),
        )))
        .map_err(&e)?;
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(x - 0.3, q1), (x + 0.3, q3)],
            c.stroke_width(2),
        )))
        .map_err(&e)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(x - 0.3, med), (x + 0.3, med)],
            c.stroke_width(3),
        )))
        .map_err(&e)?;
    let (w_lo, w_hi) = whiskers(&s, q1, q3);
    for (a, b) in [(w_lo, q1), (q3, w_hi)] {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(x, a), (x, b)],
                c.stroke_width(1),
            )))
            .map_err(&e)?;
    }
    chart
        .draw_series(s.iter().enumerate().map(|(k, &y)| {
            Circle::new(
                (x - 0.2 + 0.4 * ((k * 7919) % 97) as f64 / 97.0, y),
                3,
                c.mix(0.7).filled(),
            )
        }))
        .map_err(&e)?;
    Ok(())
}

/// Box plots of `groups` (quartiles, median, whiskers to the last points within 1.5 IQR, every
/// point), with brackets `(i, j, stars)` between groups.
pub(crate) fn box_plot<G: std::fmt::Display>(
    path: &Path,
    title: &str,
    y_label: &str,
    groups: &[(G, Vec<f64>)],
    brackets: &[(usize, usize, String)],
) -> Result<()> {
    register_font();
    let e = err(path);
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let all: Vec<f64> = groups
        .iter()
        .flat_map(|g| g.1.iter().copied())
        .filter(|v| v.is_finite())
        .collect();
    let (mut lo, mut hi) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    let span = (hi - lo).max(1e-9);
    let top = hi + span * (0.12 + 0.1 * brackets.len() as f64);
    let n = groups.len().max(1) as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FAMILY, 22))
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(-0.5f64..n - 0.5, (lo - span * 0.05)..top)
        .map_err(&e)?;
    let names: Vec<String> = groups.iter().map(|g| g.0.to_string()).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(groups.len().max(1))
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                names.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_desc(y_label)
        .label_style((FAMILY, 15))
        .draw()
        .map_err(&e)?;
    for (i, (_, v)) in groups.iter().enumerate() {
        draw_box(&mut chart, i, v, path)?;
    }
    for (k, (a, b, label)) in brackets.iter().enumerate() {
        let y = hi + span * (0.06 + 0.1 * k as f64);
        let (xa, xb) = (*a as f64, *b as f64);
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![
                    (xa, y - span * 0.02),
                    (xa, y),
                    (xb, y),
                    (xb, y - span * 0.02),
                ],
                BLACK.stroke_width(1),
            )))
            .map_err(&e)?;
        chart
            .draw_series(std::iter::once(Text::new(
                label.clone(),
                ((xa + xb) / 2.0 - 0.05, y + span * 0.035),
                (FAMILY, 18),
            )))
            .map_err(&e)?;
    }
    root.present().map_err(&e)?;
    Ok(())
}

/// Trajectories overlaid at low opacity, one panel each, with the goal circle.
pub(crate) fn trajectory_chart(
    path: &Path,
    title: &str,
    panels: &[(String, Vec<Vec<[f64; 2]>>)],
    cols: usize,
    bounds: ([f64; 2], [f64; 2]),
) -> Result<()> {
    register_font();
    let e = err(path);
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols).max(1);
    let root =
        BitMapBackend::new(path, (360 * cols as u32, 270 * rows as u32 + 40)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let (head, body) = root.split_vertically(40);
    head.draw(&Text::new(title.to_string(), (10, 10), (FAMILY, 22)))
        .map_err(&e)?;
    let areas = body.split_evenly((rows, cols));
    let (lo, hi) = bounds;
    for (area, (name, trajs)) in areas.iter().zip(panels) {
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{name} ({})", trajs.len()), (FAMILY, 15))
            .margin(6)
            .x_label_area_size(22)
            .y_label_area_size(30)
            .build_cartesian_2d(lo[0]..hi[0], lo[1]..hi[1])
            .map_err(&e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .label_style((FAMILY, 11))
            .draw()
            .map_err(&e)?;
        let alpha = (6.0 / (trajs.len().max(1) as f64).sqrt()).clamp(0.04, 0.6);
        for t in trajs {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    t.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>(),
                    BLUE.mix(alpha),
                )))
                .map_err(&e)?;
        }
        let circle: Vec<(f64, f64)> = (0..=64)
            .map(|k| {
                let a = k as f64 / 64.0 * std::f64::consts::TAU;
                (a.cos(), a.sin())
            })
            .collect();
        chart
            .draw_series(std::iter::once(PathElement::new(
                circle,
                GREEN.stroke_width(2),
            )))
            .map_err(&e)?;
    }
    root.present().map_err(&e)?;
    Ok(())
}

/// Lines of `(x, y)` points, one per series, with a legend.
pub(crate) fn line_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<()> {
    register_font();
    let e = err(path);
    let root = BitMapBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let pts: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.1.iter().copied())
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    let (x0, x1) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (y0, y1) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    let (x0, x1) = if x0.is_finite() {
        (x0, x1.max(x0 + 1e-9))
    } else {
        (0.0, 1.0)
    };
    let (y0, y1) = if y0.is_finite() {
        (y0.min(0.0), y1.max(y0 + 1e-9) * 1.08)
    } else {
        (0.0, 1.0)
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FAMILY, 22))
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(&e)?;
    // Whole-number x values (trial numbers, horizons) get whole-number labels.
    let whole = pts.iter().all(|p| p.0.fract() == 0.0);
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&|x| {
            if whole {
                format!("{x:.0}")
            } else {
                format!("{x}")
            }
        })
        .label_style((FAMILY, 14))
        .draw()
        .map_err(&e)?;
    for (i, (name, s)) in series.iter().enumerate() {
        let c = colour(i);
        chart
            .draw_series(LineSeries::new(
                s.iter().copied().filter(|p| p.1.is_finite()),
                c.stroke_width(2),
            ))
            .map_err(&e)?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        chart
            .draw_series(
                s.iter()
                    .filter(|p| p.1.is_finite())
                    .map(|&p| Circle::new(p, 3, c.filled())),
            )
            .map_err(&e)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 14))
        .position(legend_corner(&pts, (x0, x1), (y0, y1)))
        .draw()
        .map_err(&e)?;
    root.present().map_err(&e)?;
    Ok(())
}

/// The corner whose quarter of the plot (a third of each axis) holds the fewest points, so that
/// the legend hides the least data.
fn legend_corner(pts: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> SeriesLabelPosition {
    let fx = |v: f64| (v - x.0) / (x.1 - x.0);
    let fy = |v: f64| (v - y.0) / (y.1 - y.0);
    let count = |right: bool, upper: bool| {
        pts.iter()
            .filter(|p| {
                let (a, b) = (fx(p.0), fy(p.1));
                (if right {
                    a >= 2.0 / 3.0
                } else {
                    a <= 1.0 / 3.0
                }) && (if upper {
                    b >= 2.0 / 3.0
                } else {
                    b <= 1.0 / 3.0
                })
            })
            .count()
    };
    [
        (SeriesLabelPosition::UpperRight, count(true, true)),
        (SeriesLabelPosition::UpperLeft, count(false, true)),
        (SeriesLabelPosition::LowerRight, count(true, false)),
        (SeriesLabelPosition::LowerLeft, count(false, false)),
    ]
    .into_iter()
    .min_by_key(|c| c.1)
    .map_or(SeriesLabelPosition::UpperRight, |c| c.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whiskers_stop_at_the_last_point_within_one_and_a_half_iqr() {
        let s = [0.0, 1.0, 6.0, 8.0, 9.0, 9.0, 10.0, 10.0, 10.0];
        let (q1, q3) = (quantile(&s, 0.25), quantile(&s, 0.75));
        assert_eq!((q1, q3), (6.0, 10.0));
        // IQR 4: fences 0 and 16, so nothing is out and the low whisker reaches 0.
        assert_eq!(whiskers(&s, q1, q3), (0.0, 10.0));
        let s = [0.0, 1.0, 8.0, 8.0, 9.0, 9.0, 10.0, 10.0, 10.0];
        let (q1, q3) = (quantile(&s, 0.25), quantile(&s, 0.75));
        // Quartiles 8 and 10 (IQR 2): the fences are 5 and 13, so 0 and 1 are outliers.
        assert_eq!((q1, q3), (8.0, 10.0));
        assert_eq!(whiskers(&s, q1, q3), (8.0, 10.0));
        // Without outliers the whiskers reach the extremes.
        let s = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(whiskers(&s, 2.0, 4.0), (1.0, 5.0));
    }

    #[test]
    fn the_legend_goes_where_the_data_is_not() {
        // Points along the top: the legend goes to a lower corner.
        let top: Vec<_> = (0..10).map(|i| (f64::from(i), 0.9)).collect();
        let c = legend_corner(&top, (0.0, 9.0), (0.0, 1.0));
        assert!(matches!(
            c,
            SeriesLabelPosition::LowerRight | SeriesLabelPosition::LowerLeft
        ));
        // Rising data: upper left and lower right are empty; upper right is full.
        let rising: Vec<_> = (0..10)
            .map(|i| (f64::from(i), f64::from(i) / 9.0))
            .collect();
        let c = legend_corner(&rising, (0.0, 9.0), (0.0, 1.0));
        assert!(matches!(
            c,
            SeriesLabelPosition::UpperLeft | SeriesLabelPosition::LowerRight
        ));
    }
}
