//! Battery failsafe (PX4 semantics): warn at `BAT_LOW_THR`, act per `COM_LOW_BAT_ACT` at
//! `BAT_CRIT_THR` (0 warn, 2 land, 3 return), land at `BAT_EMERGEN_THR`; each level is
//! announced once, as the level only gets worse during a flight.

use super::FailsafeAction;
use crate::autopilot::commander::{self, BatteryLevel};
use crate::autopilot::vehicle::{severity, Autopilot};

impl Autopilot {
    /// Check the power monitor's remaining charge against the thresholds.
    pub(crate) fn battery_failsafe(&mut self) {
        let battery = self.battery_report();
        if battery.cells == 0 {
            return; // no power monitor reading yet
        }
        let cp = self.commander_params();
        let level = commander::battery_level(
            battery.remaining,
            cp.bat_low,
            cp.bat_critical,
            cp.bat_emergency,
        );
        if level <= self.battery_level() {
            return;
        }
        self.set_battery_level(level);
        let pct = battery.remaining * 100.0;
        match level {
            BatteryLevel::Ok => {}
            BatteryLevel::Low => self.failsafe(
                FailsafeAction::Warn,
                severity::WARNING,
                &format!("Low battery: {pct:.0}% remaining"),
            ),
            BatteryLevel::Critical => {
                let action = match cp.low_bat_action {
                    3 => FailsafeAction::Return,
                    2 => FailsafeAction::Land,
                    _ => FailsafeAction::Warn,
                };
                self.failsafe(
                    action,
                    severity::CRITICAL,
                    &format!("Critical battery: {pct:.0}% remaining"),
                );
            }
            BatteryLevel::Emergency => self.failsafe(
                FailsafeAction::Land,
                severity::EMERGENCY,
                &format!("Emergency battery: {pct:.0}% remaining"),
            ),
        }
    }
}
