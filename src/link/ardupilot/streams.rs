//! REQUEST_DATA_STREAM the ArduCopter way: which of the served messages each
//! MAV_DATA_STREAM group turns on (ArduCopter 4.5's `STREAM_*` lists in
//! GCS_Mavlink.cpp, restricted to the messages this vehicle sends; HIGHRES_IMU stands in
//! for RAW_IMU). At open only HEARTBEAT streams (ArduPilot sends little until asked).

use mavlink::dialects::common::MavDataStream;

use super::super::streams::Stream::{self, *};

/// The streams a group request starts or stops.
pub fn group(id: MavDataStream) -> &'static [Stream] {
    match id {
        MavDataStream::MAV_DATA_STREAM_ALL => &super::super::streams::ALL_DATA_STREAMS,
        MavDataStream::MAV_DATA_STREAM_RAW_SENSORS => &[HighresImu],
        MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS => {
            &[SysStatus, MissionCurrent, GpsRawInt, ExtendedSysState]
        }
        MavDataStream::MAV_DATA_STREAM_POSITION => &[GlobalPositionInt, LocalPositionNed],
        MavDataStream::MAV_DATA_STREAM_RC_CHANNELS => &[ServoOutputRaw],
        MavDataStream::MAV_DATA_STREAM_RAW_CONTROLLER => &[],
        MavDataStream::MAV_DATA_STREAM_EXTRA1 => &[Attitude],
        MavDataStream::MAV_DATA_STREAM_EXTRA2 => &[VfrHud],
        MavDataStream::MAV_DATA_STREAM_EXTRA3 => &[SystemTime, BatteryStatus, HomePosition],
    }
}
