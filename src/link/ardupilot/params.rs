//! Parameters under ArduCopter's names, units and types, each backed by the vehicle's
//! own parameter of the same meaning (so setting `WPNAV_SPEED` changes the cruise speed
//! the navigator flies), and sent C-cast (the value itself in the float field, as
//! ArduPilot does and AUTOPILOT_VERSION's PARAM_ENCODE_C_CAST says).
//!
//! Only parameters whose meaning exists here are served; none is invented. Where
//! ArduCopter's gain is in other units than ours (ATC_RAT_* act on motor output, ours on
//! angular acceleration) it is left out. Names, types and units: ArduCopter 4.5
//! (Parameters.cpp, AC_WPNav, AC_AttitudeControl, AC_PosControl).

use mavlink::dialects::common::*;

use crate::autopilot::api::VehicleApi;

use super::super::streams::StreamTable;
use super::super::transport::{Client, Transport};
use super::streams::{sr_name, sr_parse, sr_set, sr_value, SR_GROUPS};

/// Where an ArduCopter parameter's value comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Backing {
    /// Our parameter `name`; ArduCopter value = ours × `scale` (e.g. m/s → cm/s: 100).
    Scaled(&'static str, f64),
    /// Our parameter `name`, where ArduCopter's 0 means "off" and ours is −1.
    ZeroIsOff(&'static str),
    /// A fixed fact of this vehicle (read-only: setting another value is refused).
    Fixed(f64),
}

/// One ArduCopter parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ApParam {
    pub name: &'static str,
    pub ty: MavParamType,
    /// ArduCopter's unit.
    pub unit: &'static str,
    pub backing: Backing,
}

const fn p(name: &'static str, ty: MavParamType, unit: &'static str, backing: Backing) -> ApParam {
    ApParam {
        name,
        ty,
        unit,
        backing,
    }
}

use Backing::*;
use MavParamType::{
    MAV_PARAM_TYPE_INT16 as I16, MAV_PARAM_TYPE_INT32 as I32, MAV_PARAM_TYPE_INT8 as I8,
    MAV_PARAM_TYPE_REAL32 as F32,
};

/// The table, in PARAM_VALUE index order.
pub const PARAMS: &[ApParam] = &[
    p("ANGLE_MAX", I16, "cdeg", Scaled("MPC_TILTMAX_AIR", 100.0)),
    // 1 = all checks: the pre-arm checks always run here (force-arm skips them).
    p("ARMING_CHECK", I32, "", Fixed(1.0)),
    p("ATC_ANG_PIT_P", F32, "1/s", Scaled("MC_PITCH_P", 1.0)),
    p("ATC_ANG_RLL_P", F32, "1/s", Scaled("MC_ROLL_P", 1.0)),
    p("ATC_ANG_YAW_P", F32, "1/s", Scaled("MC_YAW_P", 1.0)),
    p("DISARM_DELAY", I8, "s", ZeroIsOff("COM_DISARM_LAND")),
    p("FRAME_CLASS", I8, "", Fixed(1.0)), // Quad
    p("FRAME_TYPE", I8, "", Fixed(1.0)),  // X
    p("LAND_SPEED", I16, "cm/s", Scaled("MPC_LAND_CRWL", 100.0)),
    p(
        "LAND_SPEED_HIGH",
        I16,
        "cm/s",
        Scaled("MPC_LAND_SPEED", 100.0),
    ),
    p(
        "PILOT_SPEED_UP",
        I16,
        "cm/s",
        Scaled("MPC_Z_VEL_MAX_UP", 100.0),
    ),
    p(
        "PILOT_TKOFF_ALT",
        F32,
        "cm",
        Scaled("MIS_TAKEOFF_ALT", 100.0),
    ),
    p("PSC_POSXY_P", F32, "1/s", Scaled("MPC_XY_P", 1.0)),
    p("PSC_POSZ_P", F32, "1/s", Scaled("MPC_Z_P", 1.0)),
    p("PSC_VELXY_D", F32, "", Scaled("MPC_XY_VEL_D_ACC", 1.0)),
    p("PSC_VELXY_I", F32, "1/s^2", Scaled("MPC_XY_VEL_I_ACC", 1.0)),
    p("PSC_VELXY_P", F32, "1/s", Scaled("MPC_XY_VEL_P_ACC", 1.0)),
    p("PSC_VELZ_P", F32, "1/s", Scaled("MPC_Z_VEL_P_ACC", 1.0)),
    p("RTL_ALT", I32, "cm", Scaled("RTL_RETURN_ALT", 100.0)),
    p("WPNAV_ACCEL", F32, "cm/s/s", Scaled("MPC_ACC_HOR", 100.0)),
    p("WPNAV_RADIUS", F32, "cm", Scaled("NAV_ACC_RAD", 100.0)),
    p("WPNAV_SPEED", F32, "cm/s", Scaled("MPC_XY_CRUISE", 100.0)),
    p(
        "WPNAV_SPEED_DN",
        F32,
        "cm/s",
        Scaled("MPC_Z_VEL_MAX_DN", 100.0),
    ),
    p(
        "WPNAV_SPEED_UP",
        F32,
        "cm/s",
        Scaled("MPC_Z_VEL_MAX_UP", 100.0),
    ),
];

/// The wire range of an integer type.
fn int_range(ty: MavParamType) -> Option<(f64, f64)> {
    match ty {
        I8 => Some((f64::from(i8::MIN), f64::from(i8::MAX))),
        I16 => Some((f64::from(i16::MIN), f64::from(i16::MAX))),
        I32 => Some((f64::from(i32::MIN), f64::from(i32::MAX))),
        _ => None,
    }
}

/// Index of an ArduCopter parameter by name.
pub fn index_of(name: &str) -> Option<usize> {
    PARAMS.iter().position(|p| p.name == name)
}

/// ArduCopter value of parameter `i` (`None`: no such index or backing parameter).
pub fn value(v: &impl VehicleApi, i: usize) -> Option<f64> {
    let ap = PARAMS.get(i)?;
    let store = v.params();
    let ours = |n: &str| store.index_of(n).and_then(|k| store.at(k)).map(|(_, x)| x);
    let x = match ap.backing {
        Scaled(n, k) => ours(n)? * k,
        ZeroIsOff(n) => ours(n)?.max(0.0),
        Fixed(x) => x,
    };
    Some(if int_range(ap.ty).is_some() {
        x.round()
    } else {
        x
    })
}

/// Set ArduCopter parameter `i` to `x` (its units); the backing parameter's own range
/// and type checks apply. Err carries the STATUSTEXT.
pub fn set(v: &mut impl VehicleApi, i: usize, x: f64) -> Result<(), String> {
    let ap = PARAMS.get(i).ok_or("no such parameter")?;
    if !x.is_finite() {
        return Err(format!("{}: value is not a finite number", ap.name));
    }
    if let Some((lo, hi)) = int_range(ap.ty) {
        if x.fract() != 0.0 || !(lo..=hi).contains(&x) {
            return Err(format!("{}: {x} is not an integer in {lo}..{hi}", ap.name));
        }
    }
    let (name, ours) = match ap.backing {
        Scaled(n, k) => (n, x / k),
        ZeroIsOff(n) => (n, if x <= 0.0 { -1.0 } else { x }),
        Fixed(f) if f == x => return Ok(()),
        Fixed(f) => return Err(format!("{}: fixed at {f} on this vehicle", ap.name)),
    };
    v.set_param(name, ours)
        .map(|_| ())
        .map_err(|e| format!("{}: {e} (as {name})", ap.name))
}

/// PARAM_VALUE of parameter `i`, C-cast.
pub fn param_value(v: &impl VehicleApi, i: usize) -> Option<MavMessage> {
    let ap = PARAMS.get(i)?;
    Some(MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
        param_value: value(v, i)? as f32,
        param_count: PARAMS.len() as u16,
        param_index: i as u16,
        param_id: ap.name.into(),
        param_type: ap.ty,
    }))
}

fn name_of(id: &mavlink::types::CharArray<16>) -> &str {
    id.to_str().unwrap_or("")
}

/// The link's stream tables, for the SRn_* parameters (SRn = link n), which follow
/// [`PARAMS`] in index order: 8 per link.
pub struct Links<'a> {
    pub streams: &'a mut [StreamTable],
    pub now_us: u64,
}

impl Links<'_> {
    fn count(&self) -> usize {
        PARAMS.len() + SR_GROUPS.len() * self.streams.len()
    }

    fn index_of(&self, name: &str) -> Option<usize> {
        if let Some(i) = index_of(name) {
            return Some(i);
        }
        let (chan, g) = sr_parse(name)?;
        (chan < self.streams.len()).then(|| PARAMS.len() + chan * SR_GROUPS.len() + g)
    }

    /// PARAM_VALUE of index `i` (either table), C-cast.
    fn value(&self, v: &impl VehicleApi, i: usize) -> Option<MavMessage> {
        let count = self.count() as u16;
        let msg = if i < PARAMS.len() {
            param_value(v, i)?
        } else {
            let k = i - PARAMS.len();
            let (chan, g) = (k / SR_GROUPS.len(), k % SR_GROUPS.len());
            let table = self.streams.get(chan)?;
            MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
                param_value: sr_value(table, g) as f32,
                param_count: count,
                param_index: i as u16,
                param_id: sr_name(chan, g).as_str().into(),
                param_type: I16,
            })
        };
        Some(match msg {
            MavMessage::PARAM_VALUE(mut p) => {
                p.param_count = count;
                MavMessage::PARAM_VALUE(p)
            }
            m => m,
        })
    }

    fn set(&mut self, v: &mut impl VehicleApi, i: usize, x: f64) -> Result<(), String> {
        if i < PARAMS.len() {
            return set(v, i, x);
        }
        let k = i - PARAMS.len();
        let (chan, g) = (k / SR_GROUPS.len(), k % SR_GROUPS.len());
        if !(x.is_finite() && x.fract() == 0.0 && (0.0..=50.0).contains(&x)) {
            return Err(format!(
                "{}: {x} is not an integer rate 0..50 Hz",
                sr_name(chan, g)
            ));
        }
        let now = self.now_us;
        let table = self.streams.get_mut(chan).ok_or("no such link")?;
        sr_set(table, g, x, now);
        Ok(())
    }
}

/// Paced PARAM_REQUEST_LIST answers and the single-parameter requests, on this table.
#[derive(Debug, Default)]
pub struct ApParamProtocol {
    lists: Vec<(Client, usize)>,
}

impl ApParamProtocol {
    pub fn on_request_list(&mut self, from: Client) {
        self.lists.retain(|(c, _)| *c != from);
        self.lists.push((from, 0));
    }

    pub fn on_request_read(
        &self,
        from: &Client,
        m: &PARAM_REQUEST_READ_DATA,
        links: &Links<'_>,
        net: &mut Transport,
        v: &impl VehicleApi,
    ) {
        let i = if m.param_index < 0 {
            links.index_of(name_of(&m.param_id))
        } else {
            Some(m.param_index as usize)
        };
        if let Some(msg) = i.and_then(|i| links.value(v, i)) {
            net.send_to(from, &msg);
        }
    }

    /// PARAM_SET (C-cast value): apply, then echo the resulting value on every link.
    pub fn on_set(
        &self,
        from: &Client,
        m: &PARAM_SET_DATA,
        links: &mut Links<'_>,
        net: &mut Transport,
        v: &mut impl VehicleApi,
    ) {
        let name = name_of(&m.param_id);
        let Some(i) = links.index_of(name) else {
            net.send_text_to(from, 4, &format!("Unknown parameter {name}"));
            return;
        };
        let result = links.set(v, i, f64::from(m.param_value));
        if let Some(msg) = links.value(v, i) {
            net.broadcast(&msg);
        }
        if let Err(e) = result {
            net.send_text_to(from, 4, &format!("Param rejected: {e}"));
        }
    }

    /// Send the next few PARAM_VALUEs of every list in progress.
    pub fn tick(&mut self, links: &Links<'_>, net: &mut Transport, v: &impl VehicleApi) {
        let count = links.count();
        for (client, next) in &mut self.lists {
            for _ in 0..super::super::param::LIST_PER_POLL {
                if *next >= count {
                    break;
                }
                // A parameter whose backing the vehicle lacks is skipped (never here:
                // the unit test below checks every backing exists).
                if let Some(msg) = links.value(v, *next) {
                    net.send_to(client, &msg);
                }
                *next += 1;
            }
        }
        self.lists.retain(|(_, next)| *next < count);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::params::ParamStore;

    #[test]
    fn every_backing_parameter_exists_and_names_fit() {
        let store = ParamStore::default();
        for ap in PARAMS {
            assert!(ap.name.len() <= 16, "{}", ap.name);
            match ap.backing {
                Scaled(n, _) | ZeroIsOff(n) => {
                    assert!(store.index_of(n).is_some(), "{} backed by {n}", ap.name)
                }
                Fixed(_) => {}
            }
        }
        let mut names: Vec<_> = PARAMS.iter().map(|p| p.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), PARAMS.len(), "no duplicates");
    }
}
