//! `quadsitl airframe show NAME --json`: the effective parameters after derivation.

use serde_json::{json, Value};

use super::airframe::{Airframe, MotorModel};
use crate::{Mat3, Vec3, GRAVITY_M_S2};

fn v3(v: &Vec3) -> Value {
    json!([v.x, v.y, v.z])
}

fn m3(m: &Mat3) -> Value {
    json!([
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]]
    ])
}

const RAD_S_TO_RPM: f64 = 60.0 / (2.0 * std::f64::consts::PI);

/// See [`Airframe::to_json`].
pub fn to_json(a: &Airframe) -> Value {
    let w_hover = a.hover_rotor_speed_rad_s();
    let sum_k: f64 = a.rotors.iter().map(|r| r.thrust_coeff).sum();
    let weight = a.mass_kg * GRAVITY_M_S2;
    let max_thrust = sum_k * a.max_rotor_speed_rad_s.powi(2);
    let (p_slow, p_fast) = a.motor_poles(w_hover);
    let rotors: Vec<Value> = a
        .rotors
        .iter()
        .enumerate()
        .map(|(i, r)| {
            json!({
                "index": i + 1,
                "position_m": v3(&r.position_frd_m),
                "spin": r.spin,
                "thrust_coeff": r.thrust_coeff,
                "torque_coeff": r.torque_coeff,
                "inertia_kg_m2": r.inertia_kg_m2,
            })
        })
        .collect();
    let be = a.propeller.blade_element.map(|b| {
        json!({
            "root_pitch_rad": b.root_pitch_rad,
            "twist_rad": b.twist_rad,
            "lift_slope_per_rad": b.lift_slope_per_rad,
            "profile_drag_coeff": b.profile_drag_coeff,
        })
    });
    json!({
        "name": a.name,
        "description": a.description,
        "source": a.source,
        "mass_kg": a.mass_kg,
        "weight_n": weight,
        "inertia_kg_m2": m3(&a.inertia_kg_m2),
        "inertia_from_components": a.inertia_from_components,
        "layout": a.layout.as_str(),
        "arm_length_m": a.arm_length_m,
        "rotors": rotors,
        "body_box": a.body_box.map(|b| json!({"mass_kg": b.mass_kg, "side_m": b.side_m, "height_m": b.height_m})),
        "propeller": {
            "diameter_m": a.propeller.diameter_m,
            "pitch_m": a.propeller.pitch_m,
            "mass_kg": a.propeller.mass_kg,
            "blade_element": be,
            "thrust_at_10000_rpm_n": a.rotors[0].thrust_coeff * (10000.0 / RAD_S_TO_RPM).powi(2),
        },
        "motor": {
            "model": match a.motor.model { MotorModel::Dc => "dc", MotorModel::FirstOrder => "first_order" },
            "kv_rpm_per_v": a.motor.kv_rpm_per_v,
            "kphi_v_s_rad": a.motor.kphi_v_s_rad,
            "resistance_ohm": a.motor.resistance_ohm,
            "inductance_h": a.motor.inductance_h,
            "rotor_inertia_kg_m2": a.motor.rotor_inertia_kg_m2,
            "friction_n_m_s_rad": a.motor.friction_n_m_s_rad,
            "mass_kg": a.motor.mass_kg,
            "radius_m": a.motor.radius_m,
            "height_m": a.motor.height_m,
            "poles_at_hover_1_s": [p_slow, p_fast],
        },
        "esc": { "resistance_ohm": a.esc.resistance_ohm },
        "battery": {
            "cells": a.battery.cells,
            "capacity_mah": a.battery.capacity_mah,
            "internal_resistance_ohm": a.battery.internal_resistance_ohm,
            "avionics_current_a": a.battery.avionics_current_a,
            "ocv_soc": a.battery.ocv_soc,
            "ocv_v_per_cell": a.battery.ocv_v_per_cell,
            "full_voltage_v": a.battery.full_voltage_v(),
        },
        "drag": {
            "linear_n_s_m": v3(&a.drag.linear_n_s_m),
            "quadratic_cd_area_m2": v3(&a.drag.quadratic_cd_area_m2),
            "rotational_n_m_s_rad": v3(&a.drag.rotational_n_m_s_rad),
        },
        "ground": {
            "crash_speed_m_s": a.ground.crash_speed_m_s,
            "crash_tilt_deg": a.ground.crash_tilt_rad.to_degrees(),
        },
        "derived": {
            "hover_rotor_speed_rad_s": w_hover,
            "hover_rotor_speed_rpm": w_hover * RAD_S_TO_RPM,
            "hover_command_full_battery": a.hover_command_full_battery(),
            "max_rotor_speed_rad_s": a.max_rotor_speed_rad_s,
            "max_rotor_speed_rpm": a.max_rotor_speed_rad_s * RAD_S_TO_RPM,
            "max_thrust_n": max_thrust,
            "thrust_to_weight": max_thrust / weight,
            "motor_poles_at_hover_1_s": [p_slow, p_fast],
        }
    })
}
