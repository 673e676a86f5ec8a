//! The shore's samples: a boat's store file synced at the dock into the
//! database (once, whatever the repeats), the database across a restart,
//! and the tables read back by second readers: the `csv` reader, the
//! `geojson` crate's parser, and times against Python's
//! `datetime.fromtimestamp(1798761600, timezone.utc)` = 2027-01-01T00:00:00.

use std::path::PathBuf;
use std::process::Command;

use onboard::boat::store::Store;
use onboard::no_heap::water::sample::{LatLonE7, Sample, SampleKind};
use onboard::no_heap::water::{Measurement, Parameter, Reading};
use onboard::protocol::Cell;
use shore::exports;
use shore::samples::{SampleDb, Source, SqliteDb, import_store};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "lakepatrol-shore-samples-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Sample `seq` of boat 1: 2027-01-01T00:00:00Z plus `seq` minutes, on
/// Lake Ypacaraí, pH 7 + seq/10, no DO probe, ORP failed.
fn sample(kind: SampleKind, seq: u32) -> Sample {
    let mut reading = Reading::NONE_FITTED;
    let set = |r: &mut Reading, p, v| r.set(p, Measurement::checked(p, v));
    set(&mut reading, Parameter::Temperature, 24.5);
    set(&mut reading, Parameter::Ph, 7.0 + seq as f32 / 10.0);
    reading.set(Parameter::Orp, Measurement::SENSOR_ERROR);
    set(&mut reading, Parameter::Conductivity, 0.0);
    Sample {
        kind,
        boat: 1,
        epoch: 4,
        seq,
        step: seq,
        utc_ms: Some(1_798_761_600_000 + u64::from(seq) * 60_000),
        position: LatLonE7::new(-252_950_000 - seq as i32, -573_150_000),
        cell: Cell::new(5, 6),
        reading,
    }
}

fn boat_store(path: &std::path::Path, n: u32) -> Vec<Sample> {
    let mut store = Store::open(path, 1 << 20).unwrap().store;
    let samples: Vec<Sample> = (0..n)
        .map(|i| {
            sample(
                if i % 2 == 0 {
                    SampleKind::Station
                } else {
                    SampleKind::EnRoute
                },
                i / 2,
            )
        })
        .collect();
    for s in &samples {
        store.append(s).unwrap();
    }
    samples
}

#[test]
fn a_dock_sync_stores_each_sample_once() {
    let d = dir("sync");
    let written = boat_store(&d.join("boat1.store"), 6);
    let mut db = SqliteDb::open(&d.join("samples.db")).unwrap();
    let first = import_store(&mut db, &d.join("boat1.store")).unwrap();
    assert_eq!((first.samples, first.new, first.torn_bytes), (6, 6, 0));
    // Again, and the same samples as if from the radio: nothing new.
    assert_eq!(
        import_store(&mut db, &d.join("boat1.store")).unwrap().new,
        0
    );
    assert_eq!(db.insert(&written[..2], Source::Radio).unwrap(), 0);
    let all = db.all().unwrap();
    assert_eq!(all.len(), 6);
    for s in &written {
        assert!(
            all.iter().any(|a| a.encode() == s.encode()),
            "{s:?} not stored as written"
        );
    }
    // In time order.
    assert!(all.windows(2).all(|w| w[0].utc_ms <= w[1].utc_ms));
}

#[test]
fn a_torn_store_gives_its_whole_records() {
    let d = dir("torn");
    let path = d.join("boat1.store");
    boat_store(&path, 3);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 5]).unwrap();
    let mut db = SqliteDb::open(&d.join("samples.db")).unwrap();
    let i = import_store(&mut db, &path).unwrap();
    assert_eq!((i.samples, i.new), (2, 2));
    assert_eq!(i.torn_bytes, (bytes.len() / 3 - 5) as u64);
    // The shore reads the file; it never changes it.
    assert_eq!(std::fs::read(&path).unwrap().len(), bytes.len() - 5);
}

#[test]
fn the_database_survives_its_process() {
    let d = dir("restart");
    let db_path = d.join("samples.db");
    {
        let mut db = SqliteDb::open(&db_path).unwrap();
        db.insert(&[sample(SampleKind::Station, 0)], Source::Radio)
            .unwrap();
        // Dropped without a clean close of anything but the connection.
    }
    assert!(d.join("samples.db-wal").exists() || d.join("samples.db").exists());
    let db = SqliteDb::open(&db_path).unwrap();
    assert_eq!(db.all().unwrap().len(), 1);
    let mode: String = rusqlite::Connection::open(&db_path)
        .unwrap()
        .query_row("PRAGMA journal_mode", [], |r| r.get(0))
        .unwrap();
    assert_eq!(mode, "wal");
}

#[test]
fn the_csv_has_units_in_its_columns_and_iso_times() {
    assert_eq!(
        exports::iso_utc(1_798_761_600_000).unwrap(),
        "2027-01-01T00:00:00.000Z"
    );
    assert_eq!(
        exports::iso_utc(1_798_761_661_234).unwrap(),
        "2027-01-01T00:01:01.234Z"
    );
    let mut no_fix = sample(SampleKind::Station, 1);
    no_fix.utc_ms = None;
    no_fix.position = None;
    let text = exports::csv_text(&[sample(SampleKind::Station, 0), no_fix]).unwrap();
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        [
            "boat",
            "epoch",
            "kind",
            "seq",
            "step",
            "utc",
            "lat_deg",
            "lon_deg",
            "cell_row",
            "cell_col",
            "temp_degC",
            "temp_quality",
            "ph",
            "ph_quality",
            "do_mg_per_L",
            "do_quality",
            "orp_mV",
            "orp_quality",
            "ec_uS_per_cm",
            "ec_quality",
        ]
    );
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    assert_eq!(&rows[0][col("utc")], "2027-01-01T00:00:00.000Z");
    assert_eq!(&rows[0][col("lat_deg")], "-25.2950000");
    assert_eq!(&rows[0][col("lon_deg")], "-57.3150000");
    assert_eq!(&rows[0][col("ph")], "7");
    // A value never stands where there is none: blank, with the reason.
    assert_eq!(
        (&rows[0][col("do_mg_per_L")], &rows[0][col("do_quality")]),
        ("", "not_fitted")
    );
    assert_eq!(
        (&rows[0][col("orp_mV")], &rows[0][col("orp_quality")]),
        ("", "sensor_error")
    );
    // Out of range is kept, and says so (a conductivity probe in air).
    assert_eq!(
        (&rows[0][col("ec_uS_per_cm")], &rows[0][col("ec_quality")]),
        ("0", "out_of_range")
    );
    assert_eq!((&rows[1][col("utc")], &rows[1][col("lat_deg")]), ("", ""));
}

#[test]
fn the_geojson_is_rfc_7946_points_longitude_first() {
    let mut no_fix = sample(SampleKind::Station, 1);
    no_fix.position = None;
    let text = serde_json::to_string(&exports::geojson_value(&[
        sample(SampleKind::EnRoute, 0),
        no_fix,
    ]))
    .unwrap();
    let gj: geojson::GeoJson = text.parse().expect("the geojson crate reads it");
    let geojson::GeoJson::FeatureCollection(fc) = gj else {
        panic!("not a FeatureCollection: {text}");
    };
    // The sample without a position is not a point.
    assert_eq!(fc.features.len(), 1);
    let f = &fc.features[0];
    let Some(geojson::GeometryValue::Point { coordinates }) = f.geometry.as_ref().map(|g| &g.value)
    else {
        panic!("not a Point");
    };
    assert_eq!(coordinates.as_slice(), [-57.315, -25.295]);
    let props = f.properties.as_ref().unwrap();
    assert_eq!(props["ph"], serde_json::json!(7.0));
    assert_eq!(props["do_mg_per_L"], serde_json::Value::Null);
    assert_eq!(props["kind"], "en_route");
    assert_eq!(props["utc"], "2027-01-01T00:00:00.000Z");
}

#[test]
fn the_shore_command_syncs_and_exports() {
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_shore"));
    let d = dir("cli");
    boat_store(&d.join("boat1.store"), 4);
    let run = |args: &[&str]| {
        Command::new(&bin)
            .args(args)
            .current_dir(&d)
            .output()
            .unwrap()
    };
    let out = run(&["samples", "import", "--out", "tables", "boat1.store"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("boat1.store: 4 samples, 4 new, 0 already in samples.db"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(d.join("tables/samples.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5);
    assert!(d.join("tables/samples.geojson").is_file());
    // Refused in one line, exit 2.
    let out = run(&["samples", "export", "--db", "none.db", "--out", "x"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("--db: none.db: no such database"), "{err}");
    let out = run(&["samples", "import", "missing.store"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.store"));
}

#[test]
fn a_map_from_the_samples_is_two_pictures_and_a_grid_qgis_reads() {
    // A survey of the trefoil lake (it has a [geo] frame): pH following a
    // smooth east-west gradient, sampled at every other water cell.
    let file = shore::maps::load("trefoil_lake").unwrap();
    let frame = file.geo.expect("trefoil_lake has a [geo] frame");
    let map = &file.map;
    let mut samples = Vec::new();
    for i in (0..map.len()).filter(|&i| map.is_water_index(i)).step_by(2) {
        let c = map.cell(i);
        let (lat, lon) = frame.to_lat_lon(onboard::no_heap::world::geo::GridPoint {
            row: f64::from(c.row) + 0.5,
            col: f64::from(c.col) + 0.5,
        });
        let mut s = sample(SampleKind::Station, samples.len() as u32);
        s.cell = c;
        s.position = LatLonE7::new((lat * 1e7).round() as i32, (lon * 1e7).round() as i32);
        s.reading.set(
            Parameter::Ph,
            Measurement::checked(Parameter::Ph, 7.0 + 0.1 * f32::from(c.col)),
        );
        samples.push(s);
    }
    let d = dir("map");
    let mut db = SqliteDb::open(&d.join("samples.db")).unwrap();
    db.insert(&samples, Source::Radio).unwrap();
    drop(db);
    let out = Command::new(env!("CARGO_BIN_EXE_shore"))
        .args(["samples", "map", "--map", "trefoil_lake", "--out", "maps"])
        .current_dir(&d)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // pH and temperature have good values; DO, ORP none; EC is out of range.
    for f in [
        "map_ph.svg",
        "map_ph_sd.svg",
        "map_ph.geojson",
        "map_temp.svg",
    ] {
        assert!(d.join("maps").join(f).is_file(), "{f}");
    }
    assert!(!d.join("maps/map_do.svg").exists() && !d.join("maps/map_ec.svg").exists());
    let svg = std::fs::read_to_string(d.join("maps/map_ph.svg")).unwrap();
    assert!(svg.contains("pH: the estimate from the samples") && svg.contains("length scale"));
    let text = std::fs::read_to_string(d.join("maps/map_ph.geojson")).unwrap();
    let geojson::GeoJson::FeatureCollection(fc) = text.parse().unwrap() else {
        panic!("not a FeatureCollection")
    };
    let water = (0..map.len()).filter(|&i| map.is_water_index(i)).count();
    assert_eq!(fc.features.len(), water);
    let mut in_cells = 0;
    for f in &fc.features {
        let Some(geojson::GeometryValue::Polygon { coordinates }) =
            f.geometry.as_ref().map(|g| &g.value)
        else {
            panic!("not a Polygon")
        };
        let ring: Vec<&[f64]> = coordinates[0].iter().map(|p| p.as_slice()).collect();
        assert_eq!(ring.len(), 5);
        assert_eq!(ring[0], ring[4], "closed");
        // RFC 7946: exterior rings counter-clockwise (positive area, lon = x).
        let area: f64 = ring
            .windows(2)
            .map(|w| w[0][0] * w[1][1] - w[1][0] * w[0][1])
            .sum();
        assert!(area > 0.0, "clockwise ring {ring:?}");
        let props = f.properties.as_ref().unwrap();
        let col = props["col"].as_f64().unwrap();
        let estimate = props["ph_estimate"].as_f64().unwrap();
        // The gradient comes back within a tenth of a pH unit.
        assert!(
            (estimate - (7.0 + 0.1 * col)).abs() < 0.1,
            "col {col}: {estimate}"
        );
        in_cells += props["samples"].as_u64().unwrap();
    }
    assert_eq!(in_cells as usize, samples.len());
}
