//! Plots of a run (plotters, SVG): each leaf's tip displacement over time,
//! the water ledger over time, and the drops on the leaves over time. The
//! command line turns them into PNG with ffmpeg's SVG decoder.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::RunSummary;
use crate::files::{ExportError, write_atomic};

const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// Draws one chart of several series into SVG text.
fn chart(title: &str, y_label: &str, series: &[(String, Vec<(f64, f64)>)]) -> String {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 480)).into_drawing_area();
        let _ = root.fill(&WHITE);
        let (mut x1, mut y0, mut y1) = (1e-9f64, 0.0f64, 1e-12f64);
        for (_, pts) in series {
            for &(x, y) in pts {
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        let pad = 0.05 * (y1 - y0);
        let built = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..x1, (y0 - pad)..(y1 + pad));
        let Ok(mut c) = built else {
            return svg_fallback(title);
        };
        let _ = c
            .configure_mesh()
            .x_desc("time, s")
            .y_desc(y_label)
            .light_line_style(RGBColor(235, 235, 235))
            .draw();
        for (k, (name, pts)) in series.iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            if let Ok(s) =
                c.draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))
            {
                s.label(name.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                });
            }
        }
        let _ = c
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw();
        let _ = root.present();
    }
    svg
}

fn svg_fallback(title: &str) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"800\" height=\"480\"><text x=\"20\" y=\"40\">{title}: no data</text></svg>"
    )
}

/// The plots, by file stem: `plots/NAME.svg`.
pub const PLOTS: [&str; 3] = ["tip_displacement", "ledger", "drops_on_leaves"];

/// Writes `tip_displacement.svg`, `ledger.svg` and `drops_on_leaves.svg`
/// into `dir`; returns their paths.
pub fn write_plots(summary: &RunSummary, dir: &Path) -> Result<Vec<PathBuf>, ExportError> {
    let h = &summary.history;
    let leaves = h.first().map_or(0, |r| r.leaf_tip_displacement.len());
    let tips: Vec<(String, Vec<(f64, f64)>)> = (0..leaves)
        .map(|k| {
            (
                format!("leaf {k}"),
                h.iter()
                    .map(|r| (r.time, r.leaf_tip_displacement[k] * 1e3))
                    .collect(),
            )
        })
        .collect();
    let ml = 1e6;
    let ledger: Vec<(String, Vec<(f64, f64)>)> = [
        ("spawned", 0),
        ("in the air", 1),
        ("on leaves", 2),
        ("hanging", 3),
        ("splashed off wood", 4),
        ("fallen below", 5),
    ]
    .iter()
    .map(|&(name, k)| {
        (
            name.to_string(),
            h.iter()
                .map(|r| {
                    let l = &r.ledger;
                    let v = [
                        l.spawned,
                        l.in_air,
                        l.on_leaves,
                        l.hanging,
                        l.splashed,
                        l.fallen,
                    ][k];
                    (r.time, v * ml)
                })
                .collect(),
        )
    })
    .collect();
    let drops = vec![(
        "drops on leaves".to_string(),
        h.iter()
            .map(|r| (r.time, r.drops_on_leaves as f64))
            .collect::<Vec<_>>(),
    )];
    let mut out = Vec::new();
    for (name, text) in [
        (
            "tip_displacement.svg",
            chart(
                &format!("{}: leaf tip displacement", summary.scene),
                "displacement from rest, mm",
                &tips,
            ),
        ),
        (
            "ledger.svg",
            chart(
                &format!("{}: water ledger", summary.scene),
                "volume, mL",
                &ledger,
            ),
        ),
        (
            "drops_on_leaves.svg",
            chart(
                &format!("{}: drops on the leaves", summary.scene),
                "drops",
                &drops,
            ),
        ),
    ] {
        let path = dir.join(name);
        write_atomic(&path, text.as_bytes())?;
        out.push(path);
    }
    Ok(out)
}
