//! Tests of the demonstrations layer. Run with `cargo test --release -p safegait demos`.
//!
//! `SAFEGAIT_BLESS_DATA=1 cargo test --release -p safegait demos::tests::walker2_data` rewrites
//! `data/walker2/` from the generator (then the regeneration test checks it byte for byte).

use std::path::{Path, PathBuf};

use proptest::prelude::*;

use super::*;
use crate::model::robot::Robot;
use crate::model::state::{ACC, POS, VEL, X, Y, Z};

/// A fresh, empty scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("safegait-demos-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// ZMP of the cart-table from a stored state, `p = c - z_c/g ddc` (Kajita 2003 eq. 3).
fn zmp_of(eta: &Eta, z_c: f64, g: f64) -> [f64; 2] {
    [
        eta[POS + X] - z_c / g * eta[ACC + X],
        eta[POS + Y] - z_c / g * eta[ACC + Y],
    ]
}

// ---------------------------------------------------------------- preview control

#[test]
fn preview_gains_converge_and_decay() {
    let cfg = PreviewConfig::default();
    let g = PreviewGains::for_config(&cfg).expect("gains");
    assert_eq!(g.g_d.len(), 320, "1.6 s / 5 ms preview samples");
    assert!(g.g_i > 0.0, "integral gain {}", g.g_i);
    assert_eq!(g.g_d[0], -g.g_i);
    let peak = g.g_d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let last = g.g_d[g.g_d.len() - 1].abs();
    println!(
        "G_I = {:.6}, G_x = [{:.6}, {:.6}, {:.6}], DARE iterations {}, |G_d(N_L)| / max |G_d| = {:.3e}",
        g.g_i,
        g.g_x[0],
        g.g_x[1],
        g.g_x[2],
        g.riccati_iterations,
        last / peak
    );
    assert!(
        last / peak < 5e-3,
        "preview gains still large at the horizon"
    );
}

#[test]
fn clean_preview_trajectory_keeps_zmp_on_reference() {
    let cfg = PreviewConfig::default();
    let run = nominal_run(&cfg).expect("run");
    let (z_c, g) = (run.com_height_m, run.gravity_mps2);
    // (a) At the control ticks of the steady-state window and the step before it, from the
    // stored c and ddc (not the controller's own output variable).
    let t0 = run.window_start_s() - run.step_time_s;
    let t1 = run.window_start_s() + 2.0 * run.step_time_s;
    let mut max_tick = [0.0f64; 2];
    for k in 0..run.t.len() {
        if run.t[k] < t0 || run.t[k] > t1 {
            continue;
        }
        for (axis, st) in [&run.x[k], &run.y[k]].into_iter().enumerate() {
            let p = st[0] - z_c / g * st[2];
            max_tick[axis] = max_tick[axis].max((p - run.zmp_ref[k][axis]).abs());
        }
    }
    // (b) On the canonical window, densely (every 5 ms, exact between ticks).
    let w = run.window();
    let mut max_win = [0.0f64; 2];
    let mut sq = 0.0;
    for (e, r) in w.eta.iter().zip(&w.zmp_ref) {
        let p = zmp_of(e, z_c, g);
        for axis in 0..2 {
            let d = (p[axis] - r[axis]).abs();
            max_win[axis] = max_win[axis].max(d);
            sq += d * d;
        }
    }
    let rms = (sq / (2 * w.eta.len()) as f64).sqrt();
    println!(
        "ZMP tracking, steady state: ticks max |x| {:.6} m, |y| {:.6} m; window max |x| {:.6} m, \
         |y| {:.6} m, rms {:.6} m",
        max_tick[0], max_tick[1], max_win[0], max_win[1], rms
    );
    for m in max_tick.iter().chain(&max_win) {
        assert!(*m < 0.005, "ZMP leaves its reference by {m} m");
    }
    assert!(rms < 0.0015, "rms {rms}");
}

#[test]
fn windows_start_in_mid_double_support_on_the_right_foot() {
    let cfg = PreviewConfig::default();
    let w = nominal_run(&cfg).expect("run").window();
    let (lx, ly) = (cfg.step_length_m, cfg.step_width_m);
    let big_t = cfg.step_time_s;
    let near = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9;
    assert!(near(w.footholds[0], [-lx, ly]), "{:?}", w.footholds);
    assert!(near(w.footholds[1], [0.0, 0.0]));
    assert!(near(w.footholds[2], [lx, ly]), "{:?}", w.footholds);
    let at = |t: f64| {
        let k =
            w.t.iter()
                .position(|s| (s - t).abs() < 1e-9)
                .expect("time on the grid");
        w.zmp_ref[k]
    };
    assert!(
        near(at(0.0), [-lx / 2.0, ly / 2.0]),
        "mid DS: {:?}",
        at(0.0)
    );
    assert!(
        near(at(0.5 * big_t), [0.0, 0.0]),
        "T/2: {:?}",
        at(0.5 * big_t)
    );
    assert!(near(at(big_t), [lx / 2.0, ly / 2.0]), "T: {:?}", at(big_t));
    assert!(
        near(at(1.5 * big_t), [lx, ly]),
        "1.5T: {:?}",
        at(1.5 * big_t)
    );
    // Single support on the right foot: the ZMP reference stays at (0, 0).
    let td = cfg.double_support_ratio * big_t;
    for (t, r) in w.t.iter().zip(&w.zmp_ref) {
        if *t >= td / 2.0 + 1e-9 && *t <= big_t - td / 2.0 - 1e-9 {
            assert!(near(*r, [0.0, 0.0]), "t = {t}: {r:?}");
        }
    }
    // The CoM leans over the support foot in single support: towards y = 0 at T/2, towards
    // y = l_y at 1.5T.
    let k_half =
        w.t.iter()
            .position(|s| (s - 0.5 * big_t).abs() < 1e-9)
            .expect("T/2");
    let k_3half =
        w.t.iter()
            .position(|s| (s - 1.5 * big_t).abs() < 1e-9)
            .expect("1.5T");
    assert!(w.eta[k_half][Y] < ly / 2.0 - 0.01);
    assert!(w.eta[k_3half][Y] > ly / 2.0 + 0.01);
}

#[test]
fn preview_walk_reaches_a_periodic_steady_state() {
    let cfg = PreviewConfig::default();
    let w = nominal_run(&cfg).expect("run").window();
    let mut later = cfg.clone();
    later.window_step = 8;
    let w8 = nominal_run(&later).expect("run").window();
    let d = w
        .eta
        .iter()
        .zip(&w8.eta)
        .map(|(a, b)| (a - b).abs().max())
        .fold(0.0, f64::max);
    assert!(d < 1e-6, "window at step 6 vs 8 differs by {d}");
    // Two steps later the state repeats, shifted forward by 2 l_x.
    let first = w.eta[0];
    let mut last = w.eta[w.eta.len() - 1];
    last[POS + X] -= 2.0 * cfg.step_length_m;
    let d = (first - last).abs().max();
    assert!(d < 1e-6, "eta(2T) - (2 l_x, 0) differs from eta(0) by {d}");
}

#[test]
fn preview_generator_works_for_coman() {
    let coman = Robot::builtin("coman").expect("coman");
    let mut cfg = PreviewConfig::for_robot(&coman);
    cfg.count = 16;
    let set = generate(&cfg).expect("coman set");
    assert_eq!(set.len(), 16);
    assert_eq!(set.source_robot, "coman");
    assert_eq!(set.step_time_s, 0.8);
    for d in &set.demos {
        assert_eq!(d.t.len(), 161);
        assert_eq!(d.t[160], 1.6);
    }
    let w = nominal_run(&cfg).expect("run").window();
    let (z_c, g) = (cfg.com_height_m, cfg.gravity_mps2);
    let max = w
        .eta
        .iter()
        .zip(&w.zmp_ref)
        .map(|(e, r)| {
            let p = zmp_of(e, z_c, g);
            (p[0] - r[0]).abs().max((p[1] - r[1]).abs())
        })
        .fold(0.0, f64::max);
    assert!(max < 0.005, "COMAN ZMP deviation {max}");
}

#[test]
fn bad_generator_config_is_refused_with_field() {
    let cfg = PreviewConfig {
        count: 1,
        ..PreviewConfig::default()
    };
    assert_eq!(generate(&cfg).unwrap_err().field.as_deref(), Some("count"));
    let cfg = PreviewConfig {
        window_step: 5,
        ..PreviewConfig::default()
    };
    assert_eq!(
        generate(&cfg).unwrap_err().field.as_deref(),
        Some("window_step")
    );
    let cfg = PreviewConfig {
        com_height_m: f64::NAN,
        ..PreviewConfig::default()
    };
    assert_eq!(
        generate(&cfg).unwrap_err().field.as_deref(),
        Some("com_height_m")
    );
    let mut cfg = PreviewConfig::default();
    cfg.perturb.sample_jitter_rel = 0.7;
    assert_eq!(
        generate(&cfg).unwrap_err().field.as_deref(),
        Some("perturb.sample_jitter_rel")
    );
}

// ---------------------------------------------------------------- generated demonstrations

#[test]
fn generated_demonstrations_have_the_documented_shape() {
    let cfg = PreviewConfig::default();
    let set = generate(&cfg).expect("set");
    assert_eq!(set.len(), 4);
    assert_eq!(set.support, Side::Right);
    let big_t = cfg.step_time_s;
    let info = set.generator.as_ref().expect("generator info");
    assert_eq!(info.seed, 1);
    assert_eq!(info.demos.len(), 4);
    for (d, drawn) in set.demos.iter().zip(&info.demos) {
        assert_eq!(d.t.len(), 141);
        assert_eq!(d.t[0], 0.0);
        assert_eq!(d.t[140], 2.0 * big_t);
        assert!(d.t.windows(2).all(|w| w[1] > w[0]));
        for (k, t) in d.t.iter().enumerate() {
            assert!((t - k as f64 * 0.01).abs() <= 0.2 * 0.01 + 1e-12);
        }
        let l = drawn["step_length_m"];
        let th = drawn["step_time_s"];
        let a = drawn["bob_amplitude_m"];
        assert!((l / cfg.step_length_m - 1.0).abs() <= 0.05);
        assert!((th / big_t - 1.0).abs() <= 0.02);
        assert!((0.002..=0.004).contains(&a));
        // Mean height z_c, bobbing of a few mm (plus 0.5 mm noise).
        let zs: Vec<f64> = d.eta.iter().map(|e| e[POS + Z]).collect();
        let (lo, hi) = zs
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), z| (lo.min(*z), hi.max(*z)));
        assert!(hi - lo > 2.0 * a - 0.004 && hi - lo < 2.0 * a + 0.004);
        // Starts half-way between the previous left foothold and the right one.
        assert!(
            (d.eta[0][POS + X] + l / 2.0).abs() < 0.02,
            "{}",
            d.eta[0][POS + X]
        );
        assert!(
            (d.eta[0][POS + Y] - 0.1).abs() < 0.01,
            "{}",
            d.eta[0][POS + Y]
        );
    }
    // The demonstrations differ from each other.
    assert_ne!(set.demos[0].eta, set.demos[1].eta);
}

#[test]
fn unperturbed_generation_reproduces_the_clean_window() {
    let cfg = PreviewConfig {
        perturb: Perturbations::none(),
        ..PreviewConfig::default()
    };
    let set = generate(&cfg).expect("set");
    let run = nominal_run(&cfg).expect("run");
    for d in &set.demos {
        assert_eq!(d.eta, set.demos[0].eta);
    }
    let origin = run.footholds[run.window_step];
    for (t, e) in set.demos[0].t.iter().zip(&set.demos[0].eta) {
        let (sx, sy) = run.state_at(run.window_start_s() + t);
        assert!((e[POS + X] - (sx[0] - origin[0])).abs() < 1e-12);
        assert!((e[POS + Y] - (sy[0] - origin[1])).abs() < 1e-12);
        assert!((e[VEL + Y] - sy[1]).abs() < 1e-12);
        assert!((e[ACC + X] - sx[2]).abs() < 1e-12);
        assert_eq!(e[POS + Z], cfg.com_height_m);
        assert_eq!(e[VEL + Z], 0.0);
    }
}

#[test]
fn time_normalised_derivatives_match_finite_differences() {
    // Noise off, everything else on: the recorded velocities must be the derivatives of the
    // recorded positions after the rescaling onto [0, 2T] (and likewise accelerations).
    let mut cfg = PreviewConfig::default();
    cfg.perturb.noise_pos_m = 0.0;
    cfg.perturb.noise_vel_mps = 0.0;
    cfg.perturb.noise_acc_mps2 = 0.0;
    cfg.perturb.sample_jitter_rel = 0.0;
    let set = generate(&cfg).expect("set");
    for d in &set.demos {
        let (dv, da) = fd_errors(d);
        assert!(dv < 2e-3, "velocity vs finite differences: {dv}");
        assert!(da < 0.05, "acceleration vs finite differences: {da}");
    }
}

/// Largest error of central finite differences (of positions against velocities, of
/// velocities against accelerations) at the interior samples.
fn fd_errors(d: &Demonstration) -> (f64, f64) {
    let mut dv = 0.0f64;
    let mut da = 0.0f64;
    for k in 1..d.t.len() - 1 {
        let h = d.t[k + 1] - d.t[k - 1];
        for axis in 0..3 {
            let v = (d.eta[k + 1][POS + axis] - d.eta[k - 1][POS + axis]) / h;
            let a = (d.eta[k + 1][VEL + axis] - d.eta[k - 1][VEL + axis]) / h;
            dv = dv.max((v - d.eta[k][VEL + axis]).abs());
            da = da.max((a - d.eta[k][ACC + axis]).abs());
        }
    }
    (dv, da)
}

#[test]
fn generation_is_deterministic_and_seeded() {
    let cfg = PreviewConfig::default();
    let a = generate(&cfg).expect("a");
    let b = generate(&cfg).expect("b");
    assert_eq!(a, b);
    let da = scratch("det-a");
    let db = scratch("det-b");
    a.write_dir(&da.join("set")).expect("write a");
    b.write_dir(&db.join("set")).expect("write b");
    for f in ["manifest.toml", "demo_1.csv", "demo_4.csv"] {
        let x = std::fs::read(da.join("set").join(f)).expect("read");
        let y = std::fs::read(db.join("set").join(f)).expect("read");
        assert_eq!(x, y, "{f} differs between two runs");
    }
    let mut other = cfg.clone();
    other.seed = 2;
    let c = generate(&other).expect("c");
    for (x, y) in a.demos.iter().zip(&c.demos) {
        assert_ne!(
            csvfile::demo_csv_string(x).expect("csv"),
            csvfile::demo_csv_string(y).expect("csv")
        );
    }
    // Demonstration h does not depend on how many are generated.
    let mut many = cfg.clone();
    many.count = 16;
    let m = generate(&many).expect("16");
    assert_eq!(m.demos[..4], a.demos[..]);
    let _ = std::fs::remove_dir_all(da);
    let _ = std::fs::remove_dir_all(db);
}

// ---------------------------------------------------------------- committed data

#[test]
fn walker2_data_is_regenerable_byte_for_byte() {
    let committed = workspace_root().join(WALKER2_DIR);
    let set = generate(&PreviewConfig::default()).expect("generate");
    if std::env::var_os("SAFEGAIT_BLESS_DATA").is_some() {
        set.write_dir(&committed).expect("bless data/walker2");
    }
    let dir = scratch("regen");
    let out = dir.join("walker2");
    set.write_dir(&out).expect("write");
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .expect("list")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "demo_1.csv",
            "demo_2.csv",
            "demo_3.csv",
            "demo_4.csv",
            "manifest.toml"
        ]
    );
    for name in &names {
        let fresh = std::fs::read(out.join(name)).expect("read fresh");
        let shipped = std::fs::read(committed.join(name)).expect("read committed");
        assert!(
            fresh == shipped,
            "{name}: regenerated file differs from the committed data/walker2/{name}"
        );
    }
    let loaded = DemoSet::load_dir(&committed).expect("load committed");
    let embedded = default_walker2_set().expect("embedded");
    assert_eq!(loaded, embedded);
    assert_eq!(loaded.len(), 4);
    // Quantised to 9 decimals, and otherwise the generated set.
    for (a, b) in loaded.demos.iter().zip(&set.demos) {
        for (x, y) in a.eta.iter().zip(&b.eta) {
            assert!((x - y).abs().max() <= 5.1e-10);
        }
    }
    assert_eq!(loaded.generator, set.generator);
    let _ = std::fs::remove_dir_all(dir);
}

// ---------------------------------------------------------------- CSV files

fn csv_text(rows: usize) -> String {
    let mut s = String::from("# a comment\nt,cx,cy,cz,dcx,dcy,dcz,ddcx,ddcy,ddcz\n");
    for k in 0..rows {
        let t = k as f64 * 0.1;
        s.push_str(&format!("{t},{t},0.1,0.61,1,0,0,0,0,0\n"));
    }
    s
}

/// Write `text` to `dir/name` and read it back as a demonstration.
fn read_text_as_csv(dir: &Path, name: &str, text: &str) -> Result<Demonstration, InputError> {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write test file");
    read_demo_csv(&p)
}

#[test]
fn csv_roundtrip_keeps_nine_decimals() {
    let set = generate(&PreviewConfig::default()).expect("set");
    let dir = scratch("csv-roundtrip");
    let p = dir.join("x.csv");
    write_demo_csv(&p, &set.demos[0]).expect("write");
    let back = read_demo_csv(&p).expect("read");
    assert_eq!(back.name, "x");
    assert_eq!(back.t.len(), set.demos[0].t.len());
    for (a, b) in back.eta.iter().zip(&set.demos[0].eta) {
        assert!((a - b).abs().max() <= 5.1e-10);
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_csv_files_are_refused_with_line_and_column() {
    let dir = scratch("bad-csv");
    let good = csv_text(12);
    assert!(read_text_as_csv(&dir, "good.csv", &good).is_ok());
    // Data rows start on line 3 (comment, header); row k is on line 3 + k.
    let replace_row = |k: usize, row: &str| {
        let mut lines: Vec<String> = good.lines().map(String::from).collect();
        lines[2 + k] = row.to_string();
        lines.join("\n") + "\n"
    };
    // (file, contents, expected line, expected field, part of the message)
    type Case<'a> = (&'a str, String, Option<usize>, Option<&'a str>, &'a str);
    let cases: Vec<Case> = vec![
        (
            "nan.csv",
            replace_row(4, "0.4,0.4,NaN,0.61,1,0,0,0,0,0"),
            Some(7),
            Some("cy"),
            "finite",
        ),
        (
            "inf.csv",
            replace_row(4, "0.4,0.4,0.1,0.61,1,0,0,inf,0,0"),
            Some(7),
            Some("ddcx"),
            "finite",
        ),
        (
            "text.csv",
            replace_row(2, "0.2,0.2,0.1,abc,1,0,0,0,0,0"),
            Some(5),
            Some("cz"),
            "column 4: expected a number",
        ),
        (
            "missing.csv",
            good.replace(
                "t,cx,cy,cz,dcx,dcy,dcz,ddcx,ddcy,ddcz",
                "t,cx,cy,cz,dcx,dcy,dcz,ddcx,ddcy",
            ),
            Some(2),
            Some("ddcz"),
            "missing column",
        ),
        (
            "no-cz.csv",
            "t,cx,cy\n".to_string() + &"0,0,0\n".repeat(12),
            Some(1),
            Some("cz"),
            "missing column",
        ),
        (
            "unknown.csv",
            good.replace("ddcz", "ddcq"),
            Some(2),
            Some("ddcq"),
            "column 10: unknown column",
        ),
        (
            "backwards.csv",
            replace_row(6, "0.45,0.6,0.1,0.61,1,0,0,0,0,0"),
            Some(9),
            Some("t"),
            "increase",
        ),
        (
            "short-row.csv",
            replace_row(3, "0.3,0.3,0.1,0.61,1,0,0,0"),
            Some(6),
            Some("ddcy"),
            "expected 10 fields",
        ),
        (
            "long-row.csv",
            replace_row(3, "0.3,0.3,0.1,0.61,1,0,0,0,0,0,7"),
            Some(6),
            Some("column 11"),
            "expected 10 fields",
        ),
        ("few.csv", csv_text(5), Some(7), None, "at least 10 samples"),
        ("empty.csv", String::new(), None, None, "empty file"),
        (
            "comments-only.csv",
            "# nothing\n\n".into(),
            None,
            None,
            "empty file",
        ),
        (
            "no-header.csv",
            csv_text(12).lines().skip(2).collect::<Vec<_>>().join("\n"),
            Some(1),
            Some("column 1"),
            "expected a header row",
        ),
        (
            "dup.csv",
            good.replace("ddcz", "cx"),
            Some(2),
            Some("cx"),
            "appears twice",
        ),
    ];
    for (name, text, line, field, msg) in cases {
        let err = read_text_as_csv(&dir, name, &text).expect_err(name);
        assert_eq!(err.line, line, "{name}: {err}");
        assert_eq!(err.field.as_deref(), field, "{name}: {err}");
        assert!(err.message.contains(msg), "{name}: {err}");
        assert_eq!(
            err.file.as_deref(),
            Some(dir.join(name).as_path()),
            "{name}"
        );
        let shown = err.to_string();
        assert!(shown.contains(name), "{shown}");
        if let Some(l) = line {
            assert!(shown.contains(&format!("{name}:{l}: ")), "{shown}");
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn derivatives_from_positions_match_analytic_ones() {
    // x(t) = 0.1 sin(3 t) + 0.05 t^2, non-uniform sampling around 10 ms.
    let mut rng = crate::util::rng::Rng::new(5);
    let mut t = vec![0.0];
    for _ in 0..140 {
        let last = t[t.len() - 1];
        t.push(last + 0.01 * (1.0 + 0.3 * rng.uniform_in(-1.0, 1.0)));
    }
    let x: Vec<f64> = t
        .iter()
        .map(|t| 0.1 * (3.0 * t).sin() + 0.05 * t * t)
        .collect();
    let v_true: Vec<f64> = t.iter().map(|t| 0.3 * (3.0 * t).cos() + 0.1 * t).collect();
    let a_true: Vec<f64> = t.iter().map(|t| -0.9 * (3.0 * t).sin() + 0.1).collect();
    let (v, a) = estimate_derivatives(&t, &x, 7).expect("fit");
    let n = t.len();
    let mut ev_in = 0.0f64;
    let mut ea_in = 0.0f64;
    let mut ev_end = 0.0f64;
    let mut ea_end = 0.0f64;
    for k in 0..n {
        let (ev, ea) = ((v[k] - v_true[k]).abs(), (a[k] - a_true[k]).abs());
        if (3..n - 3).contains(&k) {
            ev_in = ev_in.max(ev);
            ea_in = ea_in.max(ea);
        } else {
            ev_end = ev_end.max(ev);
            ea_end = ea_end.max(ea);
        }
    }
    println!(
        "derivative estimate errors: interior v {ev_in:.2e} a {ea_in:.2e}; ends v {ev_end:.2e} a {ea_end:.2e}"
    );
    // Amplitudes: |v| <= 0.44, |a| <= 1.0.
    // Expected orders: velocity O(h^2 x'''), acceleration O(h x''') with irregular or
    // one-sided windows (|x'''| <= 2.7 here, h = 10 ms).
    assert!(ev_in < 1e-3 && ea_in < 0.03, "interior {ev_in} {ea_in}");
    assert!(ev_end < 2e-3 && ea_end < 0.15, "ends {ev_end} {ea_end}");

    // A positions-only file gets the same estimate.
    let dir = scratch("positions-only");
    let mut text = String::from("t,cx,cy,cz\n");
    for (tk, xk) in t.iter().zip(&x) {
        text.push_str(&format!("{tk:.12},{xk:.12},{:.12},0.61\n", -xk));
    }
    let d = read_text_as_csv(&dir, "pos.csv", &text).expect("positions only");
    for k in 3..n - 3 {
        assert!((d.eta[k][VEL + X] - v_true[k]).abs() < 1e-3);
        assert!((d.eta[k][VEL + Y] + v_true[k]).abs() < 1e-3);
        assert!((d.eta[k][ACC + X] - a_true[k]).abs() < 0.03);
        assert!(d.eta[k][VEL + Z].abs() < 1e-9);
    }
    let _ = std::fs::remove_dir_all(dir);
    assert!(estimate_derivatives(&t, &x, 4).is_err());
    assert!(estimate_derivatives(&t[..5], &x[..5], 7).is_err());
}

proptest! {
    #[test]
    fn derivative_estimate_is_exact_for_quadratics(
        c0 in -1.0f64..1.0, c1 in -2.0f64..2.0, c2 in -5.0f64..5.0,
        gaps in proptest::collection::vec(0.002f64..0.02, 9..40),
    ) {
        let mut t = vec![0.3];
        for g in &gaps { let last = t[t.len() - 1]; t.push(last + g); }
        let x: Vec<f64> = t.iter().map(|t| c0 + c1 * t + c2 * t * t).collect();
        let (v, a) = estimate_derivatives(&t, &x, 7).expect("fit");
        for k in 0..t.len() {
            prop_assert!((v[k] - (c1 + 2.0 * c2 * t[k])).abs() < 1e-7);
            prop_assert!((a[k] - 2.0 * c2).abs() < 1e-4);
        }
    }
}

// ---------------------------------------------------------------- sets on disk

fn write_set_with(dir: &Path, manifest: &str, files: &[(&str, String)]) {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).expect("mkdir");
    std::fs::write(dir.join("manifest.toml"), manifest).expect("manifest");
    for (n, t) in files {
        std::fs::write(dir.join(n), t).expect("csv");
    }
}

/// A valid CSV over [0, 1.4] with 15 samples, optionally with a time offset or stretch.
fn window_csv(offset: f64, stretch: f64) -> String {
    let mut s = String::from("t,cx,cy,cz,dcx,dcy,dcz,ddcx,ddcy,ddcz\n");
    for k in 0..15 {
        let t = offset + stretch * k as f64 * 0.1;
        s.push_str(&format!("{t:.9},0,0.1,0.61,0,0,0,0,0,0\n"));
    }
    s
}

const GOOD_MANIFEST: &str =
    "robot = \"walker2\"\nstep_time_s = 0.7\nsupport = \"right\"\nfiles = [\"a.csv\", \"b.csv\"]\n";

#[test]
fn sets_load_and_bad_manifests_are_refused_with_their_line() {
    let root = scratch("bad-sets");
    let dir = root.join("set");
    let two = [
        ("a.csv", window_csv(0.0, 1.0)),
        ("b.csv", window_csv(0.0, 1.0)),
    ];
    write_set_with(&dir, GOOD_MANIFEST, &two);
    let set = DemoSet::load_dir(&dir).expect("good set");
    assert_eq!(set.len(), 2);
    assert_eq!(set.demos[1].name, "b");
    assert!(set.generator.is_none());

    let manifest = dir.join("manifest.toml");
    // One demonstration only: the error names the manifest and the `files` line.
    write_set_with(
        &dir,
        "robot = \"walker2\"\nstep_time_s = 0.7\nsupport = \"right\"\nfiles = [\"a.csv\"]\n",
        &two,
    );
    let err = DemoSet::load_dir(&dir).unwrap_err();
    assert_eq!(err.file.as_deref(), Some(manifest.as_path()), "{err}");
    assert_eq!(err.line, Some(4), "{err}");
    assert_eq!(err.field.as_deref(), Some("files"));
    assert!(err.message.contains("at least 2"), "{err}");

    // Unknown key, root and generator table.
    write_set_with(&dir, &format!("{GOOD_MANIFEST}colour = \"red\"\n"), &two);
    let err = DemoSet::load_dir(&dir).unwrap_err();
    assert_eq!(err.line, Some(5), "{err}");
    assert!(err.message.contains("colour"), "{err}");
    assert!(err.to_string().contains("manifest.toml:5:"), "{err}");
    write_set_with(
        &dir,
        &format!("{GOOD_MANIFEST}\n[generator]\nmethod = \"x\"\nseed = 3\nflavour = 1\n"),
        &two,
    );
    let err = DemoSet::load_dir(&dir).unwrap_err();
    assert_eq!(err.line, Some(9), "{err}");
    assert!(err.message.contains("flavour"), "{err}");

    // Bad support side and bad step time, located on their lines.
    write_set_with(
        &dir,
        &GOOD_MANIFEST.replace("\"right\"", "\"middle\""),
        &two,
    );
    let err = DemoSet::load_dir(&dir).unwrap_err();
    assert_eq!(
        (err.line, err.field.as_deref()),
        (Some(3), Some("support")),
        "{err}"
    );
    write_set_with(&dir, &GOOD_MANIFEST.replace("0.7", "-0.7"), &two);
    let err = DemoSet::load_dir(&dir).unwrap_err();
    assert_eq!(
        (err.line, err.field.as_deref()),
        (Some(2), Some("step_time_s")),
        "{err}"
    );
    write_set_with(&dir, &GOOD_MANIFEST.replace("a.csv", "../a.csv"), &two);
    let err = DemoSet::load_dir(&dir).unwrap_err();
    assert_eq!(
        (err.line, err.field.as_deref()),
        (Some(4), Some("files")),
        "{err}"
    );

    // Time column not starting at 0 / not reaching 2T: the CSV file and the row's line.
    let late = [
        ("a.csv", window_csv(0.0, 1.0)),
        ("b.csv", window_csv(0.25, 1.0)),
    ];
    write_set_with(&dir, GOOD_MANIFEST, &late);
    let err = DemoSet::load_dir(&dir).unwrap_err();
    assert_eq!(
        err.file.as_deref(),
        Some(dir.join("b.csv").as_path()),
        "{err}"
    );
    assert_eq!(
        (err.line, err.field.as_deref()),
        (Some(2), Some("t")),
        "{err}"
    );
    assert!(err.message.contains("start at 0"), "{err}");
    let short = [
        ("a.csv", window_csv(0.0, 0.8)),
        ("b.csv", window_csv(0.0, 1.0)),
    ];
    write_set_with(&dir, GOOD_MANIFEST, &short);
    let err = DemoSet::load_dir(&dir).unwrap_err();
    assert_eq!(
        err.file.as_deref(),
        Some(dir.join("a.csv").as_path()),
        "{err}"
    );
    assert_eq!(
        (err.line, err.field.as_deref()),
        (Some(16), Some("t")),
        "{err}"
    );
    assert!(err.message.contains("2T"), "{err}");
    // Within one sample is accepted.
    let slightly = [
        ("a.csv", window_csv(0.05, 1.0)),
        ("b.csv", window_csv(0.0, 1.0)),
    ];
    write_set_with(&dir, GOOD_MANIFEST, &slightly);
    assert!(DemoSet::load_dir(&dir).is_ok());

    // A bad CSV inside a set keeps its own file and line.
    let mut bad = window_csv(0.0, 1.0);
    bad = bad.replacen("0.61", "oops", 3);
    write_set_with(
        &dir,
        GOOD_MANIFEST,
        &[("a.csv", window_csv(0.0, 1.0)), ("b.csv", bad)],
    );
    let err = DemoSet::load_dir(&dir).unwrap_err();
    assert_eq!(
        err.file.as_deref(),
        Some(dir.join("b.csv").as_path()),
        "{err}"
    );
    assert_eq!(
        (err.line, err.field.as_deref()),
        (Some(2), Some("cz")),
        "{err}"
    );

    // Missing file and missing manifest name the path.
    write_set_with(&dir, GOOD_MANIFEST, &two[..1]);
    let err = DemoSet::load_dir(&dir).unwrap_err();
    assert_eq!(
        err.file.as_deref(),
        Some(dir.join("b.csv").as_path()),
        "{err}"
    );
    let err = DemoSet::load_dir(&root.join("nowhere")).unwrap_err();
    assert!(err.to_string().contains("manifest.toml"), "{err}");
    let _ = std::fs::remove_dir_all(root);
}

#[test]
fn write_dir_replaces_sets_but_not_foreign_directories() {
    let root = scratch("write-dir");
    let set = generate(&PreviewConfig::default()).expect("set");
    let dir = root.join("out");
    set.write_dir(&dir).expect("first write");
    let other = PreviewConfig {
        seed: 9,
        count: 2,
        ..PreviewConfig::default()
    };
    let set2 = generate(&other).expect("set2");
    set2.write_dir(&dir).expect("replace");
    let back = DemoSet::load_dir(&dir).expect("load");
    assert_eq!(back.len(), 2);
    assert!(
        !dir.join("demo_3.csv").exists(),
        "old files must not survive"
    );
    assert_eq!(back.generator.as_ref().map(|g| g.seed), Some(9));
    // No temporary siblings left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&root)
        .expect("list")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "{leftovers:?}");
    // A directory with other content is not replaced.
    let foreign = root.join("foreign");
    std::fs::create_dir_all(&foreign).expect("mkdir");
    std::fs::write(foreign.join("notes.txt"), "keep me").expect("write");
    let err = set.write_dir(&foreign).unwrap_err();
    assert!(err.message.contains("refusing"), "{err}");
    assert!(foreign.join("notes.txt").exists());
    // An invalid set is refused before anything is written.
    let mut one = set.clone();
    one.demos.truncate(1);
    assert!(one.write_dir(&root.join("one")).is_err());
    assert!(!root.join("one").exists());
    let _ = std::fs::remove_dir_all(root);
}

// ---------------------------------------------------------------- transforms

#[test]
fn mirroring_twice_is_identity() {
    let set = generate(&PreviewConfig::default()).expect("set");
    let m = set.mirrored();
    assert_eq!(m.support, Side::Left);
    for (a, b) in m.demos.iter().zip(&set.demos) {
        for (x, y) in a.eta.iter().zip(&b.eta) {
            for axis in [POS + Y, VEL + Y, ACC + Y] {
                assert_eq!(x[axis], -y[axis]);
            }
            for axis in [POS + X, POS + Z, VEL + X, ACC + Z] {
                assert_eq!(x[axis], y[axis]);
            }
        }
    }
    let mm = m.mirrored();
    assert_eq!(mm.demos, set.demos);
    assert_eq!(mm.support, Side::Right);
    // A mirrored set survives the disk.
    let dir = scratch("mirror");
    m.write_dir(&dir.join("left")).expect("write");
    let back = DemoSet::load_dir(&dir.join("left")).expect("load");
    assert_eq!(back.support, Side::Left);
    assert_eq!(
        back.generator.as_ref().map(|g| g.transforms.clone()),
        Some(vec!["mirrored".to_string()])
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn scaling_to_coman_and_back_is_identity_and_consistent() {
    let walker = Robot::walker2();
    let coman = Robot::builtin("coman").expect("coman");
    let mut cfg = PreviewConfig::default();
    cfg.perturb.noise_pos_m = 0.0;
    cfg.perturb.noise_vel_mps = 0.0;
    cfg.perturb.noise_acc_mps2 = 0.0;
    cfg.perturb.sample_jitter_rel = 0.0;
    let set = generate(&cfg).expect("set");
    let s = set.scaled_to(&walker, &coman);
    assert_eq!(s.source_robot, "coman");
    assert_eq!(s.step_time_s, 0.8);
    let f = ScaleFactors::between(&walker, &coman, 0.7);
    assert!((f.y - 0.145 / 0.2).abs() < 1e-15 && (f.z - 0.457 / 0.61).abs() < 1e-15);
    assert!((f.t - 0.8 / 0.7).abs() < 1e-15 && (f.x - 1.0).abs() < 1e-15);
    for (a, b) in s.demos.iter().zip(&set.demos) {
        assert_eq!(a.t[0], 0.0);
        assert_eq!(a.t[a.t.len() - 1], 1.6);
        let k = 37;
        assert!((a.t[k] - b.t[k] * 0.8 / 0.7).abs() < 1e-15);
        assert!((a.eta[k][POS + Z] - b.eta[k][POS + Z] * 0.457 / 0.61).abs() < 1e-15);
        assert!((a.eta[k][VEL + Y] - b.eta[k][VEL + Y] * 0.725 * 0.7 / 0.8).abs() < 1e-15);
        // Derivatives consistent with the scaled positions.
        let (dv0, da0) = fd_errors(b);
        let (dv, da) = fd_errors(a);
        println!(
            "finite differences vs derivatives: source {dv0:.2e} m/s {da0:.2e} m/s^2, scaled {dv:.2e} {da:.2e}"
        );
        assert!(
            dv < 1e-3 && da < 0.02,
            "scaled: fd errors {dv} {da} (source {dv0} {da0})"
        );
    }
    // The scaled set is a valid COMAN set on disk.
    let dir = scratch("scaled");
    s.write_dir(&dir.join("coman")).expect("write");
    assert!(DemoSet::load_dir(&dir.join("coman")).is_ok());
    let _ = std::fs::remove_dir_all(dir);
    // And back.
    let back = s.scaled_to(&coman, &walker);
    assert_eq!(back.step_time_s, 0.7);
    for (a, b) in back.demos.iter().zip(&set.demos) {
        for (ta, tb) in a.t.iter().zip(&b.t) {
            assert!((ta - tb).abs() < 1e-14);
        }
        for (x, y) in a.eta.iter().zip(&b.eta) {
            assert!((x - y).abs().max() < 1e-13);
        }
    }
}

#[test]
fn for_robot_keeps_or_scales_and_checks_the_step_time() {
    let walker = Robot::walker2();
    let coman = Robot::builtin("coman").expect("coman");
    let set = generate(&PreviewConfig::default()).expect("set");
    assert_eq!(set.for_robot(&walker, &walker).expect("same"), set);
    let c = set.for_robot(&walker, &coman).expect("scaled");
    assert_eq!(c, set.scaled_to(&walker, &coman));
    let mut slow = walker.clone();
    slow.step_time_s = 0.9;
    let err = set.for_robot(&walker, &slow).unwrap_err();
    assert_eq!(err.field.as_deref(), Some("step_time_s"));
    assert!(err.message.contains("disagrees"), "{err}");
    // Scaling from a robot other than the one the set names is refused.
    let mut custom = Robot::walker2();
    custom.name = "walker2-custom".into();
    let err = set.for_robot(&coman, &custom).unwrap_err();
    assert_eq!(err.field.as_deref(), Some("robot"), "{err}");
}

proptest! {
    #[test]
    fn scaling_roundtrip_and_mirror_roundtrip(
        sx in 0.3f64..3.0, sy in 0.3f64..3.0, sz in 0.3f64..3.0, st in 0.3f64..3.0,
        vals in proptest::collection::vec(-2.0f64..2.0, 9),
    ) {
        let e = Eta::from_fn(|i, _| vals[i]);
        let d = Demonstration { name: "p".into(), t: vec![0.0, 0.5, 1.0], eta: vec![e; 3] };
        let f = ScaleFactors { x: sx, y: sy, z: sz, t: st };
        let back = d.scaled(&f).scaled(&f.inverse());
        for (a, b) in back.eta.iter().zip(&d.eta) {
            prop_assert!((a - b).abs().max() < 1e-12);
        }
        prop_assert_eq!(d.mirrored().mirrored(), d.clone());
        // Velocity scales by s/st, acceleration by s/st^2.
        let s = d.scaled(&f);
        prop_assert!((s.eta[0][VEL + Y] - e[VEL + Y] * sy / st).abs() < 1e-12);
        prop_assert!((s.eta[0][ACC + Z] - e[ACC + Z] * sz / (st * st)).abs() < 1e-12);
    }
}
