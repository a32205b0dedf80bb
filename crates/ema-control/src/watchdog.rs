//! The CON lane's watchdog of the MON lane (item 8 of the paper's list,
//! the CON lane's half; the MON lane's half is a monitor of its lane).
//!
//! The MON lane writes an alive counter into each frame it sends over the
//! cross-lane link, one increment per MON sample; the link's hardware
//! stamps each frame with a frame counter of its own. A frame counter that
//! stands still is a lost link, not a hung lane: the watchdog then holds.
//! A frame counter that counts while the alive counter stands still is a
//! MON lane that stopped updating its outputs: after
//! [`MonWatchdog::STALE_FRAMES`] such frames in a row the watchdog trips,
//! latched, and the CON lane engages the fail-safe mode itself (the MON
//! lane can no longer watch the actuator).

/// The watchdog's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MonWatchdog {
    last: Option<(u16, u16)>,
    stale: u16,
    tripped: bool,
}

impl MonWatchdog {
    /// Frames in a row with a standing alive counter that trip it: 5, 20 ms
    /// at the MON lane's 4 ms (one frame with the same count can be a
    /// sample the MON lane skipped; five cannot).
    pub const STALE_FRAMES: u16 = 5;

    /// One frame: its link frame counter `seq` and the MON lane's alive
    /// counter `alive`. Returns whether the watchdog has tripped (latched).
    pub fn frame(&mut self, seq: u16, alive: u16) -> bool {
        if let Some((last_seq, last_alive)) = self.last
            && seq != last_seq
        {
            if alive == last_alive {
                self.stale = self.stale.saturating_add(1);
            } else {
                self.stale = 0;
            }
        }
        self.last = Some((seq, alive));
        if self.stale >= Self::STALE_FRAMES {
            self.tripped = true;
        }
        self.tripped
    }

    /// Whether it has tripped.
    pub fn tripped(&self) -> bool {
        self.tripped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_counting_lane_never_trips_a_lost_link_holds_and_a_hung_lane_trips() {
        let mut w = MonWatchdog::default();
        for k in 0..1000u16 {
            assert!(!w.frame(k, k.wrapping_mul(7)));
        }
        // The link lost: the same frame again and again, forever.
        for _ in 0..1000 {
            assert!(!w.frame(999, 999u16.wrapping_mul(7)));
        }
        // The link back, the lane counting: fine; then the lane hangs.
        for k in 1000..1010u16 {
            assert!(!w.frame(k, k));
        }
        let trip = (1010..1100u16).position(|k| w.frame(k, 1009)).unwrap();
        assert_eq!(trip as u16 + 1, MonWatchdog::STALE_FRAMES);
        assert!(w.frame(2000, 5) && w.tripped(), "latched");
    }
}
