//! The seed papers' open-loop experiment (`quadsitl openloop`): rotor speeds imposed
//! (seed 003) or motor voltages imposed (seed 000), free flight, no controller; the state
//! is written as CSV every step.

use std::io::Write;

use crate::world::{Airframe, Plant, PlantConfig};

/// What drives the rotors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OpenloopInput {
    /// [rad/s] rotor speeds, motor-output order.
    RotorSpeeds([f64; 4]),
    /// [V] motor voltages, motor-output order.
    Voltages([f64; 4]),
}

/// CSV header (CONTRACT.md).
pub const CSV_HEADER: &str = "t,x,y,z,vx,vy,vz,qw,qx,qy,qz,p,q,r,w1,w2,w3,w4";

/// Run the experiment for `duration_s` [s] at step `dt_s` [s] and write one CSV row per
/// step (plus the initial state) to `out`. Returns the number of steps.
pub fn run(
    airframe: &Airframe,
    input: OpenloopInput,
    duration_s: f64,
    dt_s: f64,
    out: &mut dyn Write,
) -> std::io::Result<u64> {
    let mut plant = Plant::new(
        airframe,
        PlantConfig {
            ground: false,
            ..PlantConfig::default()
        },
    );
    if let OpenloopInput::RotorSpeeds(w) = input {
        plant.set_rotor_speeds(&w);
    }
    writeln!(out, "{CSV_HEADER}")?;
    write_row(&plant, out)?;
    let n = (duration_s / dt_s).round().max(0.0) as u64;
    for _ in 0..n {
        match input {
            OpenloopInput::RotorSpeeds(w) => plant.step_rotor_speeds(&w, dt_s),
            OpenloopInput::Voltages(u) => plant.step_voltages(&u, dt_s),
        }
        write_row(&plant, out)?;
    }
    Ok(n)
}

fn write_row(p: &Plant, out: &mut dyn Write) -> std::io::Result<()> {
    let b = p.body();
    let q = b.att.quaternion();
    let w = p.rotor_speed_rad_s();
    writeln!(
        out,
        "{:.6},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9},{:.12},{:.12},{:.12},{:.12},{:.9},{:.9},{:.9},{:.6},{:.6},{:.6},{:.6}",
        p.time_s(),
        b.pos_ned_m.x,
        b.pos_ned_m.y,
        b.pos_ned_m.z,
        b.vel_ned_m_s.x,
        b.vel_ned_m_s.y,
        b.vel_ned_m_s.z,
        q.w,
        q.i,
        q.j,
        q.k,
        b.rate_frd_rad_s.x,
        b.rate_frd_rad_s.y,
        b.rate_frd_rad_s.z,
        w[0],
        w[1],
        w[2],
        w[3]
    )
}
