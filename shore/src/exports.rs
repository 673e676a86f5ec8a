//! The samples as a lake authority opens them: `samples.csv` (one row a
//! sample, times in ISO 8601 UTC, units in the column names) and
//! `samples.geojson` (RFC 7946 points, longitude first, one property per
//! parameter; QGIS and every GIS read it). Each is written to a temporary
//! file and renamed over the old one, so a reader never sees half a file.

use std::path::{Path, PathBuf};

use onboard::no_heap::water::sample::Sample;
use onboard::no_heap::water::{Parameter, Quality};
use serde_json::{Value, json};

use crate::error::ShoreError;
use crate::samples::{kind_name, quality_name};

/// A parameter's column: its name and its unit.
pub fn column(p: Parameter) -> &'static str {
    match p {
        Parameter::Temperature => "temp_degC",
        Parameter::Ph => "ph",
        Parameter::DissolvedOxygen => "do_mg_per_L",
        Parameter::Orp => "orp_mV",
        Parameter::Conductivity => "ec_uS_per_cm",
    }
}

/// ISO 8601 UTC with milliseconds, e.g. `2027-01-01T00:00:00.000Z`.
pub fn iso_utc(ms: u64) -> Option<String> {
    let nanos = i128::from(ms) * 1_000_000;
    let t = time::OffsetDateTime::from_unix_timestamp_nanos(nanos).ok()?;
    let format = time::macros::format_description!(
        "[year]-[month]-[day]T[hour]:[minute]:[second].[subsecond digits:3]Z"
    );
    t.format(&format).ok()
}

fn value(s: &Sample, p: Parameter) -> Option<f32> {
    let m = s.reading.get(p);
    matches!(m.quality, Quality::Ok | Quality::OutOfRange).then_some(m.value)
}

/// Writes `text` to `path` through a temporary file beside it.
fn replace(path: &Path, text: &[u8]) -> Result<(), ShoreError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).map_err(ShoreError::io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(ShoreError::io(path))
}

/// The CSV text of `samples`.
pub fn csv_text(samples: &[Sample]) -> Result<String, ShoreError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec![
        "boat", "epoch", "kind", "seq", "step", "utc", "lat_deg", "lon_deg", "cell_row", "cell_col",
    ];
    let qualities: Vec<String> = Parameter::ALL
        .iter()
        .map(|p| format!("{}_quality", p.name()))
        .collect();
    for (p, q) in Parameter::ALL.iter().zip(&qualities) {
        header.push(column(*p));
        header.push(q);
    }
    let csv_error = |e: csv::Error| ShoreError::Content {
        file: None,
        what: format!("samples.csv: {e}"),
    };
    w.write_record(&header).map_err(csv_error)?;
    for s in samples {
        let (lat, lon) = s
            .position
            .map(|p| p.degrees())
            .map_or((String::new(), String::new()), |(a, o)| {
                (format!("{a:.7}"), format!("{o:.7}"))
            });
        let mut row = vec![
            s.boat.to_string(),
            s.epoch.to_string(),
            kind_name(s.kind).to_string(),
            s.seq.to_string(),
            s.step.to_string(),
            s.utc_ms.and_then(iso_utc).unwrap_or_default(),
            lat,
            lon,
            s.cell.row.to_string(),
            s.cell.col.to_string(),
        ];
        for p in Parameter::ALL {
            row.push(value(s, p).map(|v| v.to_string()).unwrap_or_default());
            row.push(quality_name(s.reading.get(p).quality).to_string());
        }
        w.write_record(&row).map_err(csv_error)?;
    }
    let bytes = w.into_inner().map_err(|e| ShoreError::Content {
        file: None,
        what: format!("samples.csv: {e}"),
    })?;
    String::from_utf8(bytes).map_err(|e| ShoreError::Content {
        file: None,
        what: format!("samples.csv: {e}"),
    })
}

/// The GeoJSON FeatureCollection of `samples` that have a position (a
/// sample taken before the autopilot had one is in the CSV only).
pub fn geojson_value(samples: &[Sample]) -> Value {
    let features: Vec<Value> = samples
        .iter()
        .filter_map(|s| {
            let (lat, lon) = s.position?.degrees();
            let mut props = serde_json::Map::new();
            props.insert("boat".into(), json!(s.boat));
            props.insert("epoch".into(), json!(s.epoch));
            props.insert("kind".into(), json!(kind_name(s.kind)));
            props.insert("seq".into(), json!(s.seq));
            props.insert("step".into(), json!(s.step));
            props.insert("utc".into(), json!(s.utc_ms.and_then(iso_utc)));
            props.insert("cell_row".into(), json!(s.cell.row));
            props.insert("cell_col".into(), json!(s.cell.col));
            for p in Parameter::ALL {
                props.insert(column(p).into(), json!(value(s, p)));
                props.insert(
                    format!("{}_quality", p.name()),
                    json!(quality_name(s.reading.get(p).quality)),
                );
            }
            Some(json!({
                "type": "Feature",
                // RFC 7946: longitude, latitude; 7 decimals ≈ 1 cm.
                "geometry": {"type": "Point", "coordinates": [round7(lon), round7(lat)]},
                "properties": props,
            }))
        })
        .collect();
    json!({"type": "FeatureCollection", "features": features})
}

fn round7(x: f64) -> f64 {
    (x * 1e7).round() / 1e7
}

/// Writes `samples.csv` and `samples.geojson` into `dir`; returns their
/// paths.
pub fn write(dir: &Path, samples: &[Sample]) -> Result<Vec<PathBuf>, ShoreError> {
    std::fs::create_dir_all(dir).map_err(ShoreError::io(dir))?;
    let csv = dir.join("samples.csv");
    replace(&csv, csv_text(samples)?.as_bytes())?;
    let geojson = dir.join("samples.geojson");
    let text = serde_json::to_string_pretty(&geojson_value(samples)).map_err(|source| {
        ShoreError::Json {
            what: "samples.geojson",
            source,
        }
    })?;
    replace(&geojson, text.as_bytes())?;
    Ok(vec![csv, geojson])
}
