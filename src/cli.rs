//! The command line: `serve` (the default), `run JOB.json`, `design`, `fit`, and database
//! administration.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use serde_json::Value;

use crate::app::{App, fresh_seed, shutdown_signal};
use crate::config::Config;
use crate::core::doe::LhsCriterion;
use crate::core::gp::{Gp, Kernel, MeanFunction, Noise};
use crate::core::names::{Auto, Named};
use crate::runner::spec::JobRequest;
use crate::runner::{Outcome, execute_job_with};
use crate::store::Db;

/// sprung: find good suspension settings with few simulations.
#[derive(Debug, Parser)]
#[command(version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Start the REST server (the default).
    Serve(Config),
    /// Run one job in-process and print its recommendations like paper 003's Table 2.
    Run {
        /// Job file: the body of POST /v1/jobs.
        job: PathBuf,
        /// Keep the job in this database (default: in memory, discarded).
        #[arg(long = "db")]
        db_path: Option<PathBuf>,
        /// Worker threads (default: the number of CPUs).
        #[arg(long)]
        workers: Option<usize>,
        /// Print the stored recommendations as JSON instead of the table.
        #[arg(long)]
        json: bool,
        /// Server configuration file (TOML, as for `serve`): its `[[simulator]]` commands can
        /// be the job's model, and its `[server]` limits and workers apply.
        #[arg(long = "config", env = "SPRUNG_CONFIG")]
        config_file: Option<PathBuf>,
    },
    /// Print a Latin-hypercube design as CSV (header x1..xD), in the unit cube unless bounds
    /// are given.
    Design {
        /// Number of points (strata per dimension).
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100_000))]
        samples: u64,
        /// Number of dimensions.
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1_000))]
        dims: u64,
        /// maximin, correlation or discrepancy (optimised by ESE), random or centered.
        #[arg(long, default_value = "maximin", value_parser = named::<LhsCriterion>())]
        criterion: LhsCriterion,
        /// Seed of the ChaCha8 generator.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Most candidate exchanges the ESE optimiser evaluates (its run time is proportional).
        #[arg(long, default_value_t = DESIGN_ITERATIONS)]
        iterations: usize,
        /// A maximin search stops early after this many outer loops in a row that together
        /// improved its criterion by less than 1 % while evaluating at least two candidate
        /// exchanges per design entry (samples × dims); 0 runs the whole --iterations budget.
        #[arg(long, default_value_t = crate::core::doe::Stall::DEFAULT.loops)]
        stall_loops: usize,
        /// Real-unit bounds per dimension: lo:hi,lo:hi,...
        #[arg(long)]
        bounds: Option<String>,
    },
    /// Fit a Gaussian process to a CSV of samples and print its predictions at new points.
    ///
    /// TRAIN.csv has a header naming columns x1..xD (in any order) and the target; other
    /// columns are ignored. TEST.csv has the same x1..xD. Plain comma-separated numbers: no
    /// quoting. Each input is used as given after scaling to the unit box by the training
    /// data's minimum and maximum in that column (a constant column maps to 0); test points
    /// outside that range are extrapolated. Prints CSV `mean,sd` with one row per test point,
    /// in order; sd is the latent function's (without the estimated noise).
    Fit {
        /// Training samples: x1..xD and the target column.
        #[arg(long)]
        train: PathBuf,
        /// Name of the target column in TRAIN.csv.
        #[arg(long)]
        target: String,
        /// Points to predict at: x1..xD.
        #[arg(long)]
        test: PathBuf,
        /// Correlation function; auto fits every kernel and keeps the one of highest
        /// leave-one-out log predictive density (the diagnostics name it and the runner-up).
        #[arg(long, default_value = "auto", value_parser = named::<Auto<Kernel>>())]
        kernel: Auto<Kernel>,
        /// Optimiser restarts after the first start, so R+1 starts in total (like
        /// scikit-learn's n_restarts_optimizer).
        #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u64).range(0..=1_000))]
        restarts: u64,
        /// fixed: a tiny jitter, the process interpolates; estimated: the noise variance is a
        /// hyperparameter fitted by maximum likelihood.
        #[arg(long, default_value = "fixed", value_parser = named::<Noise>())]
        noise: Noise,
        /// The fixed jitter, relative to the process variance, in [1e-14, 1e-2], and at least
        /// n·ε (2.2e-16 per training point, the factorisation's round-off): multiplied by 100
        /// while the factorisation fails (the diagnostics then give the value it started from
        /// as nugget_raised_from). The default, 100 ε (2.2e-14, SMT's and egobox's), interpolates
        /// smooth noise-free functions to near machine precision; ignored with --noise
        /// estimated.
        #[arg(long, default_value_t = crate::core::gp::fit::DEFAULT_JITTER, value_parser = parse_nugget)]
        nugget: f64,
        /// Mean function, estimated by generalised least squares: constant or linear in x, or
        /// auto (chosen with the kernel). Default: auto with --kernel auto, else constant.
        #[arg(long, value_parser = named::<Auto<MeanFunction>>())]
        mean: Option<Auto<MeanFunction>>,
        /// Seed of the optimiser's starting points.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Write the diagnostics as JSON to this file instead of as text to stderr.
        #[arg(long)]
        diagnostics: Option<PathBuf>,
        /// Skip the Sobol indices and main effects of the fitted mean (over the training
        /// data's box, inputs uniform), which the diagnostics otherwise carry as `sensitivity`.
        #[arg(long)]
        no_sensitivity: bool,
    },
    /// Manage teams and their API keys.
    Team {
        #[command(subcommand)]
        action: TeamAction,
        /// Database file.
        #[arg(
            long = "db",
            env = "SPRUNG_DB",
            default_value = "sprung.db",
            global = true
        )]
        db_path: PathBuf,
    },
    /// Evaluate samples for a server started with --nats: pull tasks from NATS JetStream, run
    /// the built-in model or a simulator command of this worker's configuration file, publish
    /// the results (docs/SCALING.md).
    Worker(crate::dist::worker::WorkerArgs),
    /// Write a consistent copy of the database while the server runs.
    Backup {
        /// Destination file (must not exist).
        dest: PathBuf,
        /// Database file.
        #[arg(long = "db", env = "SPRUNG_DB", default_value = "sprung.db")]
        db_path: PathBuf,
    },
    /// Run SQLite's integrity check and sprung's consistency checks; exit 1 on any finding.
    Check {
        /// Database file.
        #[arg(long = "db", env = "SPRUNG_DB", default_value = "sprung.db")]
        db_path: PathBuf,
    },
}

#[derive(Debug, Subcommand)]
enum TeamAction {
    /// Add a team and print its new key (shown only once).
    Add {
        /// Team name.
        name: String,
    },
    /// List teams (never their keys).
    List,
    /// Revoke a team's key; its jobs stay stored.
    Revoke {
        /// Team name.
        name: String,
    },
    /// Replace a team's key and print the new one; the old one stops working.
    Rotate {
        /// Team name.
        name: String,
    },
}

/// Parses the command line and runs it.
pub fn run() -> anyhow::Result<()> {
    use clap::{CommandFactory, FromArgMatches};
    let matches = Cli::command().get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    match cli.command {
        None => serve(Config::parse_default()?),
        Some(Command::Serve(c)) => {
            let sub = matches
                .subcommand_matches("serve")
                .expect("serve was parsed");
            serve(c.with_file_from(sub)?)
        }
        Some(Command::Run {
            job,
            db_path,
            workers,
            json,
            config_file,
        }) => run_job(&job, db_path, workers, json, config_file.as_deref()),
        Some(Command::Team { action, db_path }) => team(action, &db_path),
        Some(Command::Worker(args)) => crate::dist::worker::run(args),
        Some(Command::Backup { dest, db_path }) => {
            let db = open_existing(&db_path)?;
            db.backup_to(&dest)?;
            eprintln!("backed up {} to {}", db_path.display(), dest.display());
            Ok(())
        }
        Some(Command::Check { db_path }) => check(&db_path),
        Some(Command::Fit {
            train,
            target,
            test,
            kernel,
            restarts,
            noise,
            nugget,
            mean,
            seed,
            diagnostics,
            no_sensitivity,
        }) => {
            let mean = mean.unwrap_or(if kernel.is_auto() {
                Auto::Auto
            } else {
                Auto::Is(MeanFunction::Constant)
            });
            // With `auto` the fit starts from the first candidate of each.
            let settings = crate::core::gp::GpSettings {
                kernel: kernel.named().unwrap_or(Kernel::Matern52),
                choose: crate::core::gp::ModelChoice {
                    kernel: kernel.is_auto(),
                    mean: mean.is_auto(),
                },
                starts: restarts as usize + 1,
                seed,
                nugget,
                noise,
                mean: mean.named().unwrap_or(MeanFunction::Constant),
                ..Default::default()
            };
            let out = fit_csv(&train, &target, &test, &settings, !no_sensitivity)?;
            print!("{}", out.predictions);
            match diagnostics {
                Some(path) => {
                    std::fs::write(
                        &path,
                        serde_json::to_string_pretty(&out.diagnostics)? + "\n",
                    )
                    .with_context(|| format!("writing {}", path.display()))?;
                    eprintln!("diagnostics written to {}", path.display());
                }
                None => eprint!("{}", diagnostics_text(&out.diagnostics)),
            }
            Ok(())
        }
        Some(Command::Design {
            samples,
            dims,
            criterion,
            seed,
            iterations,
            stall_loops,
            bounds,
        }) => {
            print!(
                "{}",
                design_csv(
                    samples as usize,
                    dims as usize,
                    criterion,
                    seed,
                    iterations,
                    stall_loops,
                    bounds.as_deref()
                )?
            );
            Ok(())
        }
    }
}

impl Config {
    /// Defaults, environment and configuration file only (for `sprung` without arguments).
    fn parse_default() -> anyhow::Result<Self> {
        use clap::{CommandFactory, FromArgMatches};
        #[derive(Parser)]
        struct Only {
            #[command(flatten)]
            c: Config,
        }
        let matches = Only::command().get_matches_from(["sprung"]);
        let c = Only::from_arg_matches(&matches)?.c;
        c.with_file_from(&matches)
    }

    /// Applies `--config` / `SPRUNG_CONFIG` if given: a file value is used where neither the
    /// flag nor its environment variable was given.
    fn with_file_from(mut self, matches: &clap::ArgMatches) -> anyhow::Result<Self> {
        let Some(path) = self.config_file.clone() else {
            return Ok(self);
        };
        let file = crate::config::load_file(&path)?;
        let explicit = |id: &str| {
            matches
                .value_source(id)
                .is_some_and(|s| s != clap::parser::ValueSource::DefaultValue)
        };
        self.apply_file(file, &explicit);
        Ok(self)
    }
}

fn open_existing(path: &std::path::Path) -> anyhow::Result<Db> {
    if !path.exists() {
        bail!(
            "no database at {} (start the server once, or pass --db)",
            path.display()
        );
    }
    Db::open(path).with_context(|| format!("opening {}", path.display()))
}

/// The `design` command's default optimiser budget, in candidate exchanges: in a release build
/// about 0.4 s of CPU for a 1000 × 10 maximin design (0.3 s discrepancy, 10 ms correlation),
/// where it beats SMT's ESE defaults (30 000 candidates at d = 10) on the smallest distance.
pub const DESIGN_ITERATIONS: usize = 100_000;

/// Most points of a maximin or discrepancy design: their optimisers keep `n × n` matrices
/// (1.6 GB for maximin at this size).
pub const MAX_OPTIMISED_SAMPLES: usize = 10_000;

/// A clap parser of a [`Named`] option: its names, from the option's one name table, are the
/// possible values listed in `--help`, and any other value is refused with the same message as
/// in a request (`'x' is not one of: a, b`).
fn named<T: Named + Send + Sync>() -> NamedParser<T> {
    NamedParser(std::marker::PhantomData)
}

/// See [`named`].
#[derive(Clone)]
struct NamedParser<T>(std::marker::PhantomData<fn() -> T>);

impl<T: Named + Send + Sync> clap::builder::TypedValueParser for NamedParser<T> {
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<T, clap::Error> {
        T::parse_name(&value.to_string_lossy()).map_err(|m| {
            let arg = arg.map(|a| a.to_string()).unwrap_or_default();
            clap::Error::raw(
                clap::error::ErrorKind::InvalidValue,
                format!("{arg}: {m}\n"),
            )
            .with_cmd(cmd)
        })
    }

    fn possible_values(
        &self,
    ) -> Option<Box<dyn Iterator<Item = clap::builder::PossibleValue> + '_>> {
        Some(Box::new(
            T::names()
                .into_iter()
                .map(clap::builder::PossibleValue::new),
        ))
    }
}

/// `--nugget`: a number in [MIN_JITTER, MAX_NUGGET].
fn parse_nugget(s: &str) -> Result<f64, String> {
    let (min, max) = (
        crate::core::gp::fit::MIN_JITTER,
        crate::core::gp::fit::MAX_NUGGET,
    );
    match s.parse::<f64>() {
        Ok(v) if (min..=max).contains(&v) => Ok(v),
        Ok(_) => Err(format!("{s} is outside the allowed range [{min:e}, {max}]")),
        Err(_) => Err(format!("'{s}' is not a number")),
    }
}

/// The `design` command's output: a header `x1,...,xD` and one row per point.
pub fn design_csv(
    samples: usize,
    dims: usize,
    criterion: LhsCriterion,
    seed: u64,
    iterations: usize,
    stall_loops: usize,
    bounds: Option<&str>,
) -> anyhow::Result<String> {
    use crate::core::doe::{Dimension, LhsSettings, Space, latin_hypercube};
    if matches!(criterion, LhsCriterion::Maximin | LhsCriterion::Discrepancy)
        && samples > MAX_OPTIMISED_SAMPLES
    {
        bail!(
            "--samples {samples} is above {MAX_OPTIMISED_SAMPLES}, the most the {} optimiser plans (it keeps n x n matrices); use --criterion correlation, random or centered",
            criterion.name()
        );
    }
    let space = match bounds {
        None => None,
        Some(text) => {
            let parts: Vec<&str> = text.split(',').collect();
            if parts.len() != dims {
                bail!("--bounds has {} entries but --dims is {dims}", parts.len());
            }
            let mut out = Vec::with_capacity(dims);
            for (i, part) in parts.iter().enumerate() {
                let parsed = part.split_once(':').and_then(|(lo, hi)| {
                    Some((
                        lo.trim().parse::<f64>().ok()?,
                        hi.trim().parse::<f64>().ok()?,
                    ))
                });
                let Some((low, high)) = parsed else {
                    bail!(
                        "--bounds entry {} ('{part}') is not of the form lo:hi",
                        i + 1
                    );
                };
                out.push(Dimension::linear(format!("x{}", i + 1), low, high));
            }
            Some(Space::new(out).map_err(|e| anyhow::anyhow!("--bounds: {e}"))?)
        }
    };
    let settings = LhsSettings {
        samples,
        dims,
        criterion,
        iterations,
        seed,
    };
    let design = if criterion == LhsCriterion::Maximin && stall_loops > 0 {
        crate::core::doe::latin_hypercube_until_stall(
            &settings,
            crate::core::doe::Stall {
                loops: stall_loops,
                ..crate::core::doe::Stall::DEFAULT
            },
        )
    } else {
        latin_hypercube(&settings)
    };
    let mut out = (1..=dims)
        .map(|k| format!("x{k}"))
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    for p in design {
        let row = match &space {
            Some(s) => s.to_real(&p),
            None => p,
        };
        out.push_str(
            &row.iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(","),
        );
        out.push('\n');
    }
    Ok(out)
}

fn team(action: TeamAction, db_path: &std::path::Path) -> anyhow::Result<()> {
    let db = Db::open(db_path).with_context(|| format!("opening {}", db_path.display()))?;
    let valid = |name: &str| -> anyhow::Result<()> {
        if name.is_empty()
            || name.len() > 64
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        {
            bail!("team names are 1 to 64 characters of letters, digits, '-', '_' and '.'");
        }
        Ok(())
    };
    match action {
        TeamAction::Add { name } => {
            valid(&name)?;
            let key = crate::auth::generate_key()?;
            let t = db.add_team(&name, &crate::auth::hash_key(&key))?;
            eprintln!(
                "team '{}' added (id {}); its key is shown only this once:",
                t.name, t.id
            );
            println!("{key}");
        }
        TeamAction::List => {
            println!(
                "{:<6} {:<24} {:<26} {:<26} revoked",
                "id", "name", "created", "rotated"
            );
            for t in db.teams()? {
                println!(
                    "{:<6} {:<24} {:<26} {:<26} {}",
                    t.id,
                    t.name,
                    t.created_at,
                    t.rotated_at.unwrap_or_default(),
                    t.revoked_at.unwrap_or_default()
                );
            }
        }
        TeamAction::Revoke { name } => {
            db.revoke_team(&name)
                .map_err(|e| anyhow::anyhow!("no active team '{name}': {e}"))?;
            eprintln!("team '{name}' revoked");
        }
        TeamAction::Rotate { name } => {
            let key = crate::auth::generate_key()?;
            db.rotate_team(&name, &crate::auth::hash_key(&key))
                .map_err(|e| anyhow::anyhow!("no active team '{name}': {e}"))?;
            eprintln!("team '{name}' has a new key; the old one no longer works:");
            println!("{key}");
        }
    }
    Ok(())
}

fn check(db_path: &std::path::Path) -> anyhow::Result<()> {
    let db = open_existing(db_path)?;
    let r = db.check()?;
    println!(
        "{}: {} jobs, {} samples, {} responses",
        db_path.display(),
        r.counts.0,
        r.counts.1,
        r.counts.2
    );
    println!(
        "integrity_check: {}",
        if r.integrity.is_empty() {
            "ok".to_string()
        } else {
            r.integrity.join("; ")
        }
    );
    println!(
        "foreign keys: {}",
        if r.foreign_keys.is_empty() {
            "ok".to_string()
        } else {
            r.foreign_keys.join("; ")
        }
    );
    println!(
        "consistency: {}",
        if r.consistency.is_empty() {
            "ok".to_string()
        } else {
            r.consistency.join("; ")
        }
    );
    if !r.is_clean() {
        bail!("the database has problems (see above)");
    }
    Ok(())
}

fn serve(config: Config) -> anyhow::Result<()> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    rt.block_on(async {
        let app = App::build(config).await?;
        app.run_until_stopped(shutdown_signal()).await
    })
}

fn run_job(
    path: &PathBuf,
    db_path: Option<PathBuf>,
    workers: Option<usize>,
    json: bool,
    config_file: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    let mut config = Config::with("", PathBuf::new());
    if let Some(file) = config_file {
        config.apply_file(crate::config::load_file(file)?, &|_| false);
    }
    // The flag wins over the file.
    if workers.is_some() {
        config.workers = workers;
    }
    let simulators = crate::runner::command::Simulators::new(config.simulators.clone());
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    // Read as the server reads a body: the objects' shapes, then the fields.
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: malformed JSON: {e}", path.display()))?;
    let req: JobRequest = crate::runner::spec::read_job_request(value)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let spec = req
        .validate_with(&config.limits(), &simulators, fresh_seed)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    if spec.is_external() {
        anyhow::bail!(
            "{}: an external job waits for results posted over HTTP; submit it to `sprung serve` instead",
            path.display()
        );
    }
    let db = match &db_path {
        Some(p) => Db::open(p)?,
        None => crate::store::in_memory()?,
    };
    let (job, _) = crate::runner::create_job(&db, &spec, crate::runner::Submission::default())?;
    let workers = config.worker_count();
    eprintln!(
        "job {} on {}: {} samples, seed {}, {} workers",
        job.id, spec.model, spec.samples, spec.seed, workers
    );
    let started = std::time::Instant::now();
    let progress = |done: i64, total: i64| eprint!("\revaluating samples: {done}/{total}");
    let outcome = execute_job_with(
        &db,
        job.id,
        workers,
        &AtomicBool::new(false),
        &progress,
        &simulators,
    )?;
    eprintln!(
        "\n{:?} in {:.2} s",
        outcome,
        started.elapsed().as_secs_f64()
    );
    if outcome != Outcome::Done {
        bail!(
            "job ended {outcome:?}: {}",
            db.job(job.id)?.error.unwrap_or_default()
        );
    }
    let recs = db.recommendations(job.id)?;
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({"job": job.id, "seed": spec.seed, "recommendations": recs})
            )?
        );
        return Ok(());
    }
    print!("{}", table(&recs, &db.surrogates(job.id)?));
    Ok(())
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// Five significant digits, in exponent form outside [1e-3, 1e6): a stiffness in N/m and an
/// orifice diameter in m both stay readable.
fn significant(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        return format!("{v:.4e}");
    }
    let digits = if a == 0.0 {
        0
    } else {
        (4 - a.log10().floor() as i32).max(0) as usize
    };
    format!("{v:.digits$}")
}

/// The recommendations as a table shaped like paper 003's Table 2, and the diagnostics.
pub fn table(recs: &[Value], surrogates: &[(String, Value)]) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let Some(first) = recs.first() else {
        return "no recommendations\n".into();
    };
    let params = first["parameters"].as_array().cloned().unwrap_or_default();
    let _ = writeln!(
        out,
        "Recommendations (predicted by the surrogates; verified = simulator at that point; scores min-max normalised over the samples):"
    );
    let mut header = format!("{:<9}", "wh:wc");
    for p in &params {
        let _ = write!(
            header,
            " {:>24}",
            format!(
                "{} [{}]",
                short(p["name"].as_str().unwrap_or("")),
                p["unit"].as_str().unwrap_or("")
            )
        );
    }
    let _ = write!(
        header,
        " {:>15} {:>15} {:>7} {:>9} {:>9} {:>9} {:>9}",
        "handling±sd", "comfort±sd", "total", "ver.hand", "ver.comf", "ver.total", "vs base"
    );
    let _ = writeln!(out, "{header}");
    for r in recs {
        let mut line = format!(
            "{:<9}",
            format!(
                "{:.2}:{:.2}",
                f(&r["ratio"]["handling"]),
                f(&r["ratio"]["comfort"])
            )
        );
        for p in r["parameters"].as_array().into_iter().flatten() {
            let _ = write!(line, " {:>24}", significant(f(&p["value"])));
        }
        let pr = &r["predicted"];
        let v = &r["verification"];
        let _ = write!(
            line,
            " {:>15} {:>15} {:>7.3} {:>9.3} {:>9.3} {:>9.3} {:>8.0}%",
            format!(
                "{:.3}±{:.3}",
                f(&pr["handling"]["mean"]),
                f(&pr["handling"]["sd"])
            ),
            format!(
                "{:.3}±{:.3}",
                f(&pr["comfort"]["mean"]),
                f(&pr["comfort"]["sd"])
            ),
            f(&pr["total"]["mean"]),
            f(&v["handling"]),
            f(&v["comfort"]),
            f(&v["total"]),
            f(&r["improvement_over_baseline"]["verified_total_percent"]),
        );
        for c in r["constraints"].as_array().into_iter().flatten() {
            let op = if c["bound"] == "max" { "<=" } else { ">=" };
            let verdict = match c["verified_violated"].as_bool() {
                Some(true) => "BROKEN",
                Some(false) => "ok",
                None => "unverified",
            };
            let _ = write!(
                line,
                "  {} {op} {}: predicted {}±{}, verified {} {verdict}",
                short(c["response"].as_str().unwrap_or("")),
                significant(f(&c["value"])),
                significant(f(&c["predicted"]["mean"])),
                significant(f(&c["predicted"]["sd"])),
                significant(f(&c["verified_value"])),
            );
        }
        let _ = writeln!(out, "{line}");
    }
    if let Some(b) = first["baseline"].as_object() {
        let _ = writeln!(
            out,
            "Baseline (middle of each range): handling {:.3}, comfort {:.3}",
            f(&b["handling"]),
            f(&b["comfort"])
        );
    }
    let _ = writeln!(out, "\nSurrogates (leave-one-out diagnostics):");
    let _ = writeln!(
        out,
        "{:<9} {:>9} {:>4} {:>8} {:>9} {:>9} {:>10} {:>9}  length scales (unit box)",
        "score", "kernel", "n", "LOO Q2", "LOO RMSE", "cover95", "var.adeq.", "log L"
    );
    for (name, s) in surrogates {
        let d = &s["diagnostics"];
        let ls: Vec<String> = s["length_scales_unit_box"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|v| format!("{:.3}", f(v)))
            .collect();
        let _ = writeln!(
            out,
            "{:<9} {:>9} {:>4} {:>8.4} {:>9.4} {:>9.2} {:>10.3} {:>9.2}  [{}]",
            name,
            s["kernel"].as_str().unwrap_or(""),
            s["n_samples"],
            f(&d["loo_q2"]),
            f(&d["loo_rmse"]),
            f(&d["loo_coverage_95"]),
            f(&d["variance_adequacy"]),
            f(&d["log_marginal_likelihood"]),
            ls.join(", ")
        );
    }
    if surrogates.iter().any(|(_, s)| s["sensitivity"].is_object()) {
        let _ = writeln!(
            out,
            "\nSensitivity (Sobol indices of each surrogate's mean over the parameter box, ± sd):"
        );
        let _ = writeln!(
            out,
            "{:<9} {:<24} {:>15} {:>15}",
            "score", "parameter", "first order", "total"
        );
        for (name, s) in surrogates {
            out.push_str(&sensitivity_text(&s["sensitivity"], &format!("{name:<9} ")));
        }
    }
    out
}

fn short(name: &str) -> String {
    name.replace("_spring_stiffness_n_per_m", "_k")
        .replace("_damping_n_s_per_m", "_c")
}

/// A parsed CSV: header names and rows of numbers, every cell checked.
struct Table {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

/// Reads a plain comma-separated file with a header; every cell must be a finite number and
/// every row as long as the header. Errors name the file, the line (the header is line 1) and
/// the column.
fn read_table(path: &std::path::Path) -> anyhow::Result<Table> {
    let file = path.display();
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {file}"))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        bail!("{file}: empty file, expected a header line");
    };
    let names: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
    let mut rows = Vec::new();
    for (i, line) in lines {
        let line_no = i + 1;
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != names.len() {
            bail!(
                "{file}: line {line_no} has {} cells but the header has {} columns",
                cells.len(),
                names.len()
            );
        }
        let mut row = Vec::with_capacity(cells.len());
        for (cell, name) in cells.iter().zip(&names) {
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => row.push(v),
                Ok(_) => bail!("{file}: line {line_no}, column {name}: '{cell}' is not finite"),
                Err(_) => {
                    bail!("{file}: line {line_no}, column {name}: '{cell}' is not a number")
                }
            }
        }
        rows.push(row);
    }
    Ok(Table { names, rows })
}

impl Table {
    fn column(&self, file: &std::path::Path, name: &str) -> anyhow::Result<usize> {
        self.names.iter().position(|n| n == name).with_context(|| {
            format!(
                "{}: no column '{name}' in the header ({})",
                file.display(),
                self.names.join(",")
            )
        })
    }

    /// Indices of x1..xD, D the largest k with a column xk; every xj below it must exist.
    fn inputs(&self, file: &std::path::Path) -> anyhow::Result<Vec<usize>> {
        let d = self
            .names
            .iter()
            .filter_map(|n| n.strip_prefix('x')?.parse::<usize>().ok())
            .max()
            .with_context(|| {
                format!(
                    "{}: no input columns x1..xD in the header ({})",
                    file.display(),
                    self.names.join(",")
                )
            })?;
        (1..=d)
            .map(|k| self.column(file, &format!("x{k}")))
            .collect()
    }
}

/// What `sprung fit` prints and writes.
pub struct FitOutput {
    /// CSV `mean,sd`, one row per test point.
    pub predictions: String,
    /// The fit's diagnostics and hyperparameters.
    pub diagnostics: Value,
}

/// The `fit` command: reads the files, scales the inputs to the unit box by the training
/// data's range, fits and predicts.
pub fn fit_csv(
    train: &std::path::Path,
    target: &str,
    test: &std::path::Path,
    settings: &crate::core::gp::GpSettings,
    with_sensitivity: bool,
) -> anyhow::Result<FitOutput> {
    let tr = read_table(train)?;
    let te = read_table(test)?;
    let target_col = tr.column(train, target)?;
    let cols = tr.inputs(train)?;
    let d = cols.len();
    if cols.contains(&target_col) {
        bail!(
            "{}: the target '{target}' is also an input column",
            train.display()
        );
    }
    let test_cols = te.inputs(test)?;
    if test_cols.len() != d {
        bail!(
            "{}: has inputs x1..x{} but {} has x1..x{d}",
            test.display(),
            test_cols.len(),
            train.display()
        );
    }
    if tr.rows.len() < 3 {
        bail!(
            "{}: {} data rows; a fit needs at least 3",
            train.display(),
            tr.rows.len()
        );
    }
    let ranges: Vec<(f64, f64)> = cols
        .iter()
        .map(|&c| {
            tr.rows
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                    (lo.min(r[c]), hi.max(r[c]))
                })
        })
        .collect();
    let scale = |row: &[f64], cols: &[usize]| -> Vec<f64> {
        cols.iter()
            .zip(&ranges)
            .map(|(&c, &(lo, hi))| {
                if hi > lo {
                    (row[c] - lo) / (hi - lo)
                } else {
                    0.0
                }
            })
            .collect()
    };
    let x: Vec<Vec<f64>> = tr.rows.iter().map(|r| scale(r, &cols)).collect();
    let y: Vec<f64> = tr.rows.iter().map(|r| r[target_col]).collect();
    let xt: Vec<Vec<f64>> = te.rows.iter().map(|r| scale(r, &test_cols)).collect();
    let started = std::time::Instant::now();
    let gp = Gp::fit(&x, &y, settings).map_err(|e| anyhow::anyhow!("{}: {e}", train.display()))?;
    let seconds = started.elapsed().as_secs_f64();
    let mut predictions = String::from("mean,sd\n");
    for p in gp.predict_batch(&xt) {
        predictions.push_str(&format!("{},{}\n", p.mean, p.sd));
    }
    let dg = gp.diagnostics();
    let mut diagnostics = serde_json::json!({
        "train": train.display().to_string(),
        "target": target,
        "n_samples": dg.n_samples,
        "inputs": (1..=d).map(|k| format!("x{k}")).collect::<Vec<_>>(),
        "input_ranges": ranges.iter().map(|(lo, hi)| [lo, hi]).collect::<Vec<_>>(),
        "kernel": gp.kernel().name(),
        "mean_function": gp.mean_function().name(),
        "model_selection": gp.selection().map(crate::runner::results::selection_json),
        "noise": gp.noise().name(),
        "starts": settings.starts,
        "seed": settings.seed,
        "fit_seconds": seconds,
        "length_scales_unit_box": dg.length_scales,
        "length_scales_input_units": dg.length_scales.iter().zip(&ranges)
            .map(|(l, (lo, hi))| l * (hi - lo)).collect::<Vec<_>>(),
        "nugget": dg.nugget,
        "nugget_raised_from": dg.nugget_raised_from,
        "noise_estimated": dg.noise_estimated,
        "noise_variance": dg.noise_variance,
        "process_variance": dg.process_variance,
        "variance_factor": dg.variance_factor,
        "variance_calibration_cv_rms": gp.selection().and_then(|s| s.calibration.cv_standardised_rms),
        "mean_coefficients_unit_box": dg.mean_coefficients,
        "log_marginal_likelihood": dg.log_marginal_likelihood,
        "loo_q2": dg.loo_q2,
        "loo_rmse": dg.loo_rmse,
        "loo_max_abs_error": dg.loo_max_abs_error,
        "loo_coverage_95": dg.loo_coverage_95,
        "variance_adequacy": dg.variance_adequacy,
        "loo_standardised_residuals": dg.loo_standardised_residuals,
    });
    if with_sensitivity {
        let started = std::time::Instant::now();
        let s = crate::core::gp::sensitivity(
            &gp,
            &[],
            &crate::core::gp::SensitivitySettings {
                seed: settings.seed,
                ..Default::default()
            },
        );
        diagnostics["sensitivity"] = serde_json::json!({
            "method": crate::runner::results::SENSITIVITY_METHOD,
            "inputs": (1..=d).map(|k| format!("x{k}")).collect::<Vec<_>>(),
            "first_order": s.first_order,
            "first_order_sd": s.first_order_sd,
            "total": s.total,
            "total_sd": s.total_sd,
            "variance": s.variance,
            "base_rows": s.base_rows,
            "seconds": started.elapsed().as_secs_f64(),
            "main_effects": s.main_effects.iter().zip(&ranges).enumerate().map(|(i, (m, (lo, hi)))| serde_json::json!({
                "input": format!("x{}", i + 1),
                "x": m.x.iter().map(|u| lo + u * (hi - lo)).collect::<Vec<_>>(),
                "x_unit_box": m.x,
                "mean": m.mean,
                "lo": m.lo,
                "hi": m.hi,
            })).collect::<Vec<_>>(),
        });
    }
    Ok(FitOutput {
        predictions,
        diagnostics,
    })
}

/// The diagnostics of `fit` as readable text.
fn diagnostics_text(d: &Value) -> String {
    let list = |v: &Value| -> String {
        v.as_array()
            .into_iter()
            .flatten()
            .map(|x| format!("{:.4}", f(x)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "fit of {} on {} samples: kernel {}, mean {}, noise {}, {} starts (seed {}), {:.2} s\n\
         length scales (unit box): [{}]\n\
         process variance {:.4e}{}, nugget {:.3e}, noise variance {:.4e}{}\n\
         mean coefficients (unit box): [{}]\n\
         log marginal likelihood {:.3}\n\
         LOO: Q2 {:.4}, RMSE {:.4e}, max |e| {:.4e}, 95 % coverage {:.2}, variance adequacy {:.3}\n",
        d["target"].as_str().unwrap_or(""),
        d["n_samples"],
        d["kernel"].as_str().unwrap_or(""),
        d["mean_function"].as_str().unwrap_or(""),
        d["noise"].as_str().unwrap_or(""),
        d["starts"],
        d["seed"],
        f(&d["fit_seconds"]),
        list(&d["length_scales_unit_box"]),
        f(&d["process_variance"]),
        match d["variance_factor"].as_f64() {
            Some(k) if k > 1.0 => format!(
                " (the likelihood's x {k:.3}: refitted {}-fold CV standardised rms {:.3})",
                crate::core::gp::GUARD_CV_FOLDS,
                f(&d["variance_calibration_cv_rms"])
            ),
            _ => String::new(),
        },
        f(&d["nugget"]),
        f(&d["noise_variance"]),
        if d["noise_estimated"].as_bool() == Some(true) {
            " (estimated)"
        } else {
            " (fixed jitter)"
        },
        list(&d["mean_coefficients_unit_box"]),
        f(&d["log_marginal_likelihood"]),
        f(&d["loo_q2"]),
        f(&d["loo_rmse"]),
        f(&d["loo_max_abs_error"]),
        f(&d["loo_coverage_95"]),
        f(&d["variance_adequacy"]),
    ) + &selection_text(&d["model_selection"])
        + &sensitivity_text(&d["sensitivity"], "")
}

/// The Sobol indices of one surrogate, one line per input, each line starting with `lead`
/// (empty without a sensitivity analysis).
fn sensitivity_text(s: &Value, lead: &str) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let col = |k: &str| s[k].as_array().cloned().unwrap_or_default();
    let (s1, s1sd, st, stsd) = (
        col("first_order"),
        col("first_order_sd"),
        col("total"),
        col("total_sd"),
    );
    if lead.is_empty() && !s1.is_empty() {
        let _ = writeln!(
            out,
            "Sobol indices of the fitted mean (± sd): first order, total"
        );
    }
    for (i, name) in col("inputs").iter().enumerate() {
        let g = |v: &[Value]| v.get(i).map_or(f64::NAN, f);
        let _ = writeln!(
            out,
            "{lead}{:<24} {:>7.3} ± {:<6.3} {:>7.3} ± {:<6.3}",
            short(name.as_str().unwrap_or("")),
            g(&s1),
            g(&s1sd),
            g(&st),
            g(&stsd)
        );
    }
    out
}

/// One line naming the chosen model and the runner-up with their criterion values (empty
/// without an automatic choice).
fn selection_text(sel: &Value) -> String {
    if sel.is_null() {
        return String::new();
    }
    let one = |c: &Value| {
        format!(
            "{}/{} ({:.4})",
            c["kernel"].as_str().unwrap_or(""),
            c["mean_function"].as_str().unwrap_or(""),
            f(&c["loo_log_predictive_density"])
        )
    };
    let guard = &sel["guard"];
    let kept = if guard["decided"].as_bool() == Some(true) {
        let best = &guard["best_by_criterion"];
        let cv = if best["cv_gain_over_reference"].is_number() {
            format!(
                "; refitted {}-fold cross-validation {:.4} ± {:.4}, held-out rms {:.3}",
                guard["cv_folds"].as_u64().unwrap_or(0),
                f(&best["cv_gain_over_reference"]),
                f(&best["cv_gain_standard_error"]),
                f(&best["cv_standardised_rms"])
            )
        } else {
            String::new()
        };
        format!(
            "; the guard passed over {} (gain over the reference {:.4} ± {:.4} per point{cv})",
            one(best),
            f(&guard["gain"]),
            f(&guard["standard_error"])
        )
    } else {
        String::new()
    };
    format!(
        "model chosen by {} of {} candidates{}: {}, runner-up {}{kept}\n",
        sel["criterion"].as_str().unwrap_or(""),
        sel["candidates"].as_array().map_or(0, Vec::len),
        sel["selected_on_samples"]
            .as_u64()
            .map_or(String::new(), |m| format!(
                " on a random subset of {m} samples"
            )),
        one(&sel["chosen"]),
        if sel["runner_up"].is_null() {
            "none".to_string()
        } else {
            one(&sel["runner_up"])
        }
    )
}

#[cfg(test)]
mod tests {
    use super::significant;

    #[test]
    fn significant_keeps_five_digits_whatever_the_magnitude() {
        assert_eq!(significant(35_000.0), "35000");
        assert_eq!(significant(1_234.567), "1234.6");
        assert_eq!(significant(0.004_321), "0.0043210");
        assert_eq!(significant(2.5e-5), "2.5000e-5");
        assert_eq!(significant(3.2e7), "3.2000e7");
        assert_eq!(significant(0.0), "0");
        assert_eq!(significant(f64::NAN), "-");
    }
}
