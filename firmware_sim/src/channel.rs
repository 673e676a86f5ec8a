//! The LoRa-like channel between boats: time on air (the same Semtech
//! formula the boat uses, `protocol::lora`), per-boat airtime and duty
//! cycle, and seeded impairments that compose (docs/channel.md).
//!
//! A frame sent by boat `i` at `t` is heard by each other boat `j` at
//! `t + airtime` unless an impairment says otherwise. Physical rules always
//! apply: a boat's own frames go on air one after another, and two
//! transmissions that overlap in time at a receiver (or overlap one of its
//! own) are both lost there.

use std::collections::VecDeque;
use std::fmt;

use protocol::lora::LoraParams;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::error::ArgError;
use onboard::no_heap::capacity::MAX_BOATS;

/// One impairment of the channel. They compose: every one applies.
#[derive(Debug, Clone, PartialEq)]
pub enum Impairment {
    /// Each frame is lost at each receiver with this probability.
    Loss(f64),
    /// Gilbert–Elliott bursts per directed link: a good link turns bad with
    /// probability `enter` per frame, a bad one good with `leave`; a bad
    /// link loses `loss_bad` of its frames.
    Burst {
        enter: f64,
        leave: f64,
        loss_bad: f64,
    },
    /// Boats farther apart than this many cells (Chebyshev distance, the
    /// positions at the start of the step) cannot hear each other.
    Range(u8),
    /// Two groups of boats that cannot hear each other during steps
    /// `from..to` (boats listed in `a`, and the rest).
    Partition { a: Vec<u8>, from: u32, to: u32 },
    /// Each received frame has one random bit flipped with this probability.
    Corrupt(f64),
    /// Each received frame is heard twice with this probability.
    Duplicate(f64),
    /// Each received frame is delayed by up to this many ms (uniformly), so
    /// frames are reordered.
    Delay(u64),
    /// An attacker on the lake: after each frame, with this probability it
    /// injects a forged frame (a captured one with its payload changed) and
    /// a replay of a frame captured earlier.
    Attacker(f64),
}

/// A channel: the radio settings and the impairments.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSpec {
    pub lora: LoraParams,
    pub impairments: Vec<Impairment>,
}

impl ChannelSpec {
    pub fn perfect(spreading_factor: u8) -> ChannelSpec {
        ChannelSpec {
            lora: LoraParams::eu868(spreading_factor),
            impairments: Vec::new(),
        }
    }

    /// Whether no impairment can lose or change a frame.
    pub fn is_perfect(&self) -> bool {
        self.impairments.is_empty()
    }

    /// Parses `perfect` or impairments joined by `+`: `loss:P`,
    /// `burst:ENTER:LEAVE[:LOSS_BAD]`, `range:CELLS`, `partition:0,1:FROM-TO`,
    /// `corrupt:P`, `dup:P`, `delay:MS`, `attack:P`.
    pub fn parse(text: &str, spreading_factor: u8) -> Result<ChannelSpec, ArgError> {
        let mut spec = ChannelSpec::perfect(spreading_factor);
        if text == "perfect" {
            return Ok(spec);
        }
        for part in text.split('+') {
            let fields: Vec<&str> = part.split(':').collect();
            let refused = |expected: String| ArgError::new("--channel", part, expected);
            let prob = |s: &str| -> Result<f64, ArgError> {
                match s.parse::<f64>() {
                    Ok(p) if (0.0..=1.0).contains(&p) => Ok(p),
                    _ => Err(refused(format!("a probability in [0, 1], not {s:?}"))),
                }
            };
            let imp = match fields.as_slice() {
                ["loss", p] => Impairment::Loss(prob(p)?),
                ["burst", e, l] => Impairment::Burst {
                    enter: prob(e)?,
                    leave: prob(l)?,
                    loss_bad: 1.0,
                },
                ["burst", e, l, b] => Impairment::Burst {
                    enter: prob(e)?,
                    leave: prob(l)?,
                    loss_bad: prob(b)?,
                },
                ["partition", boats, steps] => {
                    let a = boats
                        .split(',')
                        .map(|b| {
                            b.parse::<u8>()
                                .map_err(|_| refused(format!("boat numbers, not {b:?}")))
                        })
                        .collect::<Result<Vec<u8>, ArgError>>()?;
                    let (from, to) = steps
                        .split_once('-')
                        .and_then(|(f, t)| Some((f.parse().ok()?, t.parse().ok()?)))
                        .ok_or_else(|| refused(format!("steps FROM-TO, not {steps:?}")))?;
                    Impairment::Partition { a, from, to }
                }
                ["range", cells] => Impairment::Range(
                    cells
                        .parse()
                        .map_err(|_| refused(format!("a number of cells, not {cells:?}")))?,
                ),
                ["corrupt", p] => Impairment::Corrupt(prob(p)?),
                ["dup", p] => Impairment::Duplicate(prob(p)?),
                ["delay", ms] => Impairment::Delay(
                    ms.parse()
                        .map_err(|_| refused(format!("a number of ms, not {ms:?}")))?,
                ),
                ["attack", p] => Impairment::Attacker(prob(p)?),
                _ => {
                    return Err(refused(
                        "perfect, or parts joined by + of loss:P, burst:ENTER:LEAVE[:LOSS], \
                         range:CELLS, partition:0,1:FROM-TO, corrupt:P, dup:P, delay:MS, attack:P"
                            .into(),
                    ));
                }
            };
            spec.impairments.push(imp);
        }
        Ok(spec)
    }
}

impl fmt::Display for ChannelSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.impairments.is_empty() {
            return write!(f, "perfect");
        }
        let parts: Vec<String> = self
            .impairments
            .iter()
            .map(|i| match i {
                Impairment::Loss(p) => format!("loss:{p}"),
                Impairment::Burst {
                    enter,
                    leave,
                    loss_bad,
                } => format!("burst:{enter}:{leave}:{loss_bad}"),
                Impairment::Range(cells) => format!("range:{cells}"),
                Impairment::Partition { a, from, to } => format!(
                    "partition:{}:{from}-{to}",
                    a.iter().map(u8::to_string).collect::<Vec<_>>().join(",")
                ),
                Impairment::Corrupt(p) => format!("corrupt:{p}"),
                Impairment::Duplicate(p) => format!("dup:{p}"),
                Impairment::Delay(ms) => format!("delay:{ms}"),
                Impairment::Attacker(p) => format!("attack:{p}"),
            })
            .collect();
        write!(f, "{}", parts.join("+"))
    }
}

/// What the channel did, per boat and in total.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct ChannelStats {
    /// Per sender: frames, bytes, time on air (ms).
    pub frames_sent: Vec<u32>,
    pub bytes_sent: Vec<u64>,
    pub airtime_ms: Vec<f64>,
    pub delivered: u64,
    pub lost: u64,
    pub collided: u64,
    pub corrupted: u64,
    pub duplicated: u64,
    pub forged_injected: u64,
    pub replays_injected: u64,
}

#[derive(Debug, Clone)]
struct Transmission {
    start_ms: f64,
    end_ms: f64,
}

#[derive(Debug, Clone)]
struct Delivery {
    at_ms: f64,
    /// Index of the transmission (for collisions).
    tx: usize,
    bytes: Vec<u8>,
}

/// The channel's state during one mission.
#[derive(Debug)]
pub struct Channel {
    spec: ChannelSpec,
    n: usize,
    rng: Pcg64Mcg,
    step_ms: u64,
    t0_ms: u64,
    /// Gilbert–Elliott state per directed link: `bad[from][to]`.
    bad: [[bool; MAX_BOATS]; MAX_BOATS],
    /// When each boat's radio (and the attacker's) is free again.
    busy_until: [f64; MAX_BOATS],
    attacker_busy_until: f64,
    transmissions: Vec<Transmission>,
    inbox: Vec<VecDeque<Delivery>>,
    captured: Vec<Vec<u8>>,
    /// Where the boats are (for `Range`), set by the mission each step.
    positions: Vec<protocol::Cell>,
    pub stats: ChannelStats,
}

impl Channel {
    pub fn new(spec: ChannelSpec, n: usize, seed: u64, t0_ms: u64, step_ms: u64) -> Channel {
        Channel {
            spec,
            n,
            rng: Pcg64Mcg::seed_from_u64(seed ^ 0xC4A7_7E11_u64),
            step_ms,
            t0_ms,
            bad: [[false; MAX_BOATS]; MAX_BOATS],
            busy_until: [0.0; MAX_BOATS],
            attacker_busy_until: 0.0,
            transmissions: Vec::new(),
            inbox: (0..n).map(|_| VecDeque::new()).collect(),
            captured: Vec::new(),
            positions: Vec::new(),
            stats: ChannelStats {
                frames_sent: vec![0; n],
                bytes_sent: vec![0; n],
                airtime_ms: vec![0.0; n],
                ..ChannelStats::default()
            },
        }
    }

    pub fn spec(&self) -> &ChannelSpec {
        &self.spec
    }

    fn airtime_ms(&self, len: usize) -> f64 {
        self.spec.lora.airtime(len).as_secs_f64() * 1000.0
    }

    fn step_of(&self, t_ms: f64) -> u32 {
        ((t_ms - self.t0_ms as f64).max(0.0) / self.step_ms as f64) as u32
    }

    /// The boats' cells now (for the `Range` impairment).
    pub fn set_positions(&mut self, cells: &[protocol::Cell]) {
        self.positions = cells.to_vec();
    }

    fn partitioned(&self, from: usize, to: usize, step: u32) -> bool {
        self.spec.impairments.iter().any(|i| match i {
            Impairment::Range(cells) => match (self.positions.get(from), self.positions.get(to)) {
                (Some(a), Some(b)) => {
                    let d = (i32::from(a.row) - i32::from(b.row))
                        .abs()
                        .max((i32::from(a.col) - i32::from(b.col)).abs());
                    d > i32::from(*cells)
                }
                _ => false,
            },
            Impairment::Partition { a, from: f, to: t } if (*f..*t).contains(&step) => {
                a.contains(&(from as u8)) != a.contains(&(to as u8))
            }
            _ => false,
        })
    }

    /// Whether the frame from `from` is lost at `to` (loss, bursts,
    /// partitions), drawing the link's randomness.
    fn lost(&mut self, from: usize, to: usize, step: u32) -> bool {
        let mut lost = self.partitioned(from, to, step);
        for k in 0..self.spec.impairments.len() {
            match self.spec.impairments[k] {
                Impairment::Loss(p) => lost |= self.rng.random::<f64>() < p,
                Impairment::Burst {
                    enter,
                    leave,
                    loss_bad,
                } => {
                    let bad = &mut self.bad[from][to];
                    let flip: f64 = self.rng.random();
                    *bad = if *bad { flip >= leave } else { flip < enter };
                    let bad_now = *bad;
                    lost |= bad_now && self.rng.random::<f64>() < loss_bad;
                }
                _ => {}
            }
        }
        lost
    }

    fn put_on_air(&mut self, from: Option<u8>, start_ms: f64, bytes: &[u8], skip: Option<usize>) {
        let end_ms = start_ms + self.airtime_ms(bytes.len());
        let tx = self.transmissions.len();
        self.transmissions.push(Transmission { start_ms, end_ms });
        let step = self.step_of(start_ms);
        for to in 0..self.n {
            if Some(to) == skip {
                continue;
            }
            if let Some(f) = from
                && self.lost(usize::from(f), to, step)
            {
                self.stats.lost += 1;
                continue;
            }
            let mut at = end_ms;
            let mut copy = bytes.to_vec();
            let mut duplicate = false;
            for k in 0..self.spec.impairments.len() {
                match self.spec.impairments[k] {
                    Impairment::Corrupt(p) if self.rng.random::<f64>() < p => {
                        let bit = self.rng.random_range(0..(copy.len() * 8) as u32) as usize;
                        copy[bit / 8] ^= 1 << (bit % 8);
                        self.stats.corrupted += 1;
                    }
                    Impairment::Duplicate(p) if self.rng.random::<f64>() < p => duplicate = true,
                    Impairment::Delay(ms) if ms > 0 => {
                        at += self.rng.random_range(0..ms) as f64;
                    }
                    _ => {}
                }
            }
            if duplicate {
                self.stats.duplicated += 1;
                let later = at + self.rng.random_range(0..1000u32) as f64;
                self.enqueue(to, later, tx, copy.clone());
            }
            self.enqueue(to, at, tx, copy);
        }
    }

    fn enqueue(&mut self, to: usize, at_ms: f64, tx: usize, bytes: Vec<u8>) {
        let q = &mut self.inbox[to];
        let pos = q.iter().position(|d| d.at_ms > at_ms).unwrap_or(q.len());
        q.insert(pos, Delivery { at_ms, tx, bytes });
    }

    /// Boat `from` transmits `bytes` at `now_ms` (after its previous frame,
    /// if that is still on air).
    pub fn transmit(&mut self, from: usize, now_ms: u64, bytes: &[u8]) {
        let start = (now_ms as f64).max(self.busy_until[from]);
        let air = self.airtime_ms(bytes.len());
        self.busy_until[from] = start + air;
        self.stats.frames_sent[from] += 1;
        self.stats.bytes_sent[from] += bytes.len() as u64;
        self.stats.airtime_ms[from] += air;
        self.put_on_air(Some(from as u8), start, bytes, Some(from));
        // The attacker listens, and answers right after the frame ends.
        let attack = self.spec.impairments.iter().find_map(|i| match i {
            Impairment::Attacker(p) => Some(*p),
            _ => None,
        });
        if let Some(p) = attack {
            // Its own radio sends one frame after another too.
            let after = self.attacker_busy_until.max(self.busy_until[from] + 500.0);
            if self.rng.random::<f64>() < p {
                // Forged: the captured frame with one payload byte changed
                // (the attacker has no key, so the MIC cannot follow).
                let mut forged = bytes.to_vec();
                let at = 3 + self
                    .rng
                    .random_range(0..(forged.len().saturating_sub(7)).max(1) as u32)
                    as usize;
                if let Some(b) = forged.get_mut(at) {
                    *b ^= 0x5A;
                }
                self.stats.forged_injected += 1;
                self.put_on_air(None, after, &forged, None);
                self.attacker_busy_until = after + self.airtime_ms(forged.len()) + 5.0;
                if let Some(old) = (!self.captured.is_empty())
                    .then(|| self.rng.random_range(0..self.captured.len() as u32) as usize)
                    .map(|k| self.captured[k].clone())
                {
                    self.stats.replays_injected += 1;
                    let start = self.attacker_busy_until;
                    self.put_on_air(None, start, &old, None);
                    self.attacker_busy_until = start + self.airtime_ms(old.len()) + 5.0;
                }
            }
            self.captured.push(bytes.to_vec());
        }
    }

    /// The next frame heard by `to` by `now_ms`, if any: collided copies
    /// are dropped on the way.
    pub fn receive(&mut self, to: usize, now_ms: u64) -> Option<Vec<u8>> {
        while self.inbox[to]
            .front()
            .is_some_and(|d| d.at_ms <= now_ms as f64)
        {
            let d = self.inbox[to].pop_front()?;
            let me = &self.transmissions[d.tx];
            let (start, end) = (me.start_ms, me.end_ms);
            // Any other transmission overlapping this one (the receiver's
            // own included: a LoRa radio is half-duplex).
            let collided = self
                .transmissions
                .iter()
                .enumerate()
                .any(|(k, o)| k != d.tx && o.start_ms < end && start < o.end_ms);
            if collided {
                self.stats.collided += 1;
                continue;
            }
            self.stats.delivered += 1;
            return Some(d.bytes);
        }
        None
    }
}
