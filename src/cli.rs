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

fn cmd_openloop(_a: OpenloopArgs) -> ExitCode {
    fail("openloop: not built yet")
}

fn cmd_airframe_show(_name: &str, _json: bool) -> ExitCode {
    fail("airframe show: not built yet")
}

fn cmd_mission_check(file: &std::path::Path, write: Option<PathBuf>) -> ExitCode {
    use quadsitl::autopilot::mission::{self, summary};
    use std::fmt::Write as _;
    let mut text = String::new();
    // Collect the output and write it once; a closed pipe (`| head`) is not an error.
    macro_rules! outln {
        ($($t:tt)*) => {{
            let _ = writeln!(text, $($t)*);
        }};
    }
    let m = match mission::load(file) {
        Ok(m) => m,
        Err(e) => return fail(e),
    };
    match m.home {
        Some(h) => outln!(
            "home: {:.7}, {:.7}, {:.2} m AMSL",
            h.lat_deg,
            h.lon_deg,
            h.alt_amsl_m
        ),
        None => outln!("home: not given"),
    }
    outln!(
        "{:>5}  {:<27} {:<17} {:>8} {:>8} {:>8} {:>8} {:>13} {:>13} {:>9}",
        "no.",
        "command",
        "frame",
        "p1",
        "p2",
        "p3",
        "p4",
        "lat",
        "lon",
        "alt"
    );
    let show = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |x| format!("{x}"));
    for (it, n) in m.items.iter().zip(&m.numbers) {
        outln!(
            "{:>5}  {:<27} {:<17} {:>8} {:>8} {:>8} {:>8} {:>13} {:>13} {:>9}",
            n,
            it.command_name(),
            format!("{:?}", it.frame),
            if it.command == mission::cmd::DO_JUMP {
                // The target as the file numbers it.
                let t = it.param(1).unwrap_or(0.0) as usize;
                m.numbers
                    .get(t)
                    .map_or_else(|| show(it.param(1)), |n| format!("->{n}"))
            } else {
                show(it.param(1))
            },
            show(it.param(2)),
            show(it.param(3)),
            show(it.param(4)),
            show(it.param(5)),
            show(it.param(6)),
            show(it.param(7)),
        );
    }
    let s = summary::summarize(m.home, &m.items);
    outln!("items: {}", m.items.len());
    outln!("total distance: {:.1} m", s.distance_m);
    outln!("estimated time: {:.1} s", s.time_s);
    if s.unbounded {
        outln!("note: the mission does not end on its own (LOITER_UNLIM or DO_JUMP repeat -1); figures cover one pass");
    }
    if !s.lands {
        outln!("note: no LAND/RTL at the end: the vehicle will hold at the last item");
    }
    let result = match write {
        Some(out) => match mission::save(&out, &m) {
            Ok(()) => {
                outln!("written: {}", out.display());
                ExitCode::SUCCESS
            }
            Err(e) => fail(e),
        },
        None => ExitCode::SUCCESS,
    };
    let _ = std::io::Write::write_all(&mut std::io::stdout(), text.as_bytes());
    result
}

fn cmd_bench(_a: BenchArgs) -> ExitCode {
    fail("bench: not built yet")
}
