//! The boat's sample store: every sample the
//! boat takes, kept through power cuts until the shore has it.
//!
//! An append-only file of records. Each record is its body's length (u16,
//! little-endian), the body's CRC-32 (ISO-HDLC, the one of Ethernet and
//! zip; u32, little-endian) and the body; a body is a tag byte and its
//! payload: [`TAG_SAMPLE`] and a [`Sample`] in its fixed layout, or
//! [`TAG_ACK`] and what the shore acknowledged (epoch u16, cumulative u32,
//! bitmap u32). Each record is written in one `write` and synced to the
//! card before [`Store::append`] returns, so a sample is on disk before it
//! is sent, and an acknowledgement before it is acted on.
//!
//! At [`Store::open`] the records are read back in order; the first one
//! that is cut short or fails its CRC (a power cut mid-write) ends the
//! file: it and whatever follows are dropped, counted in
//! [`Opened::torn_bytes`] for the boat to log, and the file is truncated
//! to its last whole record so that new records follow good ones. A
//! record whose CRC holds but whose body this boat does not read (a newer
//! layout) is skipped and counted, never fatal.
//!
//! Bounded: at `limit_bytes` the store refuses new records
//! ([`StoreError::Full`]); from nine tenths of it en-route samples are
//! refused so that the last tenth keeps station samples and
//! acknowledgements. Nothing already stored is ever overwritten; the dock
//! sync collects the file, after which the crew starts a new one.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use crate::no_heap::water::sample::{SAMPLE_LEN, Sample, SampleKind};

/// The body tag of a sample record.
pub const TAG_SAMPLE: u8 = 1;
/// The body tag of an acknowledgement record.
pub const TAG_ACK: u8 = 2;
/// Bytes before a body: its length and its CRC.
pub const HEADER_LEN: usize = 6;
/// Bytes of an acknowledgement's payload.
pub const ACK_LEN: usize = 2 + 4 + 4;
/// The default bound of a store file: 64 MiB, about 300 hours of en-route
/// readings at one a second.
pub const DEFAULT_LIMIT_BYTES: u64 = 64 << 20;

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// What the shore acknowledged of one epoch's station samples: every seq
/// below `cumulative`, and `cumulative + 1 + i` for each bit i of `bitmap`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ack {
    pub epoch: u16,
    pub cumulative: u32,
    pub bitmap: u32,
}

impl Ack {
    /// Whether station sample `seq` of `epoch` is acknowledged by it.
    pub fn covers(&self, epoch: u16, seq: u32) -> bool {
        if epoch != self.epoch {
            return false;
        }
        if seq < self.cumulative {
            return true;
        }
        let Some(offset) = self
            .cumulative
            .checked_add(1)
            .and_then(|first| seq.checked_sub(first))
        else {
            return false;
        };
        offset < 32 && self.bitmap & (1 << offset) != 0
    }

    fn encode(&self) -> [u8; ACK_LEN] {
        let mut out = [0u8; ACK_LEN];
        out[..2].copy_from_slice(&self.epoch.to_le_bytes());
        out[2..6].copy_from_slice(&self.cumulative.to_le_bytes());
        out[6..].copy_from_slice(&self.bitmap.to_le_bytes());
        out
    }

    fn decode(bytes: &[u8]) -> Option<Ack> {
        if bytes.len() != ACK_LEN {
            return None;
        }
        let u32_at =
            |i: usize| u32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        Some(Ack {
            epoch: u16::from_le_bytes([bytes[0], bytes[1]]),
            cumulative: u32_at(2),
            bitmap: u32_at(6),
        })
    }
}

/// One record of a store file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Record {
    Sample(Sample),
    Ack(Ack),
}

/// Why the store could not do what it was asked.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("sample store {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The file reached its bound (see the module's documentation).
    #[error("sample store {}: full ({bytes} of {limit} bytes): {what} not stored", path.display())]
    Full {
        path: PathBuf,
        bytes: u64,
        limit: u64,
        what: &'static str,
    },
}

/// A store file read back.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Contents {
    /// Every whole record, in the order written.
    pub records: Vec<Record>,
    /// The bytes of whole records (where the file is truncated to).
    pub good_bytes: u64,
    /// Bytes after the last whole record: a record cut by a power cut, or
    /// one corrupt, and what followed it.
    pub torn_bytes: u64,
    /// Records whose CRC held but whose body is not one this boat reads.
    pub unreadable: usize,
}

/// Reads the records of `bytes` (a store file's content).
pub fn parse(bytes: &[u8]) -> Contents {
    let mut out = Contents::default();
    let mut at = 0usize;
    while let Some(header) = bytes.get(at..at + HEADER_LEN) {
        let len = usize::from(u16::from_le_bytes([header[0], header[1]]));
        let crc = u32::from_le_bytes([header[2], header[3], header[4], header[5]]);
        let Some(body) = bytes.get(at + HEADER_LEN..at + HEADER_LEN + len) else {
            break;
        };
        if len == 0 || CRC.checksum(body) != crc {
            break;
        }
        let record = match (body[0], &body[1..]) {
            (TAG_SAMPLE, payload) => Sample::decode(payload).ok().map(Record::Sample),
            (TAG_ACK, payload) => Ack::decode(payload).map(Record::Ack),
            _ => None,
        };
        match record {
            Some(r) => out.records.push(r),
            None => out.unreadable += 1,
        }
        at += HEADER_LEN + len;
    }
    out.good_bytes = at as u64;
    out.torn_bytes = (bytes.len() - at) as u64;
    out
}

/// Reads the store file at `path` without changing it (the shore's dock
/// sync reads a boat's file this way).
pub fn read(path: &Path) -> Result<Contents, StoreError> {
    let bytes = std::fs::read(path).map_err(|source| StoreError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(parse(&bytes))
}

/// One record, framed: length, CRC, body.
fn frame(tag: u8, payload: &[u8]) -> Vec<u8> {
    let mut body = Vec::with_capacity(1 + payload.len());
    body.push(tag);
    body.extend_from_slice(payload);
    let mut out = Vec::with_capacity(HEADER_LEN + body.len());
    // Bodies are at most 1 + SAMPLE_LEN bytes: the length fits a u16.
    out.extend_from_slice(&(body.len() as u16).to_le_bytes());
    out.extend_from_slice(&CRC.checksum(&body).to_le_bytes());
    out.extend_from_slice(&body);
    out
}

/// The bytes one sample takes in the file.
pub const SAMPLE_RECORD_LEN: usize = HEADER_LEN + 1 + SAMPLE_LEN;

/// A store opened for appending, with what it holds in memory: the station
/// samples the shore has not acknowledged.
#[derive(Debug)]
pub struct Store {
    path: PathBuf,
    file: File,
    bytes: u64,
    limit: u64,
    unacked: BTreeMap<(u16, u32), Sample>,
    acked: BTreeSet<(u16, u32)>,
    next_seq: BTreeMap<(u16, SampleKind), u32>,
}

/// What [`Store::open`] found.
#[derive(Debug)]
pub struct Opened {
    pub store: Store,
    /// Records read back.
    pub records: usize,
    /// Bytes dropped from the end (a torn record): the boat logs them.
    pub torn_bytes: u64,
    /// Records skipped as unreadable.
    pub unreadable: usize,
}

impl Store {
    /// Opens (or creates) the store at `path`, bounded at `limit` bytes,
    /// and drops a torn tail.
    pub fn open(path: &Path, limit: u64) -> Result<Opened, StoreError> {
        let io = |source| StoreError::Io {
            path: path.to_path_buf(),
            source,
        };
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(path)
            .map_err(io)?;
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).map_err(io)?;
        let contents = parse(&bytes);
        if contents.torn_bytes > 0 {
            file.set_len(contents.good_bytes).map_err(io)?;
            file.sync_all().map_err(io)?;
        }
        let mut store = Store {
            path: path.to_path_buf(),
            file,
            bytes: contents.good_bytes,
            limit,
            unacked: BTreeMap::new(),
            acked: BTreeSet::new(),
            next_seq: BTreeMap::new(),
        };
        for r in &contents.records {
            store.apply(r);
        }
        Ok(Opened {
            store,
            records: contents.records.len(),
            torn_bytes: contents.torn_bytes,
            unreadable: contents.unreadable,
        })
    }

    fn apply(&mut self, record: &Record) {
        match record {
            Record::Sample(s) => {
                let next = self.next_seq.entry((s.epoch, s.kind)).or_insert(0);
                *next = (*next).max(s.seq.saturating_add(1));
                if s.kind == SampleKind::Station && !self.acked.contains(&(s.epoch, s.seq)) {
                    self.unacked.insert((s.epoch, s.seq), *s);
                }
            }
            Record::Ack(a) => {
                let covered: Vec<(u16, u32)> = self
                    .unacked
                    .keys()
                    .copied()
                    .filter(|&(e, q)| a.covers(e, q))
                    .collect();
                for key in covered {
                    self.unacked.remove(&key);
                    self.acked.insert(key);
                }
            }
        }
    }

    fn write(&mut self, record: &[u8], what: &'static str, limit: u64) -> Result<(), StoreError> {
        if self.bytes + record.len() as u64 > limit {
            return Err(StoreError::Full {
                path: self.path.clone(),
                bytes: self.bytes,
                limit: self.limit,
                what,
            });
        }
        let io = |source| StoreError::Io {
            path: self.path.clone(),
            source,
        };
        self.file.write_all(record).map_err(io)?;
        self.file.sync_data().map_err(io)?;
        self.bytes += record.len() as u64;
        Ok(())
    }

    /// The number the next sample of `kind` in `epoch` takes.
    pub fn next_seq(&self, epoch: u16, kind: SampleKind) -> u32 {
        self.next_seq.get(&(epoch, kind)).copied().unwrap_or(0)
    }

    /// Writes `sample` durably; a station sample is then unacknowledged
    /// until [`Store::acknowledge`] covers it.
    pub fn append(&mut self, sample: &Sample) -> Result<(), StoreError> {
        let (what, limit) = match sample.kind {
            SampleKind::Station => ("station sample", self.limit),
            SampleKind::EnRoute => ("en-route sample", self.limit / 10 * 9),
        };
        self.write(&frame(TAG_SAMPLE, &sample.encode()), what, limit)?;
        self.apply(&Record::Sample(*sample));
        Ok(())
    }

    /// Writes the shore's acknowledgement durably, then forgets the
    /// samples it covers. Returns how many it newly covered.
    pub fn acknowledge(&mut self, ack: Ack) -> Result<usize, StoreError> {
        let before = self.unacked.len();
        if !self.unacked.keys().any(|&(e, q)| ack.covers(e, q)) {
            return Ok(0);
        }
        self.write(
            &frame(TAG_ACK, &ack.encode()),
            "acknowledgement",
            self.limit,
        )?;
        self.apply(&Record::Ack(ack));
        Ok(before - self.unacked.len())
    }

    /// The station samples the shore has not acknowledged, oldest first.
    pub fn unacknowledged(&self) -> impl Iterator<Item = &Sample> {
        self.unacked.values()
    }

    /// Bytes in the file.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}
