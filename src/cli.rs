//! The command line: `serve` (the default) and `run JOB.json`.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use serde_json::Value;

use crate::app::{App, fresh_seed, shutdown_signal};
use crate::config::Config;
use crate::runner::spec::JobRequest;
use crate::runner::{Outcome, execute_job};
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
        /// maximin (optimised), random or centered.
        #[arg(long, default_value = "maximin")]
        criterion: String,
        /// Seed of the ChaCha8 generator.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Candidate swaps of the maximin optimiser.
        #[arg(long, default_value_t = 10_000)]
        iterations: usize,
        /// Real-unit bounds per dimension: lo:hi,lo:hi,...
        #[arg(long)]
        bounds: Option<String>,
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
    let cli = Cli::parse();
    match cli.command {
        None => serve(Config::parse_default()),
        Some(Command::Serve(c)) => serve(c),
        Some(Command::Run {
            job,
            db_path,
            workers,
            json,
        }) => run_job(&job, db_path, workers, json),
        Some(Command::Team { action, db_path }) => team(action, &db_path),
        Some(Command::Backup { dest, db_path }) => {
            let db = open_existing(&db_path)?;
            db.backup_to(&dest)?;
            eprintln!("backed up {} to {}", db_path.display(), dest.display());
            Ok(())
        }
        Some(Command::Check { db_path }) => check(&db_path),
        Some(Command::Design {
            samples,
            dims,
            criterion,
            seed,
            iterations,
            bounds,
        }) => {
            print!(
                "{}",
                design_csv(
                    samples as usize,
                    dims as usize,
                    &criterion,
                    seed,
                    iterations,
                    bounds.as_deref()
                )?
            );
            Ok(())
        }
    }
}

impl Config {
    /// Defaults and environment only (for `sprung` without arguments).
    fn parse_default() -> Self {
        #[derive(Parser)]
        struct Only {
            #[command(flatten)]
            c: Config,
        }
        Only::parse_from(["sprung"]).c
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

/// The `design` command's output: a header `x1,...,xD` and one row per point.
pub fn design_csv(
    samples: usize,
    dims: usize,
    criterion: &str,
    seed: u64,
    iterations: usize,
    bounds: Option<&str>,
) -> anyhow::Result<String> {
    use crate::core::doe::{Dimension, LhsCriterion, LhsSettings, Space, latin_hypercube};
    let Some(criterion) = LhsCriterion::from_name(criterion) else {
        bail!(
            "--criterion '{criterion}' is not one of: maximin, random, centered (correlation and discrepancy are not implemented yet)"
        );
    };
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
    let design = latin_hypercube(&LhsSettings {
        samples,
        dims,
        criterion,
        iterations,
        seed,
    });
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
) -> anyhow::Result<()> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    let req: JobRequest = serde_path_to_error::deserialize(de)
        .map_err(|e| anyhow::anyhow!("{}: {}: {}", path.display(), e.path(), e.inner()))?;
    let spec = req
        .validate(&crate::runner::spec::Limits::default(), fresh_seed)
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
    let workers = Config {
        workers,
        ..Config::with("", PathBuf::new())
    }
    .worker_count();
    eprintln!(
        "job {} on {}: {} samples, seed {}, {} workers",
        job.id, spec.model, spec.samples, spec.seed, workers
    );
    let started = std::time::Instant::now();
    let progress = |done: i64, total: i64| eprint!("\revaluating samples: {done}/{total}");
    let outcome = execute_job(&db, job.id, workers, &AtomicBool::new(false), &progress)?;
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
            let _ = write!(line, " {:>24.1}", f(&p["value"]));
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
    out
}

fn short(name: &str) -> String {
    name.replace("_spring_stiffness_n_per_m", "_k")
        .replace("_damping_n_s_per_m", "_c")
}
