//! A lake from a GIS outline: water counts against the geometry's own area
//! (within the cells the outline crosses), an island is land, the
//! antimeridian and oversized grids are refused by name (with a cell size
//! that fits), sample points give importance in [0, 1], deploy points snap
//! to water, and the Ypacaraí outline rebuilt from its 240×160 source mask
//! agrees with the shipped 14×10 mask.
//!
//! Outlines are drawn here with a spherical-Earth formula (mean radius),
//! independent of the WGS84 tangent plane the importer lays the grid on.

use std::f64::consts::PI;
use std::process::Command;

use geo::MultiPolygon;
use shore::lake_import::{self, ImportSpec, Imported};

const EARTH_M: f64 = 6_371_008.8;

/// The point `d` metres from (lat, lon) along `bearing` (radians).
fn destination(lat: f64, lon: f64, bearing: f64, d: f64) -> (f64, f64) {
    let (p1, l1, a) = (lat.to_radians(), lon.to_radians(), d / EARTH_M);
    let p2 = (p1.sin() * a.cos() + p1.cos() * a.sin() * bearing.cos()).asin();
    let l2 = l1 + (bearing.sin() * a.sin() * p1.cos()).atan2(a.cos() - p1.sin() * p2.sin());
    (p2.to_degrees(), l2.to_degrees())
}

/// A closed ring of `r` metres around (lat, lon), `(lon, lat)` points.
fn ring_points(lat: f64, lon: f64, r: f64) -> Vec<(f64, f64)> {
    (0..=720)
        .map(|k| {
            let (y, x) = destination(lat, lon, 2.0 * PI * f64::from(k % 720) / 720.0, r);
            (x, y)
        })
        .collect()
}

/// The same ring as GeoJSON `[lon, lat]` pairs.
fn ring(lat: f64, lon: f64, r: f64) -> String {
    let points: Vec<String> = ring_points(lat, lon, r)
        .iter()
        .map(|(x, y)| format!("[{x}, {y}]"))
        .collect();
    format!("[{}]", points.join(", "))
}

fn polygon(rings: &[String]) -> String {
    format!(
        r#"{{"type": "Feature", "properties": {{}}, "geometry": {{"type": "Polygon", "coordinates": [{}]}}}}"#,
        rings.join(", ")
    )
}

fn spec(cell: f64) -> ImportSpec {
    ImportSpec {
        name: "test".into(),
        cell_size_m: cell,
        importance: None,
        deploy: None,
        origin: None,
    }
}

fn import(geojson: &str, spec: &ImportSpec) -> Result<Imported, shore::ShoreError> {
    let outline: MultiPolygon<f64> = lake_import::outline_from_geojson(geojson)?;
    lake_import::rasterize(&outline, spec)
}

/// At most this many cells of size `s` are crossed by a circle of radius
/// `r`: its curve meets at most 4·(2r/s) + 4 cells.
fn crossed(r: f64, s: f64) -> f64 {
    4.0 * (2.0 * r / s).ceil() + 4.0
}

#[test]
fn a_round_lake_has_its_area_in_water_cells() {
    // 5 km radius at 500 m: π·25 km² / 0.25 km² = 314.16 cells.
    for (lat, lon) in [(-25.3, -57.1), (0.0, 30.0), (60.0, 10.0)] {
        let lake = import(&polygon(&[ring(lat, lon, 5000.0)]), &spec(500.0)).unwrap();
        let expected = PI * 5000.0f64.powi(2) / 500.0f64.powi(2);
        let n = lake.water_cells() as f64;
        assert!(
            (n - expected).abs() <= crossed(5000.0, 500.0),
            "({lat}, {lon}): {n} water cells, area says {expected:.1}"
        );
        // In fact far closer than the crossed band: within 3 %.
        assert!(
            (n - expected).abs() / expected < 0.03,
            "({lat}, {lon}): {n}"
        );
        // 10 km across at 500 m: a 20- or 21-cell square grid.
        assert!((20..=21).contains(&lake.rows) && (20..=21).contains(&lake.cols));
        let centre = lake.frame.cell_at(lat, lon).unwrap();
        assert!(lake.water[usize::from(centre.row) * lake.cols + usize::from(centre.col)]);
        assert!(!lake.water[0], "the grid's corner is outside the circle");
        assert!(
            lake.importance
                .iter()
                .zip(&lake.water)
                .all(|(&i, &w)| i == if w { 1.0 } else { 0.0 })
        );
    }
}

#[test]
fn an_island_is_land() {
    let (lat, lon) = (-25.3, -57.1);
    let lake = import(
        &polygon(&[ring(lat, lon, 5000.0), ring(lat, lon, 2000.0)]),
        &spec(500.0),
    )
    .unwrap();
    let centre = lake.frame.cell_at(lat, lon).unwrap();
    assert!(!lake.water[usize::from(centre.row) * lake.cols + usize::from(centre.col)]);
    let expected = PI * (5000.0f64.powi(2) - 2000.0f64.powi(2)) / 500.0f64.powi(2);
    let n = lake.water_cells() as f64;
    assert!(
        (n - expected).abs() <= crossed(5000.0, 500.0) + crossed(2000.0, 500.0),
        "{n} against {expected:.1}"
    );
}

#[test]
fn a_shapefile_outline_is_the_same_lake_as_its_geojson() {
    use shapefile::{Point as ShpPoint, Polygon, PolygonRing, ShapeWriter};
    let (lat, lon) = (-25.3, -57.1);
    let dir = std::env::temp_dir().join(format!("lakepatrol-shp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let shp = dir.join("lake.shp");
    let points = |r: f64| -> Vec<ShpPoint> {
        ring_points(lat, lon, r)
            .into_iter()
            .map(|(x, y)| ShpPoint::new(x, y))
            .collect()
    };
    let shape = Polygon::with_rings(vec![
        PolygonRing::Outer(points(5000.0)),
        PolygonRing::Inner(points(2000.0)),
    ]);
    let mut writer = ShapeWriter::from_path(&shp).unwrap();
    writer.write_shape(&shape).unwrap();
    drop(writer);
    let from_shp = lake_import::rasterize(
        &lake_import::outline_from_shapefile(&shp).unwrap(),
        &spec(500.0),
    )
    .unwrap();
    let from_json = import(
        &polygon(&[ring(lat, lon, 5000.0), ring(lat, lon, 2000.0)]),
        &spec(500.0),
    )
    .unwrap();
    assert_eq!(
        (from_shp.rows, from_shp.cols),
        (from_json.rows, from_json.cols)
    );
    assert_eq!(from_shp.water, from_json.water);
    let centre = from_shp.frame.cell_at(lat, lon).unwrap();
    assert!(
        !from_shp.water[usize::from(centre.row) * from_shp.cols + usize::from(centre.col)],
        "the island"
    );
    // A projected layer is refused, naming its .prj.
    std::fs::write(
        dir.join("lake.prj"),
        r#"PROJCS["WGS_1984_UTM_Zone_21S",GEOGCS["GCS_WGS_1984"]]"#,
    )
    .unwrap();
    let e = lake_import::outline_from_shapefile(&shp)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("lake.prj: the coordinates are not WGS84") && e.contains("EPSG:4326"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn what_cannot_make_a_lake_is_refused_by_name() {
    // Across the antimeridian: 179.95 E to 179.95 W.
    let e = import(
        r#"{"type": "Polygon", "coordinates": [[[179.95, -17.0], [-179.95, -17.0], [-179.95, -17.1], [179.95, -17.1], [179.95, -17.0]]]}"#,
        &spec(100.0),
    )
    .unwrap_err().to_string();
    assert!(e.contains("crosses the antimeridian"), "{e}");
    // Not a polygon.
    let e = import(
        r#"{"type": "LineString", "coordinates": [[0.0, 0.0], [0.1, 0.1]]}"#,
        &spec(100.0),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("is a LineString"), "{e}");
    // A pond smaller than a cell: no cell centre in it.
    let e = import(&polygon(&[ring(-25.3, -57.1, 20.0)]), &spec(500.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no water cell"), "{e}");
    // Latitude and longitude swapped (a common slip): out of range.
    let e = import(
        r#"{"type": "Polygon", "coordinates": [[[-25.0, -157.0], [-25.1, -157.0], [-25.1, -157.1], [-25.0, -157.0]]]}"#,
        &spec(100.0),
    )
    .unwrap_err().to_string();
    assert!(e.contains("not longitude/latitude"), "{e}");
    assert!(
        lake_import::outline_from_geojson("{")
            .unwrap_err()
            .to_string()
            .starts_with("not GeoJSON")
    );
}

#[test]
fn a_grid_too_large_for_the_boat_names_a_cell_size_that_fits() {
    let outline = polygon(&[ring(-25.3, -57.1, 5000.0)]);
    let e = import(&outline, &spec(50.0)).unwrap_err().to_string();
    assert!(e.contains("more than the boat's 2304"), "{e}");
    let fits: f64 = e
        .split("a cell size of ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no cell size in {e:?}"));
    let lake = import(&outline, &spec(fits)).unwrap();
    assert!(lake.rows * lake.cols <= 2304);
    // Not needlessly coarse: 10 % finer does not fit.
    assert!(import(&outline, &spec(fits * 0.9)).is_err());
}

#[test]
fn sample_points_give_importance_in_0_1_and_deploy_points_snap_to_water() {
    let (lat, lon) = (-25.3, -57.1);
    let (_, west) = destination(lat, lon, -PI / 2.0, 5000.0);
    let (_, east) = destination(lat, lon, PI / 2.0, 5000.0);
    let (north, _) = destination(lat, lon, 0.0, 7000.0);
    let mut s = spec(500.0);
    s.importance = Some(vec![(lat, west, 3.0), (lat, east, 13.0)]);
    // On land, 2 km north of the shore.
    s.deploy = Some(vec![(north, lon)]);
    let lake = import(&polygon(&[ring(lat, lon, 5000.0)]), &s).unwrap();
    let water: Vec<(usize, f32)> = (0..lake.water.len())
        .filter(|&i| lake.water[i])
        .map(|i| (i, lake.importance[i]))
        .collect();
    let lo = water.iter().map(|w| w.1).fold(f32::INFINITY, f32::min);
    let hi = water.iter().map(|w| w.1).fold(f32::NEG_INFINITY, f32::max);
    assert_eq!((lo, hi), (0.0, 1.0));
    // Nearer the east sample, more important: each row rises eastward.
    let row = usize::from(lake.frame.cell_at(lat, lon).unwrap().row);
    let across: Vec<f32> = (0..lake.cols)
        .filter(|&c| lake.water[row * lake.cols + c])
        .map(|c| lake.importance[row * lake.cols + c])
        .collect();
    assert!(across.windows(2).all(|w| w[0] <= w[1]), "{across:?}");
    // The deploy point snaps to the northernmost water cell below it.
    assert_eq!(lake.deploy.len(), 1);
    let d = lake.deploy[0];
    let col = usize::from(lake.frame.cell_at(lat, lon).unwrap().col);
    let top = (0..lake.rows)
        .find(|&r| lake.water[r * lake.cols + col])
        .unwrap();
    assert_eq!((usize::from(d.row), usize::from(d.col)), (top, col));
    // Without points: shore cells, spread (no two adjacent).
    let shore = import(&polygon(&[ring(lat, lon, 5000.0)]), &spec(500.0))
        .unwrap()
        .deploy;
    assert_eq!(shore.len(), 8);
    for (i, a) in shore.iter().enumerate() {
        for b in &shore[i + 1..] {
            let gap = (i32::from(a.row) - i32::from(b.row))
                .abs()
                .max((i32::from(a.col) - i32::from(b.col)).abs());
            assert!(gap > 2, "{shore:?}");
        }
    }
}

/// The 240×160 source mask as an outline: each water cell a square of
/// 66 m (1100 m × 0.06, the authors' rescaling) from `origin`, in a
/// MultiPolygon.
fn ypacarai_outline(origin: (f64, f64)) -> String {
    let text = include_str!("fixtures/ypacarai_240x160_mask.txt");
    let frame = onboard::no_heap::world::geo::GeoFrame::new(origin.0, origin.1, 0.0, 66.0).unwrap();
    let corner = |r: usize, c: usize| {
        let (lat, lon) = frame.to_lat_lon(onboard::no_heap::world::geo::GridPoint {
            row: r as f64,
            col: c as f64,
        });
        format!("[{lon}, {lat}]")
    };
    let mut squares = Vec::new();
    for (r, line) in text.lines().enumerate() {
        for (c, ch) in line.chars().enumerate() {
            if ch == '1' {
                squares.push(format!(
                    "[[{}, {}, {}, {}, {}]]",
                    corner(r, c),
                    corner(r, c + 1),
                    corner(r + 1, c + 1),
                    corner(r + 1, c),
                    corner(r, c)
                ));
            }
        }
    }
    format!(
        r#"{{"type": "MultiPolygon", "coordinates": [{}]}}"#,
        squares.join(", ")
    )
}

#[test]
fn the_ypacarai_outline_rebuilt_from_its_source_mask_agrees_with_the_shipped_map() {
    let origin = (-25.25, -57.39);
    let mut s = spec(1100.0);
    s.origin = Some(origin);
    let started = std::time::Instant::now();
    let lake = import(&ypacarai_outline(origin), &s).unwrap();
    let took = started.elapsed();
    let shipped =
        std::fs::read_to_string(shore::maps::repo_maps_dir().join("ypacarai_14x10/mask.csv"))
            .unwrap();
    let shipped: Vec<Vec<bool>> = shipped
        .lines()
        .map(|l| {
            l.split(',')
                .map(|v| v.trim().parse::<f32>().unwrap() > 0.5)
                .collect()
        })
        .collect();
    let (mut agree, mut total) = (0, 0);
    for (r, row) in shipped.iter().enumerate() {
        for (c, &w) in row.iter().enumerate() {
            let ours = r < lake.rows && c < lake.cols && lake.water[r * lake.cols + c];
            agree += usize::from(ours == w);
            total += 1;
        }
    }
    let percent = 100.0 * agree as f64 / total as f64;
    println!(
        "Ypacaraí rebuilt from its 240×160 mask at 1100 m: {agree}/{total} cells agree with the shipped 14×10 mask ({percent:.1} %), {} water against 56, imported in {:.3} s",
        lake.water_cells(),
        took.as_secs_f64()
    );
    // Reported, not asserted to 100: the shipped map was rescaled with
    // cubic anti-aliasing and a 0.4 threshold, ours samples cell centres.
    assert!(percent >= 85.0, "{percent:.1} %");
}

#[test]
fn map_import_writes_a_folder_the_boat_loads_and_the_simulator_patrols() {
    let dir = std::env::temp_dir().join(format!("lakepatrol-import-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let outline = dir.join("pond.geojson");
    std::fs::write(
        &outline,
        polygon(&[ring(-25.3, -57.1, 3000.0), ring(-25.3, -57.1, 800.0)]),
    )
    .unwrap();
    let points = dir.join("samples.csv");
    std::fs::write(
        &points,
        "lat,lon,chlorophyll\n-25.29,-57.1,4.0\n-25.31,-57.1,9.5\n",
    )
    .unwrap();
    let folder = dir.join("pond");
    let sim = env!("CARGO_BIN_EXE_shore");
    let out = Command::new(sim)
        .args(["map", "import", "--outline"])
        .arg(&outline)
        .args(["--cell-size-m", "400", "--importance"])
        .arg(&points)
        .arg("--out")
        .arg(&folder)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(said.starts_with("imported pond: "), "{said}");
    let file = onboard::boat::map_file::load(&folder).unwrap();
    assert!(file.geo.is_some(), "map.toml carries its [geo] frame");
    assert_eq!(file.name, "pond");
    // A broken sample file is one line naming the file and the line.
    std::fs::write(&points, "lat,lon,value\n-25.29,-57.1\n").unwrap();
    let out = Command::new(sim)
        .args(["map", "import", "--cell-size-m", "400", "--outline"])
        .arg(&outline)
        .arg("--importance")
        .arg(&points)
        .arg("--out")
        .arg(&folder)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("samples.csv: line 2: expected lat,lon,value"),
        "{err}"
    );
}
