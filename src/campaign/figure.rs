//! The figure of a campaign: the empirical distribution function (ECDF) of
//! the trials' robustness ρ, with the failure threshold ρ = 0 marked, in SVG
//! or PNG through the plotters setup of [`crate::render`] (its embedded font
//! and PNG encoder).
//!
//! Why an ECDF rather than a histogram: it needs no bin width, shows every
//! trial, and the rate of failures is read off where the curve crosses the
//! threshold.

use super::{Summary, TrialRecord};
use crate::render::{encode_png, register_font, Format, RenderError, FAMILY};
use plotters::prelude::*;
use std::path::Path;

/// Width and height of the figure in pixels.
const SIZE: (u32, u32) = (720, 420);

/// Draws the ECDF of `records`' ρ and writes it to `out` (format from the
/// extension), atomically.
pub fn write(
    world: &str,
    records: &[TrialRecord],
    summary: &Summary,
    out: &Path,
) -> Result<(), RenderError> {
    let format = Format::from_path(out)?;
    register_font()?;
    let mut rho: Vec<f64> = records.iter().map(|r| r.robustness).collect();
    rho.sort_by(f64::total_cmp);
    let title = format!(
        "{world}: {} of {} trials satisfied, rate {:.3} (95 % Wilson [{:.3}, {:.3}])",
        summary.satisfied,
        summary.trials,
        summary.rate,
        summary.interval.low,
        summary.interval.high
    );
    let draw_error = |e: String| RenderError::Draw(e);
    let bytes = match format {
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
                paint(&root, &rho, &title).map_err(|e| draw_error(e.to_string()))?;
                root.present().map_err(|e| draw_error(e.to_string()))?;
            }
            svg.into_bytes()
        }
        Format::Png => {
            let mut pixels = vec![0u8; SIZE.0 as usize * SIZE.1 as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut pixels, SIZE).into_drawing_area();
                paint(&root, &rho, &title).map_err(|e| draw_error(e.to_string()))?;
                root.present().map_err(|e| draw_error(e.to_string()))?;
            }
            encode_png(&pixels, SIZE.0, SIZE.1)
                .map_err(|e| draw_error(format!("PNG encoding: {e}")))?
        }
    };
    crate::output::write_atomically(out, &bytes).map_err(|e| RenderError::Write {
        path: out.to_path_buf(),
        message: e.to_string(),
    })
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// The chart: the ECDF as a step line, the threshold as a red vertical line.
fn paint<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    rho: &[f64],
    title: &str,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let (lo, hi) = match (rho.first(), rho.last()) {
        (Some(&a), Some(&b)) => (a.min(0.0), b.max(0.0)),
        _ => (-1.0, 1.0),
    };
    let pad = ((hi - lo) * 0.05).max(1e-3);
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FAMILY, 15))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(lo - pad..hi + pad, 0.0..1.0)?;
    chart
        .configure_mesh()
        .x_desc("robustness ρ (m)")
        .y_desc("fraction of trials ≤ ρ")
        .label_style((FAMILY, 12))
        .draw()?;
    let n = rho.len().max(1) as f64;
    let mut steps = vec![(lo - pad, 0.0)];
    for (i, &r) in rho.iter().enumerate() {
        steps.push((r, i as f64 / n));
        steps.push((r, (i + 1) as f64 / n));
    }
    steps.push((hi + pad, if rho.is_empty() { 0.0 } else { 1.0 }));
    chart.draw_series(std::iter::once(PathElement::new(
        steps,
        BLUE.stroke_width(2),
    )))?;
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(0.0, 0.0), (0.0, 1.0)],
        RED.stroke_width(2),
    )))?;
    chart.draw_series(std::iter::once(Text::new(
        "ρ = 0: fails left of it",
        (0.0, 0.95),
        (FAMILY, 12).into_font().color(&RED),
    )))?;
    Ok(())
}
