//! The geofence (mission_type FENCE): inclusion / exclusion polygons and circles built
//! from uploaded items, and the geometry the geofence monitor and the mission check ask
//! of it.
//!
//! Items (MAVLink's FENCE mission type, as PX4 stores it):
//! * `MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION` (5001) / `_EXCLUSION` (5002): one
//!   vertex (x/y = latitude/longitude); param1 = the polygon's vertex count, the same on
//!   each of its consecutive items, at least 3.
//! * `MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION` (5003) / `_EXCLUSION` (5004): centre at x/y,
//!   param1 = radius [m] > 0.
//!
//! Rules (PX4 `Geofence::checkPointAgainstAllGeofences` / `insidePolygonOrCircle`): a point
//! is inside the fence when it is inside at least one inclusion area (if there is any)
//! and outside every exclusion area. Altitude is not part of the shapes.
//!
//! Geometry is planar in an equirectangular projection about the fence's first point —
//! exact enough for fences of some kilometres (error below 0.1 % of the size).

use super::item::{ItemError, ItemErrorKind, MissionItem};

/// MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION.
pub const POLYGON_INCLUSION: u16 = 5001;
/// MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION.
pub const POLYGON_EXCLUSION: u16 = 5002;
/// MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION.
pub const CIRCLE_INCLUSION: u16 = 5003;
/// MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION.
pub const CIRCLE_EXCLUSION: u16 = 5004;

/// Most vertices in one polygon (PX4 stores fences in a small dataman area).
pub const MAX_VERTICES: usize = 256;
/// Largest circle radius accepted [m].
pub const MAX_RADIUS_M: f64 = 100_000.0;

/// Mean Earth radius for the local projection [m].
const EARTH_RADIUS_M: f64 = 6_371_000.0;

/// One fence area in latitude/longitude [deg].
#[derive(Clone, Debug, PartialEq)]
pub enum Area {
    Polygon {
        inclusion: bool,
        /// Vertices (lat_deg, lon_deg) in order; the last joins the first.
        vertices: Vec<(f64, f64)>,
    },
    Circle {
        inclusion: bool,
        /// Centre (lat_deg, lon_deg).
        center: (f64, f64),
        radius_m: f64,
    },
}

impl Area {
    /// An inclusion area (the vehicle must stay inside one of them).
    pub fn inclusion(&self) -> bool {
        match self {
            Area::Polygon { inclusion, .. } | Area::Circle { inclusion, .. } => *inclusion,
        }
    }
}

/// A point in the fence's plane: [m] north, east of the fence's reference point.
type P2 = (f64, f64);

/// An area projected into the plane.
#[derive(Clone, Debug, PartialEq)]
enum Shape {
    Polygon(Vec<P2>),
    Circle(P2, f64),
}

/// The stored geofence: its areas, and their projections for the geometry.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Fence {
    areas: Vec<Area>,
    shapes: Vec<(bool, Shape)>,
    /// Projection reference (lat_deg, lon_deg) and cos(lat).
    reference: (f64, f64, f64),
}

/// Which part of a fence a point or leg violates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Violation {
    /// Outside every inclusion area.
    OutsideInclusion,
    /// Inside (or crossing) exclusion area `n` (index among the areas).
    InsideExclusion(usize),
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Violation::OutsideInclusion => f.write_str("outside the inclusion fence"),
            Violation::InsideExclusion(n) => write!(f, "inside exclusion area {}", n + 1),
        }
    }
}

fn bad(kind: ItemErrorKind, reason: String) -> ItemError {
    ItemError { kind, reason }
}

/// Check one fence item on its own (command, position, param1).
pub fn validate_item(it: &MissionItem) -> Result<(), ItemError> {
    if !matches!(it.command, POLYGON_INCLUSION..=CIRCLE_EXCLUSION) {
        return Err(bad(
            ItemErrorKind::UnsupportedCommand,
            format!("command {} is not a fence item (5001-5004)", it.command),
        ));
    }
    check_lat_lon(it)?;
    let p1 = it.params[0];
    if matches!(it.command, POLYGON_INCLUSION | POLYGON_EXCLUSION) {
        match p1 {
            Some(n) if n.fract() == 0.0 && (3.0..=MAX_VERTICES as f64).contains(&n) => Ok(()),
            Some(n) => Err(bad(
                ItemErrorKind::InvalidParam(1),
                format!("polygon vertex count {n} not an integer in 3..{MAX_VERTICES}"),
            )),
            None => Err(bad(
                ItemErrorKind::InvalidParam(1),
                "polygon vertex count (param1) missing".into(),
            )),
        }
    } else {
        match p1 {
            Some(r) if r > 0.0 && r <= MAX_RADIUS_M => Ok(()),
            Some(r) => Err(bad(
                ItemErrorKind::InvalidParam(1),
                format!("circle radius {r} m outside (0, {MAX_RADIUS_M}]"),
            )),
            None => Err(bad(
                ItemErrorKind::InvalidParam(1),
                "circle radius (param1) missing".into(),
            )),
        }
    }
}

/// Latitude and longitude present and in range (shared with rally points).
pub(crate) fn check_lat_lon(it: &MissionItem) -> Result<(), ItemError> {
    match it.lat_deg {
        Some(l) if (-90.0..=90.0).contains(&l) => {}
        Some(l) => {
            return Err(bad(
                ItemErrorKind::InvalidParam(5),
                format!("latitude {l} outside -90..90"),
            ))
        }
        None => {
            return Err(bad(
                ItemErrorKind::InvalidParam(5),
                "latitude missing".into(),
            ))
        }
    }
    match it.lon_deg {
        Some(l) if (-180.0..=180.0).contains(&l) => Ok(()),
        Some(l) => Err(bad(
            ItemErrorKind::InvalidParam(6),
            format!("longitude {l} outside -180..180"),
        )),
        None => Err(bad(
            ItemErrorKind::InvalidParam(6),
            "longitude missing".into(),
        )),
    }
}

impl Fence {
    /// The fence of a complete upload: every item valid, and each polygon's vertices
    /// consecutive, of one command, with the same count, as many as that count. The
    /// error names the item index.
    pub fn from_items(items: &[MissionItem]) -> Result<Self, (u16, ItemError)> {
        let mut areas = Vec::new();
        let mut i = 0;
        while i < items.len() {
            let it = &items[i];
            validate_item(it).map_err(|e| (i as u16, e))?;
            let (lat, lon) = (it.lat_deg.unwrap_or(0.0), it.lon_deg.unwrap_or(0.0));
            let p1 = it.params[0].unwrap_or(0.0);
            match it.command {
                CIRCLE_INCLUSION | CIRCLE_EXCLUSION => {
                    areas.push(Area::Circle {
                        inclusion: it.command == CIRCLE_INCLUSION,
                        center: (lat, lon),
                        radius_m: p1,
                    });
                    i += 1;
                }
                _ => {
                    let n = p1 as usize;
                    let mut vertices = Vec::with_capacity(n);
                    for k in 0..n {
                        let j = i + k;
                        let Some(v) = items.get(j) else {
                            return Err((
                                j.min(items.len() - 1) as u16,
                                bad(
                                    ItemErrorKind::InvalidParam(1),
                                    format!(
                                        "polygon starting at item {i} has {} of its {n} vertices",
                                        k
                                    ),
                                ),
                            ));
                        };
                        validate_item(v).map_err(|e| (j as u16, e))?;
                        if v.command != it.command || v.params[0] != it.params[0] {
                            return Err((
                                j as u16,
                                bad(
                                    ItemErrorKind::InvalidParam(1),
                                    format!(
                                        "polygon starting at item {i} needs {n} vertices of \
                                         command {}, item {j} breaks it",
                                        it.command
                                    ),
                                ),
                            ));
                        }
                        vertices.push((v.lat_deg.unwrap_or(0.0), v.lon_deg.unwrap_or(0.0)));
                    }
                    areas.push(Area::Polygon {
                        inclusion: it.command == POLYGON_INCLUSION,
                        vertices,
                    });
                    i += n;
                }
            }
        }
        Ok(Self::from_areas(areas))
    }

    /// A fence of `areas` (no checks beyond what the types say).
    pub fn from_areas(areas: Vec<Area>) -> Self {
        let first = areas.first().map_or((0.0, 0.0), |a| match a {
            Area::Polygon { vertices, .. } => vertices.first().copied().unwrap_or((0.0, 0.0)),
            Area::Circle { center, .. } => *center,
        });
        let reference = (first.0, first.1, first.0.to_radians().cos().max(1e-6));
        let mut f = Self {
            areas: Vec::new(),
            shapes: Vec::new(),
            reference,
        };
        f.shapes = areas
            .iter()
            .map(|a| match a {
                Area::Polygon {
                    inclusion,
                    vertices,
                } => (
                    *inclusion,
                    Shape::Polygon(vertices.iter().map(|v| f.project(v.0, v.1)).collect()),
                ),
                Area::Circle {
                    inclusion,
                    center,
                    radius_m,
                } => (
                    *inclusion,
                    Shape::Circle(f.project(center.0, center.1), *radius_m),
                ),
            })
            .collect();
        f.areas = areas;
        f
    }

    /// The areas, in upload order.
    pub fn areas(&self) -> &[Area] {
        &self.areas
    }

    /// No areas: every point is inside.
    pub fn is_empty(&self) -> bool {
        self.areas.is_empty()
    }

    fn project(&self, lat_deg: f64, lon_deg: f64) -> P2 {
        let (lat0, lon0, c) = self.reference;
        let k = EARTH_RADIUS_M * std::f64::consts::PI / 180.0;
        let dlon = (lon_deg - lon0 + 540.0).rem_euclid(360.0) - 180.0;
        ((lat_deg - lat0) * k, dlon * k * c)
    }

    /// Whether a point [deg] is inside the fence, and if not, why.
    pub fn check_point(&self, lat_deg: f64, lon_deg: f64) -> Result<(), Violation> {
        let p = self.project(lat_deg, lon_deg);
        let mut any_inclusion = false;
        let mut in_inclusion = false;
        for (n, (inclusion, s)) in self.shapes.iter().enumerate() {
            let inside = shape_contains(s, p);
            if *inclusion {
                any_inclusion = true;
                in_inclusion |= inside;
            } else if inside {
                return Err(Violation::InsideExclusion(n));
            }
        }
        if any_inclusion && !in_inclusion {
            return Err(Violation::OutsideInclusion);
        }
        Ok(())
    }

    /// Whether the straight leg from `a` to `b` (lat_deg, lon_deg) stays inside the fence:
    /// both ends inside, no exclusion area touched on the way, and the leg inside one
    /// inclusion area (or, where several inclusion areas overlap, inside their union,
    /// checked at 1 m steps).
    pub fn check_leg(&self, a: (f64, f64), b: (f64, f64)) -> Result<(), Violation> {
        self.check_point(a.0, a.1)?;
        self.check_point(b.0, b.1)?;
        let (pa, pb) = (self.project(a.0, a.1), self.project(b.0, b.1));
        let mut inclusions = 0;
        let mut within_one = false;
        for (n, (inclusion, s)) in self.shapes.iter().enumerate() {
            if *inclusion {
                inclusions += 1;
                within_one |= leg_within(s, pa, pb);
            } else if leg_touches(s, pa, pb) {
                return Err(Violation::InsideExclusion(n));
            }
        }
        if inclusions == 0 || within_one {
            return Ok(());
        }
        let len = ((pb.0 - pa.0).powi(2) + (pb.1 - pa.1).powi(2)).sqrt();
        let steps = (len.ceil() as usize).clamp(1, 100_000);
        for k in 1..steps {
            let t = k as f64 / steps as f64;
            let p = (pa.0 + t * (pb.0 - pa.0), pa.1 + t * (pb.1 - pa.1));
            let inside = self
                .shapes
                .iter()
                .any(|(inc, s)| *inc && shape_contains(s, p));
            if !inside {
                return Err(Violation::OutsideInclusion);
            }
        }
        Ok(())
    }
}

/// Point in shape (boundary counts as inside for circles; even-odd rule for polygons).
fn shape_contains(s: &Shape, p: P2) -> bool {
    match s {
        Shape::Circle(c, r) => (p.0 - c.0).powi(2) + (p.1 - c.1).powi(2) <= r * r,
        Shape::Polygon(v) => point_in_polygon(v, p),
    }
}

/// Even-odd (crossing number) point-in-polygon test.
pub(crate) fn point_in_polygon(v: &[P2], p: P2) -> bool {
    let mut inside = false;
    let n = v.len();
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (v[i], v[j]);
        if (a.1 > p.1) != (b.1 > p.1) {
            let x = a.0 + (p.1 - a.1) * (b.0 - a.0) / (b.1 - a.1);
            if p.0 < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Whether segments `p1p2` and `q1q2` intersect (touching counts).
pub(crate) fn segments_intersect(p1: P2, p2: P2, q1: P2, q2: P2) -> bool {
    let cross = |o: P2, a: P2, b: P2| (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0);
    let on = |a: P2, b: P2, p: P2| {
        p.0 >= a.0.min(b.0) && p.0 <= a.0.max(b.0) && p.1 >= a.1.min(b.1) && p.1 <= a.1.max(b.1)
    };
    let (d1, d2) = (cross(q1, q2, p1), cross(q1, q2, p2));
    let (d3, d4) = (cross(p1, p2, q1), cross(p1, p2, q2));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on(q1, q2, p1))
        || (d2 == 0.0 && on(q1, q2, p2))
        || (d3 == 0.0 && on(p1, p2, q1))
        || (d4 == 0.0 && on(p1, p2, q2))
}

/// Whether segment `ab` lies wholly inside the shape (boundary included).
fn leg_within(s: &Shape, a: P2, b: P2) -> bool {
    match s {
        // A circle is convex: both ends inside is enough.
        Shape::Circle(..) => shape_contains(s, a) && shape_contains(s, b),
        Shape::Polygon(v) => shape_contains(s, a) && shape_contains(s, b) && !crosses_edge(v, a, b),
    }
}

/// Whether segment `ab` enters the shape anywhere (an end inside, or passing through).
fn leg_touches(s: &Shape, a: P2, b: P2) -> bool {
    match s {
        Shape::Circle(c, r) => segment_point_dist(a, b, *c) <= *r,
        Shape::Polygon(v) => shape_contains(s, a) || shape_contains(s, b) || crosses_edge(v, a, b),
    }
}

/// Whether segment `ab` crosses (or touches) any edge of polygon `v`.
fn crosses_edge(v: &[P2], a: P2, b: P2) -> bool {
    let n = v.len();
    (0..n).any(|i| segments_intersect(a, b, v[i], v[(i + 1) % n]))
}

/// Distance from `p` to segment `ab` [m].
fn segment_point_dist(a: P2, b: P2, p: P2) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a.0 + t * dx - p.0).powi(2) + (a.1 + t * dy - p.1).powi(2)).sqrt()
}

/// Summary lines for `mission check`: each fence area and rally point.
pub fn describe(fence: &[MissionItem], rally: &[MissionItem]) -> Vec<String> {
    let mut out = Vec::new();
    if let Ok(f) = Fence::from_items(fence) {
        if !f.is_empty() {
            out.push(format!("geofence: {} area(s)", f.areas().len()));
        }
        for (k, a) in f.areas().iter().enumerate() {
            let kind = if a.inclusion() {
                "inclusion"
            } else {
                "exclusion"
            };
            out.push(match a {
                Area::Polygon { vertices, .. } => {
                    let (lat, lon) = vertices[0];
                    format!(
                        "  {}: {kind} polygon, {} vertices, first {lat:.7}, {lon:.7}",
                        k + 1,
                        vertices.len()
                    )
                }
                Area::Circle {
                    center, radius_m, ..
                } => format!(
                    "  {}: {kind} circle, centre {:.7}, {:.7}, radius {radius_m} m",
                    k + 1,
                    center.0,
                    center.1
                ),
            });
        }
    }
    if !rally.is_empty() {
        out.push(format!("rally points: {}", rally.len()));
    }
    for (k, r) in rally.iter().enumerate() {
        out.push(format!(
            "  {}: {:.7}, {:.7}, {} m above home",
            k + 1,
            r.lat_deg.unwrap_or(0.0),
            r.lon_deg.unwrap_or(0.0),
            r.alt_m.unwrap_or(0.0)
        ));
    }
    out
}

/// The items a mission flies to: waypoints, loiters, take-off and land with a position.
fn flown_position(it: &MissionItem) -> Option<(f64, f64)> {
    use super::cmd;
    if !matches!(
        it.command,
        cmd::NAV_WAYPOINT
            | cmd::NAV_LOITER_UNLIM
            | cmd::NAV_LOITER_TIME
            | cmd::NAV_LAND
            | cmd::NAV_TAKEOFF
    ) {
        return None;
    }
    let (lat, lon) = (it.lat_deg?, it.lon_deg?);
    // Take-off / land at 0,0 means "here" (QGC and MAVSDK leave them unset that way).
    (lat != 0.0 || lon != 0.0).then_some((lat, lon))
}

/// Check a mission against the fence: every position it flies to inside, and every leg
/// between consecutive positions too (PX4 checks the positions; a leg that leaves an
/// inclusion area or crosses an exclusion one is refused here as well). The error names
/// the item whose position or incoming leg violates the fence.
pub fn check_mission(fence: &Fence, mission: &[MissionItem]) -> Result<(), (u16, ItemError)> {
    if fence.is_empty() {
        return Ok(());
    }
    let mut prev: Option<(usize, (f64, f64))> = None;
    for (i, it) in mission.iter().enumerate() {
        let Some(p) = flown_position(it) else {
            continue;
        };
        let r = match prev {
            None => fence.check_point(p.0, p.1).map_err(|v| (v, false)),
            Some((_, a)) => match fence.check_point(p.0, p.1) {
                Err(v) => Err((v, false)),
                Ok(()) => fence.check_leg(a, p).map_err(|v| (v, true)),
            },
        };
        if let Err((v, leg)) = r {
            let reason = match (leg, prev) {
                (true, Some((j, _))) => {
                    format!("leg from item {j} to item {i} leaves the geofence ({v})")
                }
                _ => v.to_string(),
            };
            return Err((
                i as u16,
                ItemError {
                    kind: ItemErrorKind::Geofence,
                    reason,
                },
            ));
        }
        prev = Some((i, p));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::mission::MissionFrame;

    fn vertex(cmd: u16, n: usize, lat: f64, lon: f64) -> MissionItem {
        MissionItem::from_params(
            cmd,
            MissionFrame::Global,
            [
                Some(n as f64),
                None,
                None,
                None,
                Some(lat),
                Some(lon),
                Some(0.0),
            ],
            true,
        )
    }

    /// A square inclusion polygon ~222 m on a side about (47, 8).
    fn square(cmd: u16, lat: f64, lon: f64, d: f64) -> Vec<MissionItem> {
        vec![
            vertex(cmd, 4, lat - d, lon - d),
            vertex(cmd, 4, lat - d, lon + d),
            vertex(cmd, 4, lat + d, lon + d),
            vertex(cmd, 4, lat + d, lon - d),
        ]
    }

    fn circle(cmd: u16, lat: f64, lon: f64, r: f64) -> MissionItem {
        vertex(cmd, 0, lat, lon).with_param1(r)
    }

    impl MissionItem {
        fn with_param1(mut self, v: f64) -> Self {
            self.params[0] = Some(v);
            self
        }
    }

    #[test]
    fn point_in_polygon_even_odd() {
        let sq = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)];
        assert!(point_in_polygon(&sq, (5.0, 5.0)));
        assert!(!point_in_polygon(&sq, (15.0, 5.0)));
        assert!(!point_in_polygon(&sq, (-0.1, 5.0)));
        // A concave "U": the notch is outside.
        let u = [
            (0.0, 0.0),
            (10.0, 0.0),
            (10.0, 10.0),
            (7.0, 10.0),
            (7.0, 3.0),
            (3.0, 3.0),
            (3.0, 10.0),
            (0.0, 10.0),
        ];
        assert!(point_in_polygon(&u, (1.0, 8.0)));
        assert!(!point_in_polygon(&u, (5.0, 8.0)));
        assert!(point_in_polygon(&u, (5.0, 1.0)));
    }

    #[test]
    fn crossing_segments() {
        assert!(segments_intersect(
            (0.0, 0.0),
            (2.0, 2.0),
            (0.0, 2.0),
            (2.0, 0.0)
        ));
        assert!(!segments_intersect(
            (0.0, 0.0),
            (1.0, 1.0),
            (0.0, 2.0),
            (2.0, 3.0)
        ));
        // Touching at an end counts; parallel apart does not.
        assert!(segments_intersect(
            (0.0, 0.0),
            (1.0, 0.0),
            (1.0, 0.0),
            (1.0, 5.0)
        ));
        assert!(!segments_intersect(
            (0.0, 0.0),
            (1.0, 0.0),
            (0.0, 1.0),
            (1.0, 1.0)
        ));
    }

    #[test]
    fn inclusion_and_exclusion_rules() {
        // Inclusion square with an exclusion circle inside it.
        let mut items = square(POLYGON_INCLUSION, 47.0, 8.0, 0.001);
        items.push(circle(CIRCLE_EXCLUSION, 47.0, 8.0, 30.0));
        let f = Fence::from_items(&items).unwrap();
        assert_eq!(f.areas().len(), 2);
        assert_eq!(f.check_point(47.0005, 8.0), Ok(()));
        assert_eq!(f.check_point(47.0, 8.0), Err(Violation::InsideExclusion(1)));
        assert_eq!(f.check_point(47.002, 8.0), Err(Violation::OutsideInclusion));
        // Two inclusion areas: inside either is inside.
        let mut two = square(POLYGON_INCLUSION, 47.0, 8.0, 0.001);
        two.push(circle(CIRCLE_INCLUSION, 47.01, 8.0, 100.0));
        let f = Fence::from_items(&two).unwrap();
        assert_eq!(f.check_point(47.0100, 8.0005), Ok(()));
        assert_eq!(f.check_point(47.005, 8.0), Err(Violation::OutsideInclusion));
        // Only exclusions: everywhere else is inside.
        let f = Fence::from_items(&[circle(CIRCLE_EXCLUSION, 47.0, 8.0, 50.0)]).unwrap();
        assert_eq!(f.check_point(47.01, 8.0), Ok(()));
        assert!(f.check_point(47.0, 8.0).is_err());
        // No fence: all inside.
        assert_eq!(Fence::default().check_point(0.0, 0.0), Ok(()));
    }

    #[test]
    fn circle_radius_is_metres() {
        let f = Fence::from_items(&[circle(CIRCLE_INCLUSION, 47.0, 8.0, 100.0)]).unwrap();
        // 1e-5 deg latitude ≈ 1.11 m.
        assert_eq!(f.check_point(47.0 + 89.0e-5, 8.0), Ok(()));
        assert!(f.check_point(47.0 + 91.0e-5, 8.0).is_err());
    }

    #[test]
    fn legs_that_leave_or_enter_are_caught() {
        // A concave U-shaped inclusion: a leg across the notch leaves it.
        let u: Vec<(f64, f64)> = vec![
            (0.0, 0.0),
            (0.0, 0.010),
            (0.010, 0.010),
            (0.010, 0.007),
            (0.003, 0.007),
            (0.003, 0.003),
            (0.010, 0.003),
            (0.010, 0.0),
        ];
        let items: Vec<_> = u
            .iter()
            .map(|(la, lo)| vertex(POLYGON_INCLUSION, u.len(), 47.0 + la, 8.0 + lo))
            .collect();
        let f = Fence::from_items(&items).unwrap();
        let (a, b) = ((47.008, 8.001), (47.008, 8.009));
        assert_eq!(f.check_point(a.0, a.1), Ok(()));
        assert_eq!(f.check_point(b.0, b.1), Ok(()));
        assert_eq!(f.check_leg(a, b), Err(Violation::OutsideInclusion));
        // Around the bottom of the U it is fine.
        assert_eq!(f.check_leg((47.001, 8.001), (47.001, 8.009)), Ok(()));
        // A leg through an exclusion circle with both ends outside it.
        let f = Fence::from_items(&[circle(CIRCLE_EXCLUSION, 47.0, 8.0, 50.0)]).unwrap();
        assert_eq!(
            f.check_leg((46.999, 8.0), (47.001, 8.0)),
            Err(Violation::InsideExclusion(0))
        );
        assert_eq!(f.check_leg((46.999, 8.001), (47.001, 8.001)), Ok(()));
        // Overlapping inclusion circles: a leg through their union is inside.
        let f = Fence::from_items(&[
            circle(CIRCLE_INCLUSION, 47.0, 8.0, 100.0),
            circle(CIRCLE_INCLUSION, 47.0015, 8.0, 100.0),
        ])
        .unwrap();
        assert_eq!(f.check_leg((46.9995, 8.0), (47.002, 8.0)), Ok(()));
    }

    #[test]
    fn polygons_must_be_consistent() {
        // Too few vertices.
        let tri: Vec<_> = (0..2)
            .map(|k| vertex(POLYGON_INCLUSION, 2, 47.0 + k as f64 * 1e-3, 8.0))
            .collect();
        let e = Fence::from_items(&tri).unwrap_err();
        assert_eq!((e.0, e.1.kind), (0, ItemErrorKind::InvalidParam(1)));
        // Count says 4, only 3 given.
        let sq = square(POLYGON_INCLUSION, 47.0, 8.0, 0.001);
        assert_eq!(Fence::from_items(&sq[..3]).unwrap_err().0, 2);
        // A vertex of the other polygon type in the middle.
        let mut mixed = sq.clone();
        mixed[2].command = POLYGON_EXCLUSION;
        assert_eq!(Fence::from_items(&mixed).unwrap_err().0, 2);
        // Vertex counts that disagree.
        let mut counts = sq.clone();
        counts[1].params[0] = Some(3.0);
        assert_eq!(Fence::from_items(&counts).unwrap_err().0, 1);
        // Bad circle radius, bad latitude, foreign command.
        let e = validate_item(&circle(CIRCLE_INCLUSION, 47.0, 8.0, -1.0)).unwrap_err();
        assert_eq!(e.kind, ItemErrorKind::InvalidParam(1));
        let e = validate_item(&circle(CIRCLE_INCLUSION, 91.0, 8.0, 10.0)).unwrap_err();
        assert_eq!(e.kind, ItemErrorKind::InvalidParam(5));
        let e = validate_item(&MissionItem::waypoint(47.0, 8.0, 10.0)).unwrap_err();
        assert_eq!(e.kind, ItemErrorKind::UnsupportedCommand);
    }

    #[test]
    fn missions_are_checked_against_the_fence() {
        let f = Fence::from_items(&[circle(CIRCLE_INCLUSION, 47.0, 8.0, 200.0)]).unwrap();
        let inside = vec![
            MissionItem::waypoint(47.0, 8.0, 10.0),
            MissionItem::waypoint(47.001, 8.0, 10.0),
        ];
        assert!(check_mission(&f, &inside).is_ok());
        let mut out = inside.clone();
        out.push(MissionItem::waypoint(47.003, 8.0, 10.0));
        let e = check_mission(&f, &out).unwrap_err();
        assert_eq!((e.0, e.1.kind), (2, ItemErrorKind::Geofence));
        // A leg through an exclusion area names the item it leads to.
        let f = Fence::from_items(&[circle(CIRCLE_EXCLUSION, 47.0, 8.0, 50.0)]).unwrap();
        let across = vec![
            MissionItem::waypoint(46.999, 8.0, 10.0),
            MissionItem::waypoint(47.001, 8.0, 10.0),
        ];
        let e = check_mission(&f, &across).unwrap_err();
        assert_eq!(e.0, 1);
        assert!(e.1.reason.contains("leg from item 0 to item 1"), "{}", e.1);
    }
}
