//! One row per run — its inputs, every `fly` report figure and the outcome — written to
//! and read back from Parquet with the `parquet` crate's own (non-Arrow) column API, so
//! no Arrow crates are compiled. Uncompressed, plain-encoded columns: pandas, polars and
//! DuckDB read the file as it is (strings are UTF8, lists are standard 3-level LISTs).

use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int32Type, Int64Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::record::Field;

use super::spec::RunInputs;
use crate::sim::fly::FlyReport;

/// Key of the spec fingerprint in the file's key-value metadata.
pub const META_SPEC: &str = "quadsitl.campaign.spec_fnv1a64";

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Mission completed and landed (and disarmed).
    Completed,
    /// Disarmed before the mission completed: a failsafe landed it.
    Failsafe,
    Crashed,
    TimedOut,
    /// Anything else (arming or mission start refused, the mission rejected).
    Failed,
}

impl Outcome {
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::Failsafe => "failsafe",
            Outcome::Crashed => "crashed",
            Outcome::TimedOut => "timed_out",
            Outcome::Failed => "failed",
        }
    }

    pub const ALL: [Outcome; 5] = [
        Outcome::Completed,
        Outcome::Failsafe,
        Outcome::Crashed,
        Outcome::TimedOut,
        Outcome::Failed,
    ];

    fn parse(s: &str) -> Option<Outcome> {
        Outcome::ALL.into_iter().find(|o| o.as_str() == s)
    }
}

/// One run's row: its inputs, the outcome, the `fly` report and the re-fly command.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRow {
    pub inputs: RunInputs,
    pub outcome: Outcome,
    pub report: FlyReport,
    /// The `quadsitl fly …` command that re-flies this run alone.
    pub command: String,
}

enum Col {
    I64(Vec<i64>),
    F64(Vec<f64>),
    Bool(Vec<bool>),
    Str(Vec<String>),
    OptStr(Vec<Option<String>>),
    ListI32(Vec<Vec<i32>>),
    ListF64(Vec<Vec<f64>>),
}

impl Col {
    fn schema(&self, name: &str) -> String {
        match self {
            Col::I64(_) => format!("required int64 {name};"),
            Col::F64(_) => format!("required double {name};"),
            Col::Bool(_) => format!("required boolean {name};"),
            Col::Str(_) => format!("required binary {name} (STRING);"),
            Col::OptStr(_) => format!("optional binary {name} (STRING);"),
            Col::ListI32(_) => format!(
                "required group {name} (LIST) {{ repeated group list {{ required int32 element; }} }}"
            ),
            Col::ListF64(_) => format!(
                "required group {name} (LIST) {{ repeated group list {{ required double element; }} }}"
            ),
        }
    }
}

/// Definition and repetition levels of a required list of required elements.
fn list_levels<T: Copy>(lists: &[Vec<T>]) -> (Vec<T>, Vec<i16>, Vec<i16>) {
    let (mut vals, mut def, mut rep) = (Vec::new(), Vec::new(), Vec::new());
    for l in lists {
        if l.is_empty() {
            def.push(0);
            rep.push(0);
        }
        for (i, x) in l.iter().enumerate() {
            vals.push(*x);
            def.push(1);
            rep.push(i16::from(i > 0));
        }
    }
    (vals, def, rep)
}

fn columns(rows: &[RunRow], param_names: &[String]) -> Vec<(String, Col)> {
    let f = |g: fn(&RunRow) -> f64| Col::F64(rows.iter().map(g).collect());
    let b = |g: fn(&RunRow) -> bool| Col::Bool(rows.iter().map(g).collect());
    let mut c = vec![
        (
            "run".to_string(),
            Col::I64(rows.iter().map(|r| r.inputs.run as i64).collect()),
        ),
        (
            "mission".into(),
            Col::Str(rows.iter().map(|r| r.inputs.mission.clone()).collect()),
        ),
        (
            "airframe".into(),
            Col::Str(rows.iter().map(|r| r.inputs.airframe.clone()).collect()),
        ),
        (
            "seed".into(),
            Col::I64(rows.iter().map(|r| r.inputs.seed as i64).collect()),
        ),
        ("wind_speed_m_s".into(), f(|r| r.inputs.wind_speed_m_s)),
        ("wind_from_deg".into(), f(|r| r.inputs.wind_from_deg)),
        ("gust_m_s".into(), f(|r| r.inputs.gust_m_s)),
    ];
    for (i, p) in param_names.iter().enumerate() {
        c.push((
            format!("param_{p}"),
            Col::F64(
                rows.iter()
                    .map(|r| r.inputs.params.get(i).copied().unwrap_or(0.0))
                    .collect(),
            ),
        ));
    }
    c.extend([
        (
            "outcome".to_string(),
            Col::Str(
                rows.iter()
                    .map(|r| r.outcome.as_str().to_string())
                    .collect(),
            ),
        ),
        ("completed".into(), b(|r| r.report.completed)),
        ("landed".into(), b(|r| r.report.landed)),
        ("crashed".into(), b(|r| r.report.crashed)),
        ("sim_time_s".into(), f(|r| r.report.sim_time_s)),
        ("wall_time_s".into(), f(|r| r.report.wall_time_s)),
        ("realtime_factor".into(), f(|r| r.report.realtime_factor)),
        ("distance_m".into(), f(|r| r.report.distance_m)),
        (
            "max_cross_track_m".into(),
            f(|r| r.report.max_cross_track_m),
        ),
        (
            "rms_cross_track_m".into(),
            f(|r| r.report.rms_cross_track_m),
        ),
        ("max_alt_error_m".into(), f(|r| r.report.max_alt_error_m)),
        (
            "items_reached".into(),
            Col::ListI32(
                rows.iter()
                    .map(|r| r.report.items_reached.iter().map(|i| *i as i32).collect())
                    .collect(),
            ),
        ),
        (
            "waypoint_miss_m".into(),
            Col::ListF64(
                rows.iter()
                    .map(|r| r.report.waypoint_miss_m.clone())
                    .collect(),
            ),
        ),
        ("battery_used_pct".into(), f(|r| r.report.battery_used_pct)),
        ("final_lat_deg".into(), f(|r| r.report.final_position[0])),
        ("final_lon_deg".into(), f(|r| r.report.final_position[1])),
        ("final_alt_amsl_m".into(), f(|r| r.report.final_position[2])),
        ("landing_error_m".into(), f(|r| r.report.landing_error_m)),
        (
            "failure".into(),
            Col::OptStr(rows.iter().map(|r| r.report.failure.clone()).collect()),
        ),
        (
            "command".into(),
            Col::Str(rows.iter().map(|r| r.command.clone()).collect()),
        ),
    ]);
    c
}

/// Write `rows` (sorted by run) to `path` atomically: a temporary file beside it, renamed
/// over it, so an interrupted write never leaves a broken results file.
pub fn write(
    path: &Path,
    rows: &[RunRow],
    param_names: &[String],
    fingerprint: u64,
) -> Result<(), String> {
    let tmp = path.with_extension("parquet.partial");
    write_to(&tmp, rows, param_names, fingerprint)
        .map_err(|e| format!("{}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))
}

fn write_to(
    path: &Path,
    rows: &[RunRow],
    param_names: &[String],
    fingerprint: u64,
) -> parquet::errors::Result<()> {
    let cols = columns(rows, param_names);
    let schema: String = cols
        .iter()
        .map(|(n, c)| c.schema(n))
        .collect::<Vec<_>>()
        .join("\n  ");
    let schema = Arc::new(parquet::schema::parser::parse_message_type(&format!(
        "message campaign {{\n  {schema}\n}}"
    ))?);
    let props = Arc::new(
        WriterProperties::builder()
            .set_dictionary_enabled(false)
            .set_key_value_metadata(Some(vec![KeyValue::new(
                META_SPEC.to_string(),
                format!("{fingerprint:016x}"),
            )]))
            .build(),
    );
    let mut w = SerializedFileWriter::new(File::create(path)?, schema, props)?;
    let mut rg = w.next_row_group()?;
    let mut it = cols.iter();
    while let Some(mut cw) = rg.next_column()? {
        let Some((_, col)) = it.next() else { break };
        let bytes = |v: &[String]| {
            v.iter()
                .map(|s| ByteArray::from(s.as_str()))
                .collect::<Vec<_>>()
        };
        match col {
            Col::I64(v) => cw.typed::<Int64Type>().write_batch(v, None, None)?,
            Col::F64(v) => cw.typed::<DoubleType>().write_batch(v, None, None)?,
            Col::Bool(v) => cw.typed::<BoolType>().write_batch(v, None, None)?,
            Col::Str(v) => cw
                .typed::<ByteArrayType>()
                .write_batch(&bytes(v), None, None)?,
            Col::OptStr(v) => {
                let present: Vec<String> = v.iter().flatten().cloned().collect();
                let def: Vec<i16> = v.iter().map(|x| i16::from(x.is_some())).collect();
                cw.typed::<ByteArrayType>()
                    .write_batch(&bytes(&present), Some(&def), None)?
            }
            Col::ListI32(v) => {
                let (vals, def, rep) = list_levels(v);
                cw.typed::<Int32Type>()
                    .write_batch(&vals, Some(&def), Some(&rep))?
            }
            Col::ListF64(v) => {
                let (vals, def, rep) = list_levels(v);
                cw.typed::<DoubleType>()
                    .write_batch(&vals, Some(&def), Some(&rep))?
            }
        };
        cw.close()?;
    }
    rg.close()?;
    w.close()?;
    Ok(())
}

/// The rows of an existing results file and its spec fingerprint (if it has one).
/// Reads files written by [`write`] and the same table rewritten by pyarrow (the Dask
/// driver's merge).
pub fn read(path: &Path, param_names: &[String]) -> Result<(Vec<RunRow>, Option<u64>), String> {
    let at = |e: parquet::errors::ParquetError| format!("{}: {e}", path.display());
    let file = File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let reader = SerializedFileReader::new(file).map_err(at)?;
    let fingerprint = reader
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .and_then(|kv| kv.iter().find(|k| k.key == META_SPEC).cloned())
        .and_then(|k| k.value)
        .and_then(|v| u64::from_str_radix(&v, 16).ok());
    let mut rows = Vec::new();
    for row in reader.get_row_iter(None).map_err(at)? {
        let row = row.map_err(at)?;
        let mut fields = std::collections::HashMap::new();
        for (name, f) in row.get_column_iter() {
            fields.insert(name.as_str(), f);
        }
        let miss = |n: &str| {
            format!(
                "{}: column {n} missing or of the wrong type",
                path.display()
            )
        };
        let num = |n: &str| -> Result<f64, String> {
            match fields.get(n) {
                Some(Field::Double(x)) => Ok(*x),
                Some(Field::Float(x)) => Ok(f64::from(*x)),
                Some(Field::Long(x)) => Ok(*x as f64),
                Some(Field::Int(x)) => Ok(f64::from(*x)),
                _ => Err(miss(n)),
            }
        };
        let int = |n: &str| -> Result<i64, String> {
            match fields.get(n) {
                Some(Field::Long(x)) => Ok(*x),
                Some(Field::Int(x)) => Ok(i64::from(*x)),
                _ => Err(miss(n)),
            }
        };
        let boolean = |n: &str| match fields.get(n) {
            Some(Field::Bool(b)) => Ok(*b),
            _ => Err(miss(n)),
        };
        let string = |n: &str| match fields.get(n) {
            Some(Field::Str(s)) => Ok(s.clone()),
            _ => Err(miss(n)),
        };
        let list = |n: &str| -> Result<Vec<f64>, String> {
            match fields.get(n) {
                Some(Field::ListInternal(l)) => l
                    .elements()
                    .iter()
                    .map(|e| match e {
                        Field::Double(x) => Ok(*x),
                        Field::Int(x) => Ok(f64::from(*x)),
                        Field::Long(x) => Ok(*x as f64),
                        _ => Err(miss(n)),
                    })
                    .collect(),
                Some(Field::Null) => Ok(Vec::new()),
                _ => Err(miss(n)),
            }
        };
        let outcome = string("outcome")?;
        rows.push(RunRow {
            inputs: RunInputs {
                run: int("run")? as u64,
                mission: string("mission")?,
                airframe: string("airframe")?,
                seed: int("seed")? as u64,
                wind_speed_m_s: num("wind_speed_m_s")?,
                wind_from_deg: num("wind_from_deg")?,
                gust_m_s: num("gust_m_s")?,
                params: param_names
                    .iter()
                    .map(|p| num(&format!("param_{p}")))
                    .collect::<Result<_, _>>()?,
            },
            outcome: Outcome::parse(&outcome)
                .ok_or_else(|| format!("{}: unknown outcome {outcome:?}", path.display()))?,
            report: FlyReport {
                completed: boolean("completed")?,
                landed: boolean("landed")?,
                crashed: boolean("crashed")?,
                sim_time_s: num("sim_time_s")?,
                wall_time_s: num("wall_time_s")?,
                realtime_factor: num("realtime_factor")?,
                distance_m: num("distance_m")?,
                max_cross_track_m: num("max_cross_track_m")?,
                rms_cross_track_m: num("rms_cross_track_m")?,
                max_alt_error_m: num("max_alt_error_m")?,
                items_reached: list("items_reached")?
                    .into_iter()
                    .map(|x| x as u32)
                    .collect(),
                waypoint_miss_m: list("waypoint_miss_m")?,
                battery_used_pct: num("battery_used_pct")?,
                final_position: [
                    num("final_lat_deg")?,
                    num("final_lon_deg")?,
                    num("final_alt_amsl_m")?,
                ],
                landing_error_m: num("landing_error_m")?,
                failure: match fields.get("failure") {
                    Some(Field::Str(s)) => Some(s.clone()),
                    _ => None,
                },
            },
            command: string("command")?,
        });
    }
    Ok((rows, fingerprint))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn row(run: u64, items: Vec<u32>, failure: Option<&str>) -> RunRow {
        RunRow {
            inputs: RunInputs {
                run,
                mission: "m.plan".into(),
                airframe: "x650".into(),
                seed: run * 7,
                wind_speed_m_s: 1.5,
                wind_from_deg: 90.0,
                gust_m_s: 0.25,
                params: vec![4.5],
            },
            outcome: if failure.is_some() {
                Outcome::Crashed
            } else {
                Outcome::Completed
            },
            report: FlyReport {
                completed: failure.is_none(),
                landed: true,
                crashed: failure.is_some(),
                sim_time_s: 100.0 + run as f64,
                wall_time_s: 0.1,
                realtime_factor: 1000.0,
                distance_m: 1.0,
                max_cross_track_m: 2.0,
                rms_cross_track_m: 0.5,
                max_alt_error_m: 0.3,
                waypoint_miss_m: items.iter().map(|i| f64::from(*i) / 10.0).collect(),
                items_reached: items,
                battery_used_pct: 12.0,
                final_position: [44.0, 20.0, 295.0],
                landing_error_m: 0.2,
                failure: failure.map(str::to_string),
            },
            command: "quadsitl fly m.plan".into(),
        }
    }

    #[test]
    fn parquet_round_trip_keeps_every_field() {
        let dir = std::env::temp_dir().join(format!("quadsitl-results-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("r.parquet");
        let rows = vec![
            row(0, vec![1, 2, 3], None),
            row(1, vec![], Some("vehicle crashed")),
            row(2, vec![5], None),
        ];
        let names = vec!["MPC_XY_CRUISE".to_string()];
        write(&path, &rows, &names, 0xabc).unwrap();
        let (back, fp) = read(&path, &names).unwrap();
        assert_eq!(fp, Some(0xabc));
        assert_eq!(back, rows);
        assert!(!path.with_extension("parquet.partial").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
