//! Georeferencing: cell ↔ latitude/longitude, and the tolerance band that
//! keeps GNSS noise from flipping a boat between cells.

use onboard::no_heap::world::geo::{CellTracker, GeoFrame, GridPoint};
use onboard::protocol::Cell;

/// Roughly Lake Ypacaraí's latitude; the numbers are a test frame, not a survey.
fn frame(rotation: f64) -> GeoFrame {
    GeoFrame::new(-25.25, -57.40, rotation, 1100.0).unwrap()
}

/// Metres between two nearby positions (equirectangular, for checking).
fn metres(a: (f64, f64), b: (f64, f64)) -> f64 {
    let r = 6_371_000.0f64;
    let dlat = (b.0 - a.0).to_radians() * r;
    let dlon = (b.1 - a.1).to_radians() * r * a.0.to_radians().cos();
    (dlat * dlat + dlon * dlon).sqrt()
}

#[test]
fn centres_map_back_to_their_cells_and_are_one_cell_apart() {
    for rotation in [0.0, 17.0, 90.0, -45.0] {
        let f = frame(rotation);
        for (r, c) in [(0u8, 0u8), (3, 7), (13, 9), (57, 37)] {
            let cell = Cell::new(r, c);
            let (lat, lon) = f.centre(cell);
            assert_eq!(f.cell_at(lat, lon), Some(cell), "rotation {rotation}");
            let p = f.to_grid(lat, lon);
            assert!((p.row - (f64::from(r) + 0.5)).abs() < 1e-9);
            assert!((p.col - (f64::from(c) + 0.5)).abs() < 1e-9);
        }
        let d = metres(f.centre(Cell::new(5, 5)), f.centre(Cell::new(5, 6)));
        assert!((d - 1100.0).abs() < 5.0, "east neighbour {d} m");
        let d = metres(f.centre(Cell::new(5, 5)), f.centre(Cell::new(6, 6)));
        assert!((d - 1555.6).abs() < 7.0, "diagonal {d} m");
    }
}

#[test]
fn rows_run_south_and_columns_east_unrotated() {
    let f = frame(0.0);
    let (lat0, lon0) = f.centre(Cell::new(0, 0));
    let (lat1, _) = f.centre(Cell::new(1, 0));
    let (_, lon1) = f.centre(Cell::new(0, 1));
    assert!(lat1 < lat0, "row 1 is south of row 0");
    assert!(lon1 > lon0, "col 1 is east of col 0");
    // Rotated by 90°: the grid's "up" points east, so rows run westward.
    let g = frame(90.0);
    let (_, a) = g.centre(Cell::new(0, 0));
    let (_, b) = g.centre(Cell::new(1, 0));
    assert!(b < a);
    // Off the grid: north of the origin.
    assert_eq!(f.cell_at(-25.24, -57.39), None);
}

#[test]
fn gnss_noise_at_a_border_does_not_flip_the_cell() {
    let f = frame(0.0);
    let mut t = CellTracker::new(30.0);
    let at = |row: f64, col: f64| f.to_lat_lon(GridPoint { row, col });
    let (lat, lon) = at(4.5, 4.99);
    assert_eq!(t.update(&f, lat, lon), Some(Cell::new(4, 4)));
    // 10 m into the eastern neighbour: still (4, 4).
    let (lat, lon) = at(4.5, 5.0 + 10.0 / 1100.0);
    assert_eq!(t.update(&f, lat, lon), Some(Cell::new(4, 4)));
    // 40 m in: beyond the 30 m band, the boat is in (4, 5) ...
    let (lat, lon) = at(4.5, 5.0 + 40.0 / 1100.0);
    assert_eq!(t.update(&f, lat, lon), Some(Cell::new(4, 5)));
    // ... and noise 10 m back across the border keeps it there.
    let (lat, lon) = at(4.5, 5.0 - 10.0 / 1100.0);
    assert_eq!(t.update(&f, lat, lon), Some(Cell::new(4, 5)));
    assert_eq!(t.current(), Some(Cell::new(4, 5)));
}

#[test]
fn invalid_frames_are_refused() {
    assert!(GeoFrame::new(91.0, 0.0, 0.0, 1100.0).is_none());
    assert!(GeoFrame::new(0.0, 0.0, 0.0, 0.0).is_none());
    assert!(GeoFrame::new(f64::NAN, 0.0, 0.0, 1100.0).is_none());
}
