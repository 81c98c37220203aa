//! Reading airframe TOML files: every key checked (unknown keys, missing fields, wrong
//! types, non-finite or out-of-range numbers are refused with the file, the field and
//! the reason), then the derived quantities computed (inertia of seed 000).

use std::fmt;
use std::path::{Path, PathBuf};

use toml::{Table, Value};

use super::airframe::{
    Airframe, Battery, BladeElement, BodyBox, Drag, Esc, Ground, Layout, Motor, MotorModel,
    Propeller, RotorGeometry, OCV_TABLE_MAX, X650_TOML,
};
use crate::{Mat3, Vec3};

/// An airframe file that cannot be used. Display: `FILE: field `x`: reason`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AirframeError {
    /// The file (path as given, or `built-in x650.toml`).
    pub file: String,
    /// Dotted key path of the offending field (`motor.kv_rpm_per_v`), or `(file)` /
    /// `(syntax)` when the problem is not one field.
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

impl fmt::Display for AirframeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: field `{}`: {}", self.file, self.field, self.reason)
    }
}

impl std::error::Error for AirframeError {}

/// Resolve a name or path and parse it.
pub fn load(name_or_path: &str) -> Result<Airframe, AirframeError> {
    let looks_like_path = name_or_path.contains('/')
        || name_or_path.contains('\\')
        || name_or_path.ends_with(".toml");
    let candidates: Vec<PathBuf> = if looks_like_path {
        vec![PathBuf::from(name_or_path)]
    } else {
        vec![
            Path::new("airframes").join(format!("{name_or_path}.toml")),
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("airframes")
                .join(format!("{name_or_path}.toml")),
        ]
    };
    for p in &candidates {
        if p.is_file() {
            let file = p.display().to_string();
            let text = std::fs::read_to_string(p).map_err(|e| AirframeError {
                file: file.clone(),
                field: "(file)".into(),
                reason: format!("cannot read: {e}"),
            })?;
            return parse(&text, &file);
        }
    }
    if !looks_like_path && name_or_path == "x650" {
        return parse(X650_TOML, "built-in x650.toml");
    }
    Err(AirframeError {
        file: candidates
            .first()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| name_or_path.to_string()),
        field: "(file)".into(),
        reason: if looks_like_path {
            "no such file".into()
        } else {
            format!("no airframe named `{name_or_path}` in ./airframes or the crate's airframes/")
        },
    })
}

/// A view of one TOML table with its dotted path, for precise error messages.
struct Tab<'a> {
    file: &'a str,
    path: String,
    t: &'a Table,
}

impl<'a> Tab<'a> {
    fn err(&self, key: &str, reason: impl Into<String>) -> AirframeError {
        AirframeError {
            file: self.file.to_string(),
            field: self.key_path(key),
            reason: reason.into(),
        }
    }
    fn key_path(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else if key.is_empty() {
            self.path.clone()
        } else {
            format!("{}.{}", self.path, key)
        }
    }
    /// Refuse keys not in `allowed`.
    fn only(&self, allowed: &[&str]) -> Result<(), AirframeError> {
        for k in self.t.keys() {
            if !allowed.contains(&k.as_str()) {
                return Err(self.err(
                    k,
                    format!("unknown key (expected one of: {})", allowed.join(", ")),
                ));
            }
        }
        Ok(())
    }
    fn sub(&self, key: &str) -> Result<Option<Tab<'a>>, AirframeError> {
        match self.t.get(key) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(Tab {
                file: self.file,
                path: self.key_path(key),
                t,
            })),
            Some(_) => Err(self.err(key, "must be a table")),
        }
    }
    fn req_sub(&self, key: &str) -> Result<Tab<'a>, AirframeError> {
        self.sub(key)?.ok_or_else(|| self.err(key, "missing table"))
    }
    fn num(&self, key: &str, v: &Value) -> Result<f64, AirframeError> {
        let x = match v {
            Value::Float(x) => *x,
            Value::Integer(i) => *i as f64,
            _ => return Err(self.err(key, "must be a number")),
        };
        if !x.is_finite() {
            return Err(self.err(key, format!("must be finite, got {x}")));
        }
        Ok(x)
    }
    fn opt_f64(&self, key: &str) -> Result<Option<f64>, AirframeError> {
        match self.t.get(key) {
            None => Ok(None),
            Some(v) => self.num(key, v).map(Some),
        }
    }
    fn f64(&self, key: &str) -> Result<f64, AirframeError> {
        self.opt_f64(key)?
            .ok_or_else(|| self.err(key, "missing field"))
    }
    /// A required number with `x > 0`.
    fn pos(&self, key: &str) -> Result<f64, AirframeError> {
        let x = self.f64(key)?;
        if x <= 0.0 {
            return Err(self.err(key, format!("must be > 0, got {x}")));
        }
        Ok(x)
    }
    /// A required number with `x >= 0`.
    fn nonneg(&self, key: &str) -> Result<f64, AirframeError> {
        let x = self.f64(key)?;
        if x < 0.0 {
            return Err(self.err(key, format!("must be >= 0, got {x}")));
        }
        Ok(x)
    }
    fn str(&self, key: &str) -> Result<Option<&'a str>, AirframeError> {
        match self.t.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.as_str())),
            Some(_) => Err(self.err(key, "must be a string")),
        }
    }
    fn bool(&self, key: &str) -> Result<Option<bool>, AirframeError> {
        match self.t.get(key) {
            None => Ok(None),
            Some(Value::Boolean(b)) => Ok(Some(*b)),
            Some(_) => Err(self.err(key, "must be true or false")),
        }
    }
    fn array(&self, key: &str) -> Result<Option<Vec<f64>>, AirframeError> {
        match self.t.get(key) {
            None => Ok(None),
            Some(Value::Array(a)) => a
                .iter()
                .map(|v| self.num(key, v))
                .collect::<Result<Vec<_>, _>>()
                .map(Some),
            Some(_) => Err(self.err(key, "must be an array of numbers")),
        }
    }
    /// A required 3-vector with every component `>= 0` when `nonneg`.
    fn vec3(&self, key: &str, nonneg: bool) -> Result<Vec3, AirframeError> {
        let a = self
            .array(key)?
            .ok_or_else(|| self.err(key, "missing field"))?;
        if a.len() != 3 {
            return Err(self.err(key, format!("must have 3 components, got {}", a.len())));
        }
        if nonneg && a.iter().any(|x| *x < 0.0) {
            return Err(self.err(key, "components must be >= 0"));
        }
        Ok(Vec3::new(a[0], a[1], a[2]))
    }
}

/// Parse airframe TOML text. `file` is used in error messages.
pub fn parse(text: &str, file: &str) -> Result<Airframe, AirframeError> {
    let table: Table = toml::from_str(text).map_err(|e| AirframeError {
        file: file.to_string(),
        field: "(syntax)".into(),
        reason: e.to_string().replace('\n', " ").trim().to_string(),
    })?;
    let top = Tab {
        file,
        path: String::new(),
        t: &table,
    };
    top.only(&[
        "name",
        "description",
        "geometry",
        "body",
        "propeller",
        "motor",
        "esc",
        "battery",
        "drag",
        "ground",
        "inertia_kg_m2",
        "mass_kg",
        "rotor",
    ])?;
    let name = top
        .str("name")?
        .ok_or_else(|| top.err("name", "missing field"))?
        .to_string();
    let description = top.str("description")?.unwrap_or("").to_string();

    let propeller = parse_propeller(&top.req_sub("propeller")?)?;
    let k = top.req_sub("propeller")?.pos("thrust_coeff")?;
    let d = top.req_sub("propeller")?.pos("torque_coeff")?;
    let motor = parse_motor(&top.req_sub("motor")?)?;
    let esc = match top.sub("esc")? {
        None => Esc {
            resistance_ohm: 0.0,
        },
        Some(t) => {
            t.only(&["resistance_ohm"])?;
            Esc {
                resistance_ohm: t.opt_f64("resistance_ohm")?.unwrap_or(0.0).max(0.0),
            }
        }
    };
    let battery = parse_battery(&top.req_sub("battery")?)?;
    let drag = parse_drag(&top.req_sub("drag")?)?;
    let ground = parse_ground(top.sub("ground")?)?;

    // Rotor placement.
    let geo = top.req_sub("geometry")?;
    geo.only(&["layout", "arm_length_m", "rotor_height_m"])?;
    let layout = match geo.str("layout")? {
        Some("x") => Layout::X,
        Some("plus") | Some("+") => Layout::Plus,
        Some("custom") => Layout::Custom,
        Some(other) => {
            return Err(geo.err(
                "layout",
                format!("unknown layout `{other}` (expected x, plus or custom)"),
            ))
        }
        None => return Err(geo.err("layout", "missing field")),
    };
    let rotor_height_m = geo.opt_f64("rotor_height_m")?.unwrap_or(0.0);
    let j_rotor =
        0.5 * propeller.mass_kg * (propeller.diameter_m / 2.0).powi(2) + motor.rotor_inertia_kg_m2;
    let mk = |p: Vec3, spin: f64| RotorGeometry {
        position_frd_m: p,
        spin,
        thrust_coeff: k,
        torque_coeff: d,
        inertia_kg_m2: j_rotor,
    };
    let (rotors, arm_length_m) = match layout {
        Layout::X | Layout::Plus => {
            if top.t.contains_key("rotor") {
                return Err(top.err("rotor", "a rotor list needs geometry.layout = \"custom\""));
            }
            let l = geo.pos("arm_length_m")?;
            let h = rotor_height_m;
            let s = l * std::f64::consts::FRAC_1_SQRT_2;
            let r = if layout == Layout::X {
                [
                    mk(Vec3::new(s, s, h), -1.0),
                    mk(Vec3::new(-s, -s, h), -1.0),
                    mk(Vec3::new(s, -s, h), 1.0),
                    mk(Vec3::new(-s, s, h), 1.0),
                ]
            } else {
                [
                    mk(Vec3::new(0.0, l, h), -1.0),
                    mk(Vec3::new(0.0, -l, h), -1.0),
                    mk(Vec3::new(l, 0.0, h), 1.0),
                    mk(Vec3::new(-l, 0.0, h), 1.0),
                ]
            };
            (r, l)
        }
        Layout::Custom => {
            let list = match top.t.get("rotor") {
                Some(Value::Array(a)) => a,
                Some(_) => return Err(top.err("rotor", "must be an array of tables [[rotor]]")),
                None => {
                    return Err(top.err("rotor", "missing field (custom layout needs 4 [[rotor]])"))
                }
            };
            if list.len() != 4 {
                return Err(top.err(
                    "rotor",
                    format!("need exactly 4 rotors, got {}", list.len()),
                ));
            }
            let mut out = [mk(Vec3::zeros(), 1.0); 4];
            for (i, v) in list.iter().enumerate() {
                let t = match v {
                    Value::Table(t) => t,
                    _ => return Err(top.err(&format!("rotor[{i}]"), "must be a table")),
                };
                let rt = Tab {
                    file,
                    path: format!("rotor[{i}]"),
                    t,
                };
                rt.only(&["position_frd_m", "spin"])?;
                let p = rt.vec3("position_frd_m", false)?;
                let spin = rt.f64("spin")?;
                if spin != 1.0 && spin != -1.0 {
                    return Err(rt.err(
                        "spin",
                        format!("must be +1 (CW from above) or -1, got {spin}"),
                    ));
                }
                out[i] = mk(p, spin);
            }
            let mean = out
                .iter()
                .map(|r| r.position_frd_m.xy().norm())
                .sum::<f64>()
                / 4.0;
            (out, mean)
        }
    };

    // Mass and inertia: composed from components (seed 000) unless given.
    let body = top.sub("body")?;
    let body_box = match &body {
        Some(b) => {
            b.only(&["mass_kg", "side_m", "height_m"])?;
            Some(BodyBox {
                mass_kg: b.pos("mass_kg")?,
                side_m: b.pos("side_m")?,
                height_m: b.pos("height_m")?,
            })
        }
        None => None,
    };
    let given_mass = top.opt_f64("mass_kg")?;
    if let Some(m) = given_mass {
        if m <= 0.0 {
            return Err(top.err("mass_kg", format!("must be > 0, got {m}")));
        }
    }
    let given_inertia = match top.t.get("inertia_kg_m2") {
        None => None,
        Some(Value::Array(rows)) if rows.len() == 3 => {
            let mut m = Mat3::zeros();
            for (i, row) in rows.iter().enumerate() {
                let key = format!("inertia_kg_m2[{i}]");
                let r = match row {
                    Value::Array(r) if r.len() == 3 => r,
                    _ => return Err(top.err(&key, "must be a row of 3 numbers")),
                };
                for (j, v) in r.iter().enumerate() {
                    m[(i, j)] = top.num(&key, v)?;
                }
            }
            Some(m)
        }
        Some(_) => return Err(top.err("inertia_kg_m2", "must be a 3x3 array of numbers")),
    };
    let (mass_kg, inertia_kg_m2, from_components) = match (given_mass, given_inertia, body_box) {
        (_, Some(i), _) => {
            let m = match (given_mass, body_box) {
                (Some(m), _) => m,
                (None, Some(b)) => component_mass(&b, &motor, &propeller),
                (None, None) => return Err(top.err("mass_kg", "missing field (no [body] either)")),
            };
            (m, i, false)
        }
        (None, None, Some(b)) => (
            component_mass(&b, &motor, &propeller),
            component_inertia(&b, &motor, &propeller, &rotors),
            true,
        ),
        (Some(_), None, Some(_)) => {
            return Err(top.err(
                "mass_kg",
                "give either [body] (mass composed from components) or mass_kg with inertia_kg_m2",
            ))
        }
        (_, None, None) => {
            return Err(top.err("body", "missing table (or give mass_kg and inertia_kg_m2)"))
        }
    };
    check_inertia(&top, &inertia_kg_m2)?;

    let mut a = Airframe {
        name,
        description,
        source: file.to_string(),
        mass_kg,
        inertia_kg_m2,
        inertia_from_components: from_components,
        rotors,
        max_rotor_speed_rad_s: 0.0,
        layout,
        arm_length_m,
        body_box: if from_components { body_box } else { None },
        propeller,
        motor,
        esc,
        battery,
        drag,
        ground,
    };
    let (w_max, _) = a.steady_state_at_command(1.0, a.battery.full_voltage_v());
    a.max_rotor_speed_rad_s = w_max;
    let sum_k: f64 = a.rotors.iter().map(|r| r.thrust_coeff).sum();
    if sum_k * w_max * w_max <= a.mass_kg * crate::GRAVITY_M_S2 {
        return Err(top.err(
            "propeller.thrust_coeff",
            format!(
                "maximum thrust {:.2} N does not lift the weight {:.2} N",
                sum_k * w_max * w_max,
                a.mass_kg * crate::GRAVITY_M_S2
            ),
        ));
    }
    Ok(a)
}

fn parse_propeller(t: &Tab) -> Result<Propeller, AirframeError> {
    t.only(&[
        "diameter_m",
        "pitch_m",
        "mass_kg",
        "thrust_coeff",
        "torque_coeff",
        "blade_element",
    ])?;
    let blade_element = match t.sub("blade_element")? {
        None => None,
        Some(b) => {
            b.only(&[
                "enabled",
                "root_pitch_rad",
                "twist_rad",
                "lift_slope_per_rad",
                "profile_drag_coeff",
            ])?;
            let be = BladeElement {
                root_pitch_rad: b.f64("root_pitch_rad")?,
                twist_rad: b.f64("twist_rad")?,
                lift_slope_per_rad: b.pos("lift_slope_per_rad")?,
                profile_drag_coeff: b.nonneg("profile_drag_coeff")?,
            };
            // Hover thrust coefficient per unit solidity must be positive (seed 002 (15) at mu=0
            // with the hover inflow) or the calibration to k w^2 is meaningless.
            let base = be.root_pitch_rad / 6.0 - be.twist_rad / 8.0;
            if base <= 0.0 {
                return Err(b.err(
                    "root_pitch_rad",
                    "theta_0/6 - theta_tw/8 must be > 0 (no thrust at hover)",
                ));
            }
            if b.bool("enabled")?.unwrap_or(true) {
                Some(be)
            } else {
                None
            }
        }
    };
    Ok(Propeller {
        diameter_m: t.pos("diameter_m")?,
        pitch_m: t.pos("pitch_m")?,
        mass_kg: t.nonneg("mass_kg")?,
        blade_element,
    })
}

fn parse_motor(t: &Tab) -> Result<Motor, AirframeError> {
    t.only(&[
        "model",
        "kv_rpm_per_v",
        "resistance_ohm",
        "inductance_h",
        "rotor_inertia_kg_m2",
        "friction_n_m_s_rad",
        "mass_kg",
        "radius_m",
        "height_m",
    ])?;
    let model = match t.str("model")?.unwrap_or("dc") {
        "dc" => MotorModel::Dc,
        "first_order" => MotorModel::FirstOrder,
        other => {
            return Err(t.err(
                "model",
                format!("unknown motor model `{other}` (expected dc or first_order)"),
            ))
        }
    };
    let kv = t.pos("kv_rpm_per_v")?;
    let inductance_h = match model {
        MotorModel::Dc => t.pos("inductance_h")?,
        MotorModel::FirstOrder => t.opt_f64("inductance_h")?.unwrap_or(0.0).max(0.0),
    };
    Ok(Motor {
        model,
        kv_rpm_per_v: kv,
        kphi_v_s_rad: 60.0 / (2.0 * std::f64::consts::PI * kv),
        resistance_ohm: t.pos("resistance_ohm")?,
        inductance_h,
        rotor_inertia_kg_m2: t.nonneg("rotor_inertia_kg_m2")?,
        friction_n_m_s_rad: t.nonneg("friction_n_m_s_rad")?,
        mass_kg: t.nonneg("mass_kg")?,
        radius_m: t.nonneg("radius_m")?,
        height_m: t.nonneg("height_m")?,
    })
}

fn parse_battery(t: &Tab) -> Result<Battery, AirframeError> {
    t.only(&[
        "cells",
        "capacity_mah",
        "internal_resistance_ohm",
        "avionics_current_a",
        "ocv_soc",
        "ocv_v_per_cell",
    ])?;
    let cells = t.pos("cells")?;
    if cells.fract() != 0.0 || cells > 24.0 {
        return Err(t.err(
            "cells",
            format!("must be a whole number 1..24, got {cells}"),
        ));
    }
    let soc = t
        .array("ocv_soc")?
        .ok_or_else(|| t.err("ocv_soc", "missing field"))?;
    let v = t
        .array("ocv_v_per_cell")?
        .ok_or_else(|| t.err("ocv_v_per_cell", "missing field"))?;
    if soc.len() < 2 || soc.len() > OCV_TABLE_MAX {
        return Err(t.err(
            "ocv_soc",
            format!("need 2..{OCV_TABLE_MAX} points, got {}", soc.len()),
        ));
    }
    if v.len() != soc.len() {
        return Err(t.err(
            "ocv_v_per_cell",
            format!(
                "needs as many points as ocv_soc ({}), got {}",
                soc.len(),
                v.len()
            ),
        ));
    }
    if soc.windows(2).any(|w| w[1] <= w[0]) || soc[0] < 0.0 || soc[soc.len() - 1] > 1.0 {
        return Err(t.err("ocv_soc", "must increase strictly within 0..1"));
    }
    if v.iter().any(|x| *x <= 0.0) {
        return Err(t.err("ocv_v_per_cell", "voltages must be > 0"));
    }
    Ok(Battery {
        cells: cells as u8,
        capacity_mah: t.pos("capacity_mah")?,
        internal_resistance_ohm: t.nonneg("internal_resistance_ohm")?,
        avionics_current_a: t.nonneg("avionics_current_a")?,
        ocv_soc: soc,
        ocv_v_per_cell: v,
    })
}

fn parse_drag(t: &Tab) -> Result<Drag, AirframeError> {
    t.only(&[
        "linear_n_s_m",
        "quadratic_cd_area_m2",
        "rotational_n_m_s_rad",
    ])?;
    Ok(Drag {
        linear_n_s_m: t.vec3("linear_n_s_m", true)?,
        quadratic_cd_area_m2: t.vec3("quadratic_cd_area_m2", true)?,
        rotational_n_m_s_rad: t.vec3("rotational_n_m_s_rad", true)?,
    })
}

fn parse_ground(t: Option<Tab>) -> Result<Ground, AirframeError> {
    let (speed, tilt_deg) = match t {
        None => (3.0, 60.0),
        Some(t) => {
            t.only(&["crash_speed_m_s", "crash_tilt_deg"])?;
            (
                match t.opt_f64("crash_speed_m_s")? {
                    Some(x) if x <= 0.0 => return Err(t.err("crash_speed_m_s", "must be > 0")),
                    Some(x) => x,
                    None => 3.0,
                },
                match t.opt_f64("crash_tilt_deg")? {
                    Some(x) if x <= 0.0 || x > 180.0 => {
                        return Err(t.err("crash_tilt_deg", "must be in (0, 180]"))
                    }
                    Some(x) => x,
                    None => 60.0,
                },
            )
        }
    };
    Ok(Ground {
        crash_speed_m_s: speed,
        crash_tilt_rad: tilt_deg.to_radians(),
    })
}

fn component_mass(b: &BodyBox, m: &Motor, p: &Propeller) -> f64 {
    // seed 000: M = m_b + 4 (m_m + m_r)
    b.mass_kg + 4.0 * (m.mass_kg + p.mass_kg)
}

/// Inertia tensor about the origin from seed 000's components, each about its own centre
/// and moved to the rotor position with the parallel-axis theorem `m (|p|² E − p pᵀ)`.
/// For rotors on the axes (+ layout) at z = 0 this is exactly seed 000's I_r and I_m.
fn component_inertia(b: &BodyBox, m: &Motor, p: &Propeller, rotors: &[RotorGeometry; 4]) -> Mat3 {
    // Body box: seed 000 I_b = diag(m(a²+h²)/12, m(a²+h²)/12, m a²/6).
    let a2 = b.side_m * b.side_m;
    let h2 = b.height_m * b.height_m;
    let ixx_b = b.mass_kg * (a2 + h2) / 12.0;
    let mut i = Mat3::from_diagonal(&Vec3::new(ixx_b, ixx_b, b.mass_kg * a2 / 6.0));
    // Propeller: thin disc radius l: diag(m l²/4, m l²/4, m l²/2) (seed 000).
    let l2 = (p.diameter_m / 2.0).powi(2);
    let prop_local = Mat3::from_diagonal(&Vec3::new(
        p.mass_kg * l2 / 4.0,
        p.mass_kg * l2 / 4.0,
        p.mass_kg * l2 / 2.0,
    ));
    // Motor: solid cylinder radius r_m height h_m: diag(m(3r²+h²)/12, same, m r²/2) (seed 000).
    let rm2 = m.radius_m * m.radius_m;
    let hm2 = m.height_m * m.height_m;
    let it = m.mass_kg * (3.0 * rm2 + hm2) / 12.0;
    let motor_local = Mat3::from_diagonal(&Vec3::new(it, it, m.mass_kg * rm2 / 2.0));
    let shift =
        |mass: f64, r: &Vec3| mass * (Mat3::identity() * r.norm_squared() - r * r.transpose());
    for r in rotors {
        let pos = r.position_frd_m;
        i += prop_local + shift(p.mass_kg, &pos);
        i += motor_local + shift(m.mass_kg, &pos);
    }
    clean_products_of_inertia(i)
}

/// Products of inertia smaller than 1e-12 of the largest moment set to exactly 0: they are
/// rounding noise of a symmetric layout (rotor positions from cos 45° and sin 45°, which
/// differ in the last bit), not mass distribution, and an exactly diagonal tensor lets
/// the rigid body and the rate loop take their diagonal paths.
fn clean_products_of_inertia(mut i: Mat3) -> Mat3 {
    let tol = 1e-12 * i.diagonal().amax();
    for (r, c) in [(0, 1), (0, 2), (1, 2)] {
        if i[(r, c)].abs() < tol && i[(c, r)].abs() < tol {
            i[(r, c)] = 0.0;
            i[(c, r)] = 0.0;
        }
    }
    i
}

fn check_inertia(top: &Tab, i: &Mat3) -> Result<(), AirframeError> {
    if (i - i.transpose()).amax() > 1e-12 * i.amax().max(1e-30) {
        return Err(top.err("inertia_kg_m2", "must be symmetric"));
    }
    // positive definite (Sylvester)
    let d1 = i[(0, 0)];
    let d2 = i[(0, 0)] * i[(1, 1)] - i[(0, 1)] * i[(1, 0)];
    let d3 = i.determinant();
    if d1 <= 0.0 || d2 <= 0.0 || d3 <= 0.0 {
        return Err(top.err("inertia_kg_m2", "must be positive definite"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(replace: &str, by: &str) -> String {
        assert!(X650_TOML.contains(replace), "{replace}");
        X650_TOML.replacen(replace, by, 1)
    }

    #[test]
    fn missing_field_is_named() {
        let e = parse(&with("kv_rpm_per_v = 640.0", ""), "f.toml").unwrap_err();
        assert_eq!(e.field, "motor.kv_rpm_per_v");
        assert!(e.reason.contains("missing"), "{e}");
        assert!(e
            .to_string()
            .starts_with("f.toml: field `motor.kv_rpm_per_v`:"));
    }

    #[test]
    fn negative_mass_refused() {
        let e = parse(&with("mass_kg = 1.00", "mass_kg = -1.0"), "f.toml").unwrap_err();
        assert_eq!(e.field, "body.mass_kg");
        assert!(e.reason.contains("> 0"), "{e}");
    }

    #[test]
    fn nan_refused() {
        let e = parse(
            &with("resistance_ohm = 0.10", "resistance_ohm = nan"),
            "f.toml",
        )
        .unwrap_err();
        assert_eq!(e.field, "motor.resistance_ohm");
        assert!(e.reason.contains("finite"), "{e}");
    }

    #[test]
    fn unknown_key_refused() {
        let e = parse(&with("[motor]", "[motor]\nkv_rmp_per_v = 3"), "f.toml").unwrap_err();
        assert_eq!(e.field, "motor.kv_rmp_per_v");
        assert!(e.reason.contains("unknown key"), "{e}");
    }

    #[test]
    fn plus_layout_and_explicit_inertia() {
        let a = parse(&with("layout = \"x\"", "layout = \"plus\""), "p.toml").unwrap();
        assert_eq!(a.layout, Layout::Plus);
        assert!((a.rotors[2].position_frd_m.x - 0.325).abs() < 1e-12);
        // explicit inertia replaces the composed one
        let t = with(
            "name = \"x650\"",
            "name = \"x650\"\nmass_kg = 1.5\ninertia_kg_m2 = [[0.03,0,0],[0,0.03,0],[0,0,0.05]]",
        );
        let a = parse(&t, "i.toml").unwrap();
        assert_eq!(a.mass_kg, 1.5);
        assert_eq!(a.inertia_kg_m2[(2, 2)], 0.05);
        assert!(!a.inertia_from_components);
    }

    #[test]
    fn custom_rotor_list() {
        let rotors = "\n[[rotor]]\nposition_frd_m = [0.2, 0.25, -0.03]\nspin = -1\n\
            [[rotor]]\nposition_frd_m = [-0.2, -0.25, -0.03]\nspin = -1\n\
            [[rotor]]\nposition_frd_m = [0.2, -0.25, -0.03]\nspin = 1\n\
            [[rotor]]\nposition_frd_m = [-0.2, 0.25, -0.03]\nspin = 1\n";
        let t = with("layout = \"x\"", "layout = \"custom\"") + rotors;
        let a = parse(&t, "c.toml").unwrap();
        assert_eq!(a.layout, Layout::Custom);
        assert_eq!(a.rotors[1].position_frd_m, Vec3::new(-0.2, -0.25, -0.03));
        assert_eq!(a.rotors[2].spin, 1.0);
        // three rotors: refused
        let cut = t.rfind("[[rotor]]").unwrap();
        let e = parse(&t[..cut], "c.toml").unwrap_err();
        assert_eq!(e.field, "rotor");
        // bad spin
        let e = parse(&t.replacen("spin = 1", "spin = 0.5", 1), "c.toml").unwrap_err();
        assert_eq!(e.field, "rotor[2].spin");
    }

    #[test]
    fn seed000_inertia_formula_for_plus_layout_at_rotor_plane() {
        // rotors on the axes at z = 0: Ixx = body + 2 (prop_t + m r^2) + 2 prop_t + motors...
        let a = parse(
            &with("layout = \"x\"", "layout = \"plus\"")
                .replace("rotor_height_m = -0.03", "rotor_height_m = 0.0"),
            "p.toml",
        )
        .unwrap();
        let (mb, ab, hb) = (1.0, 0.2, 0.1);
        let (mr, l) = (0.015, 0.1015);
        let (mm, rm, hm) = (0.075, 0.014, 0.03);
        let r = 0.325;
        let ib = mb * (ab * ab + hb * hb) / 12.0;
        // seed 000 I_r sums: 2 * (m l^2/4) + 2 * (m l^2/4 + m r^2)
        let ir_xx = 4.0 * mr * l * l / 4.0 + 2.0 * mr * r * r;
        let ir_zz = 4.0 * (mr * l * l / 2.0 + mr * r * r);
        // seed 000 I_m: (1/3) m_m (3 r_m^2 + h_m^2 + 6 r^2) about x; 2 m_m (r_m^2 + 2 r^2) about z
        let im_xx = mm * (3.0 * rm * rm + hm * hm + 6.0 * r * r) / 3.0;
        let im_zz = 2.0 * mm * (rm * rm + 2.0 * r * r);
        assert!((a.inertia_kg_m2[(0, 0)] - (ib + ir_xx + im_xx)).abs() < 1e-12);
        assert!((a.inertia_kg_m2[(2, 2)] - (mb * ab * ab / 6.0 + ir_zz + im_zz)).abs() < 1e-12);
    }

    #[test]
    fn rounding_noise_in_the_products_of_inertia_is_zero_and_real_products_stay() {
        // The X layout's rotor positions (cos 45°, sin 45°) leave ~1e-19 kg m² in the
        // products of inertia; the composed x650 tensor is exactly diagonal.
        let a = parse(X650_TOML, "x650.toml").unwrap();
        let i = a.inertia_kg_m2;
        assert!(
            i[(0, 1)] == 0.0 && i[(0, 2)] == 0.0 && i[(1, 2)] == 0.0,
            "{i}"
        );
        assert!(i == i.transpose());
        let mut j = Mat3::from_diagonal(&Vec3::new(0.03, 0.03, 0.05));
        j[(0, 1)] = -8.67e-19;
        j[(1, 0)] = -8.67e-19;
        j[(0, 2)] = 1e-6; // a real product of inertia (a tenth of a gram-metre² off axis)
        j[(2, 0)] = 1e-6;
        let c = clean_products_of_inertia(j);
        assert_eq!((c[(0, 1)], c[(1, 0)]), (0.0, 0.0));
        assert_eq!((c[(0, 2)], c[(2, 0)]), (1e-6, 1e-6));
    }
}
