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
    /// More than the window's `max_ahead` beyond the highest and not confirmed by its
    /// predecessor: dropped, not adopted (one frame cannot move the window).
    TooFarAhead,
}

/// Default `max_ahead` of the link's windows: the window's own width. A jump further than this
/// is adopted only when two consecutive sequence numbers arrive beyond it.
pub const MAX_AHEAD: u64 = 64;

/// Sliding window over the last 64 sequence numbers (the anti-replay window of RFC 4303, 3.4.3):
/// O(1), no allocation.
///
/// A frame more than `max_ahead` beyond the highest is [`Arrival::TooFarAhead`] and leaves the
/// window as it was, unless it directly follows the previous too-far frame (two consecutive
/// numbers: a real jump after a long outage, which is then adopted as a gap). So no single frame,
/// whatever its number (2^63, `u64::MAX`), can make the window skip ahead and drop the frames
/// that follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SequenceWindow {
    highest: Option<u64>,
    /// Bit i set: `highest - i` was received.
    seen: u64,
    max_ahead: u64,
    /// The last too-far-ahead number, waiting for its successor.
    pending_jump: Option<u64>,
}

impl Default for SequenceWindow {
    fn default() -> Self {
        Self::with_max_ahead(u64::MAX)
    }
}

impl SequenceWindow {
    /// An empty window without a limit ahead (next frame is `InOrder` whatever its number).
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty window that drops frames more than `max_ahead` (>= 1) beyond the highest unless
    /// confirmed (see the type's documentation).
    pub fn with_max_ahead(max_ahead: u64) -> Self {
        Self {
            highest: None,
            seen: 0,
            max_ahead: max_ahead.max(1),
            pending_jump: None,
        }
    }

    /// Highest sequence number received so far.
    pub fn highest(&self) -> Option<u64> {
        self.highest
    }

    /// Forget everything (new session); the limit ahead is kept.
    pub fn reset(&mut self) {
        *self = Self::with_max_ahead(self.max_ahead);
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
            if ahead > self.max_ahead {
                let confirmed = self.pending_jump.is_some_and(|p| p.checked_add(1) == Some(seq));
                if !confirmed {
                    self.pending_jump = Some(seq);
                    return Arrival::TooFarAhead;
                }
            }
            self.pending_jump = None;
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
    /// Frames dropped unanswered because they were not this session's (the sum of the five
    /// counters below; none of them is in `frames_received` or `frames_malformed`).
    pub frames_rejected: u64,
    /// Server: frames from an address or port other than the session's controller.
    pub frames_foreign: u64,
    /// Frames carrying another session id (or a Hello while a session is live elsewhere).
    pub frames_wrong_session: u64,
    /// Frames whose authentication tag is missing, unexpected or wrong (keyed links).
    pub frames_unauthenticated: u64,
    /// Frames more than the window beyond the expected sequence number (not adopted).
    pub frames_too_far_ahead: u64,
    /// Frames of another protocol version.
    pub frames_wrong_version: u64,
}

/// Why a frame was rejected (see the `frames_*` counters of [`LinkStats`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    /// From another address or port.
    Foreign,
    /// Another session.
    WrongSession,
    /// Tag missing, unexpected or wrong.
    Unauthenticated,
    /// Far ahead of the sequence window.
    TooFarAhead,
    /// Another protocol version.
    WrongVersion,
}

impl LinkStats {
    /// Count a rejected frame (saturating: the counters never wrap).
    pub fn reject(&mut self, why: Rejection) {
        let counter = match why {
            Rejection::Foreign => &mut self.frames_foreign,
            Rejection::WrongSession => &mut self.frames_wrong_session,
            Rejection::Unauthenticated => &mut self.frames_unauthenticated,
            Rejection::TooFarAhead => &mut self.frames_too_far_ahead,
            Rejection::WrongVersion => &mut self.frames_wrong_version,
        };
        *counter = counter.saturating_add(1);
        self.frames_rejected = self.frames_rejected.saturating_add(1);
    }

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
    fn no_single_frame_moves_a_limited_window_ahead() {
        // The attack that desynchronised version 1: one frame numbered 2^63 (or u64::MAX) made
        // every later command "too old". With the limit it is dropped and the stream goes on.
        let mut w = SequenceWindow::with_max_ahead(MAX_AHEAD);
        assert_eq!(w.record(1), Arrival::InOrder);
        assert_eq!(w.record(2), Arrival::InOrder);
        for rogue in [1u64 << 63, u64::MAX, 2 + MAX_AHEAD + 1] {
            assert_eq!(w.record(rogue), Arrival::TooFarAhead, "{rogue}");
            assert_eq!(w.highest(), Some(2));
        }
        assert_eq!(w.record(3), Arrival::InOrder);
        // Exactly MAX_AHEAD ahead is still a gap (MAX_AHEAD - 1 missing).
        assert_eq!(
            w.record(3 + MAX_AHEAD),
            Arrival::Gap {
                missing: MAX_AHEAD - 1
            }
        );
        // A real jump (two consecutive numbers far ahead) is adopted on the second.
        let far = 10_000;
        assert_eq!(w.record(far), Arrival::TooFarAhead);
        assert_eq!(
            w.record(far + 1),
            Arrival::Gap {
                missing: far - 3 - MAX_AHEAD
            }
        );
        assert_eq!(w.record(far + 2), Arrival::InOrder);
        // u64::MAX followed by nothing (no successor exists) can never be confirmed.
        assert_eq!(w.record(u64::MAX), Arrival::TooFarAhead);
        assert_eq!(w.record(far + 3), Arrival::InOrder);
        w.reset();
        assert_eq!(w.record(5), Arrival::InOrder);
        assert_eq!(w.record(5 + MAX_AHEAD + 1), Arrival::TooFarAhead);
    }

    #[test]
    fn rejections_count_saturating_into_their_own_counter_and_the_total() {
        let mut s = LinkStats {
            frames_foreign: u64::MAX,
            ..LinkStats::default()
        };
        s.reject(Rejection::Foreign);
        s.reject(Rejection::WrongSession);
        s.reject(Rejection::TooFarAhead);
        assert_eq!(s.frames_foreign, u64::MAX);
        assert_eq!((s.frames_wrong_session, s.frames_too_far_ahead), (1, 1));
        assert_eq!(s.frames_rejected, 3);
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
