//! Fault injection at the link level, for tests and demonstrations: packet-loss bursts, late,
//! duplicated and corrupted frames, chosen by sequence number so every run is reproducible.
//!
//! A [`FaultPlan`] is applied by the sender: the [`crate::PlantServer`] to its measurement
//! frames, the [`crate::NetworkPlant`] to its command frames (the client cannot delay a frame
//! without breaking its own rhythm, so it ignores `delay`). The default plan injects nothing.

use std::ops::Range;

use serde::{Deserialize, Serialize};

/// What to do with the frame of a given sequence number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultAction {
    /// Send normally.
    Send,
    /// Do not send (packet loss).
    Drop,
    /// Send twice.
    Duplicate,
    /// Send after this many ns (a late frame; later frames are not held back).
    Delay(u64),
    /// Flip one payload bit after the checksum is computed (a malformed frame).
    Corrupt,
}

/// Faults by sequence number (half-open ranges). When ranges overlap, the first rule in the order
/// drop, corrupt, delay, duplicate wins.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FaultPlan {
    /// Frames not sent.
    pub drop: Vec<Range<u64>>,
    /// Frames corrupted.
    pub corrupt: Vec<Range<u64>>,
    /// Frames sent late: (sequence numbers, delay in ns).
    pub delay: Vec<(Range<u64>, u64)>,
    /// Frames sent twice.
    pub duplicate: Vec<Range<u64>>,
}

impl FaultPlan {
    /// True when the plan injects nothing.
    pub fn is_empty(&self) -> bool {
        self.drop.is_empty() && self.corrupt.is_empty() && self.delay.is_empty() && self.duplicate.is_empty()
    }

    /// The action for sequence number `seq`. No allocation.
    pub fn action(&self, seq: u64) -> FaultAction {
        if self.drop.iter().any(|r| r.contains(&seq)) {
            FaultAction::Drop
        } else if self.corrupt.iter().any(|r| r.contains(&seq)) {
            FaultAction::Corrupt
        } else if let Some((_, ns)) = self.delay.iter().find(|(r, _)| r.contains(&seq)) {
            FaultAction::Delay(*ns)
        } else if self.duplicate.iter().any(|r| r.contains(&seq)) {
            FaultAction::Duplicate
        } else {
            FaultAction::Send
        }
    }
}

/// Flip the lowest bit of the first payload byte (or of the last header byte when there is no
/// payload) so the receiver's checksum fails.
pub(crate) fn corrupt(frame: &mut [u8]) {
    let at = crate::protocol::HEADER_LEN.min(frame.len().saturating_sub(1));
    if let Some(b) = frame.get_mut(at) {
        *b ^= 1;
    }
}

#[cfg(test)]
// Fault plans are lists of sequence ranges; one range in a list is what is meant.
#[allow(clippy::single_range_in_vec_init)]
mod tests {
    use super::*;

    #[test]
    fn actions_follow_the_ranges_and_priority() {
        let plan = FaultPlan {
            drop: vec![10..13],
            corrupt: vec![12..20],
            delay: vec![(30..31, 5_000_000)],
            duplicate: vec![40..42],
        };
        assert_eq!(plan.action(9), FaultAction::Send);
        assert_eq!(plan.action(12), FaultAction::Drop);
        assert_eq!(plan.action(13), FaultAction::Corrupt);
        assert_eq!(plan.action(30), FaultAction::Delay(5_000_000));
        assert_eq!(plan.action(41), FaultAction::Duplicate);
        assert_eq!(plan.action(42), FaultAction::Send);
        assert!(FaultPlan::default().is_empty());
    }
}
