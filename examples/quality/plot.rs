//! The plot: error against run time on log-log axes, with the front and the default.

use std::error::Error;
use std::path::Path;

use plotters::prelude::*;
use sdfmarch::gpu::KernelKind;
use sdfmarch::scene::RenderSettings;

use crate::PLOT_SIZE;
use crate::report::Row;
use crate::sweep::Sweep;

/// Round log-axis ticks inside `range`: 1, 2, 5 times powers of ten, or every digit
/// where that gives fewer than four.
fn log_ticks(range: &std::ops::Range<f64>) -> Vec<f64> {
    let decades = range.start.log10().floor() as i32..=range.end.log10().ceil() as i32;
    let ticks = |mantissas: &[f64]| -> Vec<f64> {
        decades
            .clone()
            .flat_map(|k| mantissas.iter().map(move |m| m * 10f64.powi(k)))
            .filter(|v| range.contains(v))
            .collect()
    };
    let coarse = ticks(&[1.0, 2.0, 5.0]);
    if coarse.len() >= 4 { coarse } else { ticks(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]) }
}

/// A tick value without trailing zeros (the ticks have at most six decimals).
fn tick_label(v: &f64) -> String {
    ((v * 1e6).round() / 1e6).to_string()
}

const PALETTE: &[RGBColor] = &[
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

pub fn plot(
    path: &Path,
    rows: &[Row],
    sweeps: &[Sweep],
    front: &[usize],
    first_kernel: Option<KernelKind>,
    title: &str,
    x_desc: &str,
) -> Result<(), Box<dyn Error>> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
        .map_err(|_| "the embedded DejaVu Sans font did not load")?;
    let (w, h) = PLOT_SIZE;
    let floor = 1e-3;
    let point = |r: &Row| (r.time_ms(), r.errors.color_rmse.max(floor));
    let span = |v: Vec<f64>| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(0.0, f64::max);
        (lo / 1.3)..(hi * 1.3)
    };
    let xs = span(rows.iter().map(|r| point(r).0).collect());
    let ys = span(rows.iter().map(|r| point(r).1).collect());
    let mut buffer = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(80)
            .build_cartesian_2d(
                xs.clone().log_scale().with_key_points(log_ticks(&xs)),
                ys.clone().log_scale().with_key_points(log_ticks(&ys)),
            )?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc("colour RMSE against the f64 reference (8-bit levels)")
            .label_style(("sans-serif", 15))
            .x_label_formatter(&tick_label)
            .y_label_formatter(&tick_label)
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        for (k, sweep) in sweeps.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let points: Vec<_> = rows.iter().filter(|r| r.sweep == k).map(point).collect();
            chart
                .draw_series(points.into_iter().map(|p| Circle::new(p, 5, color.mix(0.8).filled())))?
                .label(&sweep.label)
                .legend(move |(x, y)| Circle::new((x, y), 5, color.filled()));
        }
        let line: Vec<_> = front.iter().map(|&i| point(&rows[i])).collect();
        chart
            .draw_series(LineSeries::new(line.clone(), RED.stroke_width(2)))?
            .label("Pareto front (labels: steps, x epsilon, omega)")
            .legend(|(x, y)| PathElement::new(vec![(x - 10, y), (x + 10, y)], RED.stroke_width(2)));
        chart.draw_series(line.iter().map(|&p| Circle::new(p, 7, RED.stroke_width(2))))?;
        // Label the front's points, leaving out any label that would overlap a marker, the
        // default's label or another label. Boxes are pixel rectangles (x0, y0, x1, y1);
        // a label's width is estimated from its length.
        let default = rows.iter().find(|r| r.is_default(first_kernel));
        let default_text = |d: &Row| {
            let s = &d.setting;
            format!("default: {} steps, epsilon {}, omega {}", s.max_steps, RenderSettings::default().epsilon, s.omega)
        };
        let around = |(x, y): (i32, i32), r: i32| (x - r, y - r, x + r, y + r);
        let mut taken: Vec<(i32, i32, i32, i32)> =
            front.iter().map(|&i| around(chart.backend_coord(&point(&rows[i])), 7)).collect();
        if let Some(d) = default {
            let (x, y) = chart.backend_coord(&point(d));
            taken.push(around((x, y), 10));
            taken.push((x + 14, y - 34, x + 14 + 9 * default_text(d).len() as i32, y - 16));
        }
        for &i in front {
            let s = &rows[i].setting;
            let text = format!("{}, x{}, {}", s.max_steps, s.epsilon_scale, s.omega);
            let (x, y) = chart.backend_coord(&point(&rows[i]));
            let bounds = (x + 9, y + 3, x + 9 + 7 * text.len() as i32, y + 17);
            let overlaps =
                |b: &(i32, i32, i32, i32)| b.0 < bounds.2 && bounds.0 < b.2 && b.1 < bounds.3 && bounds.1 < b.3;
            if taken.iter().any(overlaps) {
                continue;
            }
            taken.push(bounds);
            let label = EmptyElement::at(point(&rows[i])) + Text::new(text, (9, 3), ("sans-serif", 13));
            chart.draw_series(std::iter::once(label))?;
        }
        if let Some(d) = default {
            let text = default_text(d);
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(point(d))
                        + Cross::new((0, 0), 9, BLACK.stroke_width(3))
                        + Text::new(text, (14, -34), ("sans-serif", 16).into_font()),
                ))?
                .label("crate default")
                .legend(|(x, y)| Cross::new((x, y), 6, BLACK.stroke_width(3)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
    }
    let image = image::RgbImage::from_raw(w, h, buffer).ok_or("the plot buffer has the wrong size")?;
    image.save(path).map_err(|source| sdfmarch::FileError::Image { path: path.display().to_string(), source })?;
    Ok(())
}
