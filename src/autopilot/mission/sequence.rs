//! How the mission's item order unfolds: DO_JUMP with repeat counts, shared by the
//! navigator and by the file summary (distance and time).

use super::cmd;
use super::item::MissionItem;

/// What a DO_JUMP does when it is reached.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Jump {
    /// Jump to this 0-based item.
    To(usize),
    /// The repeat count is used up: carry on with the next item.
    Done,
}

/// Per-DO_JUMP counters of jumps already taken (PX4/MAVLink semantics: a DO_JUMP with
/// repeat count N jumps N times, so the jumped-over stretch is flown N + 1 times in all;
/// -1 repeats forever).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct JumpCounters {
    taken: Vec<u32>,
}

impl JumpCounters {
    /// Counters for a mission of `n` items, all zero.
    pub fn new(n: usize) -> Self {
        Self { taken: vec![0; n] }
    }

    /// Reset every counter to zero.
    pub fn reset(&mut self) {
        self.taken.iter_mut().for_each(|t| *t = 0);
    }

    /// The DO_JUMP at `index` is reached: decide and count. Non-jump items give `Done`.
    pub fn reach(&mut self, items: &[MissionItem], index: usize) -> Jump {
        let Some(it) = items.get(index).filter(|it| it.command == cmd::DO_JUMP) else {
            return Jump::Done;
        };
        let target = it.param(1).unwrap_or(0.0) as usize;
        let repeat = it.param(2).unwrap_or(0.0);
        let Some(taken) = self.taken.get_mut(index) else {
            return Jump::Done;
        };
        if target >= items.len() {
            return Jump::Done;
        }
        if repeat < 0.0 || f64::from(*taken) < repeat {
            *taken = taken.saturating_add(1);
            Jump::To(target)
        } else {
            Jump::Done
        }
    }

    /// Jumps already taken by the DO_JUMP at `index`.
    pub fn taken(&self, index: usize) -> u32 {
        self.taken.get(index).copied().unwrap_or(0)
    }
}

/// True when the DO_JUMP at `index` repeats forever (repeat count -1).
pub fn repeats_forever(items: &[MissionItem], index: usize) -> bool {
    items
        .get(index)
        .is_some_and(|it| it.command == cmd::DO_JUMP && it.param(2).unwrap_or(0.0) < 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::mission::MissionFrame;

    fn jump(target: f64, repeat: f64) -> MissionItem {
        MissionItem {
            command: cmd::DO_JUMP,
            frame: MissionFrame::Mission,
            params: [Some(target), Some(repeat), None, None],
            lat_deg: None,
            lon_deg: None,
            alt_m: None,
            autocontinue: true,
        }
    }

    #[test]
    fn repeat_count_n_jumps_n_times() {
        let items = vec![MissionItem::waypoint(1.0, 1.0, 1.0), jump(0.0, 2.0)];
        let mut c = JumpCounters::new(2);
        assert_eq!(c.reach(&items, 1), Jump::To(0));
        assert_eq!(c.reach(&items, 1), Jump::To(0));
        assert_eq!(c.reach(&items, 1), Jump::Done);
        assert_eq!(c.taken(1), 2);
        c.reset();
        assert_eq!(c.reach(&items, 1), Jump::To(0));
        assert_eq!(c.reach(&items, 0), Jump::Done);
        let forever = vec![MissionItem::waypoint(1.0, 1.0, 1.0), jump(0.0, -1.0)];
        let mut c = JumpCounters::new(2);
        assert!((0..100).all(|_| c.reach(&forever, 1) == Jump::To(0)));
        assert!(repeats_forever(&forever, 1));
    }
}
