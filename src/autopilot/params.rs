//! Parameters: declared once each (name in PX4 style, type, default, range, unit,
//! description). The same declarations serve the controller, the navigator, the CLI and
//! MAVLink's parameter protocol.
//!
//! Each module that owns parameters exports a `pub const PARAMS: &[ParamDef]`; [`ALL`]
//! gathers them; [`ParamStore`] holds the current values in declaration order (that order
//! is the MAVLink `param_index`).

/// A parameter's type on the wire (PX4: REAL32 or INT32).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamKind {
    Float,
    Int,
}

/// One parameter declaration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamDef {
    /// PX4-style name, at most 16 characters.
    pub name: &'static str,
    pub kind: ParamKind,
    pub default: f64,
    pub min: f64,
    pub max: f64,
    /// Unit as PX4 writes it ("m/s", "rad/s", "" for none).
    pub unit: &'static str,
    pub description: &'static str,
}

/// Why a parameter could not be set.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamError {
    UnknownName(String),
    NotFinite {
        name: &'static str,
    },
    OutOfRange {
        name: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
    NotInteger {
        name: &'static str,
        value: f64,
    },
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamError::UnknownName(n) => write!(f, "unknown parameter {n}"),
            ParamError::NotFinite { name } => write!(f, "{name}: value is not a finite number"),
            ParamError::OutOfRange {
                name,
                value,
                min,
                max,
            } => {
                write!(f, "{name}: {value} out of range [{min}, {max}]")
            }
            ParamError::NotInteger { name, value } => {
                write!(f, "{name}: {value} is not an integer")
            }
        }
    }
}

impl std::error::Error for ParamError {}

/// The declarations of every module, in MAVLink index order.
pub fn all() -> Vec<&'static ParamDef> {
    let tables: &[&[ParamDef]] = &[
        SYSTEM,
        crate::autopilot::commander::PARAMS,
        crate::autopilot::control::PARAMS,
        crate::autopilot::navigator::PARAMS,
        crate::autopilot::failsafe::geofence::PARAMS,
        crate::autopilot::failsafe::position::PARAMS,
        crate::autopilot::failsafe::failure_detector::PARAMS,
        crate::autopilot::calibration::PARAMS,
        crate::autopilot::failsafe::PARAMS,
        crate::sim::sim_battery::PARAMS,
        crate::autopilot::navigator::rtl_cone::PARAMS,
        crate::autopilot::navigator::orbit::PARAMS,
        crate::autopilot::navigator::follow_target::PARAMS,
    ];
    tables.iter().flat_map(|t| t.iter()).collect()
}

/// System-wide parameters MAVSDK reads.
pub const SYSTEM: &[ParamDef] = &[ParamDef {
    name: "SYS_FAILURE_EN",
    kind: ParamKind::Int,
    default: 0.0,
    min: 0.0,
    max: 1.0,
    unit: "",
    description: "Enable failure injection (MAV_CMD_INJECT_FAILURE); 0 = refused",
}];

/// Current values of every declared parameter.
#[derive(Clone, Debug)]
pub struct ParamStore {
    defs: Vec<&'static ParamDef>,
    values: Vec<f64>,
    /// Bumped on every successful set, so consumers can re-read lazily.
    generation: u64,
}

impl Default for ParamStore {
    fn default() -> Self {
        Self::new(all())
    }
}

impl ParamStore {
    /// A store holding `defs` at their defaults.
    pub fn new(defs: Vec<&'static ParamDef>) -> Self {
        let values = defs.iter().map(|d| d.default).collect();
        Self {
            defs,
            values,
            generation: 0,
        }
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.defs.len()
    }

    /// True when no parameter is declared.
    pub fn is_empty(&self) -> bool {
        self.defs.is_empty()
    }

    /// Index of a parameter by name.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.defs.iter().position(|d| d.name == name)
    }

    /// Declaration and value at `index`.
    pub fn at(&self, index: usize) -> Option<(&'static ParamDef, f64)> {
        Some((*self.defs.get(index)?, self.values[index]))
    }

    /// Value by name; panics only on a name no module declared (a programming error).
    pub fn get(&self, name: &str) -> f64 {
        match self.index_of(name) {
            Some(i) => self.values[i],
            None => panic!("parameter {name} is not declared"),
        }
    }

    /// Change counter: differs after any successful [`ParamStore::set`].
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Set a value after type and range checks; an invalid value is not applied.
    pub fn set(&mut self, name: &str, value: f64) -> Result<usize, ParamError> {
        let i = self
            .index_of(name)
            .ok_or_else(|| ParamError::UnknownName(name.to_string()))?;
        let d = self.defs[i];
        if !value.is_finite() {
            return Err(ParamError::NotFinite { name: d.name });
        }
        if d.kind == ParamKind::Int && value.fract() != 0.0 {
            return Err(ParamError::NotInteger {
                name: d.name,
                value,
            });
        }
        if value < d.min || value > d.max {
            return Err(ParamError::OutOfRange {
                name: d.name,
                value,
                min: d.min,
                max: d.max,
            });
        }
        self.values[i] = value;
        self.generation += 1;
        Ok(i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_checks_range_type_and_finiteness() {
        let mut p = ParamStore::default();
        assert_eq!(p.get("SYS_FAILURE_EN"), 0.0);
        assert!(matches!(
            p.set("SYS_FAILURE_EN", 2.0),
            Err(ParamError::OutOfRange { .. })
        ));
        assert!(matches!(
            p.set("SYS_FAILURE_EN", 0.5),
            Err(ParamError::NotInteger { .. })
        ));
        assert!(matches!(
            p.set("SYS_FAILURE_EN", f64::NAN),
            Err(ParamError::NotFinite { .. })
        ));
        assert!(matches!(
            p.set("NOPE", 1.0),
            Err(ParamError::UnknownName(_))
        ));
        assert_eq!(p.generation(), 0);
        p.set("SYS_FAILURE_EN", 1.0).unwrap();
        assert_eq!(p.get("SYS_FAILURE_EN"), 1.0);
        assert_eq!(p.generation(), 1);
    }

    #[test]
    fn names_are_unique_and_fit_mavlink() {
        let defs = all();
        for (i, d) in defs.iter().enumerate() {
            assert!(d.name.len() <= 16, "{} longer than 16", d.name);
            assert!(
                d.min <= d.default && d.default <= d.max,
                "{} default out of range",
                d.name
            );
            assert!(
                defs[..i].iter().all(|o| o.name != d.name),
                "{} declared twice",
                d.name
            );
        }
    }
}
