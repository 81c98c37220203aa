//! Battery failsafe (PX4 semantics, `failsafe.cpp` `fromBatteryWarningActParam`): the
//! power monitor's remaining charge against `BAT_LOW_THR`, `BAT_CRIT_THR` and
//! `BAT_EMERGEN_THR`; low only warns; critical and emergency act per `COM_LOW_BAT_ACT`:
//!
//! | COM_LOW_BAT_ACT | critical | emergency |
//! |---|---|---|
//! | 0 warning | warn | warn |
//! | 1 return (PX4's hidden legacy value) | return | return |
//! | 2 land | land | land |
//! | 3 return, then land (default here) | return | land |
//!
//! Each level is announced once when it is reached. While armed the level only gets worse
//! (PX4's battery library keeps the worst warning of a flight); disarmed, it follows the
//! reading (a fresh pack, or the simulator's drain reset). The level is reported in
//! BATTERY_STATUS.charge_state and HEARTBEAT system_status.

use super::FailsafeAction;
use crate::autopilot::commander::{self, BatteryLevel};
use crate::autopilot::vehicle::{severity, Autopilot};

/// The action for `level` under COM_LOW_BAT_ACT `act`.
pub fn battery_action(act: i64, level: BatteryLevel) -> FailsafeAction {
    match (level, act) {
        (BatteryLevel::Ok | BatteryLevel::Low, _) => FailsafeAction::Warn,
        (_, 1) => FailsafeAction::Return,
        (_, 2) => FailsafeAction::Land,
        (BatteryLevel::Critical, 3) => FailsafeAction::Return,
        (BatteryLevel::Emergency, 3) => FailsafeAction::Land,
        _ => FailsafeAction::Warn,
    }
}

impl Autopilot {
    /// Check the power monitor's remaining charge against the thresholds.
    pub(crate) fn battery_failsafe(&mut self) {
        let battery = self.battery_report();
        if !self.power_monitor_check(battery.cells > 0) {
            return; // no power monitor reading (yet, or any more)
        }
        let cp = self.commander_params();
        let level = commander::battery_level(
            battery.remaining,
            cp.bat_low,
            cp.bat_critical,
            cp.bat_emergency,
        );
        let was = self.battery_level();
        if level <= was {
            if !self.armed() && level < was {
                self.set_battery_level(level);
            }
            return;
        }
        self.set_battery_level(level);
        let pct = battery.remaining * 100.0;
        let action = battery_action(cp.low_bat_action, level);
        let warn = action == FailsafeAction::Warn;
        let reason = match level {
            BatteryLevel::Ok => return,
            BatteryLevel::Low => format!("Low battery level, return advised ({pct:.0}% remaining)"),
            BatteryLevel::Critical if warn => {
                format!("Critical battery level, land now ({pct:.0}% remaining)")
            }
            BatteryLevel::Critical => format!("Critical battery level ({pct:.0}% remaining)"),
            BatteryLevel::Emergency if warn => {
                format!("Emergency battery level, land immediately ({pct:.0}% remaining)")
            }
            BatteryLevel::Emergency => format!("Emergency battery level ({pct:.0}% remaining)"),
        };
        let sev = match level {
            BatteryLevel::Emergency => severity::EMERGENCY,
            BatteryLevel::Critical => severity::CRITICAL,
            _ => severity::WARNING,
        };
        self.failsafe(action, sev, &reason);
    }
}

impl Autopilot {
    /// PX4's battery health check (`batteryCheck.cpp`, failsafe flag `battery_unhealthy`,
    /// action Warn): a power monitor that has reported and then falls silent (no cells,
    /// e.g. MAV_CMD_INJECT_FAILURE battery OFF) → STATUSTEXT CRITICAL "Battery unhealthy: no
    /// power monitor reading", once; its readings back → INFO "Battery reading regained".
    /// SYS_STATUS shows the battery health bit off meanwhile (telemetry reads the cells).
    /// Returns whether there is a reading for the level checks.
    fn power_monitor_check(&mut self, reading: bool) -> bool {
        let was = self.monitors.power;
        self.monitors.power = match (reading, was) {
            (true, _) => PowerMonitor::Reporting,
            (false, PowerMonitor::Reporting) => PowerMonitor::Lost,
            (false, w) => w,
        };
        match (was, self.monitors.power) {
            (PowerMonitor::Reporting, PowerMonitor::Lost) => self.failsafe(
                FailsafeAction::Warn,
                severity::CRITICAL,
                "Battery unhealthy: no power monitor reading",
            ),
            (PowerMonitor::Lost, PowerMonitor::Reporting) => {
                self.text(severity::INFO, "Battery reading regained".into())
            }
            _ => {}
        }
        reading
    }
}

/// The power monitor as the battery check has seen it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PowerMonitor {
    /// No reading yet since boot.
    #[default]
    NotYet,
    /// Reading.
    Reporting,
    /// It reported, then stopped.
    Lost,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn com_low_bat_act_table_is_px4s() {
        use BatteryLevel::*;
        use FailsafeAction::*;
        for act in 0..=3 {
            assert_eq!(battery_action(act, Low), Warn);
        }
        assert_eq!(battery_action(0, Critical), Warn);
        assert_eq!(battery_action(0, Emergency), Warn);
        assert_eq!(battery_action(1, Critical), Return);
        assert_eq!(battery_action(1, Emergency), Return);
        assert_eq!(battery_action(2, Critical), Land);
        assert_eq!(battery_action(2, Emergency), Land);
        assert_eq!(battery_action(3, Critical), Return);
        assert_eq!(battery_action(3, Emergency), Land);
    }
}
