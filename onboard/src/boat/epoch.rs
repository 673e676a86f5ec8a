//! The boot epoch across reboots and power cuts (`epoch_file` of
//! `boat.toml`).
//!
//! Every frame's sequence number starts with the boat's boot epoch, and
//! peers drop frames whose number they have seen: an epoch used twice makes
//! a boat mute until it passes its old one. So the epoch of a boot is
//! written, durably, before the first frame, and a power cut at any moment
//! must neither stop the next boot nor hand it an epoch already used.
//!
//! The epoch lives in two slot files, `FILE` and `FILE.b`, each holding
//! one decimal epoch and written atomically (a temporary file, fsync,
//! rename over the slot, fsync of the folder), so a slot is always either
//! its old content or its new one. A boot reads both, writes its own epoch
//! into the older slot and only then returns it:
//!
//! * both slots valid: this boot's epoch is the newer one + 1;
//! * one slot valid, the other missing or unreadable: the valid one + 2
//!   (the other may have held the next epoch, written and used, before it
//!   was lost);
//! * neither valid: the first boot (both missing; it fills both slots) or
//!   both lost: the configured floor (`epoch` of `boat.toml`), and
//!   [`Boot::lost`] says which so the boat logs it;
//! * never below the configured floor; 65 535 used: an error (re-key the
//!   fleet).

use std::fs::{File, OpenOptions};
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};

/// What a boot found and chose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Boot {
    /// This boot's epoch, already durable.
    pub epoch: u16,
    /// The slots held no valid epoch although at least one was there:
    /// the epoch is the configured floor and may have been used before.
    pub lost: bool,
    /// A slot was missing or unreadable (an epoch was skipped to be safe).
    pub skipped: bool,
}

/// Why no epoch could be chosen.
#[derive(Debug)]
pub enum EpochError {
    /// The newest slot holds 65 535: every epoch of the fleet key is used.
    Exhausted,
    /// The slot could not be written (the boat must not transmit).
    Write { path: PathBuf, error: io::Error },
}

impl std::error::Error for EpochError {}

impl std::fmt::Display for EpochError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EpochError::Exhausted => {
                f.write_str("epoch_file: all 65 535 epochs are used; re-key the fleet")
            }
            EpochError::Write { path, error } => {
                write!(f, "epoch_file {}: cannot write: {error}", path.display())
            }
        }
    }
}

/// The file operations an epoch write needs, so a test can cut the power
/// between any two of them ([`Disk`] is the real one).
pub trait Store {
    /// The file's bytes; `Ok(None)` if it does not exist.
    fn read(&mut self, path: &Path) -> io::Result<Option<Vec<u8>>>;
    /// Creates or truncates `path` and writes `bytes` (not yet durable).
    fn write(&mut self, path: &Path, bytes: &[u8]) -> io::Result<()>;
    /// Makes `path`'s content durable (fsync).
    fn sync(&mut self, path: &Path) -> io::Result<()>;
    /// Renames `from` over `to` (not yet durable).
    fn rename(&mut self, from: &Path, to: &Path) -> io::Result<()>;
    /// Makes the folder's names durable (fsync of the directory).
    fn sync_dir(&mut self, dir: &Path) -> io::Result<()>;
}

/// The real file system.
#[derive(Debug, Default, Clone, Copy)]
pub struct Disk;

impl Store for Disk {
    fn read(&mut self, path: &Path) -> io::Result<Option<Vec<u8>>> {
        match File::open(path) {
            Ok(mut f) => {
                let mut bytes = Vec::new();
                // An epoch is a few bytes; a larger file is not one.
                Read::by_ref(&mut f).take(64).read_to_end(&mut bytes)?;
                Ok(Some(bytes))
            }
            Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(e),
        }
    }
    fn write(&mut self, path: &Path, bytes: &[u8]) -> io::Result<()> {
        let mut f = OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .open(path)?;
        f.write_all(bytes)
    }
    fn sync(&mut self, path: &Path) -> io::Result<()> {
        OpenOptions::new().write(true).open(path)?.sync_all()
    }
    fn rename(&mut self, from: &Path, to: &Path) -> io::Result<()> {
        std::fs::rename(from, to)
    }
    fn sync_dir(&mut self, dir: &Path) -> io::Result<()> {
        File::open(dir)?.sync_all()
    }
}

/// The two slots of `path`.
pub fn slots(path: &Path) -> [PathBuf; 2] {
    [path.to_path_buf(), sibling(path, ".b")]
}

fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(suffix);
    path.with_file_name(name)
}

/// A slot's epoch: one decimal number, an optional newline, nothing else.
fn parse(bytes: &[u8]) -> Option<u16> {
    let text = std::str::from_utf8(bytes).ok()?;
    let digits = text.strip_suffix('\n').unwrap_or(text);
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// What a slot holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    Missing,
    Bad,
    Epoch(u16),
}

fn read_slot(store: &mut impl Store, path: &Path) -> Slot {
    match store.read(path) {
        Ok(None) => Slot::Missing,
        Ok(Some(bytes)) => parse(&bytes).map_or(Slot::Bad, Slot::Epoch),
        // Unreadable is as good as lost.
        Err(_) => Slot::Bad,
    }
}

/// Chooses this boot's epoch from the slots of `path` (at least `floor`,
/// at least 1), writes it durably, and returns it.
pub fn boot(store: &mut impl Store, path: &Path, floor: u16) -> Result<Boot, EpochError> {
    let paths = slots(path);
    let found = [read_slot(store, &paths[0]), read_slot(store, &paths[1])];
    let valid = |s: Slot| match s {
        Slot::Epoch(e) => Some(e),
        _ => None,
    };
    let (newest, target) = match (valid(found[0]), valid(found[1])) {
        (Some(a), Some(b)) if a >= b => (Some(a), 1),
        (Some(_), Some(b)) => (Some(b), 0),
        (Some(a), None) => (Some(a), 1),
        (None, Some(b)) => (Some(b), 0),
        (None, None) => (None, 0),
    };
    let skipped = newest.is_some() && found.iter().any(|&s| valid(s).is_none());
    let lost = newest.is_none() && found.contains(&Slot::Bad);
    let next = match newest {
        Some(e) => e
            .checked_add(if skipped { 2 } else { 1 })
            .ok_or(EpochError::Exhausted)?,
        None => 1,
    };
    let epoch = next.max(floor).max(1);
    write_slot(store, &paths[target], epoch)?;
    // The first boot fills both slots, so one lost slot never leaves a
    // boat without a copy.
    if found[1 - target] == Slot::Missing {
        write_slot(store, &paths[1 - target], epoch)?;
    }
    Ok(Boot {
        epoch,
        lost,
        skipped,
    })
}

/// Writes `epoch` into `slot` atomically: temporary file, fsync, rename,
/// fsync of the folder.
fn write_slot(store: &mut impl Store, slot: &Path, epoch: u16) -> Result<(), EpochError> {
    let tmp = sibling(slot, ".tmp");
    let dir = match slot.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let fail = |error| EpochError::Write {
        path: slot.to_path_buf(),
        error,
    };
    store
        .write(&tmp, format!("{epoch}\n").as_bytes())
        .map_err(fail)?;
    store.sync(&tmp).map_err(fail)?;
    store.rename(&tmp, slot).map_err(fail)?;
    store.sync_dir(&dir).map_err(fail)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slot_is_one_decimal_epoch_and_nothing_else() {
        assert_eq!(parse(b"17\n"), Some(17));
        assert_eq!(parse(b"17"), Some(17));
        assert_eq!(parse(b"65535\n"), Some(65535));
        for bad in [
            &b""[..],
            b"\n",
            b"1 7",
            b"+17",
            b"17\n\n",
            b"65536",
            b"\xef\xbb\xbf17",
            b"1\x00",
        ] {
            assert_eq!(parse(bad), None, "{bad:?}");
        }
    }
}
