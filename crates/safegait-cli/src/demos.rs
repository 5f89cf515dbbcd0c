//! `safegait demos`: generate demonstrations by ZMP preview control (Kajita et al. 2003) with
//! the perturbations of docs/method.md section 9. With the defaults it regenerates the shipped
//! `data/walker2` byte for byte (and, beside it, `index.html` and `demos.svg`).
//!
//! `safegait demos import LOG --out DIR`: cut a continuous walking log into demonstrations
//! ([`safegait::demos::import`]).

use std::path::PathBuf;

use clap::{Args, Subcommand};
use safegait::Robot;
use safegait::demos::DemoSet;
use safegait::demos::import::{ImportSettings, import, read_footsteps, read_log};
use safegait::demos::preview::{PreviewConfig, generate_with_progress};

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct DemosArgs {
    #[command(subcommand)]
    pub action: Option<DemosCommand>,
    /// Robot whose nominal gait is demonstrated: built-in name or robot TOML.
    #[arg(long, default_value = "walker2", value_name = "NAME|FILE")]
    pub robot: String,
    /// Number of demonstrations.
    #[arg(long, default_value_t = 4)]
    pub count: usize,
    /// Seed of the perturbations (step length, timing, bobbing, sensor noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Directory to write manifest.toml and demo_N.csv into (replaced atomically), with
    /// index.html and demos.svg beside them.
    #[arg(long, value_name = "DIR", required = true)]
    pub out: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
pub enum DemosCommand {
    /// Cut a continuous walking log into two-step demonstrations (from mid double support,
    /// in the support foot's frame, left-support cycles mirrored, resampled onto [0, 2T]);
    /// see docs/outputs.md, "Walking logs".
    Import(ImportArgs),
}

#[derive(Args, Debug)]
pub struct ImportArgs {
    /// The log: CSV with t, cx, cy, cz, optionally dcx..dcz and ddcx..ddcz, and contact flags
    /// left_contact, right_contact with the feet's positions left_x..right_z (as in
    /// `safegait walk`'s trajectory.csv), unless --footsteps is given.
    #[arg(value_name = "LOG")]
    pub log: PathBuf,
    /// The steps instead of contact flags: CSV with t (touchdown, s), x, y, z (m), side
    /// (left|right) and optionally liftoff (s, when the other foot lifts off).
    #[arg(long, value_name = "FILE")]
    pub footsteps: Option<PathBuf>,
    /// Robot the log was recorded on (its step time T is the demonstrations' T).
    #[arg(long, default_value = "walker2", value_name = "NAME|FILE")]
    pub robot: String,
    /// Sample interval of the demonstrations (s).
    #[arg(long, default_value_t = 0.005, value_name = "S")]
    pub dt: f64,
    /// Largest relative difference between a cycle's duration and 2T.
    #[arg(long, default_value_t = 0.1)]
    pub tolerance: f64,
    /// Directory to write the demonstration set into (manifest.toml, one CSV per cycle,
    /// index.html, demos.svg).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

pub fn run(args: DemosArgs) -> anyhow::Result<u8> {
    if let Some(DemosCommand::Import(a)) = args.action {
        return run_import(a);
    }
    let Some(out) = args.out.clone() else {
        return Err(anyhow::Error::new(safegait::InputError::field(
            "--out",
            "give the directory to write the demonstrations into",
        )));
    };
    let robot = Robot::resolve(&args.robot)?;
    let mut cfg = PreviewConfig::for_robot(&robot);
    cfg.count = args.count;
    cfg.seed = args.seed;
    let set = {
        let bar = crate::progress::Bar::new("demos", args.count);
        let mut cb = bar.callback();
        generate_with_progress(&cfg, &mut cb)?
    };
    let inputs = vec![
        ("command".to_string(), crate::common::command_line()),
        ("robot".into(), robot.name.clone()),
        ("count".into(), args.count.to_string()),
        ("seed".into(), args.seed.to_string()),
        (
            "method".into(),
            "ZMP preview control (Kajita et al. 2003)".into(),
        ),
    ];
    write_set(&set, &out, "safegait demos", inputs, Vec::new())?;
    outln!(
        "wrote {} demonstrations of {} (T = {} s) to {}",
        set.demos.len(),
        robot.name,
        set.step_time_s,
        out.display()
    );
    Ok(0)
}

/// Write a set with its report page and figure.
fn write_set(
    set: &DemoSet,
    dir: &std::path::Path,
    title: &str,
    inputs: Vec<(String, String)>,
    tables: Vec<(String, Vec<String>, Vec<Vec<String>>)>,
) -> anyhow::Result<()> {
    let svg = safegait::apps::pages::demo_set_figure(set)?;
    let mut files = vec![(
        "manifest.toml".to_string(),
        "the set: robot, T, support, files, how it was made".to_string(),
    )];
    for f in set.file_names()? {
        files.push((
            f,
            "one demonstration: t and the CoM state (canonical frame)".into(),
        ));
    }
    files.push((
        "demos.svg".into(),
        "every demonstration's CoM against time".into(),
    ));
    files.push(("index.html".into(), "this page".into()));
    let page = safegait::apps::pages::table_page(
        title,
        inputs,
        tables,
        &[("demos.svg".to_string(), svg.clone())],
        files,
    );
    set.write_dir_with(
        dir,
        &[
            ("demos.svg".to_string(), svg),
            ("index.html".to_string(), page),
        ],
    )?;
    Ok(())
}

fn run_import(a: ImportArgs) -> anyhow::Result<u8> {
    let robot = Robot::resolve(&a.robot).map_err(|e| crate::common::as_flag(e, "--robot"))?;
    let log = read_log(&a.log)?;
    let steps = match &a.footsteps {
        Some(p) => Some(read_footsteps(p)?),
        None => None,
    };
    let mut settings =
        ImportSettings::new(&robot.name, robot.step_time_s, robot.double_support_ratio);
    settings.dt_s = a.dt;
    settings.tolerance = a.tolerance;
    let imported = {
        let bar = crate::progress::Bar::new("demos import", 1);
        let mut cb = bar.callback();
        import(&log, steps.as_deref(), &settings, &mut cb).map_err(|e| {
            let e = if e.field.as_deref() == Some("dt") {
                crate::common::as_flag(e, "--dt")
            } else {
                e
            };
            if e.file.is_none() {
                e.in_file(&a.log)
            } else {
                e
            }
        })?
    };
    let n = imported.kept.len();
    if n < 2 {
        let reasons: Vec<String> = imported
            .skipped
            .iter()
            .map(|s| format!("cycle {}: {}", s.cycle, s.reason))
            .collect();
        return Err(anyhow::Error::new(
            safegait::InputError::new(format!(
                "found {} cycles but only {n} could be imported (a set needs at least 2); skipped: {}",
                imported.cycles_found,
                reasons.join("; ")
            ))
            .in_file(&a.log),
        ));
    }
    let inputs = vec![
        ("command".to_string(), crate::common::command_line()),
        ("log".into(), a.log.display().to_string()),
        (
            "steps from".into(),
            match &a.footsteps {
                Some(p) => format!("footsteps file {}", p.display()),
                None => "the log's contact flags".into(),
            },
        ),
        (
            "robot".into(),
            format!("{} (T = {} s)", robot.name, robot.step_time_s),
        ),
        ("sample interval".into(), format!("{} s", a.dt)),
        (
            "tolerance on 2T".into(),
            format!("{:.0} %", a.tolerance * 100.0),
        ),
        ("log samples".into(), log.t.len().to_string()),
        (
            "estimated from positions".into(),
            if log.estimated.is_empty() {
                "nothing".into()
            } else {
                log.estimated.join(", ")
            },
        ),
        ("cycles found".into(), imported.cycles_found.to_string()),
        ("cycles imported".into(), n.to_string()),
        ("cycles skipped".into(), imported.skipped.len().to_string()),
    ];
    let kept_rows = imported
        .kept
        .iter()
        .map(|k| {
            vec![
                k.name.clone(),
                format!("{:.3}", k.start_s),
                format!("{:.3}", k.duration_s),
                k.support.name().to_string(),
            ]
        })
        .collect();
    let skipped_rows = imported
        .skipped
        .iter()
        .map(|s| {
            vec![
                s.cycle.to_string(),
                s.start_s
                    .map(|t| format!("{t:.3}"))
                    .unwrap_or_else(|| "—".into()),
                s.reason.clone(),
            ]
        })
        .collect();
    let tables = vec![
        (
            "Cycles imported".to_string(),
            vec![
                "demonstration".into(),
                "start in the log (s)".into(),
                "duration (s)".into(),
                "support (mirrored if left)".into(),
            ],
            kept_rows,
        ),
        (
            "Cycles skipped".to_string(),
            vec!["cycle".into(), "start in the log (s)".into(), "why".into()],
            skipped_rows,
        ),
    ];
    write_set(
        &imported.set,
        &a.out,
        "safegait demos import",
        inputs,
        tables,
    )?;
    outln!(
        "{} cycles found in {}: {} imported, {} skipped",
        imported.cycles_found,
        a.log.display(),
        n,
        imported.skipped.len()
    );
    for s in &imported.skipped {
        outln!(
            "  skipped cycle {}{}: {}",
            s.cycle,
            s.start_s
                .map(|t| format!(" (t = {t:.3} s)"))
                .unwrap_or_default(),
            s.reason
        );
    }
    outln!(
        "wrote {n} demonstrations of {} (T = {} s) to {}",
        robot.name,
        robot.step_time_s,
        a.out.display()
    );
    Ok(0)
}
