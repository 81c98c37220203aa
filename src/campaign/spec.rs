//! The campaign spec (TOML): which missions, airframes, seeds, winds and parameter
//! overrides to fly, as fixed values, a grid (cartesian product of lists) and/or random
//! draws from stated distributions. Every error names the file, line and field.
//!
//! Run `r` of a spec with `G` grid points and `D` draws is grid point `r / D`, draw `r % D`.
//! A draw's random numbers come from its own generator, seeded from `random_seed` and
//! `r` alone (SplitMix64), so any run — and so any shard — is computed without the others
//! and the same spec gives the same runs, bit for bit.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::autopilot::mission::MissionItem;
use crate::autopilot::params::{self, ParamKind};
use crate::world::Airframe;

/// A spec error: "FILE:LINE: FIELD: reason".
#[derive(Clone, Debug, PartialEq)]
pub struct SpecError(pub String);

impl std::fmt::Display for SpecError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// A value of a factor.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Str(String),
    Num(f64),
}

/// How a factor varies across runs.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    Fixed(Value),
    Grid(Vec<Value>),
    Random(Dist),
}

/// A distribution of a random factor.
#[derive(Clone, Debug, PartialEq)]
pub enum Dist {
    /// `{ uniform = [lo, hi] }`: uniform on [lo, hi).
    Uniform(f64, f64),
    /// `{ normal = [mean, std] }`, clamped into the factor's valid range.
    Normal(f64, f64),
    /// `{ integer = [lo, hi] }`: uniform on the integers lo..=hi.
    Integer(u64, u64),
    /// `{ choice = [a, b, ...] }`: one of the values, equally likely.
    Choice(Vec<Value>),
}

/// What a factor sets.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Factor {
    Mission,
    Airframe,
    Seed,
    WindSpeed,
    WindFrom,
    Gust,
    Param(String),
}

impl Factor {
    fn key(&self) -> String {
        match self {
            Factor::Mission => "mission".into(),
            Factor::Airframe => "airframe".into(),
            Factor::Seed => "seed".into(),
            Factor::WindSpeed => "wind_speed_m_s".into(),
            Factor::WindFrom => "wind_from_deg".into(),
            Factor::Gust => "gust_m_s".into(),
            Factor::Param(n) => format!("params.{n}"),
        }
    }

    /// Valid numeric range (inclusive) and whether the value must be an integer.
    fn range(&self) -> Option<(f64, f64, bool)> {
        match self {
            Factor::Mission | Factor::Airframe => None,
            // Seeds are stored as Parquet INT64.
            Factor::Seed => Some((0.0, i64::MAX as f64, true)),
            Factor::WindSpeed | Factor::Gust => Some((0.0, 40.0, false)),
            Factor::WindFrom => Some((-360.0, 720.0, false)),
            Factor::Param(n) => params::all()
                .into_iter()
                .find(|d| d.name == n)
                .map(|d| (d.min, d.max, d.kind == ParamKind::Int)),
        }
    }
}

/// The inputs of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInputs {
    pub run: u64,
    /// The mission as the spec names it.
    pub mission: String,
    pub airframe: String,
    pub seed: u64,
    pub wind_speed_m_s: f64,
    pub wind_from_deg: f64,
    pub gust_m_s: f64,
    /// Values of [`Spec::param_names`], in that order.
    pub params: Vec<f64>,
}

/// A loaded mission: its items, the file's numbers for them, and its home.
#[derive(Clone, Debug)]
pub struct LoadedMission {
    pub path: PathBuf,
    pub items: Vec<MissionItem>,
    pub numbers: Vec<u32>,
    pub home: Option<crate::autopilot::command::GeoPoint>,
    /// The file's fence and rally items (a `.plan`'s `geoFence`, `rallyPoints`), flown
    /// with the mission as `fly` does.
    pub fence: Vec<MissionItem>,
    pub rally: Vec<MissionItem>,
}

/// A validated spec.
#[derive(Clone, Debug)]
pub struct Spec {
    pub file: PathBuf,
    /// FNV-1a 64 of the spec's text (written into the results, checked by `--resume`).
    pub fingerprint: u64,
    pub random_seed: u64,
    pub draws: u64,
    /// [s] simulated time limit of each run.
    pub timeout_s: f64,
    /// [s since the UNIX epoch] simulated UTC at the start of every run.
    pub start_time_s: u64,
    pub physics_hz: f64,
    /// Every factor, in a fixed order (missing ones have their defaults).
    pub factors: BTreeMap<Factor, Source>,
    pub param_names: Vec<String>,
    /// Grid factors in enumeration order (the first varies slowest) and their sizes.
    grid: Vec<(Factor, usize)>,
    pub missions: BTreeMap<String, LoadedMission>,
    pub airframes: BTreeMap<String, Airframe>,
}

/// One table of the spec: the top level, `[grid]` or `[random]` (the same keys, so one
/// struct; serde's `flatten` would lose the spans). The settings and the nested tables
/// are allowed at the top level only.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawTable {
    random_seed: Option<Spanned<toml::Value>>,
    draws: Option<Spanned<toml::Value>>,
    timeout_s: Option<Spanned<toml::Value>>,
    start_time: Option<Spanned<toml::Value>>,
    physics_hz: Option<Spanned<toml::Value>>,
    mission: Option<Spanned<toml::Value>>,
    airframe: Option<Spanned<toml::Value>>,
    seed: Option<Spanned<toml::Value>>,
    wind_speed_m_s: Option<Spanned<toml::Value>>,
    wind_from_deg: Option<Spanned<toml::Value>>,
    gust_m_s: Option<Spanned<toml::Value>>,
    #[serde(default)]
    params: BTreeMap<String, Spanned<toml::Value>>,
    // In the issue, but not supported by the engine's `fly` on main: rejected by name.
    failures: Option<Spanned<toml::Value>>,
    sensors: Option<Spanned<toml::Value>>,
    grid: Option<Spanned<Box<RawTable>>>,
    random: Option<Spanned<Box<RawTable>>>,
}

/// Most runs one spec may describe.
pub const MAX_RUNS: u64 = 100_000_000;

struct Ctx<'a> {
    file: &'a Path,
    text: &'a str,
}

impl Ctx<'_> {
    fn err(
        &self,
        span: std::ops::Range<usize>,
        field: &str,
        msg: impl std::fmt::Display,
    ) -> SpecError {
        let line = self.text[..span.start.min(self.text.len())]
            .bytes()
            .filter(|b| *b == b'\n')
            .count()
            + 1;
        SpecError(format!("{}:{line}: {field}: {msg}", self.file.display()))
    }
}

/// FNV-1a, 64 bit.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Read and validate a spec file (missions and airframes are loaded here, once).
pub fn load(file: &Path) -> Result<Spec, SpecError> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| SpecError(format!("{}: cannot read: {e}", file.display())))?;
    parse(file, &text)
}

/// Validate spec `text` read from `file` (relative mission paths are from its folder).
pub fn parse(file: &Path, text: &str) -> Result<Spec, SpecError> {
    let cx = Ctx { file, text };
    let raw: RawTable = toml::from_str(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        let msg = e.message().trim().to_string();
        let field = msg
            .split('`')
            .nth(1)
            .filter(|_| msg.starts_with("unknown field"))
            .unwrap_or("spec")
            .to_string();
        cx.err(span, &field, msg)
    })?;
    let num = |v: &Option<Spanned<toml::Value>>,
               field: &str,
               lo: f64,
               hi: f64,
               int: bool,
               default: f64| {
        let Some(v) = v else { return Ok(default) };
        let x = as_num(v.get_ref()).ok_or_else(|| cx.err(v.span(), field, "expected a number"))?;
        check_num(&cx, v.span(), field, x, lo, hi, int)?;
        Ok::<f64, SpecError>(x)
    };
    let random_seed = num(
        &raw.random_seed,
        "random_seed",
        0.0,
        u64::MAX as f64,
        true,
        0.0,
    )? as u64;
    let draws = num(&raw.draws, "draws", 1.0, MAX_RUNS as f64, true, 1.0)? as u64;
    let timeout_s = num(&raw.timeout_s, "timeout_s", 1.0, 1e7, false, 7200.0)?;
    let start_time_s = num(
        &raw.start_time,
        "start_time",
        0.0,
        253_402_300_799.0,
        true,
        1_700_000_000.0,
    )? as u64;
    let physics_hz = num(
        &raw.physics_hz,
        "physics_hz",
        100.0,
        10_000.0,
        false,
        1000.0,
    )?;

    let mut factors: BTreeMap<Factor, (Source, std::ops::Range<usize>, &'static str)> =
        BTreeMap::new();
    let mut grid = Vec::new();
    let empty = RawTable::default();
    for (table, raw_f) in [
        ("", &raw),
        (
            "grid.",
            raw.grid.as_ref().map_or(&empty, |g| g.get_ref().as_ref()),
        ),
        (
            "random.",
            raw.random.as_ref().map_or(&empty, |r| r.get_ref().as_ref()),
        ),
    ] {
        if !table.is_empty() {
            for (key, v) in [
                ("random_seed", &raw_f.random_seed),
                ("draws", &raw_f.draws),
                ("timeout_s", &raw_f.timeout_s),
                ("start_time", &raw_f.start_time),
                ("physics_hz", &raw_f.physics_hz),
            ] {
                if let Some(v) = v {
                    return Err(cx.err(
                        v.span(),
                        &format!("{table}{key}"),
                        "a setting of the top level, not of a table",
                    ));
                }
            }
            if let Some(v) = raw_f
                .grid
                .as_ref()
                .map(|g| g.span())
                .or(raw_f.random.as_ref().map(|r| r.span()))
            {
                return Err(cx.err(
                    v,
                    table.trim_end_matches('.'),
                    "[grid] and [random] are not nested",
                ));
            }
        }
        for (key, v) in [("failures", &raw_f.failures), ("sensors", &raw_f.sensors)] {
            if let Some(v) = v {
                return Err(cx.err(
                    v.span(),
                    &format!("{table}{key}"),
                    "not supported yet: `fly` on this version has no timed failure injection or sensor profiles",
                ));
            }
        }
        let mut entries: Vec<(Factor, &Spanned<toml::Value>)> = Vec::new();
        for (f, v) in [
            (Factor::Mission, &raw_f.mission),
            (Factor::Airframe, &raw_f.airframe),
            (Factor::Seed, &raw_f.seed),
            (Factor::WindSpeed, &raw_f.wind_speed_m_s),
            (Factor::WindFrom, &raw_f.wind_from_deg),
            (Factor::Gust, &raw_f.gust_m_s),
        ] {
            if let Some(v) = v {
                entries.push((f, v));
            }
        }
        for (name, v) in &raw_f.params {
            entries.push((Factor::Param(name.clone()), v));
        }
        // Grid order: as the file lists them.
        entries.sort_by_key(|(_, v)| v.span().start);
        for (f, v) in entries {
            let field = format!("{table}{}", f.key());
            if let Factor::Param(n) = &f {
                if f.range().is_none() {
                    return Err(cx.err(v.span(), &field, format!("unknown parameter {n}")));
                }
            }
            if let Some((_, prev, t)) = factors.get(&f) {
                let line = text[..prev.start].bytes().filter(|b| *b == b'\n').count() + 1;
                return Err(cx.err(
                    v.span(),
                    &field,
                    format!("already given at line {line} (in {}); a factor is fixed, a grid or random, once", if t.is_empty() { "the top level" } else { t.trim_end_matches('.') }),
                ));
            }
            let src = match table {
                "" => Source::Fixed(value(&cx, &f, &field, v.span(), v.get_ref())?),
                "grid." => {
                    let Some(list) = v.get_ref().as_array().filter(|a| !a.is_empty()) else {
                        return Err(cx.err(v.span(), &field, "a grid entry is a non-empty list"));
                    };
                    let vals = list
                        .iter()
                        .map(|x| value(&cx, &f, &field, v.span(), x))
                        .collect::<Result<Vec<_>, _>>()?;
                    grid.push((f.clone(), vals.len()));
                    Source::Grid(vals)
                }
                _ => Source::Random(dist(&cx, &f, &field, v.span(), v.get_ref())?),
            };
            let tname: &'static str = match table {
                "" => "",
                "grid." => "grid.",
                _ => "random.",
            };
            factors.insert(f, (src, v.span(), tname));
        }
    }
    let Some((_, mission_span, _)) = factors.get(&Factor::Mission).cloned() else {
        return Err(SpecError(format!(
            "{}:1: mission: required (a mission file, or a grid/choice of them)",
            file.display()
        )));
    };
    let mut grid_points: u64 = 1;
    for (_, n) in &grid {
        grid_points = grid_points.saturating_mul(*n as u64);
    }
    if grid_points.saturating_mul(draws) > MAX_RUNS {
        return Err(SpecError(format!(
            "{}:1: grid × draws: more than {MAX_RUNS} runs",
            file.display()
        )));
    }
    // Load every mission and airframe a run can name, once.
    let base = file.parent().unwrap_or(Path::new("."));
    let mut missions = BTreeMap::new();
    let mut airframes = BTreeMap::new();
    let strings = |f: &Factor| -> Vec<String> {
        match factors.get(f).map(|(s, _, _)| s) {
            Some(Source::Fixed(Value::Str(s))) => vec![s.clone()],
            Some(Source::Grid(v)) | Some(Source::Random(Dist::Choice(v))) => v
                .iter()
                .filter_map(|x| match x {
                    Value::Str(s) => Some(s.clone()),
                    Value::Num(_) => None,
                })
                .collect(),
            _ => Vec::new(),
        }
    };
    for m in strings(&Factor::Mission) {
        let path = base.join(&m);
        let f = crate::autopilot::mission::file::load(&path)
            .map_err(|e| cx.err(mission_span.clone(), "mission", e))?;
        missions.insert(
            m,
            LoadedMission {
                path,
                items: f.items,
                numbers: f.numbers,
                home: f.home,
                fence: f.fence,
                rally: f.rally,
            },
        );
    }
    let mut afs = strings(&Factor::Airframe);
    if afs.is_empty() {
        afs.push("x650".into());
    }
    for a in afs {
        let span = factors
            .get(&Factor::Airframe)
            .map_or(0..0, |(_, s, _)| s.clone());
        let af = Airframe::load(&a).map_err(|e| cx.err(span, "airframe", e))?;
        airframes.insert(a, af);
    }
    let param_names = factors
        .keys()
        .filter_map(|f| match f {
            Factor::Param(n) => Some(n.clone()),
            _ => None,
        })
        .collect();
    Ok(Spec {
        file: file.to_path_buf(),
        fingerprint: fnv1a64(text.as_bytes()),
        random_seed,
        draws,
        timeout_s,
        start_time_s,
        physics_hz,
        factors: factors.into_iter().map(|(f, (s, _, _))| (f, s)).collect(),
        param_names,
        grid,
        missions,
        airframes,
    })
}

fn as_num(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(x) => Some(*x),
        _ => None,
    }
}

fn check_num(
    cx: &Ctx,
    span: std::ops::Range<usize>,
    field: &str,
    x: f64,
    lo: f64,
    hi: f64,
    int: bool,
) -> Result<(), SpecError> {
    if !x.is_finite() {
        return Err(cx.err(span, field, format!("{x} is not a finite number")));
    }
    if int && x.fract() != 0.0 {
        return Err(cx.err(span, field, format!("{x} is not an integer")));
    }
    if x < lo || x > hi {
        return Err(cx.err(span, field, format!("{x} outside {lo}..{hi}")));
    }
    Ok(())
}

/// One value of factor `f`, checked.
fn value(
    cx: &Ctx,
    f: &Factor,
    field: &str,
    span: std::ops::Range<usize>,
    v: &toml::Value,
) -> Result<Value, SpecError> {
    match f.range() {
        None => match v {
            toml::Value::String(s) if !s.is_empty() => Ok(Value::Str(s.clone())),
            _ => Err(cx.err(span, field, "expected a non-empty string")),
        },
        Some((lo, hi, int)) => {
            let x = as_num(v).ok_or_else(|| cx.err(span.clone(), field, "expected a number"))?;
            check_num(cx, span, field, x, lo, hi, int)?;
            Ok(Value::Num(x))
        }
    }
}

/// A distribution for factor `f`, checked.
fn dist(
    cx: &Ctx,
    f: &Factor,
    field: &str,
    span: std::ops::Range<usize>,
    v: &toml::Value,
) -> Result<Dist, SpecError> {
    let usage = "expected { uniform = [lo, hi] }, { normal = [mean, std] }, { integer = [lo, hi] } or { choice = [...] }";
    let Some(t) = v.as_table().filter(|t| t.len() == 1) else {
        return Err(cx.err(span, field, usage));
    };
    let (kind, args) = t
        .iter()
        .next()
        .ok_or_else(|| cx.err(span.clone(), field, usage))?;
    let list = args
        .as_array()
        .ok_or_else(|| cx.err(span.clone(), field, format!("{kind}: expected a list")))?;
    let range = f.range();
    let pair = || -> Result<(f64, f64), SpecError> {
        let nums: Option<Vec<f64>> = list.iter().map(as_num).collect();
        match nums.as_deref() {
            Some([a, b]) if a.is_finite() && b.is_finite() => Ok((*a, *b)),
            _ => Err(cx.err(
                span.clone(),
                field,
                format!("{kind}: expected two finite numbers"),
            )),
        }
    };
    let (lo, hi, int) = match (kind.as_str(), range) {
        ("choice", _) => {
            if list.is_empty() {
                return Err(cx.err(span, field, "choice: expected a non-empty list"));
            }
            let vals = list
                .iter()
                .map(|x| value(cx, f, field, span.clone(), x))
                .collect::<Result<Vec<_>, _>>()?;
            return Ok(Dist::Choice(vals));
        }
        (_, None) => {
            return Err(cx.err(
                span,
                field,
                "a string factor is random only as { choice = [...] }",
            ))
        }
        (_, Some(r)) => r,
    };
    match kind.as_str() {
        "uniform" | "integer" => {
            let (a, b) = pair()?;
            if a > b {
                return Err(cx.err(
                    span,
                    field,
                    format!("{kind}: lower bound {a} above upper {b}"),
                ));
            }
            check_num(cx, span.clone(), field, a, lo, hi, kind == "integer")?;
            check_num(cx, span.clone(), field, b, lo, hi, kind == "integer")?;
            if kind == "integer" {
                if a < 0.0 {
                    return Err(cx.err(span, field, "integer: bounds must be >= 0"));
                }
                Ok(Dist::Integer(a as u64, b as u64))
            } else if int {
                Err(cx.err(
                    span,
                    field,
                    "an integer factor: use { integer = [lo, hi] } or { choice = [...] }",
                ))
            } else {
                Ok(Dist::Uniform(a, b))
            }
        }
        "normal" => {
            let (m, s) = pair()?;
            if int {
                return Err(cx.err(
                    span,
                    field,
                    "an integer factor: use { integer = [lo, hi] } or { choice = [...] }",
                ));
            }
            if s < 0.0 {
                return Err(cx.err(span, field, format!("normal: standard deviation {s} < 0")));
            }
            Ok(Dist::Normal(m, s))
        }
        _ => Err(cx.err(
            span,
            field,
            format!("unknown distribution {kind:?}: {usage}"),
        )),
    }
}

/// SplitMix64: the per-run generator of the random draws.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform on [0, 1) with 53 bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform on 0..n (n > 0), by rejection (no modulo bias).
    pub fn below(&mut self, n: u64) -> u64 {
        let zone = u64::MAX - (u64::MAX % n);
        loop {
            let x = self.next_u64();
            if x < zone {
                return x % n;
            }
        }
    }
}

impl Spec {
    /// Number of runs the spec describes.
    pub fn runs(&self) -> u64 {
        self.grid.iter().map(|(_, n)| *n as u64).product::<u64>() * self.draws
    }

    /// The inputs of run `run` (< [`Spec::runs`]).
    pub fn inputs(&self, run: u64) -> RunInputs {
        let mut point = run / self.draws;
        let mut grid_index: BTreeMap<&Factor, usize> = BTreeMap::new();
        for (f, n) in self.grid.iter().rev() {
            grid_index.insert(f, (point % *n as u64) as usize);
            point /= *n as u64;
        }
        let mut rng = SplitMix64::new(self.random_seed ^ SplitMix64::new(run).next_u64());
        let mut get = |f: &Factor| -> Option<Value> {
            Some(match self.factors.get(f)? {
                Source::Fixed(v) => v.clone(),
                Source::Grid(v) => v[grid_index.get(f).copied().unwrap_or(0)].clone(),
                Source::Random(d) => {
                    let (lo, hi, _) = f.range().unwrap_or((f64::MIN, f64::MAX, false));
                    match d {
                        Dist::Uniform(a, b) => Value::Num(a + (b - a) * rng.next_f64()),
                        Dist::Normal(m, s) => {
                            // Box–Muller; u1 in (0, 1].
                            let u1 = 1.0 - rng.next_f64();
                            let u2 = rng.next_f64();
                            let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                            Value::Num((m + s * z).clamp(lo, hi))
                        }
                        Dist::Integer(a, b) => {
                            let span = b - a;
                            let k = if span == u64::MAX {
                                rng.next_u64()
                            } else {
                                a + rng.below(span + 1)
                            };
                            Value::Num(k as f64)
                        }
                        Dist::Choice(v) => v[rng.below(v.len() as u64) as usize].clone(),
                    }
                }
            })
        };
        let s = |v: Option<Value>, d: &str| match v {
            Some(Value::Str(s)) => s,
            _ => d.to_string(),
        };
        let n = |v: Option<Value>, d: f64| match v {
            Some(Value::Num(x)) => x,
            _ => d,
        };
        // Fixed order of the draws, so adding a fixed factor does not move the others.
        let mission = s(get(&Factor::Mission), "");
        let airframe = s(get(&Factor::Airframe), "x650");
        let seed = n(get(&Factor::Seed), 1.0) as u64;
        let wind_speed_m_s = n(get(&Factor::WindSpeed), 0.0);
        let wind_from_deg = n(get(&Factor::WindFrom), 0.0);
        let gust_m_s = n(get(&Factor::Gust), 0.0);
        let params = self
            .param_names
            .iter()
            .map(|p| n(get(&Factor::Param(p.clone())), 0.0))
            .collect();
        RunInputs {
            run,
            mission,
            airframe,
            seed,
            wind_speed_m_s,
            wind_from_deg,
            gust_m_s,
            params,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> Result<Spec, SpecError> {
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/test.toml");
        parse(&file, text)
    }

    const LAKE: &str = "mission = \"../missions/garasi_lake.waypoints\"\n";

    #[test]
    fn grid_times_draws_and_determinism() {
        let s = spec(&format!(
            "{LAKE}random_seed = 7\ndraws = 3\n[grid]\nwind_speed_m_s = [0, 5]\nairframe = [\"x650\"]\n[random]\nwind_from_deg = {{ uniform = [0, 360] }}\nseed = {{ integer = [1, 1000] }}\n[params]\nMPC_XY_CRUISE = 4\n"
        ))
        .unwrap();
        assert_eq!(s.runs(), 6);
        let a: Vec<_> = (0..6).map(|r| s.inputs(r)).collect();
        let b: Vec<_> = (0..6).map(|r| s.inputs(r)).collect();
        assert_eq!(a, b);
        assert_eq!(
            [
                a[0].wind_speed_m_s,
                a[2].wind_speed_m_s,
                a[3].wind_speed_m_s
            ],
            [0.0, 0.0, 5.0]
        );
        assert!(a
            .iter()
            .all(|r| (0.0..360.0).contains(&r.wind_from_deg) && (1..=1000).contains(&r.seed)));
        assert_ne!(a[0].wind_from_deg, a[1].wind_from_deg);
        assert_eq!(a[0].params, vec![4.0]);
        assert_eq!(s.param_names, vec!["MPC_XY_CRUISE".to_string()]);
    }

    #[test]
    fn errors_name_line_and_field() {
        let e = spec(&format!(
            "{LAKE}\n[random]\nwind_speed_m_s = {{ uniform = [0, 80] }}\n"
        ))
        .unwrap_err()
        .0;
        assert!(
            e.contains("test.toml:4: random.wind_speed_m_s: 80 outside 0..40"),
            "{e}"
        );
        let e = spec(&format!("{LAKE}[params]\nNOPE = 1\n")).unwrap_err().0;
        assert!(e.contains(":3: params.NOPE: unknown parameter NOPE"), "{e}");
        let e = spec(&format!("{LAKE}wind = 3\n")).unwrap_err().0;
        assert!(e.contains(":2: wind: unknown field"), "{e}");
        let e = spec(&format!("{LAKE}[grid]\nfailures = [1]\n"))
            .unwrap_err()
            .0;
        assert!(e.contains(":3: grid.failures: not supported yet"), "{e}");
        let e = spec(&format!("{LAKE}seed = 3\n[grid]\nseed = [1, 2]\n"))
            .unwrap_err()
            .0;
        assert!(e.contains(":4: grid.seed: already given at line 2"), "{e}");
        let e = spec("mission = \"nowhere.plan\"\n").unwrap_err().0;
        assert!(e.contains(":1: mission:"), "{e}");
        let e = spec(&format!("{LAKE}[random]\nseed = {{ uniform = [1, 9] }}\n"))
            .unwrap_err()
            .0;
        assert!(e.contains(":3: random.seed: an integer factor"), "{e}");
        let e = spec("draws = 2\n").unwrap_err().0;
        assert!(e.contains("mission: required"), "{e}");
        let e = spec(&format!("{LAKE}draws = 1.5\n")).unwrap_err().0;
        assert!(e.contains(":2: draws: 1.5 is not an integer"), "{e}");
    }

    #[test]
    fn normal_is_clamped_and_splitmix_is_uniform() {
        let s = spec(&format!(
            "{LAKE}draws = 200\n[random]\ngust_m_s = {{ normal = [0, 5] }}\n"
        ))
        .unwrap();
        let g: Vec<f64> = (0..200).map(|r| s.inputs(r).gust_m_s).collect();
        assert!(g.iter().all(|x| (0.0..=40.0).contains(x)));
        assert!(g.iter().filter(|x| **x == 0.0).count() > 50);
        let mut r = SplitMix64::new(1);
        let mean = (0..10_000).map(|_| r.next_f64()).sum::<f64>() / 10_000.0;
        assert!((mean - 0.5).abs() < 0.02);
    }
}
