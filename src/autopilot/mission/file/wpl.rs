//! QGC WPL 110 text, as QGroundControl, MAVProxy and Mission Planner write it:
//!
//! ```text
//! QGC WPL 110
//! INDEX CURRENT FRAME COMMAND P1 P2 P3 P4 LAT LON ALT AUTOCONTINUE
//! ```
//! fields separated by tabs (spaces accepted). Row 0 is home (altitude AMSL); the mission
//! items follow. DO_JUMP's param 1 names a row by its INDEX.

use std::fmt::Write as _;
use std::path::Path;

use super::{ErrorAt, MissionFile, MissionFileError};
use crate::autopilot::command::GeoPoint;
use crate::autopilot::mission::cmd;
use crate::autopilot::mission::item::{MissionFrame, MissionItem};
use crate::autopilot::mission::validate::{validate_item, validate_mission};

const HEADER: &str = "QGC WPL 110";
const FIELDS: [&str; 12] = [
    "index",
    "current",
    "frame",
    "command",
    "param1",
    "param2",
    "param3",
    "param4",
    "latitude",
    "longitude",
    "altitude",
    "autocontinue",
];

/// The frame enum from a MAV_FRAME number.
pub(super) fn frame_from(n: i64) -> Option<MissionFrame> {
    match n {
        0 | 5 => Some(MissionFrame::Global),
        3 | 6 => Some(MissionFrame::GlobalRelativeAlt),
        2 => Some(MissionFrame::Mission),
        _ => None,
    }
}

/// The MAV_FRAME number written for a frame.
pub(super) fn frame_number(f: MissionFrame) -> u8 {
    match f {
        MissionFrame::Global => 0,
        MissionFrame::GlobalRelativeAlt => 3,
        MissionFrame::Mission => 2,
    }
}

fn num(path: &Path, line: usize, field: &str, s: &str) -> Result<f64, MissionFileError> {
    s.parse::<f64>().map_err(|_| {
        MissionFileError::new(
            path,
            ErrorAt::Line(line),
            field,
            format!("`{s}` is not a number"),
        )
    })
}

fn int(path: &Path, line: usize, field: &str, s: &str) -> Result<i64, MissionFileError> {
    let v = num(path, line, field, s)?;
    if v.fract() != 0.0 || !v.is_finite() || v.abs() > 1e9 {
        return Err(MissionFileError::new(
            path,
            ErrorAt::Line(line),
            field,
            format!("`{s}` is not an integer"),
        ));
    }
    Ok(v as i64)
}

/// Parse WPL 110 text (errors name `path` and the 1-based line).
pub(super) fn parse(path: &Path, text: &str) -> Result<MissionFile, MissionFileError> {
    let mut lines = text.lines().enumerate();
    let header = lines.next().map(|(_, l)| l.trim()).unwrap_or("");
    if header != HEADER {
        let reason = format!("expected `{HEADER}`, found `{header}`");
        return Err(MissionFileError::new(
            path,
            ErrorAt::Line(1),
            "header",
            reason,
        ));
    }
    let mut home = None;
    let mut items = Vec::new();
    let mut numbers = Vec::new();
    let mut line_of = Vec::new();
    let mut home_index = None;
    for (i, raw) in lines {
        let line = i + 1;
        let l = raw.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = l.split_whitespace().collect();
        if f.len() != 12 {
            let reason = format!(
                "expected 12 fields (index current frame command p1 p2 p3 p4 lat lon alt autocontinue), found {}",
                f.len()
            );
            return Err(MissionFileError::new(
                path,
                ErrorAt::Line(line),
                "line",
                reason,
            ));
        }
        let index = int(path, line, FIELDS[0], f[0])?;
        if index < 0 || index > i64::from(u32::MAX) {
            return Err(MissionFileError::new(
                path,
                ErrorAt::Line(line),
                "index",
                format!("`{}` is not a row number", f[0]),
            ));
        }
        int(path, line, FIELDS[1], f[1])?;
        let frame_n = int(path, line, FIELDS[2], f[2])?;
        let command = int(path, line, FIELDS[3], f[3])?;
        let mut p = [None; 7];
        for k in 0..7 {
            let v = num(path, line, FIELDS[4 + k], f[4 + k])?;
            p[k] = if v.is_nan() { None } else { Some(v) };
        }
        let autocontinue = int(path, line, FIELDS[11], f[11])? != 0;
        if home_index.is_none() {
            // Row 0: home, altitude AMSL.
            home_index = Some(index);
            let (Some(lat_deg), Some(lon_deg), Some(alt_amsl_m)) = (p[4], p[5], p[6]) else {
                return Err(MissionFileError::new(
                    path,
                    ErrorAt::Line(line),
                    "latitude",
                    "home row needs a position",
                ));
            };
            let h = GeoPoint {
                lat_deg,
                lon_deg,
                alt_amsl_m,
            };
            let probe = MissionItem {
                frame: MissionFrame::Global,
                ..MissionItem::waypoint(lat_deg, lon_deg, alt_amsl_m)
            };
            validate_item(&probe)
                .map_err(|e| MissionFileError::from_item(path, ErrorAt::Line(line), e))?;
            home = Some(h);
            continue;
        }
        let Some(frame) = frame_from(frame_n) else {
            let reason = format!("unsupported frame {frame_n} (accepted: 0/5 global, 3/6 relative to home, 2 mission)");
            return Err(MissionFileError {
                kind: Some(crate::autopilot::mission::ItemErrorKind::UnsupportedFrame),
                ..MissionFileError::new(path, ErrorAt::Line(line), "frame", reason)
            });
        };
        let Ok(command) = u16::try_from(command) else {
            let e = MissionFileError::new(
                path,
                ErrorAt::Line(line),
                "command",
                format!("unsupported command {command}"),
            );
            return Err(MissionFileError {
                kind: Some(crate::autopilot::mission::ItemErrorKind::UnsupportedCommand),
                ..e
            });
        };
        let item = MissionItem::from_params(command, frame, p, autocontinue);
        validate_item(&item)
            .map_err(|e| MissionFileError::from_item(path, ErrorAt::Line(line), e))?;
        items.push(item);
        numbers.push(index as u32);
        line_of.push(line);
    }
    // DO_JUMP targets: INDEX column → position in `items`.
    for k in 0..items.len() {
        if items[k].command != cmd::DO_JUMP {
            continue;
        }
        let target = items[k].param(1).unwrap_or(0.0) as u32;
        let Some(pos) = numbers.iter().position(|&n| n == target) else {
            let reason = format!("DO_JUMP target {target} is not the index of a mission row");
            return Err(MissionFileError {
                kind: Some(crate::autopilot::mission::ItemErrorKind::InvalidSequence),
                ..MissionFileError::new(path, ErrorAt::Line(line_of[k]), "param1", reason)
            });
        };
        items[k].params[0] = Some(pos as f64);
    }
    if let Err((seq, e)) = validate_mission(&items) {
        let line = line_of.get(usize::from(seq)).copied().unwrap_or(1);
        return Err(MissionFileError::from_item(path, ErrorAt::Line(line), e));
    }
    Ok(MissionFile {
        home,
        items,
        numbers,
        fence: Vec::new(),
        rally: Vec::new(),
    })
}

fn field(v: Option<f64>) -> String {
    match v {
        Some(x) => format!("{x}"),
        None => "NaN".into(),
    }
}

/// Render WPL 110 text: home row 0 (0, 0, 0 when the mission has no home), items 1..=n.
pub(super) fn write(m: &MissionFile) -> String {
    let mut s = String::new();
    let h = m.home.unwrap_or(GeoPoint {
        lat_deg: 0.0,
        lon_deg: 0.0,
        alt_amsl_m: 0.0,
    });
    let _ = writeln!(s, "{HEADER}");
    let _ = writeln!(
        s,
        "0\t1\t0\t16\t0\t0\t0\t0\t{}\t{}\t{}\t1",
        h.lat_deg, h.lon_deg, h.alt_amsl_m
    );
    for (i, it) in m.items.iter().enumerate() {
        let mut p = [
            it.params[0],
            it.params[1],
            it.params[2],
            it.params[3],
            it.lat_deg,
            it.lon_deg,
            it.alt_m,
        ];
        if it.command == cmd::DO_JUMP {
            p[0] = p[0].map(|t| t + 1.0);
        }
        let _ = write!(
            s,
            "{}\t0\t{}\t{}",
            i + 1,
            frame_number(it.frame),
            it.command
        );
        for v in p {
            let _ = write!(s, "\t{}", field(v));
        }
        let _ = writeln!(s, "\t{}", u8::from(it.autocontinue));
    }
    s
}
