//! The seed 003 Garaši lake mission through the navigator, flown by the kinematic point
//! mass (line tracking, 3 m/s² limit): every point reached, the ground track close to the
//! planned polyline, altitude AMSL held, landing at home. This checks the navigator's
//! legs, corners and altitude handling; the full physics closed loop is `quadsitl fly`.

use std::path::Path;

use quadsitl::autopilot::mission;
use quadsitl::autopilot::navigator::point_mass::fly_mission;
use quadsitl::geo::{GeoPoint, LocalFrame};
use quadsitl::Vec3;

fn seg_dist_xy(p: &Vec3, a: &Vec3, b: &Vec3) -> f64 {
    let (p, a, b) = (p.xy(), a.xy(), b.xy());
    let d = b - a;
    let l2 = d.norm_squared();
    let s = if l2 > 0.0 {
        ((p - a).dot(&d) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + d * s)).norm()
}

#[test]
fn garasi_lake_mission_flown_by_the_navigator() {
    let m = mission::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/garasi_lake.waypoints"),
    )
    .unwrap();
    let home = m.home.unwrap();
    let f = LocalFrame::new(home);
    let track = fly_mission(home, m.items.clone(), 6000.0);
    assert!(track.landed);
    assert_eq!(track.reached, (0..22).collect::<Vec<u16>>());
    // Planned polyline: above home at 350 m AMSL, then points 1..20.
    let mut poly = vec![f.to_ned(&GeoPoint {
        alt_amsl_m: 350.0,
        ..home
    })];
    for it in &m.items[1..21] {
        poly.push(f.to_ned(&GeoPoint {
            lat_deg: it.lat_deg.unwrap(),
            lon_deg: it.lon_deg.unwrap(),
            alt_amsl_m: 350.0,
        }));
    }
    let t_of = |seq: u16| {
        let e = quadsitl::autopilot::status::Event::MissionItemReached { seq };
        track
            .events
            .iter()
            .find(|(_, x)| *x == e)
            .map(|(t, _)| *t)
            .unwrap()
    };
    let (t0, t1, t20) = (t_of(0), t_of(1), t_of(20));
    let mut max_xt: f64 = 0.0;
    let mut max_dalt: f64 = 0.0;
    let mut closest = vec![f64::INFINITY; poly.len()];
    for (t, p) in &track.samples {
        if *t < t0 || *t > t20 {
            continue;
        }
        let xt = poly
            .windows(2)
            .map(|w| seg_dist_xy(p, &w[0], &w[1]))
            .fold(f64::INFINITY, f64::min);
        max_xt = max_xt.max(xt);
        if *t >= t1 {
            // Altitude from point 1 on (the take-off is reached within NAV_MC_ALT_RAD).
            max_dalt = max_dalt.max((f.to_geo(p).alt_amsl_m - 350.0).abs());
        }
        for (c, w) in closest.iter_mut().zip(&poly) {
            *c = c.min((p - w).norm());
        }
    }
    let worst_pass = closest[1..].iter().cloned().fold(0.0, f64::max);
    eprintln!("lake (point mass): max cross-track {max_xt:.3} m, worst waypoint pass {worst_pass:.3} m, max |alt-350| {max_dalt:.4} m");
    assert!(max_xt < 2.0, "cross-track {max_xt}");
    assert!(worst_pass < 2.0, "waypoint pass {worst_pass}");
    assert!(max_dalt < 0.05, "altitude {max_dalt}");
    let last = track.samples.last().unwrap().1;
    assert!(last.norm() < 0.1, "landed {last} from home");
}
