//! The boot epoch survives power cuts: on a file system that loses what was
//! not made durable (an unsynced write keeps any prefix of its bytes, an
//! unsynced rename may or may not have happened), the power is cut at every
//! point of an epoch write, over thousands of seeded trials; the next boot
//! must always come up, and never with an epoch a boot already used. Then
//! the same on the real disk, with a slot corrupted by hand.

use std::collections::{BTreeMap, BTreeSet};
use std::io;
use std::path::{Path, PathBuf};

use onboard::boat::epoch::{self, Boot, Disk, EpochError, Store};

/// A small deterministic generator (xorshift64*), so every trial is seeded.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// A file system with a power switch: names and contents each have a live
/// state (what the process sees) and a durable one (what survives a cut).
#[derive(Default)]
struct Flaky {
    live_names: BTreeMap<PathBuf, usize>,
    durable_names: BTreeMap<PathBuf, usize>,
    live: Vec<Vec<u8>>,
    durable: Vec<Vec<u8>>,
    /// Operations left before the power goes (`None`: it never does).
    ops_left: Option<usize>,
}

impl Flaky {
    fn tick(&mut self) -> io::Result<()> {
        match &mut self.ops_left {
            Some(0) => Err(io::Error::other("power cut")),
            Some(n) => {
                *n -= 1;
                Ok(())
            }
            None => Ok(()),
        }
    }

    /// The power comes back: every name is its durable or its live entry,
    /// every file its durable content or a prefix of its live one.
    fn power_cut(&mut self, rng: &mut Rng) {
        let names: BTreeSet<PathBuf> = self
            .live_names
            .keys()
            .chain(self.durable_names.keys())
            .cloned()
            .collect();
        let mut after = BTreeMap::new();
        for name in names {
            let pick = if rng.below(2) == 0 {
                self.durable_names.get(&name)
            } else {
                self.live_names.get(&name)
            };
            if let Some(&inode) = pick {
                after.insert(name, inode);
            }
        }
        for inode in 0..self.live.len() {
            if self.live[inode] != self.durable[inode] && rng.below(2) == 0 {
                let keep = rng.below(self.live[inode].len() as u64 + 1) as usize;
                self.durable[inode] = self.live[inode][..keep].to_vec();
            }
            self.live[inode] = self.durable[inode].clone();
        }
        self.durable_names = after.clone();
        self.live_names = after;
        self.ops_left = None;
    }

    /// A slot's durable bytes replaced (bit rot, a hand edit).
    fn corrupt(&mut self, path: &Path, bytes: &[u8]) {
        if let Some(&inode) = self.live_names.get(path) {
            self.live[inode] = bytes.to_vec();
            self.durable[inode] = bytes.to_vec();
        }
    }
}

impl Store for Flaky {
    fn read(&mut self, path: &Path) -> io::Result<Option<Vec<u8>>> {
        Ok(self.live_names.get(path).map(|&i| self.live[i].clone()))
    }
    fn write(&mut self, path: &Path, bytes: &[u8]) -> io::Result<()> {
        self.tick()?;
        let inode = match self.live_names.get(path) {
            Some(&i) => i,
            None => {
                self.live.push(Vec::new());
                self.durable.push(Vec::new());
                self.live_names
                    .insert(path.to_path_buf(), self.live.len() - 1);
                self.live.len() - 1
            }
        };
        self.live[inode] = bytes.to_vec();
        Ok(())
    }
    fn sync(&mut self, path: &Path) -> io::Result<()> {
        self.tick()?;
        let inode = *self.live_names.get(path).ok_or(io::ErrorKind::NotFound)?;
        self.durable[inode] = self.live[inode].clone();
        Ok(())
    }
    fn rename(&mut self, from: &Path, to: &Path) -> io::Result<()> {
        self.tick()?;
        let inode = self
            .live_names
            .remove(from)
            .ok_or(io::ErrorKind::NotFound)?;
        self.live_names.insert(to.to_path_buf(), inode);
        Ok(())
    }
    fn sync_dir(&mut self, _dir: &Path) -> io::Result<()> {
        self.tick()?;
        self.durable_names = self.live_names.clone();
        Ok(())
    }
}

const FILE: &str = "/var/lib/lakepatrol/epoch";

#[test]
fn a_power_cut_anywhere_in_an_epoch_write_never_stops_a_boot_or_reuses_an_epoch() {
    let path = Path::new(FILE);
    let (mut trials, mut cut_mid_write, mut corrupted) = (0, 0, 0);
    // How often the power went after 0, 1, 2, 3 and 4 of the operations.
    let mut cut_after = [0u32; 5];
    for seed in 1..=3000u64 {
        let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
        let mut fs = Flaky::default();
        let mut used = BTreeSet::new();
        let floor = 1 + rng.below(3) as u16;
        for _ in 0..rng.below(6) {
            used.insert(epoch::boot(&mut fs, path, floor).unwrap().epoch);
        }
        // Sometimes one slot rots as well (at most one of the two).
        if rng.below(4) == 0 && !used.is_empty() {
            let slot = &epoch::slots(path)[rng.below(2) as usize];
            fs.corrupt(slot, if rng.below(2) == 0 { b"" } else { b"4\x007" });
            corrupted += 1;
        }
        // The power goes after 0..=4 of the write's 4 operations.
        let ops = rng.below(5) as usize;
        cut_after[ops] += 1;
        fs.ops_left = Some(ops);
        match epoch::boot(&mut fs, path, floor) {
            Ok(b) => {
                used.insert(b.epoch);
            }
            Err(EpochError::Write { .. }) => cut_mid_write += 1,
            Err(e) => panic!("seed {seed}: {e}"),
        }
        fs.power_cut(&mut rng);
        let next = epoch::boot(&mut fs, path, floor)
            .unwrap_or_else(|e| panic!("seed {seed}: the boot after the cut failed: {e}"));
        assert!(!next.lost, "seed {seed}: {next:?}");
        assert!(
            used.iter().all(|&u| next.epoch > u),
            "seed {seed}: epoch {} after {used:?}",
            next.epoch
        );
        assert!(next.epoch >= floor);
        trials += 1;
    }
    // The power was cut at every point of the write, each many times.
    assert!(cut_after.iter().all(|&n| n > 300), "{cut_after:?}");
    eprintln!(
        "{trials} trials, {cut_mid_write} cut inside the write, {corrupted} with a rotten copy"
    );
    // The cut fell inside the write often enough to mean something.
    assert!(cut_mid_write > 1000, "{cut_mid_write}");
    assert!(corrupted > 300, "{corrupted}");
}

#[test]
fn epochs_on_the_real_disk_rise_skip_past_a_lost_slot_and_respect_the_floor() {
    let dir = std::env::temp_dir().join(format!("lakepatrol-epoch-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("epoch");
    let mut disk = Disk;
    let boot = |disk: &mut Disk, floor| epoch::boot(disk, &path, floor).unwrap();
    // First boot: the floor, in both slots. Then one more each boot.
    assert_eq!(
        boot(&mut disk, 1),
        Boot {
            epoch: 1,
            lost: false,
            skipped: false
        }
    );
    assert_eq!(std::fs::read_to_string(dir.join("epoch.b")).unwrap(), "1\n");
    assert_eq!(boot(&mut disk, 1).epoch, 2);
    assert_eq!(boot(&mut disk, 1).epoch, 3);
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "3\n");
    // A slot written by hand with garbage: the other one + 2.
    std::fs::write(dir.join("epoch.b"), "three").unwrap();
    let b = boot(&mut disk, 1);
    assert_eq!((b.epoch, b.skipped), (5, true));
    // The configured floor wins when it is higher.
    assert_eq!(boot(&mut disk, 100).epoch, 100);
    // Both slots lost: the floor, and the boot says so.
    std::fs::write(&path, "").unwrap();
    std::fs::write(dir.join("epoch.b"), "x").unwrap();
    let b = boot(&mut disk, 7);
    assert_eq!((b.epoch, b.lost), (7, true));
    // The last epoch of the key: refused by name.
    std::fs::write(&path, "65535\n").unwrap();
    std::fs::write(dir.join("epoch.b"), "65534\n").unwrap();
    let e = epoch::boot(&mut disk, &path, 1).unwrap_err();
    assert!(e.to_string().starts_with("epoch_file: all 65 535"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
