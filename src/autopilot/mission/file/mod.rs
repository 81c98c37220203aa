//! Mission files: QGroundControl `.plan` (JSON) and QGC WPL 110 text (`.waypoints`,
//! `.txt`, `.wpl`), read into and written from one [`MissionFile`].
//!
//! Inside, DO_JUMP's param 1 is the 0-based index of the target in `items` (the stored
//! mission, as PX4 numbers it). The files number items their own way and the readers and
//! writers convert: WPL 110 by the INDEX column (row 0 is home), `.plan` by `doJumpId`.

mod plan;
mod plan_fence;
mod wpl;

use std::fmt;
use std::path::{Path, PathBuf};

use super::item::{ItemError, ItemErrorKind, MissionItem};
use super::validate::validate_mission;
use crate::autopilot::command::GeoPoint;

/// A mission as read from (or to be written to) a file.
#[derive(Clone, Debug, PartialEq)]
pub struct MissionFile {
    /// Home / planned home position, when the file gives one (WPL row 0,
    /// `.plan` `plannedHomePosition`).
    pub home: Option<GeoPoint>,
    /// The mission items, in flight order, validated.
    pub items: Vec<MissionItem>,
    /// How the file numbers each item (same length as `items`): the INDEX column of a
    /// WPL 110 file; the 1-based position in a `.plan`'s `items` list (the items a
    /// survey ComplexItem expands to all carry that complex item's position).
    pub numbers: Vec<u32>,
    /// Fence items (mission_type FENCE: 5001-5004), from a `.plan`'s `geoFence`.
    pub fence: Vec<MissionItem>,
    /// Rally items (mission_type RALLY: 5100), from a `.plan`'s `rallyPoints`.
    pub rally: Vec<MissionItem>,
}

impl MissionFile {
    /// A file from items, numbered 1..=n as the writers number them.
    pub fn new(home: Option<GeoPoint>, items: Vec<MissionItem>) -> Self {
        let numbers = (1..=items.len() as u32).collect();
        Self {
            home,
            items,
            numbers,
            fence: Vec::new(),
            rally: Vec::new(),
        }
    }
}

/// Where in a file an error is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ErrorAt {
    /// The file as a whole (cannot be read, unknown extension, JSON structure).
    File,
    /// A 1-based line (WPL 110, and JSON syntax errors).
    Line(usize),
    /// A 1-based position in a `.plan`'s `items` list.
    Item(u32),
}

/// Why a mission file could not be read or written. Display:
/// `FILE:LINE: field `x`: reason`, `FILE: item N: field `x`: reason` or `FILE: field `x`: reason`.
#[derive(Clone, Debug, PartialEq)]
pub struct MissionFileError {
    /// The file.
    pub path: PathBuf,
    /// Where in it.
    pub at: ErrorAt,
    /// The field at fault (`header`, `command`, `latitude`, `param1`, `frame`, ...).
    pub field: String,
    /// Why, for a human ("latitude 95 outside -90..90").
    pub reason: String,
    /// The item error behind it, when it is one (maps onto MAV_MISSION_RESULT).
    pub kind: Option<ItemErrorKind>,
}

impl fmt::Display for MissionFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.path.display();
        match self.at {
            ErrorAt::File => write!(f, "{p}: ")?,
            ErrorAt::Line(l) => write!(f, "{p}:{l}: ")?,
            ErrorAt::Item(n) => write!(f, "{p}: item {n}: ")?,
        }
        write!(f, "field `{}`: {}", self.field, self.reason)
    }
}

impl std::error::Error for MissionFileError {}

impl MissionFileError {
    fn new(path: &Path, at: ErrorAt, field: &str, reason: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            at,
            field: field.to_string(),
            reason: reason.into(),
            kind: None,
        }
    }

    fn from_item(path: &Path, at: ErrorAt, e: ItemError) -> Self {
        Self {
            kind: Some(e.kind),
            ..Self::new(path, at, field_of(e.kind), e.reason)
        }
    }
}

/// The file field an item error points at.
fn field_of(kind: ItemErrorKind) -> &'static str {
    match kind {
        ItemErrorKind::UnsupportedCommand => "command",
        ItemErrorKind::UnsupportedFrame => "frame",
        ItemErrorKind::InvalidParam(1) | ItemErrorKind::InvalidSequence => "param1",
        ItemErrorKind::InvalidParam(2) => "param2",
        ItemErrorKind::InvalidParam(3) => "param3",
        ItemErrorKind::InvalidParam(4) => "param4",
        ItemErrorKind::InvalidParam(5) => "latitude",
        ItemErrorKind::InvalidParam(6) | ItemErrorKind::Geofence => "longitude",
        ItemErrorKind::InvalidParam(_) => "altitude",
    }
}

/// The two formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Plan,
    Wpl,
}

fn format_of(path: &Path) -> Result<Format, MissionFileError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("plan") => Ok(Format::Plan),
        Some("waypoints" | "txt" | "wpl" | "mission") => Ok(Format::Wpl),
        _ => Err(MissionFileError::new(
            path,
            ErrorAt::File,
            "file",
            "unknown mission format: use .plan (QGroundControl) or .waypoints/.txt (QGC WPL 110)",
        )),
    }
}

/// Read and validate a mission file; the format follows the extension (`.plan`, else WPL 110;
/// a `.txt` that starts with `{` is read as a `.plan`).
pub fn load(path: &Path) -> Result<MissionFile, MissionFileError> {
    let fmt = format_of(path)?;
    let text = std::fs::read_to_string(path).map_err(|e| {
        MissionFileError::new(path, ErrorAt::File, "file", format!("cannot read: {e}"))
    })?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let json = fmt == Format::Plan || text.trim_start().starts_with('{');
    if json {
        plan::parse(path, text)
    } else {
        wpl::parse(path, text)
    }
}

/// Parse mission text in the given format (`plan` = true for JSON), for tests and uploads.
pub fn parse(path: &Path, text: &str, plan_json: bool) -> Result<MissionFile, MissionFileError> {
    if plan_json {
        plan::parse(path, text)
    } else {
        wpl::parse(path, text)
    }
}

/// Write a mission file; the format follows the extension. Items are numbered 1..=n.
pub fn save(path: &Path, m: &MissionFile) -> Result<(), MissionFileError> {
    if let Err((seq, e)) = validate_mission(&m.items) {
        return Err(MissionFileError::from_item(
            path,
            ErrorAt::Item(u32::from(seq) + 1),
            e,
        ));
    }
    let text = match format_of(path)? {
        Format::Plan => plan::write(m),
        Format::Wpl => wpl::write(m),
    };
    std::fs::write(path, text).map_err(|e| {
        MissionFileError::new(path, ErrorAt::File, "file", format!("cannot write: {e}"))
    })
}

/// Render a mission in the format of `path`'s extension without writing it.
pub fn render(path: &Path, m: &MissionFile) -> Result<String, MissionFileError> {
    Ok(match format_of(path)? {
        Format::Plan => plan::write(m),
        Format::Wpl => wpl::write(m),
    })
}
