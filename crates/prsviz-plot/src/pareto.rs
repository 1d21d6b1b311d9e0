//! `plot pareto`: the designs of a `design sweep` CSV on two global indices, the non-dominated
//! ones marked (lower is better for the ICI, ρ and the condition number; higher for M_i, det J
//! and the usable fraction).

use std::path::Path;

use anyhow::Result;
use plotters::prelude::*;

use super::draw::{self, FONT, INK};
use prsviz_core::design::table::DesignTable;
use prsviz_core::output::Outputs;

pub use prsviz_core::design::table::{lower_is_better, non_dominated};

/// Draws the Pareto plot of `designs` on indices `x` and `y` to `out` (PNG), and writes the
/// designs plotted beside it as CSV with a `pareto` column; returns (designs, non-dominated).
pub fn pareto(
    designs: &Path,
    x: &str,
    y: &str,
    out: &Path,
    size: (u32, u32),
) -> Result<(usize, usize)> {
    let table = DesignTable::read(designs)?;
    let (kept, points) = table.points(x, y)?;
    // An axis must span a finite range with its margins (±1e308 would overflow them, and
    // the ticks between would never end).
    for (name, values) in [
        (x, points.iter().map(|p| p.0).collect::<Vec<_>>()),
        (y, points.iter().map(|p| p.1).collect()),
    ] {
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !(lo.is_finite()
            && hi.is_finite()
            && (2.2 * (hi - lo)).is_finite()
            && (2.2 * hi.abs().max(lo.abs())).is_finite())
        {
            anyhow::bail!(
                "{}: the column `{name}` spans {} to {}, more than a plot's axis can hold: \
                 no design index is that large; is the column a design index?",
                designs.display(),
                prsviz_core::human::Num(lo),
                prsviz_core::human::Num(hi)
            );
        }
    }
    let (x_low, y_low) = (lower_is_better(x), lower_is_better(y));
    let front = non_dominated(&points, x_low, y_low);
    draw::register_fonts();
    let (w, h) = size;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw_pareto(&root, &points, &front, x, y, x_low, y_low)?;
        root.present().map_err(|e| anyhow::anyhow!("{e:?}"))?;
    }
    // The figure and its data are written together, or neither is.
    let mut outputs = Outputs::new();
    outputs.add(out, |wr| draw::write_png(wr, &rgb, w, h));
    outputs.add(&super::data_path(out), |wr| {
        let mut c = csv::Writer::from_writer(wr);
        let mut header = table.header.clone();
        header.push("pareto".into());
        c.write_record(&header)?;
        for (&k, on) in kept.iter().zip(&front) {
            let mut r = table.rows[k].raw.clone();
            r.push(on.to_string());
            c.write_record(&r)?;
        }
        c.flush()?;
        Ok(())
    });
    outputs.write()?;
    Ok((points.len(), front.iter().filter(|f| **f).count()))
}

fn draw_pareto<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    points: &[(f64, f64)],
    front: &[bool],
    x: &str,
    y: &str,
    x_low: bool,
    y_low: bool,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{e:?}");
    root.fill(&WHITE).map_err(e)?;
    let span = |v: Vec<f64>| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let pad = ((hi - lo) * 0.05).max(hi.abs().max(1e-12) * 1e-3);
        (lo - pad)..(hi + pad)
    };
    let xs = span(points.iter().map(|p| p.0).collect());
    let ys = span(points.iter().map(|p| p.1).collect());
    let better = |low: bool| {
        if low {
            "lower is better"
        } else {
            "higher is better"
        }
    };
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!(
                "{} designs: {y} against {x}, the non-dominated marked",
                points.len()
            ),
            (FONT, 26).into_font().color(&INK),
        )
        .margin(24)
        .x_label_area_size(56)
        .y_label_area_size(96)
        .build_cartesian_2d(xs, ys)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(format!("{x} ({})", better(x_low)))
        .y_desc(format!("{y} ({})", better(y_low)))
        .label_style((FONT, 16).into_font().color(&INK))
        .axis_desc_style((FONT, 18).into_font().color(&INK))
        .light_line_style(RGBColor(0xf0, 0xf1, 0xf3))
        .bold_line_style(RGBColor(0xe0, 0xe2, 0xe6))
        // Six significant digits, whatever the magnitude (never a 300-digit label).
        .x_label_formatter(&|v| prsviz_core::human::Num(*v).to_string())
        .y_label_formatter(&|v| prsviz_core::human::Num(*v).to_string())
        .draw()
        .map_err(e)?;
    let grey = RGBColor(0xa0, 0xa4, 0xab);
    let accent = RGBColor(0xd6, 0x27, 0x28);
    chart
        .draw_series(
            points
                .iter()
                .zip(front)
                .filter(|(_, f)| !**f)
                .map(|(p, _)| Circle::new(*p, 3, grey.filled())),
        )
        .map_err(e)?
        .label("dominated")
        .legend(move |(px, py)| Circle::new((px + 10, py), 4, grey.filled()));
    let mut on: Vec<(f64, f64)> = points
        .iter()
        .zip(front)
        .filter(|(_, f)| **f)
        .map(|(p, _)| *p)
        .collect();
    on.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart
        .draw_series(LineSeries::new(on.iter().copied(), accent.stroke_width(2)))
        .map_err(e)?;
    chart
        .draw_series(on.iter().map(|p| Circle::new(*p, 5, accent.filled())))
        .map_err(e)?
        .label("non-dominated")
        .legend(move |(px, py)| Circle::new((px + 10, py), 5, accent.filled()));
    chart
        .configure_series_labels()
        .label_font((FONT, 16).into_font().color(&INK))
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(0xd0, 0xd3, 0xd8))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)?;
    Ok(())
}
