//! The per-sender sliding replay window (RFC 4303 §3.4.3 style, 64 frames).

/// How many sequence numbers below the newest one are still accepted if not
/// seen before (late or reordered frames).
pub const REPLAY_WINDOW: u32 = 64;

/// What a receiver remembers of one sender's sequence numbers.
///
/// `top` is the highest sequence number accepted (or primed); bit `i` of
/// `seen` is set when `top - i` was accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReplayWindow {
    top: u32,
    seen: u64,
}

/// The verdict on a sequence number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Freshness {
    /// Not seen and inside or above the window: accept it.
    Fresh,
    /// Already accepted once.
    Replayed,
    /// Below the window (or an earlier boot epoch).
    Stale,
}

impl ReplayWindow {
    /// A window that has accepted exactly `seq`.
    pub const fn accepted(seq: u32) -> Self {
        ReplayWindow { top: seq, seen: 1 }
    }

    /// A window that expects `next` and has accepted nothing (used to start
    /// from a known sequence, e.g. when decoding a capture offline).
    pub const fn primed(next: u32) -> Self {
        ReplayWindow { top: next, seen: 0 }
    }

    /// The highest sequence number accepted or primed.
    pub const fn top(&self) -> u32 {
        self.top
    }

    pub fn check(&self, seq: u32) -> Freshness {
        if seq > self.top {
            return Freshness::Fresh;
        }
        let behind = self.top - seq;
        if behind >= REPLAY_WINDOW {
            Freshness::Stale
        } else if self.seen & (1u64 << behind) != 0 {
            Freshness::Replayed
        } else {
            Freshness::Fresh
        }
    }

    /// Records `seq` as accepted. Call only after [`ReplayWindow::check`]
    /// said `Fresh` and the frame was authenticated.
    pub fn accept(&mut self, seq: u32) {
        if seq > self.top {
            let shift = seq - self.top;
            self.seen = if shift >= REPLAY_WINDOW {
                0
            } else {
                self.seen << shift
            };
            self.top = seq;
            self.seen |= 1;
        } else {
            self.seen |= 1u64 << (self.top - seq);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newer_is_fresh_duplicate_is_replayed_old_is_stale() {
        let mut w = ReplayWindow::accepted(100);
        assert_eq!(w.check(100), Freshness::Replayed);
        assert_eq!(w.check(101), Freshness::Fresh);
        assert_eq!(w.check(99), Freshness::Fresh);
        w.accept(99);
        assert_eq!(w.check(99), Freshness::Replayed);
        assert_eq!(w.check(100 - REPLAY_WINDOW), Freshness::Stale);
        assert_eq!(w.check(100 - REPLAY_WINDOW + 1), Freshness::Fresh);
    }

    #[test]
    fn a_jump_beyond_the_window_forgets_the_past() {
        let mut w = ReplayWindow::accepted(10);
        w.accept(10 + 200);
        assert_eq!(w.top(), 210);
        assert_eq!(w.check(10), Freshness::Stale);
        assert_eq!(w.check(209), Freshness::Fresh);
        assert_eq!(w.check(210), Freshness::Replayed);
    }

    #[test]
    fn reordered_frames_inside_the_window_are_each_accepted_once() {
        let mut w = ReplayWindow::accepted(0);
        for seq in [5u32, 3, 4, 1, 2] {
            assert_eq!(w.check(seq), Freshness::Fresh, "seq {seq}");
            w.accept(seq);
        }
        for seq in 0..=5 {
            assert_eq!(w.check(seq), Freshness::Replayed, "seq {seq}");
        }
    }

    #[test]
    fn primed_window_accepts_the_expected_sequence() {
        let w = ReplayWindow::primed(7);
        assert_eq!(w.check(7), Freshness::Fresh);
        assert_eq!(w.check(8), Freshness::Fresh);
    }
}
