//! Pictures of an episode as SVG (the paper's Fig. 16): the final idleness
//! map and the visit-frequency map, each with every boat's trajectory.

use std::path::{Path, PathBuf};

use onboard::world::Map;
use onboard::world::observation::AGENT_COLOURS;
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
    std::fs::create_dir_all(dir)?;
    let idleness: Vec<f32> = episode
        .final_idleness
        .iter()
        .map(|&w| w as f32 / max_idleness.max(1) as f32)
        .collect();
    let most = episode
        .final_visits
        .iter()
        .copied()
        .max()
        .unwrap_or(1)
        .max(1);
    let visits: Vec<f32> = episode
        .final_visits
        .iter()
        .map(|&v| f32::from(v) / f32::from(most))
        .collect();
    let mut written = Vec::new();
    for (name, values) in [("idleness.svg", &idleness), ("visits.svg", &visits)] {
        let path = dir.join(name);
        draw(&path, map, values, &episode.trajectories)?;
        written.push(path);
    }
    Ok(written)
}
