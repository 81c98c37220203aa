//! CONDITION_DELAY: DO items held back while the vehicle flies on.
//!
//! The MAVLink mission protocol: a condition command delays the DO commands that follow
//! it until the condition is met; navigation goes on. As in ArduPilot's `AP_Mission`
//! (`advance_current_nav_cmd` / `advance_current_do_cmd`), the DO and CONDITION items
//! between two NAV items form one sequential "do stream" that runs while the vehicle
//! flies to the second NAV item:
//!
//! * A CONDITION_DELAY of t s, and every DO item after it up to the next NAV item, go into
//!   a queue instead of running; the current item moves on to that NAV item at once
//!   (`MissionCurrentChanged` for each item passed, as for instantaneous DO items), so
//!   the vehicle does not stop.
//! * The queue runs front first, at the start of each navigator tick in a running
//!   mission: a CONDITION_DELAY at the front starts its timer when it gets there and
//!   holds the rest back until t s have passed (a second CONDITION_DELAY behind it then
//!   starts its own); a DO item at the front is carried out. Each gets its
//!   `MissionItemReached` when it is met or carried out.
//! * When the next NAV item is reached (or otherwise completes, e.g. a NAV_DELAY running
//!   out) before the queue has drained, what is left is **skipped** — ArduPilot clears
//!   its running do command when the next nav command starts, and the rest of the old
//!   do stream is never run. Each skipped item still gets its `MissionItemReached`
//!   (before the NAV item's own), with a STATUSTEXT naming it as skipped, so a ground
//!   station sees every item reached, in mission order; MISSION_CURRENT never goes back.
//! * At the end of the mission (no NAV item after the condition) the queue runs out
//!   while the vehicle holds there.
//! * DO_JUMP is not queued: it decides where navigation goes, so it is taken at once
//!   (ArduPilot follows jumps when it looks for the next command).
//! * Pausing the mission pauses the queue (a running condition keeps its deadline);
//!   `set_mission`, `set_current` and a restart from item 0 empty it.

use std::collections::VecDeque;

use super::{Ctx, NavMode, Navigator, Step};
use crate::autopilot::mission::cmd;
use crate::autopilot::status::{Event, MissionState};

/// MAV_SEVERITY_NOTICE.
const NOTICE: u8 = 5;

/// The do stream behind a CONDITION_DELAY.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Deferred {
    /// Item indices in mission order; the front one runs next.
    items: VecDeque<usize>,
    /// [µs] when the CONDITION_DELAY at the front is met (set once it is at the front).
    until_us: Option<u64>,
}

impl Deferred {
    /// Forget everything queued.
    pub(super) fn clear(&mut self) {
        self.items.clear();
        self.until_us = None;
    }

    /// Something is queued (DO items after it must queue too).
    pub(super) fn pending(&self) -> bool {
        !self.items.is_empty()
    }
}

impl Navigator {
    /// The current item (a CONDITION_DELAY, or a DO item behind one) joins the queue; its
    /// `MissionItemReached` waits until it runs; the mission moves on.
    pub(super) fn defer_current(&mut self, c: &Ctx) {
        self.deferred.items.push_back(self.current);
        self.start_front_condition(c);
        self.reached_sent = true;
        self.step = Step::Next;
    }

    /// A CONDITION_DELAY that has reached the front starts its timer now.
    fn start_front_condition(&mut self, c: &Ctx) {
        let Some(&i) = self.deferred.items.front() else {
            return;
        };
        if self.deferred.until_us.is_some() {
            return;
        }
        if let Some(it) = self
            .items
            .get(i)
            .filter(|it| it.command == cmd::CONDITION_DELAY)
        {
            let delay_s = it.param(1).unwrap_or(0.0).max(0.0);
            self.deferred.until_us = Some(c.now_us.saturating_add((delay_s * 1e6) as u64));
        }
    }

    /// Run the queue as far as its front condition allows (running missions only).
    pub(super) fn run_deferred(&mut self, c: &Ctx) {
        let running = matches!(self.state, MissionState::Active | MissionState::Complete);
        if self.mode != NavMode::Mission || !running {
            return;
        }
        while let Some(&i) = self.deferred.items.front() {
            let Some(it) = self.items.get(i).cloned() else {
                self.deferred.clear();
                return;
            };
            if it.command == cmd::CONDITION_DELAY {
                self.start_front_condition(c);
                if self.deferred.until_us.is_some_and(|until| c.now_us < until) {
                    return;
                }
                self.deferred.until_us = None;
            } else {
                self.do_item(c, &it);
            }
            self.deferred.items.pop_front();
            self.pending
                .push(Event::MissionItemReached { seq: i as u16 });
            self.start_front_condition(c);
        }
    }

    /// The NAV item after the queue is done: run what is due, skip the rest (each still
    /// reported reached, before the NAV item, the DO items with a STATUSTEXT).
    pub(super) fn finish_deferred(&mut self, c: &Ctx) {
        self.run_deferred(c);
        if !self.deferred.pending() {
            return;
        }
        let nav = self.current;
        let skipped: Vec<usize> = self.deferred.items.drain(..).collect();
        self.deferred.until_us = None;
        let mut condition = None;
        for i in skipped {
            match self.items.get(i) {
                Some(it) if it.command == cmd::CONDITION_DELAY => condition = Some(i),
                Some(it) => {
                    let name = it.command_name();
                    let c = condition.map_or_else(String::new, |c| format!(" {c}"));
                    self.text(
                        NOTICE,
                        format!(
                            "{name} (item {i}) skipped: CONDITION_DELAY{c} unmet at item {nav}"
                        ),
                    );
                }
                None => {}
            }
            self.pending
                .push(Event::MissionItemReached { seq: i as u16 });
        }
    }
}
