//! The `geoFence` and `rallyPoints` sections of a QGroundControl `.plan`, as QGC writes
//! them (geoFence version 2, rallyPoints version 2):
//!
//! ```json
//! "geoFence": {
//!   "circles":  [ { "circle": { "center": [lat, lon], "radius": 50 }, "inclusion": true, "version": 1 } ],
//!   "polygons": [ { "polygon": [[lat, lon], ...], "inclusion": true, "version": 1 } ],
//!   "version": 2 },
//! "rallyPoints": { "points": [[lat, lon, alt_rel_m], ...], "version": 2 }
//! ```
//!
//! They become the FENCE and RALLY items the wire carries (polygons first, then circles,
//! as QGC uploads them), checked as an upload is; errors name the field path.

use serde_json::{json, Value};

use super::{ErrorAt, MissionFileError};
use crate::autopilot::mission::fence::{self, Area, Fence};
use crate::autopilot::mission::item::{MissionFrame, MissionItem};
use crate::autopilot::mission::rally;
use std::path::Path;

fn err(path: &Path, field: &str, reason: impl Into<String>) -> MissionFileError {
    MissionFileError::new(path, ErrorAt::File, field, reason)
}

fn fence_item(command: u16, p1: f64, lat: f64, lon: f64) -> MissionItem {
    MissionItem::from_params(
        command,
        MissionFrame::Global,
        [Some(p1), None, None, None, Some(lat), Some(lon), Some(0.0)],
        true,
    )
}

/// A `[lat, lon]` (or longer) array of numbers.
fn point(path: &Path, field: &str, v: &Value, n: usize) -> Result<Vec<f64>, MissionFileError> {
    match v.as_array() {
        Some(a) if a.len() == n && a.iter().all(Value::is_number) => {
            Ok(a.iter().filter_map(Value::as_f64).collect())
        }
        _ => Err(err(
            path,
            field,
            format!("expected [{}] numbers, found {v}", n),
        )),
    }
}

fn inclusion(path: &Path, field: &str, o: &Value) -> Result<bool, MissionFileError> {
    match o.get("inclusion") {
        None => Ok(true),
        Some(Value::Bool(b)) => Ok(*b),
        Some(v) => Err(err(
            path,
            &format!("{field}.inclusion"),
            format!("expected a boolean, found {v}"),
        )),
    }
}

/// The fence items of `root["geoFence"]` (none when absent).
pub(super) fn parse_fence(path: &Path, root: &Value) -> Result<Vec<MissionItem>, MissionFileError> {
    let Some(gf) = root.get("geoFence").filter(|v| !v.is_null()) else {
        return Ok(Vec::new());
    };
    if !gf.is_object() {
        return Err(err(path, "geoFence", "expected an object"));
    }
    let list = |key: &str| -> Result<Vec<Value>, MissionFileError> {
        match gf.get(key) {
            None | Some(Value::Null) => Ok(Vec::new()),
            Some(Value::Array(a)) => Ok(a.clone()),
            Some(v) => Err(err(
                path,
                &format!("geoFence.{key}"),
                format!("expected an array, found {v}"),
            )),
        }
    };
    let mut items = Vec::new();
    for (k, p) in list("polygons")?.iter().enumerate() {
        let field = format!("geoFence.polygons[{k}]");
        let inc = inclusion(path, &field, p)?;
        let Some(vs) = p.get("polygon").and_then(Value::as_array) else {
            return Err(err(
                path,
                &format!("{field}.polygon"),
                "missing or not an array",
            ));
        };
        if vs.len() < 3 {
            return Err(err(
                path,
                &format!("{field}.polygon"),
                format!("{} vertices, a polygon needs at least 3", vs.len()),
            ));
        }
        let cmd = if inc {
            fence::POLYGON_INCLUSION
        } else {
            fence::POLYGON_EXCLUSION
        };
        for (j, v) in vs.iter().enumerate() {
            let ll = point(path, &format!("{field}.polygon[{j}]"), v, 2)?;
            items.push(fence_item(cmd, vs.len() as f64, ll[0], ll[1]));
        }
    }
    for (k, c) in list("circles")?.iter().enumerate() {
        let field = format!("geoFence.circles[{k}]");
        let inc = inclusion(path, &field, c)?;
        let Some(circle) = c.get("circle") else {
            return Err(err(path, &format!("{field}.circle"), "missing"));
        };
        let ll = point(
            path,
            &format!("{field}.circle.center"),
            circle.get("center").unwrap_or(&Value::Null),
            2,
        )?;
        let Some(r) = circle.get("radius").and_then(Value::as_f64) else {
            return Err(err(
                path,
                &format!("{field}.circle.radius"),
                "missing or not a number",
            ));
        };
        let cmd = if inc {
            fence::CIRCLE_INCLUSION
        } else {
            fence::CIRCLE_EXCLUSION
        };
        items.push(fence_item(cmd, r, ll[0], ll[1]));
    }
    if let Err((seq, e)) = Fence::from_items(&items) {
        return Err(err(path, "geoFence", format!("fence item {seq}: {e}")));
    }
    Ok(items)
}

/// The rally items of `root["rallyPoints"]` (none when absent); altitudes relative to home.
pub(super) fn parse_rally(path: &Path, root: &Value) -> Result<Vec<MissionItem>, MissionFileError> {
    let Some(rp) = root.get("rallyPoints").filter(|v| !v.is_null()) else {
        return Ok(Vec::new());
    };
    let pts = match rp.get("points") {
        None | Some(Value::Null) => return Ok(Vec::new()),
        Some(Value::Array(a)) => a,
        Some(v) => {
            return Err(err(
                path,
                "rallyPoints.points",
                format!("expected an array, found {v}"),
            ))
        }
    };
    let mut items = Vec::new();
    for (k, p) in pts.iter().enumerate() {
        let field = format!("rallyPoints.points[{k}]");
        let v = point(path, &field, p, 3)?;
        let it = MissionItem::from_params(
            rally::RALLY_POINT,
            MissionFrame::GlobalRelativeAlt,
            [None, None, None, None, Some(v[0]), Some(v[1]), Some(v[2])],
            true,
        );
        rally::validate_item(&it).map_err(|e| err(path, &field, e.reason))?;
        items.push(it);
    }
    if let Err((_, e)) = rally::validate(&items) {
        return Err(err(path, "rallyPoints.points", e.reason));
    }
    Ok(items)
}

/// The `geoFence` section for fence items (already valid).
pub(super) fn write_fence(items: &[MissionItem]) -> Value {
    let mut polygons = Vec::new();
    let mut circles = Vec::new();
    if let Ok(f) = Fence::from_items(items) {
        for a in f.areas() {
            match a {
                Area::Polygon {
                    inclusion,
                    vertices,
                } => polygons.push(json!({
                    "inclusion": inclusion,
                    "polygon": vertices.iter().map(|v| json!([v.0, v.1])).collect::<Vec<_>>(),
                    "version": 1,
                })),
                Area::Circle {
                    inclusion,
                    center,
                    radius_m,
                } => circles.push(json!({
                    "circle": { "center": [center.0, center.1], "radius": radius_m },
                    "inclusion": inclusion,
                    "version": 1,
                })),
            }
        }
    }
    json!({ "circles": circles, "polygons": polygons, "version": 2 })
}

/// The `rallyPoints` section for rally items.
pub(super) fn write_rally(items: &[MissionItem]) -> Value {
    let points: Vec<Value> = items
        .iter()
        .map(|it| {
            json!([
                it.lat_deg.unwrap_or(0.0),
                it.lon_deg.unwrap_or(0.0),
                it.alt_m.unwrap_or(0.0)
            ])
        })
        .collect();
    json!({ "points": points, "version": 2 })
}

#[cfg(test)]
mod tests {
    use super::super::parse;
    use std::path::Path;

    fn plan(extra: &str) -> String {
        format!(
            r#"{{"fileType": "Plan", {extra}
              "mission": {{"items": [
                {{"type": "SimpleItem", "command": 16, "frame": 3, "autoContinue": true,
                  "params": [0, 0, 0, null, 47.0005, 8.0, 10]}}]}}}}"#
        )
    }

    const FENCE: &str = r#""geoFence": {"version": 2,
        "polygons": [{"inclusion": true, "version": 1,
                      "polygon": [[46.999, 7.999], [46.999, 8.001], [47.001, 8.001], [47.001, 7.999]]}],
        "circles": [{"inclusion": false, "version": 1,
                     "circle": {"center": [46.9995, 7.9995], "radius": 20}}]},
        "rallyPoints": {"version": 2, "points": [[47.0008, 8.0008, 15]]},"#;

    #[test]
    fn geofence_and_rally_points_are_read_and_written_back() {
        let p = Path::new("t.plan");
        let m = parse(p, &plan(FENCE), true).unwrap();
        assert_eq!(m.fence.len(), 5);
        assert!(m.fence[..4]
            .iter()
            .all(|i| i.command == 5001 && i.params[0] == Some(4.0)));
        assert_eq!(
            (m.fence[4].command, m.fence[4].params[0]),
            (5004, Some(20.0))
        );
        assert_eq!(m.rally.len(), 1);
        assert_eq!(
            (m.rally[0].command, m.rally[0].lat_deg, m.rally[0].alt_m),
            (5100, Some(47.0008), Some(15.0))
        );
        // Round trip through the writer.
        let text = super::super::render(Path::new("t.plan"), &m).unwrap();
        let again = parse(p, &text, true).unwrap();
        assert_eq!((again.fence, again.rally), (m.fence, m.rally));
        // No sections: none.
        let bare = parse(p, &plan(""), true).unwrap();
        assert!(bare.fence.is_empty() && bare.rally.is_empty());
    }

    #[test]
    fn errors_name_the_field() {
        let p = Path::new("t.plan");
        let two = r#""geoFence": {"polygons": [{"polygon": [[47, 8], [47.001, 8]]}]},"#;
        let e = parse(p, &plan(two), true).unwrap_err().to_string();
        assert!(
            e.contains("geoFence.polygons[0].polygon") && e.contains("at least 3"),
            "{e}"
        );
        let bad_r = r#""geoFence": {"circles": [{"circle": {"center": [47, 8], "radius": -5}}]},"#;
        let e = parse(p, &plan(bad_r), true).unwrap_err().to_string();
        assert!(e.contains("geoFence") && e.contains("radius"), "{e}");
        let bad_pt = r#""rallyPoints": {"points": [[47, 8]]},"#;
        let e = parse(p, &plan(bad_pt), true).unwrap_err().to_string();
        assert!(e.contains("rallyPoints.points[0]"), "{e}");
        let far = r#""rallyPoints": {"points": [[97, 8, 10]]},"#;
        let e = parse(p, &plan(far), true).unwrap_err().to_string();
        assert!(
            e.contains("rallyPoints.points[0]") && e.contains("latitude"),
            "{e}"
        );
        // The file's mission must stay inside the file's fence: item 1 named.
        let small = r#""geoFence": {"circles": [{"circle": {"center": [47, 8], "radius": 20}}]},"#;
        let e = parse(p, &plan(small), true).unwrap_err().to_string();
        assert!(
            e.contains("item 1") && e.contains("outside the inclusion fence"),
            "{e}"
        );
    }
}
