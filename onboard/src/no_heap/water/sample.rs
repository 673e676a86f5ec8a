//! A tagged sample (which boat, which mission epoch, its number, the UTC
//! time and position the autopilot gave, the cell, the reading) and its
//! fixed little-endian layout of [`SAMPLE_LEN`] bytes, the record of the
//! boat's store (docs/samples.md writes the layout out).

use protocol::Cell;

use super::{Measurement, PARAMETERS, Parameter, Quality, Reading};

/// The layout's version, its first byte.
pub const SAMPLE_VERSION: u8 = 1;

/// Bytes of an encoded sample.
pub const SAMPLE_LEN: usize = 3 + 2 + 4 + 4 + 8 + 4 + 4 + 2 + PARAMETERS * 5;

/// Where a sample was taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "std", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "std", serde(rename_all = "snake_case"))]
pub enum SampleKind {
    /// The cell's sample, on arrival, after the probes settled while the
    /// autopilot held position: sent to the shore.
    Station,
    /// A reading under way, logged on the boat and collected at the dock.
    EnRoute,
}

impl SampleKind {
    const fn code(self) -> u8 {
        match self {
            SampleKind::Station => 1,
            SampleKind::EnRoute => 2,
        }
    }
}

/// A position in degrees × 10⁷ (MAVLink's `GLOBAL_POSITION_INT` units).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize, serde::Deserialize))]
pub struct LatLonE7 {
    pub lat: i32,
    pub lon: i32,
}

impl LatLonE7 {
    /// The position in degrees, if it is one (|lat| ≤ 90°, |lon| ≤ 180°).
    pub fn new(lat: i32, lon: i32) -> Option<LatLonE7> {
        let valid = lat.unsigned_abs() <= 900_000_000 && lon.unsigned_abs() <= 1_800_000_000;
        valid.then_some(LatLonE7 { lat, lon })
    }

    pub fn degrees(self) -> (f64, f64) {
        (f64::from(self.lat) * 1e-7, f64::from(self.lon) * 1e-7)
    }
}

/// The "unknown position" marker of the layout.
const NO_POSITION: i32 = i32::MIN;

/// One sample, tagged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub kind: SampleKind,
    pub boat: u8,
    /// The boat's boot epoch (its replay-protection epoch): a reboot
    /// starts a new one, so (boat, epoch) names one run of the boat.
    pub epoch: u16,
    /// Its number among the boat's samples of this kind in this epoch,
    /// from 0: (boat, epoch, kind, seq) names a sample once.
    pub seq: u32,
    /// The mission step it was taken in.
    pub step: u32,
    /// UTC, ms since 1970, from the autopilot's GPS time (`None`: no time).
    pub utc_ms: Option<u64>,
    /// From the autopilot (`None`: no position yet).
    pub position: Option<LatLonE7>,
    pub cell: Cell,
    pub reading: Reading,
}

/// Why bytes are not a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SampleError {
    /// Not [`SAMPLE_LEN`] bytes.
    Length(usize),
    /// A layout version this boat does not know.
    Version(u8),
    /// A kind code other than 1 (station) or 2 (en route).
    Kind(u8),
    /// A position that is not a latitude/longitude.
    Position,
    /// A quality code other than 0..=3, or a value its quality does not
    /// allow (a number for an error or a missing probe, NaN for a value,
    /// an "ok" outside the parameter's range or an "out of range" inside).
    Measurement(Parameter),
}

impl core::fmt::Display for SampleError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SampleError::Length(n) => write!(f, "{n} bytes, expected {SAMPLE_LEN}"),
            SampleError::Version(v) => write!(f, "layout version {v}, expected {SAMPLE_VERSION}"),
            SampleError::Kind(k) => write!(f, "kind {k}, expected 1 (station) or 2 (en route)"),
            SampleError::Position => {
                f.write_str("a position outside ±90° latitude, ±180° longitude")
            }
            SampleError::Measurement(p) => {
                write!(f, "{}: a value its quality flag does not allow", p.name())
            }
        }
    }
}

const fn quality_code(q: Quality) -> u8 {
    match q {
        Quality::Ok => 0,
        Quality::OutOfRange => 1,
        Quality::SensorError => 2,
        Quality::NotFitted => 3,
    }
}

/// The measurement as stored, if its value and flag agree.
fn measurement(p: Parameter, code: u8, value: f32) -> Option<Measurement> {
    let quality = match code {
        0 => Quality::Ok,
        1 => Quality::OutOfRange,
        2 => Quality::SensorError,
        3 => Quality::NotFitted,
        _ => return None,
    };
    match quality {
        Quality::Ok | Quality::OutOfRange => {
            let m = Measurement::checked(p, value);
            (m.quality == quality).then_some(m)
        }
        Quality::SensorError | Quality::NotFitted => value.is_nan().then_some(Measurement {
            value: f32::NAN,
            quality,
        }),
    }
}

/// A little-endian cursor over a slice of known length.
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        // The caller checked the total length.
        if let Some(src) = self.bytes.get(self.at..self.at + N) {
            out.copy_from_slice(src);
        }
        self.at += N;
        out
    }
    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take())
    }
}

impl Sample {
    /// The layout: version, kind, boat (u8 each); epoch (u16); seq, step
    /// (u32);
    /// UTC ms (u64, 0 = none); latitude, longitude (i32, degrees × 10⁷,
    /// i32::MIN = none); cell row, col (u8); then per parameter in
    /// [`Parameter::ALL`]'s order a quality code (u8: 0 ok, 1 out of range,
    /// 2 sensor error, 3 not fitted) and the value (f32, NaN unless 0 or 1).
    pub fn encode(&self) -> [u8; SAMPLE_LEN] {
        let mut out = [0u8; SAMPLE_LEN];
        let mut at = 0;
        let mut put = |bytes: &[u8]| {
            out[at..at + bytes.len()].copy_from_slice(bytes);
            at += bytes.len();
        };
        put(&[SAMPLE_VERSION, self.kind.code(), self.boat]);
        put(&self.epoch.to_le_bytes());
        put(&self.seq.to_le_bytes());
        put(&self.step.to_le_bytes());
        put(&self.utc_ms.unwrap_or(0).to_le_bytes());
        let (lat, lon) = self
            .position
            .map_or((NO_POSITION, NO_POSITION), |p| (p.lat, p.lon));
        put(&lat.to_le_bytes());
        put(&lon.to_le_bytes());
        put(&[self.cell.row, self.cell.col]);
        for (_, m) in self.reading.iter() {
            let value = match m.quality {
                Quality::Ok | Quality::OutOfRange => m.value,
                Quality::SensorError | Quality::NotFitted => f32::NAN,
            };
            put(&[quality_code(m.quality)]);
            put(&value.to_le_bytes());
        }
        out
    }

    /// The sample `bytes` encode; refused whole if any field is not one.
    pub fn decode(bytes: &[u8]) -> Result<Sample, SampleError> {
        if bytes.len() != SAMPLE_LEN {
            return Err(SampleError::Length(bytes.len()));
        }
        let mut c = Cursor { bytes, at: 0 };
        let version = c.u8();
        if version != SAMPLE_VERSION {
            return Err(SampleError::Version(version));
        }
        let kind = match c.u8() {
            1 => SampleKind::Station,
            2 => SampleKind::EnRoute,
            k => return Err(SampleError::Kind(k)),
        };
        let boat = c.u8();
        let epoch = u16::from_le_bytes(c.take());
        let (seq, step) = (c.u32(), c.u32());
        let utc_ms = Some(c.u64()).filter(|&t| t != 0);
        let (lat, lon) = (c.i32(), c.i32());
        let position = if (lat, lon) == (NO_POSITION, NO_POSITION) {
            None
        } else {
            Some(LatLonE7::new(lat, lon).ok_or(SampleError::Position)?)
        };
        let cell = Cell::new(c.u8(), c.u8());
        let mut reading = Reading::NONE_FITTED;
        for p in Parameter::ALL {
            let (code, value) = (c.u8(), c.f32());
            let m = measurement(p, code, value).ok_or(SampleError::Measurement(p))?;
            reading.set(p, m);
        }
        Ok(Sample {
            kind,
            boat,
            epoch,
            seq,
            step,
            utc_ms,
            position,
            cell,
            reading,
        })
    }
}
