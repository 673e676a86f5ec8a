//! Where the shore keeps the fleet's samples: one narrow interface,
//! [`SampleDb`], so that a lake authority's own database (PostgreSQL with
//! PostGIS, say) can stand in for the embedded one later, and
//! [`SqliteDb`], the embedded one (SQLite through `rusqlite`, WAL mode,
//! every insert synced before it returns: what the station acknowledges is
//! on disk first).
//!
//! A sample is named once by (boat, epoch, kind, seq): the same sample
//! from the radio and again from the dock sync, or twice from the radio,
//! is kept once. [`import_store`] is the dock sync: a boat's store file,
//! read as the boat reads it, every whole record inserted.

use std::path::{Path, PathBuf};

use onboard::boat::store::{self, Record};
use onboard::no_heap::water::sample::{LatLonE7, Sample, SampleKind};
use onboard::no_heap::water::{Measurement, Parameter, Quality, Reading};
use onboard::protocol::Cell;

use crate::error::ShoreError;

/// How a sample reached the shore.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// Over the LoRa link, acknowledged.
    Radio,
    /// From the boat's store file, at the dock.
    Dock,
}

impl Source {
    pub const fn name(self) -> &'static str {
        match self {
            Source::Radio => "radio",
            Source::Dock => "dock",
        }
    }
}

/// What the shore asks of a sample database.
pub trait SampleDb {
    /// Stores `samples` in one transaction, durably; returns how many were
    /// new (the others were stored before and are left as they were).
    fn insert(&mut self, samples: &[Sample], source: Source) -> Result<usize, ShoreError>;

    /// Every sample, in the order (UTC time, boat, epoch, kind, seq); a
    /// sample without a time sorts first.
    fn all(&self) -> Result<Vec<Sample>, ShoreError>;
}

/// The embedded database: one SQLite file.
#[derive(Debug)]
pub struct SqliteDb {
    path: PathBuf,
    conn: rusqlite::Connection,
}

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS samples (
    boat INTEGER NOT NULL,
    epoch INTEGER NOT NULL,
    kind TEXT NOT NULL CHECK (kind IN ('station', 'en_route')),
    seq INTEGER NOT NULL,
    step INTEGER NOT NULL,
    utc_ms INTEGER,
    lat_e7 INTEGER,
    lon_e7 INTEGER,
    cell_row INTEGER NOT NULL,
    cell_col INTEGER NOT NULL,
    temp_value REAL, temp_quality TEXT NOT NULL,
    ph_value REAL, ph_quality TEXT NOT NULL,
    do_value REAL, do_quality TEXT NOT NULL,
    orp_value REAL, orp_quality TEXT NOT NULL,
    ec_value REAL, ec_quality TEXT NOT NULL,
    source TEXT NOT NULL,
    PRIMARY KEY (boat, epoch, kind, seq)
);";

/// A sample kind's name in the tables.
pub fn kind_name(kind: SampleKind) -> &'static str {
    match kind {
        SampleKind::Station => "station",
        SampleKind::EnRoute => "en_route",
    }
}

/// A quality flag's name in the tables.
pub fn quality_name(q: Quality) -> &'static str {
    match q {
        Quality::Ok => "ok",
        Quality::OutOfRange => "out_of_range",
        Quality::SensorError => "sensor_error",
        Quality::NotFitted => "not_fitted",
    }
}

fn quality_from(name: &str) -> Option<Quality> {
    [
        Quality::Ok,
        Quality::OutOfRange,
        Quality::SensorError,
        Quality::NotFitted,
    ]
    .into_iter()
    .find(|&q| quality_name(q) == name)
}

impl SqliteDb {
    /// Opens (or creates) the database at `path`, in WAL mode with full
    /// sync.
    pub fn open(path: &Path) -> Result<SqliteDb, ShoreError> {
        let db = |source| ShoreError::Db {
            path: path.to_path_buf(),
            source,
        };
        let conn = rusqlite::Connection::open(path).map_err(db)?;
        let mode: String = conn
            .query_row("PRAGMA journal_mode = WAL", [], |r| r.get(0))
            .map_err(db)?;
        if mode != "wal" {
            return Err(ShoreError::Content {
                file: Some(path.to_path_buf()),
                what: format!(
                    "journal mode {mode:?}: expected \"wal\" (is it on a network share?)"
                ),
            });
        }
        conn.execute_batch("PRAGMA synchronous = FULL;")
            .map_err(db)?;
        conn.execute_batch(SCHEMA).map_err(db)?;
        Ok(SqliteDb {
            path: path.to_path_buf(),
            conn,
        })
    }

    fn db_error(&self) -> impl Fn(rusqlite::Error) -> ShoreError + '_ {
        |source| ShoreError::Db {
            path: self.path.clone(),
            source,
        }
    }

    fn row(&self, r: &rusqlite::Row<'_>) -> rusqlite::Result<Result<Sample, String>> {
        let kind: String = r.get("kind")?;
        let kind = match kind.as_str() {
            "station" => SampleKind::Station,
            "en_route" => SampleKind::EnRoute,
            other => return Ok(Err(format!("kind {other:?}"))),
        };
        let mut reading = Reading::NONE_FITTED;
        for p in Parameter::ALL {
            let value: Option<f64> = r.get(format!("{}_value", p.name()).as_str())?;
            let quality: String = r.get(format!("{}_quality", p.name()).as_str())?;
            let Some(quality) = quality_from(&quality) else {
                return Ok(Err(format!("{}_quality {quality:?}", p.name())));
            };
            let m = match (quality, value) {
                (Quality::Ok | Quality::OutOfRange, Some(v)) => Measurement::checked(p, v as f32),
                (Quality::SensorError | Quality::NotFitted, None) => Measurement {
                    value: f32::NAN,
                    quality,
                },
                _ => {
                    return Ok(Err(format!(
                        "{}: a value its quality does not allow",
                        p.name()
                    )));
                }
            };
            reading.set(p, m);
        }
        let lat: Option<i32> = r.get("lat_e7")?;
        let lon: Option<i32> = r.get("lon_e7")?;
        Ok(Ok(Sample {
            kind,
            boat: r.get("boat")?,
            epoch: r.get("epoch")?,
            seq: r.get("seq")?,
            step: r.get("step")?,
            utc_ms: r.get::<_, Option<i64>>("utc_ms")?.map(|t| t as u64),
            position: lat.zip(lon).and_then(|(a, o)| LatLonE7::new(a, o)),
            cell: Cell::new(r.get("cell_row")?, r.get("cell_col")?),
            reading,
        }))
    }
}

impl SampleDb for SqliteDb {
    fn insert(&mut self, samples: &[Sample], source: Source) -> Result<usize, ShoreError> {
        let path = self.path.clone();
        let db = |source| ShoreError::Db {
            path: path.clone(),
            source,
        };
        let tx = self.conn.transaction().map_err(db)?;
        let mut new = 0;
        {
            let mut insert = tx
                .prepare_cached(
                    "INSERT OR IGNORE INTO samples VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10,
                     ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21)",
                )
                .map_err(db)?;
            for s in samples {
                let value = |p: Parameter| {
                    let m = s.reading.get(p);
                    let v = matches!(m.quality, Quality::Ok | Quality::OutOfRange)
                        .then_some(f64::from(m.value));
                    (v, quality_name(m.quality))
                };
                let [t, ph, o2, orp, ec] = Parameter::ALL.map(value);
                new += insert
                    .execute(rusqlite::params![
                        s.boat,
                        s.epoch,
                        kind_name(s.kind),
                        s.seq,
                        s.step,
                        s.utc_ms.map(|t| t as i64),
                        s.position.map(|p| p.lat),
                        s.position.map(|p| p.lon),
                        s.cell.row,
                        s.cell.col,
                        t.0,
                        t.1,
                        ph.0,
                        ph.1,
                        o2.0,
                        o2.1,
                        orp.0,
                        orp.1,
                        ec.0,
                        ec.1,
                        source.name(),
                    ])
                    .map_err(db)?;
            }
        }
        tx.commit().map_err(db)?;
        Ok(new)
    }

    fn all(&self) -> Result<Vec<Sample>, ShoreError> {
        let mut query = self
            .conn
            .prepare(
                "SELECT * FROM samples ORDER BY utc_ms IS NOT NULL, utc_ms, boat, epoch, kind, seq",
            )
            .map_err(self.db_error())?;
        let rows = query
            .query_map([], |r| self.row(r))
            .map_err(self.db_error())?;
        let mut out = Vec::new();
        for row in rows {
            let sample = row
                .map_err(self.db_error())?
                .map_err(|what| ShoreError::Content {
                    file: Some(self.path.clone()),
                    what: format!("a samples row with {what}"),
                })?;
            out.push(sample);
        }
        Ok(out)
    }
}

/// What a dock sync found in a boat's store file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Imported {
    /// Samples in the file.
    pub samples: usize,
    /// Of them, new to the database.
    pub new: usize,
    /// Bytes after the last whole record (a power cut's torn record).
    pub torn_bytes: u64,
    /// Records the shore could not read (a newer layout).
    pub unreadable: usize,
}

/// The dock sync: every sample of the boat's store file at `path` into
/// `db` (the file is read, never changed).
pub fn import_store(db: &mut dyn SampleDb, path: &Path) -> Result<Imported, ShoreError> {
    let contents = store::read(path).map_err(|e| match e {
        store::StoreError::Io { path, source } => ShoreError::Io { path, source },
        other => ShoreError::Content {
            file: Some(path.to_path_buf()),
            what: other.to_string(),
        },
    })?;
    let samples: Vec<Sample> = contents
        .records
        .iter()
        .filter_map(|r| match r {
            Record::Sample(s) => Some(*s),
            Record::Ack(_) => None,
        })
        .collect();
    let new = db.insert(&samples, Source::Dock)?;
    Ok(Imported {
        samples: samples.len(),
        new,
        torn_bytes: contents.torn_bytes,
        unreadable: contents.unreadable,
    })
}
