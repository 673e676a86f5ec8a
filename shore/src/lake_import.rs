//! A lake of the user's own: an outline (GeoJSON Polygon or MultiPolygon,
//! or an ESRI shapefile of polygons; WGS84, holes for islands) and a cell
//! size in metres to a map folder
//! (`mask.csv`, `importance.csv`, `map.toml` with its `[geo]` frame), the
//! grid laid with `onboard`'s own [`GeoFrame`] (the one the boat steers
//! by) and the result checked by the boat's own map loader.
//!
//! A cell is water when its centre lies in or on the outline (on the water
//! side of every ring: an island's hole is land). Importance is uniform, or interpolated from sample
//! points (inverse distance squared, in metres) and normalised to [0, 1]
//! over the water. Deploy cells are the water cells nearest to given shore
//! points, or, without any, up to eight shore cells spread around the lake.

use std::path::{Path, PathBuf};

use crate::error::ShoreError;
use geo::{BoundingRect, Intersects, MultiPolygon, Point};
use onboard::no_heap::capacity::{MAX_CELLS, MAX_DEPLOY};
use onboard::no_heap::world::geo::{GeoFrame, GridPoint};
use onboard::protocol::Cell;

/// What to import, beyond the outline.
#[derive(Debug, Clone)]
pub struct ImportSpec {
    pub name: String,
    pub cell_size_m: f64,
    /// Sample points `(lat, lon, value)`; `None`: uniform importance.
    pub importance: Option<Vec<(f64, f64, f64)>>,
    /// Shore points `(lat, lon)` to deploy from; `None`: chosen on the shore.
    pub deploy: Option<Vec<(f64, f64)>>,
    /// The grid's north-west corner `(lat, lon)` (to line up with another
    /// survey); `None`: the outline's north-west corner.
    pub origin: Option<(f64, f64)>,
}

/// A lake on a grid, ready to be written.
#[derive(Debug, Clone)]
pub struct Imported {
    pub name: String,
    pub rows: usize,
    pub cols: usize,
    pub cell_size_m: f64,
    pub frame: GeoFrame,
    /// Row-major, `true` = water.
    pub water: Vec<bool>,
    pub importance: Vec<f32>,
    pub deploy: Vec<Cell>,
}

impl Imported {
    pub fn water_cells(&self) -> usize {
        self.water.iter().filter(|&&w| w).count()
    }
}

/// The outline of a GeoJSON text: every Polygon and MultiPolygon in it
/// (a geometry, a feature or a feature collection), as one MultiPolygon.
pub fn outline_from_geojson(text: &str) -> Result<MultiPolygon<f64>, ShoreError> {
    let gj: geojson::GeoJson = text
        .parse()
        .map_err(|e| ShoreError::content(format!("not GeoJSON: {e}")))?;
    let collection = geo::GeometryCollection::<f64>::try_from(&gj)
        .map_err(|e| ShoreError::content(format!("not GeoJSON geometry: {e}")))?;
    let mut polygons = Vec::new();
    for (i, g) in collection.into_iter().enumerate() {
        match g {
            geo::Geometry::Polygon(p) => polygons.push(p),
            geo::Geometry::MultiPolygon(m) => polygons.extend(m),
            other => {
                return Err(ShoreError::content(format!(
                    "geometry {i} is a {}: a lake outline is a Polygon or MultiPolygon",
                    kind(&other)
                )));
            }
        }
    }
    if polygons.is_empty() {
        return Err(ShoreError::content(
            "no Polygon or MultiPolygon in the file",
        ));
    }
    Ok(MultiPolygon(polygons))
}

/// The outline of an ESRI shapefile (`.shp`, its `.shx` beside it):
/// every polygon in it, as one MultiPolygon. Its `.prj`, if present, must
/// be geographic WGS84 (EPSG:4326); a projected one is refused.
pub fn outline_from_shapefile(path: &Path) -> Result<MultiPolygon<f64>, ShoreError> {
    let prj = path.with_extension("prj");
    if let Ok(text) = std::fs::read_to_string(&prj) {
        let wgs84 = text.contains("WGS_1984") || text.contains("WGS 84") || text.contains("WGS84");
        if text.trim_start().starts_with("PROJCS") || !wgs84 {
            let head: String = text.chars().take(60).collect();
            return Err(ShoreError::Content {
                file: Some(prj),
                what: format!(
                    "the coordinates are not WGS84 longitude/latitude ({head}…): reproject the layer to EPSG:4326"
                ),
            });
        }
    }
    let shapes = shapefile::read_shapes_as::<_, shapefile::Polygon>(path)
        .map_err(|e| ShoreError::content(format!("not a shapefile of polygons: {e}")))?;
    let mut polygons = Vec::new();
    for shape in shapes {
        let m = MultiPolygon::<f64>::try_from(shape)
            .map_err(|e| ShoreError::content(format!("a polygon of the shapefile: {e:?}")))?;
        polygons.extend(m);
    }
    if polygons.is_empty() {
        return Err(ShoreError::content("no polygon in the shapefile"));
    }
    Ok(MultiPolygon(polygons))
}

fn kind(g: &geo::Geometry<f64>) -> &'static str {
    match g {
        geo::Geometry::Point(_) => "Point",
        geo::Geometry::Line(_) | geo::Geometry::LineString(_) => "LineString",
        geo::Geometry::MultiPoint(_) => "MultiPoint",
        geo::Geometry::MultiLineString(_) => "MultiLineString",
        geo::Geometry::GeometryCollection(_) => "GeometryCollection",
        _ => "geometry of another kind",
    }
}

/// The largest grid side (cells are addressed by one byte).
const MAX_SIDE: usize = 255;

/// Lays `outline` on a grid of `spec.cell_size_m`, north up, its origin
/// the outline's north-west corner.
pub fn rasterize(outline: &MultiPolygon<f64>, spec: &ImportSpec) -> Result<Imported, ShoreError> {
    let s = spec.cell_size_m;
    if !(s.is_finite() && s > 0.0) {
        return Err(ShoreError::Arg {
            key: "--cell-size-m",
            what: format!("{s}: expected a positive number of metres"),
        });
    }
    let rect = outline
        .bounding_rect()
        .ok_or_else(|| ShoreError::content("the outline has no points"))?;
    let (min, max) = (rect.min(), rect.max());
    let finite = [min.x, min.y, max.x, max.y].iter().all(|v| v.is_finite());
    if !finite || min.x < -180.0 || max.x > 180.0 || min.y < -90.0 || max.y > 90.0 {
        return Err(ShoreError::content(format!(
            "the outline's coordinates ({:.4}, {:.4})..({:.4}, {:.4}) are not longitude/latitude in degrees (WGS84, [lon, lat] as GeoJSON orders them)",
            min.x, min.y, max.x, max.y
        )));
    }
    if max.x - min.x > 180.0 {
        return Err(ShoreError::content(format!(
            "the outline spans {:.1}° of longitude, from {:.4} to {:.4}: it crosses the antimeridian (±180°), which one grid cannot; give its longitudes continuously (e.g. 179.9 to 180.1 as -180.1 ..) or split the lake",
            max.x - min.x,
            min.x,
            max.x
        )));
    }
    let (origin_lat, origin_lon) = spec.origin.unwrap_or((max.y, min.x));
    if origin_lat < max.y || origin_lon > min.x {
        return Err(ShoreError::Arg {
            key: "--origin",
            what: format!(
                "[{origin_lat}, {origin_lon}] is not north-west of the whole outline (it reaches [{:.6}, {:.6}])",
                max.y, min.x
            ),
        });
    }
    let frame = GeoFrame::new(origin_lat, origin_lon, 0.0, s).ok_or_else(|| {
        ShoreError::content(format!(
            "the grid's north-west corner at latitude {origin_lat:.4}: the frame needs it within ±89°"
        ))
    })?;
    let far = frame.to_grid(min.y, max.x);
    let (rows, cols) = (far.row.ceil().max(1.0), far.col.ceil().max(1.0));
    let too_big =
        rows * cols > MAX_CELLS as f64 || rows > MAX_SIDE as f64 || cols > MAX_SIDE as f64;
    if too_big {
        // Cells scale with 1/size²; each side with 1/size.
        let factor = ((rows * cols) / MAX_CELLS as f64)
            .sqrt()
            .max(rows / MAX_SIDE as f64)
            .max(cols / MAX_SIDE as f64);
        let fits = (s * factor * 1.02 + 1.0).ceil();
        return Err(ShoreError::content(format!(
            "at {s} m the lake needs {rows}×{cols} = {} cells, more than the boat's {MAX_CELLS} (sides at most {MAX_SIDE}): a cell size of {fits} m or more fits",
            rows * cols
        )));
    }
    let (rows, cols) = (rows as usize, cols as usize);
    let cell_centre = |r: usize, c: usize| {
        frame.to_lat_lon(GridPoint {
            row: r as f64 + 0.5,
            col: c as f64 + 0.5,
        })
    };
    let mut water = vec![false; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            let (lat, lon) = cell_centre(r, c);
            // In or on the outline: a centre on a shared edge of two
            // polygons (a lake given as cells) is water.
            water[r * cols + c] = outline.intersects(&Point::new(lon, lat));
        }
    }
    if !water.iter().any(|&w| w) {
        return Err(ShoreError::content(format!(
            "no cell centre of the {rows}×{cols} grid at {s} m lies in the outline: no water cell (a smaller cell size may find some)"
        )));
    }
    let importance = importance(&frame, rows, cols, &water, spec.importance.as_deref())?;
    let deploy = match &spec.deploy {
        Some(points) => snap_deploy(&frame, rows, cols, &water, points)?,
        None => shore_deploy(rows, cols, &water),
    };
    Ok(Imported {
        name: spec.name.clone(),
        rows,
        cols,
        cell_size_m: s,
        frame,
        water,
        importance,
        deploy,
    })
}

/// Importance on water: 1 without samples; with them, inverse distance
/// squared (metres) between the cell centre and each sample, then scaled
/// so the water's least is 0 and its most 1 (all 1 if they are equal).
fn importance(
    frame: &GeoFrame,
    rows: usize,
    cols: usize,
    water: &[bool],
    samples: Option<&[(f64, f64, f64)]>,
) -> Result<Vec<f32>, ShoreError> {
    let Some(samples) = samples else {
        return Ok(water.iter().map(|&w| if w { 1.0 } else { 0.0 }).collect());
    };
    if samples.is_empty() {
        return Err(ShoreError::Arg {
            key: "--importance",
            what: "no sample points".into(),
        });
    }
    let points: Vec<GridPoint> = samples
        .iter()
        .map(|&(lat, lon, _)| frame.to_grid(lat, lon))
        .collect();
    let mut raw = vec![f64::NAN; rows * cols];
    for (i, slot) in raw.iter_mut().enumerate() {
        if !water[i] {
            continue;
        }
        let (r, c) = ((i / cols) as f64 + 0.5, (i % cols) as f64 + 0.5);
        let mut weight_sum = 0.0;
        let mut value_sum = 0.0;
        let mut exact = None;
        for (p, &(_, _, v)) in points.iter().zip(samples) {
            let d2 = ((p.row - r).powi(2) + (p.col - c).powi(2)) * frame.cell_size_m.powi(2);
            if d2 < 1e-6 {
                exact = Some(v);
                break;
            }
            weight_sum += 1.0 / d2;
            value_sum += v / d2;
        }
        *slot = exact.unwrap_or(value_sum / weight_sum);
    }
    let on_water = raw.iter().copied().filter(|v| !v.is_nan());
    let (lo, hi) = on_water.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    Ok(raw
        .iter()
        .map(|&v| {
            if v.is_nan() {
                0.0
            } else if hi > lo {
                ((v - lo) / (hi - lo)) as f32
            } else {
                1.0
            }
        })
        .collect())
}

/// The water cell whose centre is nearest each point (ties: the first in
/// row-major order); two points on one cell count once.
fn snap_deploy(
    frame: &GeoFrame,
    rows: usize,
    cols: usize,
    water: &[bool],
    points: &[(f64, f64)],
) -> Result<Vec<Cell>, ShoreError> {
    if points.is_empty() || points.len() > MAX_DEPLOY {
        return Err(ShoreError::Arg {
            key: "--deploy",
            what: format!("{} points; expected 1 to {MAX_DEPLOY}", points.len()),
        });
    }
    let mut out: Vec<Cell> = Vec::new();
    for &(lat, lon) in points {
        if !(lat.is_finite() && lon.is_finite()) {
            return Err(ShoreError::Arg {
                key: "--deploy",
                what: format!("({lat}, {lon}) is not a position"),
            });
        }
        let p = frame.to_grid(lat, lon);
        let nearest = (0..rows * cols)
            .filter(|&i| water[i])
            .min_by(|&a, &b| {
                let d = |i: usize| {
                    ((i / cols) as f64 + 0.5 - p.row).powi(2)
                        + ((i % cols) as f64 + 0.5 - p.col).powi(2)
                };
                d(a).total_cmp(&d(b))
            })
            .map(|i| Cell::new((i / cols) as u8, (i % cols) as u8));
        if let Some(c) = nearest
            && !out.contains(&c)
        {
            out.push(c);
        }
    }
    Ok(out)
}

/// Up to eight shore cells (water next to land or the grid's edge), spread
/// by taking each time the one farthest from those taken, from the
/// northernmost.
fn shore_deploy(rows: usize, cols: usize, water: &[bool]) -> Vec<Cell> {
    let is_water = |r: isize, c: isize| {
        r >= 0
            && c >= 0
            && (r as usize) < rows
            && (c as usize) < cols
            && water[r as usize * cols + c as usize]
    };
    let shore: Vec<(isize, isize)> = (0..rows * cols)
        .filter(|&i| water[i])
        .map(|i| ((i / cols) as isize, (i % cols) as isize))
        .filter(|&(r, c)| {
            [(-1, 0), (1, 0), (0, -1), (0, 1)]
                .iter()
                .any(|&(dr, dc)| !is_water(r + dr, c + dc))
        })
        .collect();
    let mut taken: Vec<(isize, isize)> = shore.first().copied().into_iter().collect();
    while taken.len() < 8.min(shore.len()) {
        let far = shore
            .iter()
            .filter(|s| !taken.contains(s))
            .max_by_key(|&&(r, c)| {
                taken
                    .iter()
                    .map(|&(tr, tc)| (tr - r).pow(2) + (tc - c).pow(2))
                    .min()
                    .unwrap_or(0)
            })
            .copied();
        match far {
            Some(s) => taken.push(s),
            None => break,
        }
    }
    taken
        .into_iter()
        .map(|(r, c)| Cell::new(r as u8, c as u8))
        .collect()
}

/// Sample points from CSV text: `lat,lon,value` a line (a first line that
/// is not numbers is a header); errors name the line.
pub fn points_csv(text: &str) -> Result<Vec<(f64, f64, f64)>, ShoreError> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let numbers: Option<Vec<f64>> = fields.iter().map(|f| f.parse().ok()).collect();
        match numbers {
            Some(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => {
                out.push((v[0], v[1], v[2]))
            }
            None if i == 0 => continue,
            _ => {
                return Err(ShoreError::content(format!(
                    "line {}: expected lat,lon,value (three numbers), got {line:?}",
                    i + 1
                )));
            }
        }
    }
    Ok(out)
}

/// Writes the map folder and checks it with the boat's own loader; returns
/// the files written.
pub fn write(dir: &Path, lake: &Imported) -> Result<Vec<PathBuf>, ShoreError> {
    std::fs::create_dir_all(dir).map_err(ShoreError::io(dir))?;
    let grid = |value: &dyn Fn(usize) -> f32| {
        let mut text = String::new();
        for r in 0..lake.rows {
            let row: Vec<String> = (0..lake.cols)
                .map(|c| format!("{:e}", value(r * lake.cols + c)))
                .collect();
            text += &row.join(",");
            text.push('\n');
        }
        text
    };
    let mask = grid(&|i| if lake.water[i] { 1.0 } else { 0.0 });
    let importance = grid(&|i| lake.importance[i]);
    let deploy: Vec<String> = lake
        .deploy
        .iter()
        .map(|c| format!("[{}, {}]", c.row, c.col))
        .collect();
    let toml = format!(
        "# lakepatrol map, imported from an outline by `shore map import`\n\
         name = {name:?}\n\
         cell_size_m = {size:?}\n\
         deploy = [{deploy}]\n\n\
         [geo]\n\
         # The north-west corner of cell (0, 0), [lat, lon]; rows run south.\n\
         origin = [{lat:?}, {lon:?}]\n\
         rotation_deg = 0.0\n",
        name = lake.name,
        size = lake.cell_size_m,
        deploy = deploy.join(", "),
        lat = lake.frame.origin_lat,
        lon = lake.frame.origin_lon,
    );
    let files = [
        ("mask.csv", mask),
        ("importance.csv", importance),
        ("map.toml", toml),
    ];
    let mut written = Vec::new();
    for (name, text) in files {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(ShoreError::io(&path))?;
        written.push(path);
    }
    // The boat's loader is the judge: what it refuses is not a lake.
    onboard::boat::map_file::load(dir)?;
    Ok(written)
}

/// Area of the water cells, km².
pub fn water_area_km2(lake: &Imported) -> f64 {
    lake.water_cells() as f64 * (lake.cell_size_m / 1000.0).powi(2)
}

/// What `shore map import` is asked for: the outline file (GeoJSON, or a
/// shapefile by its `.shp` extension), the sample points' CSV if any, the
/// import's settings and the folder to write.
#[derive(Debug, Clone)]
pub struct ImportRequest {
    pub outline: PathBuf,
    pub importance: Option<PathBuf>,
    pub name: String,
    pub cell_size_m: f64,
    pub deploy: Option<Vec<(f64, f64)>>,
    pub origin: Option<(f64, f64)>,
    pub out: PathBuf,
}

/// Reads the request's files, lays the grid and writes the map folder;
/// returns the lake and the paths written. Every error names its file.
pub fn import(req: &ImportRequest) -> Result<(Imported, Vec<PathBuf>), ShoreError> {
    let shapefile = req
        .outline
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("shp"));
    let outline = if shapefile {
        outline_from_shapefile(&req.outline)
    } else {
        let text = std::fs::read_to_string(&req.outline).map_err(ShoreError::io(&req.outline))?;
        outline_from_geojson(&text)
    }
    .map_err(|e| e.in_file(&req.outline))?;
    let importance = match &req.importance {
        None => None,
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(ShoreError::io(p))?;
            Some(points_csv(&text).map_err(|e| e.in_file(p))?)
        }
    };
    let spec = ImportSpec {
        name: req.name.clone(),
        cell_size_m: req.cell_size_m,
        importance,
        deploy: req.deploy.clone(),
        origin: req.origin,
    };
    let lake = rasterize(&outline, &spec).map_err(|e| e.in_file(&req.outline))?;
    let written = write(&req.out, &lake)?;
    Ok((lake, written))
}

/// One line on the lake imported: its grid, water, deploy cells and origin.
pub fn summary(lake: &Imported) -> String {
    format!(
        "imported {}: {}×{} cells of {} m, {} water ({:.2} km²), deploy {}, origin [{:.6}, {:.6}]",
        lake.name,
        lake.rows,
        lake.cols,
        lake.cell_size_m,
        lake.water_cells(),
        water_area_km2(lake),
        lake.deploy
            .iter()
            .map(|c| format!("({}, {})", c.row, c.col))
            .collect::<Vec<_>>()
            .join(" "),
        lake.frame.origin_lat,
        lake.frame.origin_lon,
    )
}
