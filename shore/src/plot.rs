//! Pictures of an episode as SVG (the paper's Fig. 16): the final idleness
//! map and the visit-frequency map, each with every boat's trajectory, a
//! title (map, policy, seed), a legend, a colour scale with its unit and
//! a distance bar; `index.html` gathers a mission's pictures and summary.

use std::path::{Path, PathBuf};

use crate::error::ShoreError;
use onboard::no_heap::world::Map;
use onboard::no_heap::world::observation::AGENT_COLOURS;
use plotters::prelude::*;
use protocol::Cell;

const LAND: RGBColor = RGBColor(153, 102, 51);
/// The title band above the map, the panel right of it (scale and
/// legend), and the band below it (the distance bar).
const TITLE_PX: i32 = 52;
const PANEL_PX: i32 = 250;
const FOOT_PX: i32 = 34;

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

/// What a map picture shows, for its title, legend and scale.
#[derive(Debug, Clone)]
pub struct Caption {
    /// The map's name (its folder).
    pub map: String,
    pub policy: String,
    /// The episode's seed (`None`: a mission at sea).
    pub seed: Option<u64>,
    /// The step each boat's battery ended, if it did.
    pub died_at: Vec<Option<u32>>,
}

/// One picture: its title, the colour scale's label and its top value.
struct Layer<'a> {
    title: &'a str,
    unit: String,
    max: u32,
    values: &'a [f32],
}

/// Pixels per cell: 36, smaller for large maps (the map ≤ about 720 px).
fn cell_px(map: &Map) -> i32 {
    let longest = map.rows().max(map.cols()).max(1) as i32;
    (720 / longest).clamp(8, 36)
}

fn font(size: u32) -> TextStyle<'static> {
    ("sans-serif", size).into_font().color(&BLACK)
}

fn draw(
    path: &Path,
    map: &Map,
    caption: &Caption,
    layer: &Layer<'_>,
    trajectories: &[Vec<Cell>],
) -> Result<(), Box<dyn std::error::Error>> {
    let px = cell_px(map);
    let (w, h) = (map.cols() as i32 * px, map.rows() as i32 * px);
    let size = ((w + PANEL_PX) as u32, (h + TITLE_PX + FOOT_PX) as u32);
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE)?;
    root.draw(&Text::new(layer.title.to_string(), (8, 6), font(18)))?;
    let boats = trajectories.len();
    root.draw(&Text::new(
        format!(
            "map {} · {}{} · {boats} boat{} · cell {} m",
            caption.map,
            caption.policy,
            caption
                .seed
                .map_or(String::new(), |s| format!(" · seed {s}")),
            if boats == 1 { "" } else { "s" },
            map.cell_size_m()
        ),
        (8, 30),
        font(13),
    ))?;
    let centre = |c: Cell| {
        (
            i32::from(c.col) * px + px / 2,
            TITLE_PX + i32::from(c.row) * px + px / 2,
        )
    };
    for (i, &value) in layer.values.iter().enumerate().take(map.len()) {
        let c = map.cell(i);
        let (x, y) = (i32::from(c.col) * px, TITLE_PX + i32::from(c.row) * px);
        let colour = if map.is_water_index(i) {
            shade(value)
        } else {
            LAND
        };
        root.draw(&Rectangle::new([(x, y), (x + px, y + px)], colour.filled()))?;
        root.draw(&Rectangle::new(
            [(x, y), (x + px, y + px)],
            RGBColor(200, 200, 200).stroke_width(1),
        ))?;
    }
    let mark = (px / 6).max(3);
    for (id, cells) in trajectories.iter().enumerate() {
        let colour = rgb(AGENT_COLOURS[id % AGENT_COLOURS.len()]);
        let points: Vec<(i32, i32)> = cells.iter().map(|&c| centre(c)).collect();
        root.draw(&PathElement::new(points.clone(), colour.stroke_width(3)))?;
        if let (Some(&start), Some(&end)) = (points.first(), points.last()) {
            root.draw(&Circle::new(start, mark, colour.filled()))?;
            root.draw(&Rectangle::new(
                [(end.0 - mark, end.1 - mark), (end.0 + mark, end.1 + mark)],
                colour.stroke_width(3),
            ))?;
        }
        let died = caption.died_at.get(id).copied().flatten();
        if let Some(&(x, y)) = died.and_then(|d| points.get(d as usize)) {
            let k = mark + 2;
            for (a, b) in [
                ((x - k, y - k), (x + k, y + k)),
                ((x - k, y + k), (x + k, y - k)),
            ] {
                root.draw(&PathElement::new(vec![a, b], BLACK.stroke_width(3)))?;
            }
        }
    }
    // The colour scale: a vertical bar from 0 (top) to max, with its unit.
    let (sx, sy, sh) = (w + 16, TITLE_PX + 22, 120);
    let top = layer.max.max(1);
    let ticks = [0, top / 2, top].map(|v| (f64::from(v) / f64::from(top), v.to_string()));
    colour_scale(&root, (w, sh), &layer.unit, |x| shade(x as f32), &ticks)?;
    // The legend: each boat's colour, the markers, land.
    let mut y = sy + sh + 18;
    for id in 0..boats {
        let colour = rgb(AGENT_COLOURS[id % AGENT_COLOURS.len()]);
        root.draw(&PathElement::new(
            vec![(sx, y + 6), (sx + 22, y + 6)],
            colour.stroke_width(3),
        ))?;
        let died = caption.died_at.get(id).copied().flatten();
        let label = match died {
            Some(d) => format!("boat {id} (battery empty, step {d})"),
            None => format!("boat {id}"),
        };
        root.draw(&Text::new(label, (sx + 28, y), font(12)))?;
        y += 18;
    }
    let grey = RGBColor(90, 90, 90);
    root.draw(&Circle::new((sx + 11, y + 6), 4, grey.filled()))?;
    root.draw(&Text::new("start", (sx + 28, y), font(12)))?;
    y += 18;
    root.draw(&Rectangle::new(
        [(sx + 7, y + 2), (sx + 15, y + 10)],
        grey.stroke_width(2),
    ))?;
    root.draw(&Text::new("end", (sx + 28, y), font(12)))?;
    y += 18;
    for (a, b) in [
        ((sx + 6, y + 1), (sx + 16, y + 11)),
        ((sx + 6, y + 11), (sx + 16, y + 1)),
    ] {
        root.draw(&PathElement::new(vec![a, b], BLACK.stroke_width(2)))?;
    }
    root.draw(&Text::new("battery empty", (sx + 28, y), font(12)))?;
    y += 18;
    root.draw(&Rectangle::new(
        [(sx + 4, y), (sx + 18, y + 12)],
        LAND.filled(),
    ))?;
    root.draw(&Text::new("land", (sx + 28, y), font(12)))?;
    distance_bar(&root, map, px, TITLE_PX + h + 12)?;
    root.present()?;
    Ok(())
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

/// A picture's colour scale right of a map `w` px wide: its unit above, a
/// bar `sh` px tall coloured by `colour(fraction from the top)`, and each
/// tick (fraction from the top, label) beside it.
fn colour_scale(
    root: &Area<'_>,
    (w, sh): (i32, i32),
    unit: &str,
    colour: impl Fn(f64) -> RGBColor,
    ticks: &[(f64, String)],
) -> Result<(), Box<dyn std::error::Error>> {
    let (sx, sy) = (w + 16, TITLE_PX + 22);
    root.draw(&Text::new(
        unit.to_string(),
        (w + 12, TITLE_PX + 2),
        font(12),
    ))?;
    for k in 0..sh {
        let x = f64::from(k) / f64::from(sh - 1);
        root.draw(&Rectangle::new(
            [(sx, sy + k), (sx + 18, sy + k + 1)],
            colour(x).filled(),
        ))?;
    }
    root.draw(&Rectangle::new(
        [(sx, sy), (sx + 18, sy + sh)],
        BLACK.stroke_width(1),
    ))?;
    for (frac, label) in ticks {
        let y = sy + (frac * f64::from(sh - 1)) as i32;
        root.draw(&PathElement::new(vec![(sx + 18, y), (sx + 23, y)], BLACK))?;
        root.draw(&Text::new(label.clone(), (sx + 27, y - 6), font(12)))?;
    }
    Ok(())
}

/// The distance bar at height `by`: about a fifth of the map, in cells and
/// metres.
fn distance_bar(
    root: &Area<'_>,
    map: &Map,
    px: i32,
    by: i32,
) -> Result<(), Box<dyn std::error::Error>> {
    let cells = (map.cols() / 5).max(1) as i32;
    let bx = 8;
    root.draw(&PathElement::new(
        vec![(bx, by), (bx + cells * px, by)],
        BLACK.stroke_width(3),
    ))?;
    for x in [bx, bx + cells * px] {
        root.draw(&PathElement::new(
            vec![(x, by - 5), (x, by + 5)],
            BLACK.stroke_width(2),
        ))?;
    }
    let metres = f64::from(map.cell_size_m()) * f64::from(cells);
    let distance = if metres >= 1000.0 {
        format!("{:.1} km ({cells} cells)", metres / 1000.0)
    } else {
        format!("{metres:.0} m ({cells} cells)")
    };
    root.draw(&Text::new(
        distance,
        (bx + cells * px + 10, by - 7),
        font(12),
    ))?;
    Ok(())
}

/// A colour of the perceptually ordered scale from dark purple (0) through
/// teal to yellow (1), after matplotlib's viridis (five stops, linear
/// between).
pub fn viridis(x: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let x = if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let f = x * (STOPS.len() - 1) as f64;
    let i = (f.floor() as usize).min(STOPS.len() - 2);
    let t = f - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |u: f64, v: f64| (u + (v - u) * t).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A parameter's scale label: its name and unit ("dissolved oxygen,
/// mg/L"; pH, whose unit is its name, once).
pub fn parameter_axis(p: onboard::no_heap::water::Parameter) -> String {
    if p.unit() == p.label() {
        p.label().to_string()
    } else {
        format!("{}, {}", p.label(), p.unit())
    }
}

/// What a field picture shows: a value per cell (row-major; NaN where
/// there is none), its colour scale's range and unit, and points to mark
/// (row, col in cells, fractional: where samples were taken).
#[derive(Debug, Clone)]
pub struct Field<'a> {
    pub title: &'a str,
    pub subtitle: &'a str,
    /// The scale's label, unit included (e.g. "dissolved oxygen, mg/L").
    pub unit: &'a str,
    pub values: &'a [f64],
    pub range: (f64, f64),
    pub points: &'a [(f64, f64)],
    /// What the points are, for the legend (e.g. "sample").
    pub points_label: &'a str,
    /// Lines under the legend (how the field was made).
    pub notes: &'a [String],
}

/// Draws `field` over `map` as an SVG at `path`: land brown, water by the
/// colour scale, the points as small black rings, a title, the scale with
/// its unit and three ticks, a legend and the distance bar.
pub fn write_field(path: &Path, map: &Map, field: &Field<'_>) -> Result<(), ShoreError> {
    draw_field(path, map, field).map_err(|e| ShoreError::Picture {
        path: path.to_path_buf(),
        what: e.to_string(),
    })
}

fn draw_field(path: &Path, map: &Map, field: &Field<'_>) -> Result<(), Box<dyn std::error::Error>> {
    let px = cell_px(map);
    let (w, h) = (map.cols() as i32 * px, map.rows() as i32 * px);
    let size = ((w + PANEL_PX) as u32, (h + TITLE_PX + FOOT_PX) as u32);
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE)?;
    root.draw(&Text::new(field.title.to_string(), (8, 6), font(18)))?;
    root.draw(&Text::new(
        format!("{} · cell {} m", field.subtitle, map.cell_size_m()),
        (8, 30),
        font(13),
    ))?;
    let (lo, hi) = field.range;
    let span = if hi > lo { hi - lo } else { 1.0 };
    for i in 0..map.len() {
        let c = map.cell(i);
        let (x, y) = (i32::from(c.col) * px, TITLE_PX + i32::from(c.row) * px);
        let v = field.values.get(i).copied().unwrap_or(f64::NAN);
        let colour = if !map.is_water_index(i) {
            LAND
        } else if v.is_finite() {
            viridis((v - lo) / span)
        } else {
            RGBColor(230, 230, 230)
        };
        root.draw(&Rectangle::new([(x, y), (x + px, y + px)], colour.filled()))?;
    }
    let ring = (px / 8).max(2);
    for &(r, c) in field.points {
        let centre = (
            (c * f64::from(px)) as i32,
            TITLE_PX + (r * f64::from(px)) as i32,
        );
        root.draw(&Circle::new(centre, ring, BLACK.stroke_width(1)))?;
    }
    // The scale: top is the range's high end, three significant digits of
    // its span.
    let (sx, sy, sh) = (w + 16, TITLE_PX + 22, 160);
    let decimals = (2.0 - span.log10().floor()).clamp(0.0, 8.0) as usize;
    let ticks = [0.0, 0.5, 1.0].map(|f: f64| (f, format!("{:.decimals$}", hi - f * (hi - lo))));
    colour_scale(&root, (w, sh), field.unit, |x| viridis(1.0 - x), &ticks)?;
    let mut y = sy + sh + 18;
    if !field.points.is_empty() {
        root.draw(&Circle::new((sx + 11, y + 6), 4, BLACK.stroke_width(1)))?;
        root.draw(&Text::new(
            format!("{} ({})", field.points_label, field.points.len()),
            (sx + 28, y),
            font(12),
        ))?;
        y += 18;
    }
    root.draw(&Rectangle::new(
        [(sx + 4, y), (sx + 18, y + 12)],
        LAND.filled(),
    ))?;
    root.draw(&Text::new("land", (sx + 28, y), font(12)))?;
    y += 30;
    for note in field.notes {
        root.draw(&Text::new(note.clone(), (sx, y), font(12)))?;
        y += 16;
    }
    distance_bar(&root, map, px, TITLE_PX + h + 12)?;
    root.present()?;
    Ok(())
}

/// What the map pictures are drawn from: every boat's cells from deploy to
/// the end, and the final idleness W and visit count per cell (row-major).
#[derive(Debug, Clone, Copy)]
pub struct Maps<'a> {
    pub trajectories: &'a [Vec<Cell>],
    pub final_idleness: &'a [u32],
    pub final_visits: &'a [u8],
}

/// Writes `idleness.svg` (final W / max W, white = just sampled) and
/// `visits.svg` (visits / most visits) into `dir`, with every boat's
/// trajectory (a dot at its start, a square at its end, a cross where its
/// battery ended), a title, a legend, a colour scale and a distance bar.
/// Returns the paths written.
pub fn write_maps(
    dir: &Path,
    map: &Map,
    caption: &Caption,
    max_idleness: u32,
    maps: Maps<'_>,
) -> Result<Vec<PathBuf>, Box<dyn std::error::Error>> {
    std::fs::create_dir_all(dir)?;
    let max_w = max_idleness.max(1);
    let idleness: Vec<f32> = maps
        .final_idleness
        .iter()
        .map(|&w| w as f32 / max_w as f32)
        .collect();
    let most = maps.final_visits.iter().copied().max().unwrap_or(1).max(1);
    let visits: Vec<f32> = maps
        .final_visits
        .iter()
        .map(|&v| f32::from(v) / f32::from(most))
        .collect();
    let layers = [
        (
            "idleness.svg",
            Layer {
                title: "Idleness at the end of the mission",
                unit: "W: steps since sampled".into(),
                max: max_w,
                values: &idleness,
            },
        ),
        (
            "visits.svg",
            Layer {
                title: "Samples per cell over the mission",
                unit: "visits".into(),
                max: u32::from(most),
                values: &visits,
            },
        ),
    ];
    let mut written = Vec::new();
    for (name, layer) in &layers {
        let path = dir.join(name);
        draw(&path, map, caption, layer, maps.trajectories)?;
        written.push(path);
    }
    Ok(written)
}

/// A results folder an operator opens after a mission: `json` (a file
/// name and its text) if given, the two map pictures, and `index.html`
/// with `title`, the `summary` and the pictures. Returns the paths
/// written; errors name the folder.
pub fn write_folder(
    dir: &Path,
    json: Option<(&str, &str)>,
    map: &Map,
    caption: &Caption,
    max_idleness: u32,
    maps: Maps<'_>,
    (title, summary): (&str, &str),
) -> Result<Vec<PathBuf>, ShoreError> {
    std::fs::create_dir_all(dir).map_err(ShoreError::io(dir))?;
    let mut written = Vec::new();
    if let Some((name, text)) = json {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(ShoreError::io(&path))?;
        written.push(path);
    }
    let pictures =
        write_maps(dir, map, caption, max_idleness, maps).map_err(|e| ShoreError::Picture {
            path: dir.to_path_buf(),
            what: e.to_string(),
        })?;
    let index = write_index(dir, title, summary, &pictures).map_err(ShoreError::io(dir))?;
    written.extend(pictures);
    written.push(index);
    Ok(written)
}

/// Writes `index.html` into `dir`: `title`, the pictures (file names in
/// `dir`) and the `summary` table as printed, so an operator opens one file
/// after a mission. Returns its path.
pub fn write_index(
    dir: &Path,
    title: &str,
    summary: &str,
    pictures: &[PathBuf],
) -> std::io::Result<PathBuf> {
    let escape = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
            .replace('"', "&quot;")
    };
    let mut html = format!(
        "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{t}</title>\n\
         <style>body{{font-family:sans-serif;margin:1.5em}} pre{{background:#f4f4f4;padding:1em;overflow-x:auto}} img{{max-width:100%;margin:0.5em 0}}</style>\n\
         </head>\n<body>\n<h1>{t}</h1>\n<h2>Summary</h2>\n<pre>{s}</pre>\n",
        t = escape(title),
        s = escape(summary)
    );
    for p in pictures {
        if let Some(name) = p.file_name().and_then(|n| n.to_str()) {
            html += &format!(
                "<figure><img src=\"{n}\" alt=\"{n}\"><figcaption>{n}</figcaption></figure>\n",
                n = escape(name)
            );
        }
    }
    html += "</body>\n</html>\n";
    let path = dir.join("index.html");
    std::fs::write(&path, html)?;
    Ok(path)
}

/// A line chart of reward retention (reward / perfect-channel reward)
/// against the loss rate, one line per channel kind, into `path`.
/// `what` names the runs (map, policy, boats, seeds) under the title.
pub fn write_retention(
    path: &Path,
    what: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (720, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let (upper, lower) = root.split_vertically(472);
    lower.draw(&Text::new(what.to_string(), (14, 6), font(12)))?;
    let mut chart = ChartBuilder::on(&upper)
        .caption("Reward retention against frame loss", ("sans-serif", 20))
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
