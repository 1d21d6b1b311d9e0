//! Scatter plots of the crosstalk study (`reproduce`'s "Does the ICI predict crosstalk?"): the
//! crosstalk against each index that might predict it, one panel per index, with its Spearman
//! rank correlation in the panel's title.

use std::path::Path;

use anyhow::Result;
use plotters::prelude::*;

use super::draw::{self, FONT, INK};
use prsviz_core::output::Outputs;

/// One panel: its title and x axis, and the points (index, crosstalk).
pub struct ScatterPanel {
    pub title: String,
    pub x_label: String,
    pub points: Vec<(f64, f64)>,
}

/// Draws `panels` side by side into the PNG `out` (`size` pixels), the shared y axis labelled
/// `y_label`, under `title`, and writes `data` (named columns of equal length) beside it as CSV
/// (`plot`'s rule: a figure with its data); both or neither.
pub fn scatter_png(
    out: &Path,
    title: &str,
    y_label: &str,
    panels: &[ScatterPanel],
    size: (u32, u32),
    data: &[(&str, Vec<f64>)],
) -> Result<()> {
    draw::register_fonts();
    let (w, h) = size;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw_scatter(&root, title, y_label, panels)?;
        root.present().map_err(|e| anyhow::anyhow!("{e:?}"))?;
    }
    let mut outputs = Outputs::new();
    outputs.add(out, |wr| draw::write_png(wr, &rgb, w, h));
    outputs.add(&super::data_path(out), |wr| {
        let mut c = csv::Writer::from_writer(wr);
        c.write_record(data.iter().map(|(name, _)| *name))?;
        let rows = data.first().map_or(0, |(_, v)| v.len());
        for k in 0..rows {
            c.write_record(
                data.iter()
                    .map(|(_, v)| v.get(k).map_or(String::new(), |x| x.to_string())),
            )?;
        }
        c.flush()?;
        Ok(())
    });
    outputs.write()
}

fn draw_scatter<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    y_label: &str,
    panels: &[ScatterPanel],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{e:?}");
    root.fill(&WHITE).map_err(e)?;
    let (top, body) = root.split_vertically(48);
    top.draw(&Text::new(
        title.to_owned(),
        (24, 14),
        (FONT, 22).into_font().color(&INK),
    ))
    .map_err(e)?;
    let span = |v: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
        let pad = ((hi - lo) * 0.04).max(hi.abs().max(1e-12) * 1e-3);
        (lo - pad)..(hi + pad)
    };
    let ys = span(&mut panels.iter().flat_map(|p| p.points.iter().map(|q| q.1)));
    let dot = RGBColor(0x1f, 0x77, 0xb4).mix(0.35);
    for (panel, area) in panels
        .iter()
        .zip(body.split_evenly((1, panels.len())).iter())
    {
        let xs = span(&mut panel.points.iter().map(|q| q.0));
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, (FONT, 17).into_font().color(&INK))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(xs, ys.clone())
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(panel.x_label.as_str())
            .y_desc(y_label)
            .x_labels(6)
            .y_labels(6)
            .y_label_formatter(&|v| format!("{v:.0}"))
            .label_style((FONT, 14).into_font().color(&INK))
            .axis_desc_style((FONT, 15).into_font().color(&INK))
            .light_line_style(RGBColor(0xf0, 0xf1, 0xf3))
            .bold_line_style(RGBColor(0xe0, 0xe2, 0xe6))
            .draw()
            .map_err(e)?;
        chart
            .draw_series(
                panel
                    .points
                    .iter()
                    .map(|p| Circle::new(*p, 2, dot.filled())),
            )
            .map_err(e)?;
    }
    Ok(())
}
