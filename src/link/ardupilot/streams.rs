//! REQUEST_DATA_STREAM the ArduCopter way: which of the served messages each
//! MAV_DATA_STREAM group turns on (ArduCopter 4.5's `STREAM_*` lists in
//! GCS_Mavlink.cpp, restricted to the messages this vehicle sends; HIGHRES_IMU stands in
//! for RAW_IMU). At open only HEARTBEAT streams (ArduPilot sends little until asked).

use mavlink::dialects::common::MavDataStream;

use super::super::streams::Stream::{self, *};
use super::super::streams::{StreamTable, STREAMS};

/// REQUEST_DATA_STREAM's "all" here: every stream but HEARTBEAT, the ArduPilot-only
/// ones included.
const AP_ALL: [Stream; STREAMS.len() - 1] = {
    let mut out = [SysStatus; STREAMS.len() - 1];
    let mut i = 1;
    while i < STREAMS.len() {
        out[i - 1] = STREAMS[i].0;
        i += 1;
    }
    out
};

/// The streams a group request starts or stops.
pub fn group(id: MavDataStream) -> &'static [Stream] {
    match id {
        MavDataStream::MAV_DATA_STREAM_ALL => &AP_ALL,
        MavDataStream::MAV_DATA_STREAM_RAW_SENSORS => &[HighresImu],
        MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS => &[
            SysStatus,
            PowerStatus,
            MissionCurrent,
            GpsRawInt,
            NavControllerOutput,
            ExtendedSysState,
        ],
        MavDataStream::MAV_DATA_STREAM_POSITION => &[GlobalPositionInt, LocalPositionNed],
        MavDataStream::MAV_DATA_STREAM_RC_CHANNELS => &[ServoOutputRaw, RcChannels],
        MavDataStream::MAV_DATA_STREAM_RAW_CONTROLLER => &[],
        MavDataStream::MAV_DATA_STREAM_EXTRA1 => &[Attitude],
        MavDataStream::MAV_DATA_STREAM_EXTRA2 => &[VfrHud],
        MavDataStream::MAV_DATA_STREAM_EXTRA3 => {
            &[SystemTime, Vibration, BatteryStatus, HomePosition]
        }
    }
}

/// The SRn_* stream-rate parameter groups (ArduPilot's GCS_MAVLINK_Parameters), in
/// parameter order. SRn belongs to link n (SR0 = the first `--link`, which for the
/// default links is TCP 5760, ArduPilot SITL's SERIAL0).
pub const SR_GROUPS: [(&str, MavDataStream); 8] = [
    ("RAW_SENS", MavDataStream::MAV_DATA_STREAM_RAW_SENSORS),
    ("EXT_STAT", MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS),
    ("RC_CHAN", MavDataStream::MAV_DATA_STREAM_RC_CHANNELS),
    ("RAW_CTRL", MavDataStream::MAV_DATA_STREAM_RAW_CONTROLLER),
    ("POSITION", MavDataStream::MAV_DATA_STREAM_POSITION),
    ("EXTRA1", MavDataStream::MAV_DATA_STREAM_EXTRA1),
    ("EXTRA2", MavDataStream::MAV_DATA_STREAM_EXTRA2),
    ("EXTRA3", MavDataStream::MAV_DATA_STREAM_EXTRA3),
];

/// (link, group) of an SRn_* name.
pub fn sr_parse(name: &str) -> Option<(usize, usize)> {
    let rest = name.strip_prefix("SR")?;
    let (n, g) = rest.split_once('_')?;
    let chan = n.parse().ok()?;
    let group = SR_GROUPS.iter().position(|(s, _)| *s == g)?;
    Some((chan, group))
}

/// The name of SR`chan`_`group`.
pub fn sr_name(chan: usize, group: usize) -> String {
    format!("SR{chan}_{}", SR_GROUPS[group].0)
}

/// SRn_* value [Hz]: the rate of the group's first stream on that link (0 = off).
pub fn sr_value(table: &StreamTable, group: usize) -> f64 {
    let Some(first) = group_indices(group).next() else {
        return 0.0;
    };
    table
        .interval_us(first)
        .filter(|iv| *iv > 0)
        .map_or(0.0, |iv| (1e6 / iv as f64).round())
}

/// Set SRn_* to `hz` (0 = off), as REQUEST_DATA_STREAM for that group would.
pub fn sr_set(table: &mut StreamTable, group: usize, hz: f64, now_us: u64) {
    let idx: Vec<usize> = group_indices(group).collect();
    for i in idx {
        table.set_rate_hz(i, hz, now_us);
    }
}

fn group_indices(g: usize) -> impl Iterator<Item = usize> {
    group(SR_GROUPS[g].1)
        .iter()
        .filter_map(|st| STREAMS.iter().position(|s| s.0 == *st))
}
