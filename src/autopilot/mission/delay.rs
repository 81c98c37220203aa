//! MAV_CMD_NAV_DELAY's two forms, and the UTC time-of-day arithmetic of the second.
//!
//! common.xml: param 1 "Delay (-1 to enable time-of-day fields)" [s], param 2 "hour (24h
//! format, UTC, -1 to ignore)", param 3 "minute (24h format, UTC, -1 to ignore)", param 4
//! "second (24h format, UTC)". UTC here is UNIX time, which has no leap seconds: every day
//! is 86 400 s long and the time of day is the UNIX time modulo 86 400 s.

/// [µs] one UTC day.
const DAY_US: u64 = 86_400_000_000;

/// What a NAV_DELAY waits for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NavDelay {
    /// Param 1 ≥ 0: this many seconds [s] from when the item begins.
    For { delay_s: f64 },
    /// Param 1 = -1: the next UTC instant whose set fields match.
    Until(TimeOfDay),
}

/// A UTC time of day with optional hour and minute: the instants it matches are every
/// whole second whose set fields are equal to the time of day's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TimeOfDay {
    /// 0..=23, `None` = any hour.
    pub hour: Option<u8>,
    /// 0..=59, `None` = any minute.
    pub minute: Option<u8>,
    /// 0..=59.
    pub second: u8,
}

/// (hour, minute, second) of the UTC instant `utc_us` [µs since the UNIX epoch].
pub fn utc_hms(utc_us: u64) -> (u8, u8, u8) {
    let s = (utc_us % DAY_US) / 1_000_000;
    ((s / 3600) as u8, (s / 60 % 60) as u8, (s % 60) as u8)
}

impl TimeOfDay {
    /// [µs] from `utc_us` [µs since the UNIX epoch] to the first matching instant at or
    /// after it (0 when `utc_us` is one): the smallest wait over every candidate time of
    /// day (each hour when the hour is ignored, each minute when the minute is), taken
    /// modulo one day — so "hour ignored, 14:00" is the next time minute 14 second 0
    /// comes round, and 23:59:50 → 00:00:05 waits 15 s across midnight.
    pub fn wait_us(&self, utc_us: u64) -> u64 {
        let now = utc_us % DAY_US;
        let hours = self.hour.map_or(0..=23, |h| h..=h);
        let mut best = DAY_US;
        for h in hours {
            let minutes = self.minute.map_or(0..=59, |m| m..=m);
            for m in minutes {
                let target =
                    ((u64::from(h) * 60 + u64::from(m)) * 60 + u64::from(self.second)) * 1_000_000;
                best = best.min((target + DAY_US - now) % DAY_US);
            }
        }
        best
    }
}

impl std::fmt::Display for TimeOfDay {
    /// `14:30:05 UTC`, `**:30:05 UTC` (any hour), `**:**:05 UTC` (any hour and minute).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let two = |v: Option<u8>| v.map_or_else(|| "**".to_string(), |x| format!("{x:02}"));
        write!(
            f,
            "{}:{}:{:02} UTC",
            two(self.hour),
            two(self.minute),
            self.second
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [µs] UNIX time of 2023-11-14 at `h:m:s` UTC (1 699 920 000 s is that day's midnight).
    fn at(h: u64, m: u64, s: u64) -> u64 {
        (1_699_920_000 + h * 3600 + m * 60 + s) * 1_000_000
    }

    fn tod(hour: Option<u8>, minute: Option<u8>, second: u8) -> TimeOfDay {
        TimeOfDay {
            hour,
            minute,
            second,
        }
    }

    #[test]
    fn hms_of_a_unix_time() {
        assert_eq!(utc_hms(1_700_000_000_000_000), (22, 13, 20));
        assert_eq!(utc_hms(at(23, 59, 59) + 999_999), (23, 59, 59));
        assert_eq!(utc_hms(at(24, 0, 0)), (0, 0, 0));
    }

    #[test]
    fn hour_ignored_waits_for_the_next_minute_and_second_of_any_hour() {
        let t = tod(None, Some(14), 0);
        // 22:13:20 → 22:14:00 this hour.
        assert_eq!(t.wait_us(at(22, 13, 20)), 40_000_000);
        // 22:14:30 is past it: 23:14:00.
        assert_eq!(t.wait_us(at(22, 14, 30)), 3_570_000_000);
        // 23:50:00 → 00:14:00, the next hour being the next day's first.
        assert_eq!(t.wait_us(at(23, 50, 0)), 24 * 60 * 1_000_000);
        // Exactly on it: no wait; 1 µs after it: a full hour less 1 µs.
        assert_eq!(t.wait_us(at(22, 14, 0)), 0);
        assert_eq!(t.wait_us(at(22, 14, 0) + 1), 3_600_000_000 - 1);
    }

    #[test]
    fn hour_and_minute_ignored_waits_for_the_second_of_any_minute() {
        let t = tod(None, None, 30);
        assert_eq!(t.wait_us(at(10, 0, 10) + 500_000), 19_500_000);
        assert_eq!(t.wait_us(at(10, 0, 45)), 45_000_000);
        assert_eq!(t.wait_us(at(23, 59, 45)), 45_000_000);
    }

    #[test]
    fn hour_set_waits_up_to_a_day_and_wraps_past_midnight() {
        // 23:59:50 → 00:00:05 the next day: 15 s.
        assert_eq!(tod(Some(0), Some(0), 5).wait_us(at(23, 59, 50)), 15_000_000);
        // 10:00:00 → 09:00:00 tomorrow: 23 h.
        assert_eq!(
            tod(Some(9), Some(0), 0).wait_us(at(10, 0, 0)),
            23 * 3_600_000_000
        );
        // 06:00:00 → 09:00:00 today: 3 h.
        assert_eq!(
            tod(Some(9), Some(0), 0).wait_us(at(6, 0, 0)),
            3 * 3_600_000_000
        );
        // Hour set, minute ignored: within that hour the next minute with second 0, else
        // the hour's first minute.
        let t = tod(Some(14), None, 0);
        assert_eq!(t.wait_us(at(14, 20, 30)), 30_000_000);
        assert_eq!(t.wait_us(at(13, 59, 59)), 1_000_000);
        assert_eq!(t.wait_us(at(15, 0, 0)), 23 * 3_600_000_000);
    }

    #[test]
    fn displays_ignored_fields_as_stars() {
        assert_eq!(tod(Some(7), Some(5), 9).to_string(), "07:05:09 UTC");
        assert_eq!(tod(None, Some(30), 0).to_string(), "**:30:00 UTC");
        assert_eq!(tod(None, None, 59).to_string(), "**:**:59 UTC");
    }
}
