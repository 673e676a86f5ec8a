//! The lake's map of each parameter from the fleet's samples: a
//! Gaussian-process estimate over the water cells ([`crate::estimate`],
//! fitted to the samples averaged per cell),
//! drawn as two pictures (the estimate with the samples marked, and its
//! uncertainty) and written as a GeoJSON grid of the cells (RFC 7946
//! polygons with the estimate, its standard deviation and the number of
//! samples in the cell), which QGIS styles by any of them.

use std::path::{Path, PathBuf};

use onboard::no_heap::water::sample::Sample;
use onboard::no_heap::water::{Parameter, Quality};
use onboard::no_heap::world::Map;
use onboard::no_heap::world::geo::{GeoFrame, GridPoint};
use serde_json::json;

use crate::error::ShoreError;
use crate::estimate::{Estimate, Method, Observation, gaussian_process, per_cell};
use crate::plot::{Field, write_field};

/// One parameter's map.
#[derive(Debug, Clone)]
pub struct Survey {
    pub parameter: Parameter,
    /// The samples it was made from, in metres of the map.
    pub samples: Vec<Observation>,
    /// Over every cell (row-major); NaN on land.
    pub estimate: Estimate,
}

/// Where `sample` lies on the map, in metres (its position through the
/// map's frame, else its cell's centre).
fn place(map: &Map, frame: Option<&GeoFrame>, s: &Sample) -> (f64, f64) {
    let cell = f64::from(map.cell_size_m());
    let point = match (frame, s.position) {
        (Some(f), Some(p)) => {
            let (lat, lon) = p.degrees();
            f.to_grid(lat, lon)
        }
        _ => GridPoint {
            row: f64::from(s.cell.row) + 0.5,
            col: f64::from(s.cell.col) + 0.5,
        },
    };
    (point.col * cell, point.row * cell)
}

/// The centre of every water cell of `map`, metres (x east, y south of
/// its north-west corner), in cell order: where the maps are estimated.
pub fn water_centres(map: &Map) -> Vec<(f64, f64)> {
    let cell = f64::from(map.cell_size_m());
    (0..map.len())
        .filter(|&i| map.is_water_index(i))
        .map(|i| {
            let c = map.cell(i);
            (
                (f64::from(c.col) + 0.5) * cell,
                (f64::from(c.row) + 0.5) * cell,
            )
        })
        .collect()
}

/// The map of `parameter` from the good (`ok`) values of `samples`; `None`
/// if none has one.
pub fn survey(
    map: &Map,
    frame: Option<&GeoFrame>,
    samples: &[Sample],
    parameter: Parameter,
) -> Result<Option<Survey>, ShoreError> {
    let obs: Vec<Observation> = samples
        .iter()
        .filter_map(|s| {
            let value = f64::from(s.reading.ok(parameter)?);
            let (x_m, y_m) = place(map, frame, s);
            Some(Observation { x_m, y_m, value })
        })
        .collect();
    if obs.is_empty() {
        return Ok(None);
    }
    let cell = f64::from(map.cell_size_m());
    let water: Vec<usize> = (0..map.len()).filter(|&i| map.is_water_index(i)).collect();
    let points = water_centres(map);
    let e = gaussian_process(&per_cell(&obs, cell), &points).map_err(|e| ShoreError::Content {
        file: None,
        what: format!("{} map: {e}", parameter.name()),
    })?;
    let mut mean = vec![f64::NAN; map.len()];
    let mut sd = vec![f64::NAN; map.len()];
    for (k, &i) in water.iter().enumerate() {
        mean[i] = e.mean[k];
        sd[i] = e.sd[k];
    }
    Ok(Some(Survey {
        parameter,
        samples: obs,
        estimate: Estimate {
            method: e.method,
            mean,
            sd,
        },
    }))
}

fn finite_range(values: &[f64]) -> (f64, f64) {
    values
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        })
}

/// Writes `map_P.svg` (the estimate, samples marked), `map_P_sd.svg` (its
/// uncertainty) and, with a frame, `map_P.geojson` into `dir`.
pub fn write(
    dir: &Path,
    map: &Map,
    map_name: &str,
    frame: Option<&GeoFrame>,
    s: &Survey,
) -> Result<Vec<PathBuf>, ShoreError> {
    std::fs::create_dir_all(dir).map_err(ShoreError::io(dir))?;
    let p = s.parameter;
    let cell = f64::from(map.cell_size_m());
    let points: Vec<(f64, f64)> = s
        .samples
        .iter()
        .map(|o| (o.y_m / cell, o.x_m / cell))
        .collect();
    let notes: Vec<String> = match s.estimate.method {
        Method::GaussianProcess {
            length_scale_m,
            amplitude,
            noise,
        } => vec![
            "Gaussian process, fitted:".into(),
            format!("length scale {length_scale_m:.0} m"),
            format!("sd {amplitude:.3} {}", p.unit()),
            format!("noise {noise:.3} {}", p.unit()),
        ],
        Method::InverseDistance { power } => vec![format!("inverse distance, power {power}")],
    };
    let subtitle = format!("map {map_name} · {} samples", s.samples.len());
    let mut written = Vec::new();
    let estimate_svg = dir.join(format!("map_{}.svg", p.name()));
    let title = format!("{}: the estimate from the samples", p.label());
    let unit = crate::plot::parameter_axis(p);
    write_field(
        &estimate_svg,
        map,
        &Field {
            title: &title,
            subtitle: &subtitle,
            unit: &unit,
            values: &s.estimate.mean,
            range: finite_range(&s.estimate.mean),
            points: &points,
            points_label: "sample",
            notes: &notes,
        },
    )?;
    written.push(estimate_svg);
    let sd_svg = dir.join(format!("map_{}_sd.svg", p.name()));
    let title = format!(
        "{}: the estimate's uncertainty (one standard deviation)",
        p.label()
    );
    let unit = format!("sd, {}", p.unit());
    let (_, top) = finite_range(&s.estimate.sd);
    write_field(
        &sd_svg,
        map,
        &Field {
            title: &title,
            subtitle: &subtitle,
            unit: &unit,
            values: &s.estimate.sd,
            range: (0.0, top.max(1e-9)),
            points: &points,
            points_label: "sample",
            notes: &notes,
        },
    )?;
    written.push(sd_svg);
    if let Some(frame) = frame {
        let path = dir.join(format!("map_{}.geojson", p.name()));
        let text = serde_json::to_string(&grid_geojson(map, frame, s)).map_err(|source| {
            ShoreError::Json {
                what: "map geojson",
                source,
            }
        })?;
        std::fs::write(&path, text).map_err(ShoreError::io(&path))?;
        written.push(path);
    }
    Ok(written)
}

/// The water cells as RFC 7946 polygons (corners through the map's frame,
/// counter-clockwise, longitude first) with the estimate's properties.
pub fn grid_geojson(map: &Map, frame: &GeoFrame, s: &Survey) -> serde_json::Value {
    let cell = f64::from(map.cell_size_m());
    let name = s.parameter.name();
    let features: Vec<serde_json::Value> = (0..map.len())
        .filter(|&i| map.is_water_index(i))
        .map(|i| {
            let c = map.cell(i);
            let (r, k) = (f64::from(c.row), f64::from(c.col));
            // South-west, south-east, north-east, north-west, closed: with
            // rows running south, counter-clockwise seen from above.
            let ring: Vec<[f64; 2]> = [
                (r + 1.0, k),
                (r + 1.0, k + 1.0),
                (r, k + 1.0),
                (r, k),
                (r + 1.0, k),
            ]
            .iter()
            .map(|&(row, col)| {
                let (lat, lon) = frame.to_lat_lon(GridPoint { row, col });
                [(lon * 1e7).round() / 1e7, (lat * 1e7).round() / 1e7]
            })
            .collect();
            let inside = s
                .samples
                .iter()
                .filter(|o| (o.y_m / cell).floor() == r && (o.x_m / cell).floor() == k)
                .count();
            json!({
                "type": "Feature",
                "geometry": {"type": "Polygon", "coordinates": [ring]},
                "properties": {
                    "row": c.row,
                    "col": c.col,
                    format!("{name}_estimate"): s.estimate.mean[i],
                    format!("{name}_sd"): s.estimate.sd[i],
                    "samples": inside,
                    "unit": s.parameter.unit(),
                },
            })
        })
        .collect();
    json!({"type": "FeatureCollection", "features": features})
}

/// Every parameter that has good samples, mapped and written into `dir`.
pub fn write_all(
    dir: &Path,
    map: &Map,
    map_name: &str,
    frame: Option<&GeoFrame>,
    samples: &[Sample],
) -> Result<Vec<PathBuf>, ShoreError> {
    let mut written = Vec::new();
    for p in Parameter::ALL {
        let good = samples
            .iter()
            .any(|s| s.reading.get(p).quality == Quality::Ok);
        if !good {
            continue;
        }
        if let Some(s) = survey(map, frame, samples, p)? {
            written.extend(write(dir, map, map_name, frame, &s)?);
        }
    }
    Ok(written)
}
