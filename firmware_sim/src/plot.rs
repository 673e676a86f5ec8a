//! Pictures of an episode as SVG (the paper's Fig. 16): the final idleness
//! map and the visit-frequency map, each with every boat's trajectory.

use std::path::{Path, PathBuf};

use onboard::core::world::Map;
use onboard::core::world::observation::AGENT_COLOURS;
use plotters::prelude::*;
use protocol::Cell;

use crate::eval::EpisodeResult;

const CELL_PX: i32 = 36;
const LAND: RGBColor = RGBColor(153, 102, 51);

fn rgb(c: [f32; 3]) -> RGBColor {
    RGBColor(
        (c[0] * 255.0) as u8,
        (c[1] * 255.0) as u8,
        (c[2] * 255.0) as u8,
    )
}

/// White (0) to dark blue (1).
fn shade(x: f32) -> RGBColor {
    let x = x.clamp(0.0, 1.0);
    RGBColor(
        (255.0 * (1.0 - 0.85 * x)) as u8,
        (255.0 * (1.0 - 0.7 * x)) as u8,
        (255.0 * (1.0 - 0.3 * x)) as u8,
    )
}

fn centre(c: Cell) -> (i32, i32) {
    (
        i32::from(c.col) * CELL_PX + CELL_PX / 2,
        i32::from(c.row) * CELL_PX + CELL_PX / 2,
    )
}

fn draw(
    path: &Path,
    map: &Map,
    values: &[f32],
    trajectories: &[Vec<Cell>],
) -> Result<(), Box<dyn std::error::Error>> {
    let size = (
        (map.cols() as i32 * CELL_PX) as u32,
        (map.rows() as i32 * CELL_PX) as u32,
    );
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE)?;
    for (i, &value) in values.iter().enumerate().take(map.len()) {
        let c = map.cell(i);
        let (x, y) = (i32::from(c.col) * CELL_PX, i32::from(c.row) * CELL_PX);
        let colour = if map.is_water_index(i) {
            shade(value)
        } else {
            LAND
        };
        root.draw(&Rectangle::new(
            [(x, y), (x + CELL_PX, y + CELL_PX)],
            colour.filled(),
        ))?;
        root.draw(&Rectangle::new(
            [(x, y), (x + CELL_PX, y + CELL_PX)],
            RGBColor(200, 200, 200).stroke_width(1),
        ))?;
    }
    for (id, cells) in trajectories.iter().enumerate() {
        let colour = rgb(AGENT_COLOURS[id % AGENT_COLOURS.len()]);
        let points: Vec<(i32, i32)> = cells.iter().map(|&c| centre(c)).collect();
        root.draw(&PathElement::new(points.clone(), colour.stroke_width(3)))?;
        if let (Some(&start), Some(&end)) = (points.first(), points.last()) {
            root.draw(&Circle::new(start, 6, colour.filled()))?;
            root.draw(&Rectangle::new(
                [(end.0 - 5, end.1 - 5), (end.0 + 5, end.1 + 5)],
                colour.stroke_width(3),
            ))?;
        }
    }
    root.present()?;
    Ok(())
}

/// Writes `idleness.svg` (final W / max W, white = just sampled) and
/// `visits.svg` (visits / most visits) for `episode` into `dir`, with every
/// boat's trajectory (a dot at its start, a square at its end). Returns the
/// paths written.
pub fn write_episode(
    dir: &Path,
    map: &Map,
    max_idleness: u32,
    episode: &EpisodeResult,
) -> Result<Vec<PathBuf>, Box<dyn std::error::Error>> {
    write_maps(
        dir,
        map,
        max_idleness,
        &episode.trajectories,
        &episode.final_idleness,
        &episode.final_visits,
    )
}

/// [`write_episode`] from its parts: trajectories, final idleness W and
/// visit counts per cell (row-major).
pub fn write_maps(
    dir: &Path,
    map: &Map,
    max_idleness: u32,
    trajectories: &[Vec<Cell>],
    final_idleness: &[u32],
    final_visits: &[u8],
) -> Result<Vec<PathBuf>, Box<dyn std::error::Error>> {
    std::fs::create_dir_all(dir)?;
    let idleness: Vec<f32> = final_idleness
        .iter()
        .map(|&w| w as f32 / max_idleness.max(1) as f32)
        .collect();
    let most = final_visits.iter().copied().max().unwrap_or(1).max(1);
    let visits: Vec<f32> = final_visits
        .iter()
        .map(|&v| f32::from(v) / f32::from(most))
        .collect();
    let mut written = Vec::new();
    for (name, values) in [("idleness.svg", &idleness), ("visits.svg", &visits)] {
        let path = dir.join(name);
        draw(&path, map, values, trajectories)?;
        written.push(path);
    }
    Ok(written)
}

/// A line chart of reward retention (reward / perfect-channel reward)
/// against the loss rate, one line per channel kind, into `path`.
pub fn write_retention(
    path: &Path,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (720, 480)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("reward retention against loss", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0f64..0.6f64, 0.0f64..1.2f64)?;
    chart
        .configure_mesh()
        .x_desc("frame loss rate")
        .y_desc("reward / perfect channel")
        .draw()?;
    for (k, (name, points)) in series.iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                colour.stroke_width(2),
            ))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    }
    chart
        .draw_series(LineSeries::new([(0.0, 0.95), (0.6, 0.95)], BLACK.mix(0.4)))?
        .label("goal 0.95")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.4)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
