//! Georeferencing the grid: cell ↔ latitude/longitude on a local tangent
//! plane (WGS84 radii at the origin; under a metre of error across a
//! 30 km lake), and "which cell am I in" with a tolerance band at cell
//! borders so that GNSS noise does not flip a boat between cells.

use protocol::Cell;

const WGS84_A: f64 = 6_378_137.0;
const WGS84_E2: f64 = 0.006_694_379_990_14;

/// Where the grid lies on Earth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeoFrame {
    /// Latitude and longitude (degrees) of the north-west corner of cell
    /// (0, 0), the grid's origin.
    pub origin_lat: f64,
    pub origin_lon: f64,
    /// Bearing of the grid's "up" (decreasing row) axis, degrees clockwise
    /// from true north (0: rows run north to south).
    pub rotation_deg: f64,
    pub cell_size_m: f64,
    /// Metres per degree of latitude and of longitude at the origin.
    m_per_deg_lat: f64,
    m_per_deg_lon: f64,
}

/// A position on the grid in cell units: `row` grows southward (in the
/// grid's frame), `col` eastward; cell (r, c) spans `[r, r+1) × [c, c+1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridPoint {
    pub row: f64,
    pub col: f64,
}

impl GeoFrame {
    /// A frame; `None` for a latitude outside ±89°, a non-positive cell
    /// size or a non-finite value.
    pub fn new(
        origin_lat: f64,
        origin_lon: f64,
        rotation_deg: f64,
        cell_size_m: f64,
    ) -> Option<GeoFrame> {
        let finite = [origin_lat, origin_lon, rotation_deg, cell_size_m]
            .iter()
            .all(|v| v.is_finite());
        if !finite || origin_lat.abs() > 89.0 || origin_lon.abs() > 180.0 || cell_size_m <= 0.0 {
            return None;
        }
        let phi = origin_lat.to_radians();
        let s = libm::sin(phi);
        let w = 1.0 - WGS84_E2 * s * s;
        let n = WGS84_A / libm::sqrt(w);
        let m = WGS84_A * (1.0 - WGS84_E2) / (w * libm::sqrt(w));
        let deg = core::f64::consts::PI / 180.0;
        Some(GeoFrame {
            origin_lat,
            origin_lon,
            rotation_deg,
            cell_size_m,
            m_per_deg_lat: m * deg,
            m_per_deg_lon: n * libm::cos(phi) * deg,
        })
    }

    fn rotation(&self) -> (f64, f64) {
        let t = self.rotation_deg.to_radians();
        (libm::sin(t), libm::cos(t))
    }

    /// The grid position of a latitude/longitude.
    pub fn to_grid(&self, lat: f64, lon: f64) -> GridPoint {
        let east = (lon - self.origin_lon) * self.m_per_deg_lon;
        let north = (lat - self.origin_lat) * self.m_per_deg_lat;
        let (s, c) = self.rotation();
        let right = east * c - north * s;
        let up = east * s + north * c;
        GridPoint {
            row: -up / self.cell_size_m,
            col: right / self.cell_size_m,
        }
    }

    /// The latitude/longitude of a grid position.
    pub fn to_lat_lon(&self, p: GridPoint) -> (f64, f64) {
        let right = p.col * self.cell_size_m;
        let up = -p.row * self.cell_size_m;
        let (s, c) = self.rotation();
        let east = right * c + up * s;
        let north = -right * s + up * c;
        (
            self.origin_lat + north / self.m_per_deg_lat,
            self.origin_lon + east / self.m_per_deg_lon,
        )
    }

    /// The latitude/longitude of a cell's centre (a waypoint).
    pub fn centre(&self, cell: Cell) -> (f64, f64) {
        self.to_lat_lon(GridPoint {
            row: f64::from(cell.row) + 0.5,
            col: f64::from(cell.col) + 0.5,
        })
    }

    /// The cell containing a latitude/longitude, `None` off the 0..=255 grid.
    pub fn cell_at(&self, lat: f64, lon: f64) -> Option<Cell> {
        let p = self.to_grid(lat, lon);
        let (r, c) = (libm::floor(p.row), libm::floor(p.col));
        ((0.0..256.0).contains(&r) && (0.0..256.0).contains(&c))
            .then(|| Cell::new(r as u8, c as u8))
    }
}

/// "Which cell am I in", with hysteresis: the boat stays in its current
/// cell until its fix is more than `band_m` outside it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellTracker {
    pub band_m: f64,
    current: Option<Cell>,
}

impl CellTracker {
    pub const fn new(band_m: f64) -> CellTracker {
        CellTracker {
            band_m,
            current: None,
        }
    }

    pub fn current(&self) -> Option<Cell> {
        self.current
    }

    /// Takes a fix; returns the cell the boat is in.
    pub fn update(&mut self, frame: &GeoFrame, lat: f64, lon: f64) -> Option<Cell> {
        let p = frame.to_grid(lat, lon);
        let band = self.band_m / frame.cell_size_m;
        if let Some(c) = self.current {
            let (r0, c0) = (f64::from(c.row), f64::from(c.col));
            let inside = p.row >= r0 - band
                && p.row < r0 + 1.0 + band
                && p.col >= c0 - band
                && p.col < c0 + 1.0 + band;
            if inside {
                return self.current;
            }
        }
        let cell = frame.cell_at(lat, lon);
        if cell.is_some() {
            self.current = cell;
        }
        cell
    }
}
