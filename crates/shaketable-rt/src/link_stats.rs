//! Link health: classify each received sequence number and count loss, duplication, reordering,
//! lateness and malformed frames.

use serde::Serialize;

/// How a received sequence number relates to those seen before.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arrival {
    /// The first frame of the session, or exactly one after the highest seen.
    InOrder,
    /// Newer than expected: `missing` sequence numbers were skipped (lost or still in flight).
    Gap { missing: u64 },
    /// Already received (within the window).
    Duplicate,
    /// Older than the highest seen but not received before: arrived out of order.
    Reordered,
    /// Older than the window can tell (more than 64 behind the highest).
    TooOld,
}

/// Sliding window over the last 64 sequence numbers (the anti-replay window of RFC 4303, 3.4.3):
/// O(1), no allocation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SequenceWindow {
    highest: Option<u64>,
    /// Bit i set: `highest - i` was received.
    seen: u64,
}

impl SequenceWindow {
    /// An empty window (next frame is `InOrder` whatever its number).
    pub fn new() -> Self {
        Self::default()
    }

    /// Highest sequence number received so far.
    pub fn highest(&self) -> Option<u64> {
        self.highest
    }

    /// Forget everything (new session).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Record `seq` and say how it arrived.
    pub fn record(&mut self, seq: u64) -> Arrival {
        let Some(highest) = self.highest else {
            self.highest = Some(seq);
            self.seen = 1;
            return Arrival::InOrder;
        };
        if seq > highest {
            let ahead = seq - highest;
            self.seen = if ahead >= 64 { 0 } else { self.seen << ahead };
            self.seen |= 1;
            self.highest = Some(seq);
            return if ahead == 1 {
                Arrival::InOrder
            } else {
                Arrival::Gap { missing: ahead - 1 }
            };
        }
        let behind = highest - seq;
        if behind >= 64 {
            return Arrival::TooOld;
        }
        let bit = 1u64 << behind;
        if self.seen & bit != 0 {
            Arrival::Duplicate
        } else {
            self.seen |= bit;
            Arrival::Reordered
        }
    }
}

/// Counters of one end of the link. Serialized as JSON for reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct LinkStats {
    /// Frames sent.
    pub frames_sent: u64,
    /// Valid frames received (any kind).
    pub frames_received: u64,
    /// Datagrams that failed to decode (bad magic/version/checksum, truncated, wrong tables...).
    pub frames_malformed: u64,
    /// Answers that never arrived: steps that timed out minus those whose answer came later.
    /// Server side: command sequence numbers skipped.
    pub frames_lost: u64,
    /// Frames received twice.
    pub frames_duplicated: u64,
    /// Frames received after a newer one.
    pub frames_reordered: u64,
    /// Client: answers that arrived after their step's deadline. Server: unused (0).
    pub frames_late: u64,
    /// Client: steps answered in time.
    pub fresh_steps: u64,
    /// Client: steps that returned a held (stale) measurement.
    pub stale_steps: u64,
    /// Client: longest run of consecutive stale steps.
    pub max_consecutive_stale: u32,
    /// Client: round-trip time of the last fresh answer, ns.
    pub rtt_last_ns: u64,
    /// Client: longest round trip of a fresh answer, ns.
    pub rtt_max_ns: u64,
    /// Client: sum of fresh round trips, ns (mean = sum / fresh steps).
    pub rtt_sum_ns: u64,
}

impl LinkStats {
    /// Mean round trip of fresh answers, µs (0 when none).
    pub fn rtt_mean_us(&self) -> f64 {
        let fresh = self
            .frames_received
            .saturating_sub(self.frames_late + self.frames_duplicated);
        if fresh == 0 {
            0.0
        } else {
            self.rtt_sum_ns as f64 / fresh as f64 / 1e3
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_window_classifies_every_arrival_pattern() {
        let mut w = SequenceWindow::new();
        assert_eq!(w.record(10), Arrival::InOrder);
        assert_eq!(w.record(11), Arrival::InOrder);
        assert_eq!(w.record(11), Arrival::Duplicate);
        assert_eq!(w.record(14), Arrival::Gap { missing: 2 });
        assert_eq!(w.record(12), Arrival::Reordered);
        assert_eq!(w.record(12), Arrival::Duplicate);
        assert_eq!(w.record(13), Arrival::Reordered);
        assert_eq!(w.record(10), Arrival::Duplicate);
        assert_eq!(w.record(200), Arrival::Gap { missing: 185 });
        assert_eq!(w.record(14), Arrival::TooOld);
        assert_eq!(w.record(137), Arrival::Reordered); // 63 behind: still inside
        assert_eq!(w.record(136), Arrival::TooOld); // 64 behind
        assert_eq!(w.highest(), Some(200));
        w.reset();
        assert_eq!(w.record(3), Arrival::InOrder);
    }

    #[test]
    fn the_window_agrees_with_a_set_based_reference_on_random_streams() {
        // Independent reference: a HashSet of everything seen plus the running maximum.
        use std::collections::HashSet;
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut w = SequenceWindow::new();
        let mut seen = HashSet::new();
        let mut highest: Option<u64> = None;
        let mut base = 1000u64;
        for _ in 0..20_000 {
            base += next() % 3;
            let seq = base - (next() % 40).min(base);
            let expected = match highest {
                None => Arrival::InOrder,
                Some(h) if seq > h => {
                    if seq == h + 1 {
                        Arrival::InOrder
                    } else {
                        Arrival::Gap { missing: seq - h - 1 }
                    }
                }
                Some(h) if h - seq >= 64 => Arrival::TooOld,
                Some(_) if seen.contains(&seq) => Arrival::Duplicate,
                Some(_) => Arrival::Reordered,
            };
            assert_eq!(w.record(seq), expected, "seq {seq}");
            if expected != Arrival::TooOld {
                seen.insert(seq);
                highest = Some(highest.map_or(seq, |h| h.max(seq)));
            }
        }
    }
}
