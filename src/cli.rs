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
    /// Fly many seeded missions from a TOML spec in parallel; one Parquet row per run.
    Campaign(CampaignCliArgs),
}

#[derive(Args, Debug)]
struct CampaignCliArgs {
    /// Campaign spec (TOML; see campaigns/ and docs/mavlink.md "Campaigns").
    spec: PathBuf,
    /// Results file (Parquet), one row per run.
    #[arg(long)]
    out: PathBuf,
    /// Fly only runs with run % N == K - 1 (1 <= K <= N), for a distributed driver.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Worker threads (default: one per core).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Continue a stopped campaign: keep the runs already in --out, fly the rest.
    #[arg(long)]
    resume: bool,
    /// Also write the summary as JSON here.
    #[arg(long)]
    summary_json: Option<PathBuf>,
}

/// Options shared by `run` and `fly`.
#[derive(Args, Debug, Clone)]
pub struct SimArgs {
    /// Link URL (repeatable): udpout:HOST:PORT, udpin:ADDR:PORT, tcpin:ADDR:PORT or
    /// tcpout:HOST:PORT. Replaces the defaults.
    #[arg(long = "link")]
    pub links: Vec<String>,
    /// Which autopilot the vehicle is on the wire: px4 or ardupilot (ArduCopter mode
    /// numbers and rules; default links tcpin:0.0.0.0:5760, udpout:127.0.0.1:14550 and
    /// udpout:127.0.0.1:14551).
    #[arg(long, default_value = "px4")]
    pub autopilot: quadsitl::link::Autopilot,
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
    /// Simulated UTC at start, whole UNIX seconds (default: the host clock at start).
    #[arg(long, value_name = "UNIX_SECONDS", allow_hyphen_values = true)]
    pub start_time: Option<String>,
}

#[derive(Args, Debug)]
struct RunArgs {
    #[command(flatten)]
    sim: SimArgs,
    /// MAVLink 2 signing key for every link: a file of 32 raw bytes or 64 hex digits.
    #[arg(long, value_name = "FILE")]
    signing_key: Option<PathBuf>,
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
    /// Write the ground-truth state (every 10 ms) to this CSV file.
    #[arg(long)]
    state_log: Option<PathBuf>,
    /// Set a parameter before arming (repeatable), e.g. --param MPC_XY_CRUISE=4.
    #[arg(long = "param", value_name = "NAME=VALUE")]
    params: Vec<String>,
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
    /// Measure COMMAND_LONG → COMMAND_ACK latency over UDP loopback against a running
    /// simulation (all vehicles paced at --speedup, vehicle 0 commanded) instead.
    #[arg(long)]
    latency: bool,
    /// Commands to time with --latency.
    #[arg(long, default_value_t = 1000)]
    samples: u32,
    /// Run the real `run` loop with its default links (GCS 127.0.0.1:14550 shared, API
    /// 14540+i) paced at --speedup for --seconds of wall time (after a 5 s warm-up) and
    /// report the achieved ratio, CPU and memory per vehicle instead.
    #[arg(long, conflicts_with = "latency")]
    run: bool,
    /// Speedup of the simulation under --latency and --run.
    #[arg(long, default_value_t = 1.0)]
    speedup: f64,
}

/// Parse arguments, set up tracing, run the subcommand.
pub fn main() -> ExitCode {
    // The default simulated UTC start is the host clock now, at process start.
    quadsitl::sim::clock::host_utc_at_start_us();
    let cli = Cli::parse();
    // A campaign's thousands of flights would drown the progress in per-flight info lines.
    let default_level = if matches!(cli.command, Commands::Campaign(_)) {
        "warn"
    } else {
        "info"
    };
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default_level)),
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
        Commands::Campaign(a) => cmd_campaign(a),
    }
}

fn cmd_campaign(a: CampaignCliArgs) -> ExitCode {
    use quadsitl::campaign::{self, CampaignEnd, Shard};
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let shard = match a.shard.as_deref().map(Shard::parse).transpose() {
        Ok(s) => s.unwrap_or(Shard::ALL),
        Err(e) => return fail(e),
    };
    // Ctrl-C: the runs in flight finish and everything flown is written; a second one
    // exits at once (the last 30 s checkpoint is on disk).
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    if let Err(e) = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::Relaxed) {
            std::process::exit(130);
        }
        eprintln!("campaign: stopping after the runs in flight (Ctrl-C again to quit now)");
    }) {
        tracing::warn!("Ctrl-C handler: {e}");
    }
    let args = campaign::CampaignArgs {
        spec: a.spec,
        out: a.out,
        shard,
        jobs: a.jobs,
        resume: a.resume,
        summary_json: a.summary_json,
    };
    match campaign::run(&args, stop) {
        CampaignEnd::Done => ExitCode::SUCCESS,
        CampaignEnd::Interrupted => ExitCode::from(130),
        CampaignEnd::BadSpec(e) => fail(e),
        CampaignEnd::Error(e) => {
            eprintln!("quadsitl: error: {e}");
            ExitCode::from(1)
        }
    }
}

/// Print `r` as pretty JSON, or as the human table `human` writes.
fn print_report<T: serde::Serialize>(
    r: &T,
    json: bool,
    human: impl FnOnce(&T),
) -> Result<(), String> {
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(r).map_err(|e| e.to_string())?
        );
    } else {
        human(r);
    }
    Ok(())
}

/// Print an error the way every subcommand does and return exit code 2.
fn fail(msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("quadsitl: error: {msg}");
    ExitCode::from(2)
}

/// Build the library's simulation config from the shared options.
fn sim_config(
    a: &SimArgs,
    default_speedup: f64,
) -> Result<quadsitl::sim::config::SimConfig, String> {
    use quadsitl::sim::config::{parse_home, parse_start_time, parse_wind, SimConfig};
    let airframe = quadsitl::world::Airframe::load(&a.airframe).map_err(|e| e.to_string())?;
    let mut cfg = SimConfig::new(airframe);
    if let Some(h) = &a.home {
        cfg.home = parse_home(h)?;
    }
    if let Some(w) = &a.wind {
        cfg.wind = parse_wind(w)?;
    }
    if let Some(t) = &a.start_time {
        cfg.utc_start_us = parse_start_time(t)?;
    }
    let speedup = a.speedup.unwrap_or(default_speedup);
    if !speedup.is_finite() || speedup < 0.0 {
        return Err(format!("--speedup {speedup}: must be a finite number >= 0"));
    }
    cfg.speedup = speedup;
    if !(a.physics_hz.is_finite() && (100.0..=10_000.0).contains(&a.physics_hz)) {
        return Err(format!(
            "--physics-hz {}: must be within 100..10000",
            a.physics_hz
        ));
    }
    cfg.physics_hz = a.physics_hz;
    if a.vehicles == 0 || a.vehicles > 10_000 {
        return Err(format!(
            "--vehicles {}: must be within 1..10000",
            a.vehicles
        ));
    }
    if a.sysid == 0 {
        return Err("--sysid 0: 0 is MAVLink's broadcast id; use 1..255".to_string());
    }
    if u32::from(a.sysid) + a.vehicles - 1 > 255 {
        // MAVLink has one byte for the system id: past 255 they repeat (each vehicle still
        // has its own API port, so a client on that port talks to exactly one vehicle).
        tracing::warn!(
            "--sysid {} with --vehicles {}: system ids wrap within 1..255 and repeat on the shared GCS port",
            a.sysid,
            a.vehicles
        );
    }
    if !(a.spacing.is_finite() && a.spacing >= 0.0) {
        return Err(format!(
            "--spacing {}: must be a finite number >= 0",
            a.spacing
        ));
    }
    cfg.vehicles = a.vehicles;
    cfg.sysid = a.sysid;
    cfg.seed = a.seed;
    cfg.autopilot = a.autopilot;
    cfg.spacing_m = a.spacing;
    cfg.links = a
        .links
        .iter()
        .map(|l| quadsitl::link::parse_link(l).map_err(|e| format!("--link {l:?}: {e}")))
        .collect::<Result<_, _>>()?;
    Ok(cfg)
}

fn cmd_run(a: RunArgs) -> ExitCode {
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;
    let mut cfg = match sim_config(&a.sim, 1.0) {
        Ok(c) => c,
        Err(e) => return fail(e),
    };
    if let Some(path) = &a.signing_key {
        match quadsitl::link::signing::read_key_file(path) {
            Ok(k) => cfg.signing_key = Some(k),
            Err(e) => return fail(format!("--signing-key {e}")),
        }
    }
    let mut vehicles = quadsitl::sim::runner::build_vehicles(&cfg);
    if let Some(path) = &a.sim.mission {
        let file = match quadsitl::autopilot::mission::file::load(path) {
            Ok(f) => f,
            Err(e) => return fail(e),
        };
        for v in vehicles.iter_mut() {
            use quadsitl::autopilot::api::VehicleApi;
            if let Err(e) = v.autopilot.load_fence_and_rally(&file.fence, &file.rally) {
                return fail(format!("{}: {e}", path.display()));
            }
            if let Err((seq, e)) = v.autopilot.replace_mission(file.items.clone()) {
                let n = file
                    .numbers
                    .get(usize::from(seq))
                    .copied()
                    .unwrap_or(u32::from(seq));
                return fail(format!("{}: item {n}: {e}", path.display()));
            }
        }
    }
    let shutdown = Arc::new(AtomicBool::new(false));
    match quadsitl::sim::runner::run(&cfg, vehicles, shutdown) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(e),
    }
}

fn cmd_fly(a: FlyArgs) -> ExitCode {
    let mut cfg = match sim_config(&a.sim, 0.0) {
        Ok(c) => c,
        Err(e) => return fail(e),
    };
    let file = match quadsitl::autopilot::mission::file::load(&a.mission_file) {
        Ok(f) => f,
        Err(e) => return fail(e),
    };
    if a.sim.home.is_none() {
        if let Some(h) = file.home {
            cfg.home = h;
        }
    }
    if !(a.timeout.is_finite() && a.timeout > 0.0) {
        return fail(format!(
            "--timeout {}: must be a positive number of seconds",
            a.timeout
        ));
    }
    let state_log: Option<Box<dyn std::io::Write>> = match &a.state_log {
        Some(p) => match std::fs::File::create(p) {
            Ok(f) => Some(Box::new(std::io::BufWriter::new(f))),
            Err(e) => return fail(format!("{}: {e}", p.display())),
        },
        None => None,
    };
    let mut params = Vec::new();
    for p in &a.params {
        match p
            .split_once('=')
            .map(|(n, v)| (n.trim(), v.trim().parse::<f64>()))
        {
            Some((n, Ok(v))) if !n.is_empty() => params.push((n.to_string(), v)),
            _ => return fail(format!("--param {p:?}: expected NAME=NUMBER")),
        }
    }
    let opts = quadsitl::sim::fly::FlyOptions {
        timeout_s: a.timeout,
        state_log,
        fence: file.fence.clone(),
        rally: file.rally.clone(),
        params,
    };
    match quadsitl::sim::fly::fly(&cfg, file.items, file.numbers, opts) {
        Ok(report) => {
            match serde_json::to_string_pretty(&report) {
                Ok(s) => println!("{s}"),
                Err(e) => return fail(e),
            }
            if report.completed && report.landed {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            }
        }
        Err(e) => fail(format!("{}: {e}", a.mission_file.display())),
    }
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
    if s.waits_for_utc {
        outln!("note: a NAV_DELAY waits for a UTC time of day; its wait (counted as 0 s) depends on --start-time");
    }
    if !s.lands {
        outln!("note: no LAND/RTL at the end: the vehicle will hold at the last item");
    }
    for line in mission::fence::describe(&m.fence, &m.rally) {
        outln!("{line}");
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

fn cmd_bench(a: BenchArgs) -> ExitCode {
    let airframe = match quadsitl::world::Airframe::load("x650") {
        Ok(af) => af,
        Err(e) => return fail(e),
    };
    if a.vehicles == 0 || a.vehicles > 100_000 {
        return fail(format!(
            "--vehicles {}: must be within 1..100000",
            a.vehicles
        ));
    }
    if !(a.seconds.is_finite() && a.seconds > 0.0) {
        return fail(format!(
            "--seconds {}: must be a positive number",
            a.seconds
        ));
    }
    let mut cfg = quadsitl::sim::config::SimConfig::new(airframe);
    cfg.vehicles = a.vehicles;
    if a.latency {
        if !(a.speedup.is_finite() && a.speedup >= 0.0) || a.samples == 0 {
            return fail("--latency needs --speedup >= 0 and --samples >= 1");
        }
        cfg.speedup = a.speedup;
        let r = match quadsitl::sim::bench::ack_latency(&cfg, a.samples) {
            Ok(r) => r,
            Err(e) => return fail(e),
        };
        if let Err(e) = print_report(&r, a.json, |r| {
            println!("vehicles             {}", r.vehicles);
            println!("speedup              {}", r.speedup);
            println!("commands             {} ({} lost)", r.samples, r.lost);
            println!(
                "ACK latency µs       p50 {:.0}  p90 {:.0}  p99 {:.0}  max {:.0}  mean {:.0}",
                r.p50_us, r.p90_us, r.p99_us, r.max_us, r.mean_us
            );
        }) {
            return fail(e);
        }
        return ExitCode::SUCCESS;
    }
    if a.run {
        if !(a.speedup.is_finite() && a.speedup >= 0.0) {
            return fail("--run needs --speedup >= 0");
        }
        cfg.speedup = a.speedup;
        let r = match quadsitl::sim::bench::run_bench(&cfg, 5.0, a.seconds) {
            Ok(r) => r,
            Err(e) => return fail(e),
        };
        if let Err(e) = print_report(&r, a.json, |r| {
            println!("vehicles             {}", r.vehicles);
            println!("threads              {}", r.threads);
            println!(
                "achieved ratio       {:.4} at --speedup {} ({} of {} threads lagged)",
                r.achieved_ratio, r.speedup, r.lagging_threads, r.threads
            );
            println!(
                "CPU                  {:.1} % of one core, {:.3} % per vehicle",
                r.cpu_percent, r.cpu_percent_per_vehicle
            );
            println!(
                "CPU per sim second   {:.3} core·s ({:.0} vehicles per free core at 1x)",
                r.cpu_s_per_sim_s, r.vehicles_per_core_at_1x
            );
            println!(
                "memory (RSS)         {:.1} MiB, {:.0} KiB per vehicle",
                r.rss_mib, r.rss_kib_per_vehicle
            );
        }) {
            return fail(e);
        }
        return ExitCode::SUCCESS;
    }
    let r = quadsitl::sim::bench::bench(&cfg, a.seconds);
    if let Err(e) = print_report(&r, a.json, |r| {
        println!("vehicles             {}", r.vehicles);
        println!("threads              {}", r.threads);
        println!("simulated time       {:.1} s per vehicle", r.sim_time_s);
        println!("wall time            {:.3} s", r.wall_time_s);
        println!("vehicle steps / s    {:.0}", r.steps_per_s);
        println!("real-time factor     {:.1}x", r.realtime_factor);
        println!(
            "ns per vehicle step  {:.0} (per core)",
            r.ns_per_vehicle_step
        );
    }) {
        return fail(e);
    }
    ExitCode::SUCCESS
}
