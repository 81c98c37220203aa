//! QGroundControl `.plan` files (JSON): `mission.items` of `SimpleItem`s (`command`,
//! `frame`, `params` [7, `null` = not set], `autoContinue`, `doJumpId`) and
//! `mission.plannedHomePosition` [lat, lon, alt AMSL]. A `ComplexItem` (survey, corridor
//! scan, structure scan) is read from the waypoints QGroundControl stores inside it
//! (`TransectStyleComplexItem.Items`); one without them is refused. DO_JUMP's param 1 names
//! its target by `doJumpId`.

use std::path::Path;

use serde_json::{json, Map, Value};

use super::plan_fence;
use super::wpl::{frame_from, frame_number};
use super::{ErrorAt, MissionFile, MissionFileError};
use crate::autopilot::command::GeoPoint;
use crate::autopilot::mission::cmd;
use crate::autopilot::mission::item::{ItemErrorKind, MissionFrame, MissionItem};
use crate::autopilot::mission::validate::{validate_item, validate_mission};

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

struct Ctx<'a> {
    path: &'a Path,
}

impl Ctx<'_> {
    fn err(&self, at: ErrorAt, field: &str, reason: impl Into<String>) -> MissionFileError {
        MissionFileError::new(self.path, at, field, reason)
    }

    fn int(
        &self,
        at: &ErrorAt,
        o: &Map<String, Value>,
        field: &str,
    ) -> Result<i64, MissionFileError> {
        match o.get(field) {
            Some(v) => v.as_i64().ok_or_else(|| {
                self.err(
                    at.clone(),
                    field,
                    format!("expected an integer, found {}", kind_of(v)),
                )
            }),
            None => Err(self.err(at.clone(), field, "missing")),
        }
    }

    /// One SimpleItem → (item, doJumpId).
    fn simple(
        &self,
        at: &ErrorAt,
        o: &Map<String, Value>,
    ) -> Result<(MissionItem, Option<i64>), MissionFileError> {
        let command = self.int(at, o, "command")?;
        let frame_n = self.int(at, o, "frame")?;
        let params = match o.get("params") {
            Some(Value::Array(a)) if a.len() == 7 => a,
            Some(Value::Array(a)) => {
                return Err(self.err(
                    at.clone(),
                    "params",
                    format!("expected 7 values, found {}", a.len()),
                ))
            }
            Some(v) => {
                return Err(self.err(
                    at.clone(),
                    "params",
                    format!("expected an array, found {}", kind_of(v)),
                ))
            }
            None => return Err(self.err(at.clone(), "params", "missing")),
        };
        let mut p = [None; 7];
        for (k, v) in params.iter().enumerate() {
            p[k] = match v {
                Value::Null => None,
                Value::Number(n) => n.as_f64(),
                other => {
                    let reason = format!(
                        "params[{k}]: expected a number or null, found {}",
                        kind_of(other)
                    );
                    return Err(self.err(at.clone(), "params", reason));
                }
            };
        }
        let autocontinue = match o.get("autoContinue") {
            None => true,
            Some(Value::Bool(b)) => *b,
            Some(v) => {
                return Err(self.err(
                    at.clone(),
                    "autoContinue",
                    format!("expected a boolean, found {}", kind_of(v)),
                ))
            }
        };
        let jump_id = o.get("doJumpId").and_then(Value::as_i64);
        let Some(frame) = frame_from(frame_n) else {
            let reason = format!("unsupported frame {frame_n} (accepted: 0/5 global, 3/6 relative to home, 2 mission)");
            return Err(MissionFileError {
                kind: Some(ItemErrorKind::UnsupportedFrame),
                ..self.err(at.clone(), "frame", reason)
            });
        };
        let Ok(command) = u16::try_from(command) else {
            let e = self.err(
                at.clone(),
                "command",
                format!("unsupported command {command}"),
            );
            return Err(MissionFileError {
                kind: Some(ItemErrorKind::UnsupportedCommand),
                ..e
            });
        };
        let item = MissionItem::from_params(command, frame, p, autocontinue);
        validate_item(&item).map_err(|e| MissionFileError::from_item(self.path, at.clone(), e))?;
        Ok((item, jump_id))
    }
}

/// Parse `.plan` JSON (errors name `path` and the 1-based item position).
pub(super) fn parse(path: &Path, text: &str) -> Result<MissionFile, MissionFileError> {
    let c = Ctx { path };
    let root: Value = serde_json::from_str(text).map_err(|e| {
        c.err(
            ErrorAt::Line(e.line()),
            "json",
            format!("not valid JSON: {e}"),
        )
    })?;
    let Some(root) = root.as_object() else {
        return Err(c.err(
            ErrorAt::File,
            "json",
            format!("expected an object, found {}", kind_of(&root)),
        ));
    };
    match root.get("fileType") {
        Some(Value::String(s)) if s == "Plan" => {}
        Some(v) => {
            return Err(c.err(
                ErrorAt::File,
                "fileType",
                format!("expected \"Plan\", found {v}"),
            ))
        }
        None => {
            return Err(c.err(
                ErrorAt::File,
                "fileType",
                "missing (not a QGroundControl plan)",
            ))
        }
    }
    let Some(mission) = root.get("mission").and_then(Value::as_object) else {
        return Err(c.err(ErrorAt::File, "mission", "missing or not an object"));
    };
    let home = match mission.get("plannedHomePosition") {
        None | Some(Value::Null) => None,
        Some(Value::Array(a)) if a.len() == 3 && a.iter().all(Value::is_number) => {
            let v: Vec<f64> = a.iter().filter_map(Value::as_f64).collect();
            let h = GeoPoint {
                lat_deg: v[0],
                lon_deg: v[1],
                alt_amsl_m: v[2],
            };
            let probe = MissionItem {
                frame: MissionFrame::Global,
                ..MissionItem::waypoint(v[0], v[1], v[2])
            };
            validate_item(&probe).map_err(|e| {
                MissionFileError::from_item(path, ErrorAt::File, e)
                    .with_field("plannedHomePosition")
            })?;
            Some(h)
        }
        Some(v) => {
            let reason = format!("expected [lat, lon, alt], found {v}");
            return Err(c.err(ErrorAt::File, "plannedHomePosition", reason));
        }
    };
    let Some(list) = mission.get("items").and_then(Value::as_array) else {
        return Err(c.err(ErrorAt::File, "items", "missing or not an array"));
    };
    let mut items = Vec::new();
    let mut numbers = Vec::new();
    let mut jump_ids = Vec::new();
    for (k, v) in list.iter().enumerate() {
        let number = k as u32 + 1;
        let at = ErrorAt::Item(number);
        let Some(o) = v.as_object() else {
            return Err(c.err(
                at,
                "item",
                format!("expected an object, found {}", kind_of(v)),
            ));
        };
        match o.get("type").and_then(Value::as_str) {
            Some("SimpleItem") => {
                let (it, id) = c.simple(&at, o)?;
                items.push(it);
                numbers.push(number);
                jump_ids.push(id.unwrap_or(i64::from(number)));
            }
            Some("ComplexItem") => {
                let ty = o
                    .get("complexItemType")
                    .and_then(Value::as_str)
                    .unwrap_or("?")
                    .to_string();
                let inner = o
                    .get("TransectStyleComplexItem")
                    .and_then(|t| t.get("Items"))
                    .and_then(Value::as_array);
                let Some(inner) = inner else {
                    let reason = format!(
                        "complex item `{ty}` without stored waypoints is not supported; \
                         open and save it in QGroundControl, or convert it to waypoints"
                    );
                    return Err(c.err(at, "complexItemType", reason));
                };
                for w in inner {
                    let Some(wo) = w.as_object() else {
                        return Err(c.err(
                            at,
                            "Items",
                            format!("expected an object, found {}", kind_of(w)),
                        ));
                    };
                    let (it, id) = c.simple(&at, wo)?;
                    items.push(it);
                    numbers.push(number);
                    jump_ids.push(id.unwrap_or(-1));
                }
            }
            Some(t) => return Err(c.err(at, "type", format!("unknown item type `{t}`"))),
            None => return Err(c.err(at, "type", "missing")),
        }
    }
    // DO_JUMP targets: doJumpId → position in `items`.
    for k in 0..items.len() {
        if items[k].command != cmd::DO_JUMP {
            continue;
        }
        let target = items[k].param(1).unwrap_or(0.0) as i64;
        let Some(pos) = jump_ids.iter().position(|&id| id == target) else {
            let reason = format!("DO_JUMP target {target} is no item's doJumpId");
            let e = c.err(ErrorAt::Item(numbers[k]), "param1", reason);
            return Err(MissionFileError {
                kind: Some(ItemErrorKind::InvalidSequence),
                ..e
            });
        };
        items[k].params[0] = Some(pos as f64);
    }
    if let Err((seq, e)) = validate_mission(&items) {
        let n = numbers.get(usize::from(seq)).copied().unwrap_or(1);
        return Err(MissionFileError::from_item(path, ErrorAt::Item(n), e));
    }
    let root = Value::Object(root.clone());
    let fence = plan_fence::parse_fence(path, &root)?;
    let rally = plan_fence::parse_rally(path, &root)?;
    // The mission must stay inside the file's own fence, as an upload must.
    let f = crate::autopilot::mission::fence::Fence::from_items(&fence).unwrap_or_default();
    if let Err((seq, e)) = crate::autopilot::mission::fence::check_mission(&f, &items) {
        let n = numbers.get(usize::from(seq)).copied().unwrap_or(1);
        return Err(MissionFileError::from_item(path, ErrorAt::Item(n), e));
    }
    Ok(MissionFile {
        home,
        items,
        numbers,
        fence,
        rally,
    })
}

impl MissionFileError {
    fn with_field(mut self, field: &str) -> Self {
        self.field = field.to_string();
        self
    }
}

fn opt(v: Option<f64>) -> Value {
    v.map_or(Value::Null, |x| json!(x))
}

/// Render `.plan` JSON; items get doJumpId 1..=n.
pub(super) fn write(m: &MissionFile) -> String {
    let items: Vec<Value> = m
        .items
        .iter()
        .enumerate()
        .map(|(i, it)| {
            let mut p1 = it.params[0];
            if it.command == cmd::DO_JUMP {
                p1 = p1.map(|t| t + 1.0);
            }
            let params = [
                p1,
                it.params[1],
                it.params[2],
                it.params[3],
                it.lat_deg,
                it.lon_deg,
                it.alt_m,
            ];
            let mut o = json!({
                "type": "SimpleItem",
                "autoContinue": it.autocontinue,
                "command": it.command,
                "doJumpId": i + 1,
                "frame": frame_number(it.frame),
                "params": params.iter().map(|v| opt(*v)).collect::<Vec<_>>(),
            });
            if it.frame != MissionFrame::Mission {
                if let (Some(map), Some(alt)) = (o.as_object_mut(), it.param(7)) {
                    let mode = if it.frame == MissionFrame::Global {
                        2
                    } else {
                        1
                    };
                    map.insert("Altitude".into(), json!(alt));
                    map.insert("AltitudeMode".into(), json!(mode));
                    map.insert("AMSLAltAboveTerrain".into(), Value::Null);
                }
            }
            o
        })
        .collect();
    let home = m
        .home
        .map(|h| json!([h.lat_deg, h.lon_deg, h.alt_amsl_m]))
        .unwrap_or(Value::Null);
    let doc = json!({
        "fileType": "Plan",
        "version": 1,
        "groundStation": "quadsitl",
        "geoFence": plan_fence::write_fence(&m.fence),
        "rallyPoints": plan_fence::write_rally(&m.rally),
        "mission": {
            "version": 2,
            "firmwareType": 12,
            "vehicleType": 2,
            "cruiseSpeed": 10,
            "hoverSpeed": 10,
            "globalPlanAltitudeMode": 1,
            "plannedHomePosition": home,
            "items": items,
        },
    });
    let mut s = serde_json::to_string_pretty(&doc).unwrap_or_default();
    s.push('\n');
    s
}
