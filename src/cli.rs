//! Command-line parsing (clap) and tracing setup. Each subcommand hands over to the
//! library at once; this file holds no simulation logic.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

/// quadsitl: a MAVLink software-in-the-loop quadrotor.
#[derive(Parser, Debug)]
#[command(name = "quadsitl", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Commands,
}

#[derive(Subcommand, Debug)]
enum Commands {
    /// Start one or more simulated vehicles and serve MAVLink until interrupted.
    Run(RunArgs),
    /// Headless: load a mission, arm, fly it, print a JSON report.
    Fly(FlyArgs),
    /// The seed papers' open-loop experiment: rotor speeds (or motor voltages) imposed.
    Openloop(OpenloopArgs),
    /// Airframe tools.
    #[command(subcommand)]
    Airframe(AirframeCmd),
    /// Mission file tools.
    #[command(subcommand)]
    Mission(MissionCmd),
    /// Measure the simulation's own speed.
    Bench(BenchArgs),
}

/// Options shared by `run` and `fly`.
#[derive(Args, Debug, Clone)]
pub struct SimArgs {
    /// Link URL (repeatable): udpout:HOST:PORT or udpin:ADDR:PORT. Replaces the defaults.
    #[arg(long = "link")]
    pub links: Vec<String>,
    /// Home position LAT,LON,ALT (degrees, degrees, metres AMSL).
    #[arg(long, allow_hyphen_values = true)]
    pub home: Option<String>,
    /// Airframe name (in airframes/) or TOML file.
    #[arg(long, default_value = "x650")]
    pub airframe: String,
    /// Mission file to preload (.plan or QGC WPL 110).
    #[arg(long)]
    pub mission: Option<PathBuf>,
    /// Simulated seconds per wall second; 0 = as fast as possible.
    #[arg(long)]
    pub speedup: Option<f64>,
    /// Seed for every random process.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// MAVLink system id of the first vehicle.
    #[arg(long, default_value_t = 1)]
    pub sysid: u8,
    /// Number of vehicles in this process.
    #[arg(long, default_value_t = 1)]
    pub vehicles: u32,
    /// Mean wind SPEED,FROM_DEG[,GUST] in m/s, compass degrees, m/s.
    #[arg(long)]
    pub wind: Option<String>,
    /// Physics rate [Hz].
    #[arg(long, default_value_t = 1000.0)]
    pub physics_hz: f64,
    /// Home spacing between vehicles [m] with --vehicles.
    #[arg(long, default_value_t = 10.0)]
    pub spacing: f64,
}

#[derive(Args, Debug)]
struct RunArgs {
    #[command(flatten)]
    sim: SimArgs,
}

#[derive(Args, Debug)]
struct FlyArgs {
    /// Mission file (.plan or QGC WPL 110).
    mission_file: PathBuf,
    #[command(flatten)]
    sim: SimArgs,
    /// Give up after this much simulated time [s].
    #[arg(long, default_value_t = 7200.0)]
    timeout: f64,
}

#[derive(Args, Debug)]
struct OpenloopArgs {
    /// Airframe name or TOML file.
    #[arg(long, default_value = "x650")]
    airframe: String,
    /// Rotor angular speeds W1,W2,W3,W4 [rad/s], imposed directly.
    #[arg(long, conflicts_with = "voltages")]
    rotor_speeds: Option<String>,
    /// Motor voltages V1,V2,V3,V4 [V], driving the motor model.
    #[arg(long)]
    voltages: Option<String>,
    /// Duration [s].
    #[arg(long)]
    duration: f64,
    /// Output CSV file.
    #[arg(long)]
    csv: PathBuf,
    /// Integration step [s].
    #[arg(long, default_value_t = 0.001)]
    dt: f64,
}

#[derive(Subcommand, Debug)]
enum AirframeCmd {
    /// Print the effective physical parameters after everything is derived.
    Show {
        /// Airframe name or TOML file.
        name: String,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Subcommand, Debug)]
enum MissionCmd {
    /// Validate a mission file and print its summary.
    Check {
        /// Mission file (.plan or QGC WPL 110).
        file: PathBuf,
        /// Also write the mission to this file (format from its extension).
        #[arg(long)]
        write: Option<PathBuf>,
    },
}

#[derive(Args, Debug)]
struct BenchArgs {
    /// Number of vehicles.
    #[arg(long, default_value_t = 1)]
    vehicles: u32,
    /// Simulated seconds to run.
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Parse arguments, set up tracing, run the subcommand.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .init();
    match cli.command {
        Commands::Run(a) => cmd_run(a),
        Commands::Fly(a) => cmd_fly(a),
        Commands::Openloop(a) => cmd_openloop(a),
        Commands::Airframe(AirframeCmd::Show { name, json }) => cmd_airframe_show(&name, json),
        Commands::Mission(MissionCmd::Check { file, write }) => cmd_mission_check(&file, write),
        Commands::Bench(a) => cmd_bench(a),
    }
}

/// Print an error the way every subcommand does and return exit code 2.
fn fail(msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("quadsitl: error: {msg}");
    ExitCode::from(2)
}

fn cmd_run(_a: RunArgs) -> ExitCode {
    fail("run: not built yet")
}

fn cmd_fly(_a: FlyArgs) -> ExitCode {
    fail("fly: not built yet")
}

fn cmd_openloop(a: OpenloopArgs) -> ExitCode {
    use quadsitl::sim::openloop::{run, OpenloopInput};
    let airframe = match quadsitl::world::Airframe::load(&a.airframe) {
        Ok(af) => af,
        Err(e) => return fail(e),
    };
    let four = |s: &str, what: &str| -> Result<[f64; 4], String> {
        let v: Vec<f64> = s
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("--{what}: {e}"))?;
        match <[f64; 4]>::try_from(v) {
            Ok(a) if a.iter().all(|x| x.is_finite() && *x >= 0.0) => Ok(a),
            Ok(_) => Err(format!("--{what}: values must be finite and >= 0")),
            Err(v) => Err(format!(
                "--{what}: need 4 comma-separated values, got {}",
                v.len()
            )),
        }
    };
    let input = match (&a.rotor_speeds, &a.voltages) {
        (Some(w), None) => four(w, "rotor-speeds").map(OpenloopInput::RotorSpeeds),
        (None, Some(u)) => four(u, "voltages").map(OpenloopInput::Voltages),
        _ => Err("give --rotor-speeds W1,W2,W3,W4 or --voltages V1,V2,V3,V4".to_string()),
    };
    let input = match input {
        Ok(i) => i,
        Err(e) => return fail(e),
    };
    if !(a.duration.is_finite() && a.duration >= 0.0) {
        return fail("--duration must be finite and >= 0");
    }
    if !(a.dt.is_finite() && a.dt > 0.0 && a.dt <= 0.1) {
        return fail("--dt must be in (0, 0.1] s");
    }
    let file = match std::fs::File::create(&a.csv) {
        Ok(f) => f,
        Err(e) => return fail(format!("{}: {e}", a.csv.display())),
    };
    let mut w = std::io::BufWriter::new(file);
    match run(&airframe, input, a.duration, a.dt, &mut w) {
        Ok(n) => match std::io::Write::flush(&mut w) {
            Ok(()) => {
                tracing::info!("openloop: {n} steps written to {}", a.csv.display());
                ExitCode::SUCCESS
            }
            Err(e) => fail(format!("{}: {e}", a.csv.display())),
        },
        Err(e) => fail(format!("{}: {e}", a.csv.display())),
    }
}

fn cmd_airframe_show(name: &str, json: bool) -> ExitCode {
    let airframe = match quadsitl::world::Airframe::load(name) {
        Ok(af) => af,
        Err(e) => return fail(e),
    };
    let v = airframe.to_json();
    if json {
        match serde_json::to_string_pretty(&v) {
            Ok(s) => println!("{s}"),
            Err(e) => return fail(e),
        }
    } else {
        let d = &v["derived"];
        println!("airframe   {} ({})", airframe.name, airframe.source);
        println!("mass       {:.3} kg", airframe.mass_kg);
        let i = &airframe.inertia_kg_m2;
        println!(
            "inertia    diag [{:.5}, {:.5}, {:.5}] kg m^2",
            i[(0, 0)],
            i[(1, 1)],
            i[(2, 2)]
        );
        for (k, r) in airframe.rotors.iter().enumerate() {
            let p = r.position_frd_m;
            println!(
                "rotor {}    [{:+.4}, {:+.4}, {:+.4}] m  {}  k={:.4e}  d={:.4e}",
                k + 1,
                p.x,
                p.y,
                p.z,
                if r.spin > 0.0 { "CW " } else { "CCW" },
                r.thrust_coeff,
                r.torque_coeff
            );
        }
        println!(
            "hover      {:.1} rad/s, command {:.3} (full pack)",
            d["hover_rotor_speed_rad_s"].as_f64().unwrap_or(0.0),
            d["hover_command_full_battery"].as_f64().unwrap_or(0.0)
        );
        println!(
            "max        {:.1} rad/s ({:.0} rpm), thrust/weight {:.2}",
            d["max_rotor_speed_rad_s"].as_f64().unwrap_or(0.0),
            d["max_rotor_speed_rpm"].as_f64().unwrap_or(0.0),
            d["thrust_to_weight"].as_f64().unwrap_or(0.0)
        );
        println!("(use --json for every parameter)");
    }
    ExitCode::SUCCESS
}

fn cmd_mission_check(_file: &std::path::Path, _write: Option<PathBuf>) -> ExitCode {
    fail("mission check: not built yet")
}

fn cmd_bench(_a: BenchArgs) -> ExitCode {
    fail("bench: not built yet")
}
