//! The command line: `design`, `fit` and error reporting.

use std::collections::HashSet;

use crate::helpers::run_cli as sprung;

fn rows(csv: &str) -> Vec<Vec<f64>> {
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

#[test]
fn design_prints_a_stratified_csv_in_the_unit_cube_or_within_the_bounds() {
    let (ok, out, err) = sprung(&["design", "--samples", "20", "--dims", "4", "--seed", "7"]);
    assert!(ok, "{err}");
    assert_eq!(out.lines().next(), Some("x1,x2,x3,x4"));
    let pts = rows(&out);
    assert_eq!(pts.len(), 20);
    for k in 0..4 {
        let strata: HashSet<i64> = pts.iter().map(|p| (p[k] * 20.0).floor() as i64).collect();
        assert_eq!(strata.len(), 20, "dimension {k}");
    }
    // Same seed, same design; bounds map the same strata to real units.
    let (_, again, _) = sprung(&["design", "--samples", "20", "--dims", "4", "--seed", "7"]);
    assert_eq!(out, again);
    let (ok, real, _) = sprung(&[
        "design",
        "--samples",
        "20",
        "--dims",
        "4",
        "--seed",
        "7",
        "--bounds",
        "18000:35000,18000:35000,1500:2500,1500:2500",
    ]);
    assert!(ok);
    for (u, r) in pts.iter().zip(rows(&real)) {
        assert!((18_000.0 + u[0] * 17_000.0 - r[0]).abs() < 1e-6);
        assert!((1_500.0 + u[3] * 1_000.0 - r[3]).abs() < 1e-9);
    }
}

fn assert_stratified(pts: &[Vec<f64>], n: usize, d: usize) {
    assert_eq!(pts.len(), n);
    for k in 0..d {
        let strata: HashSet<i64> = pts
            .iter()
            .map(|p| (p[k] * n as f64).floor() as i64)
            .filter(|s| (0..n as i64).contains(s))
            .collect();
        assert_eq!(strata.len(), n, "dimension {k}");
    }
}

#[test]
fn correlation_designs_are_stratified_csv() {
    let (ok, out, err) = sprung(&[
        "design",
        "--samples",
        "30",
        "--dims",
        "5",
        "--criterion",
        "correlation",
        "--seed",
        "3",
    ]);
    assert!(ok, "{err}");
    assert_eq!(out.lines().next(), Some("x1,x2,x3,x4,x5"));
    assert_stratified(&rows(&out), 30, 5);
}

#[test]
fn discrepancy_designs_are_stratified_csv() {
    let (ok, out, err) = sprung(&[
        "design",
        "--samples",
        "25",
        "--dims",
        "3",
        "--criterion",
        "discrepancy",
        "--seed",
        "4",
        "--iterations",
        "5000",
    ]);
    assert!(ok, "{err}");
    assert_eq!(out.lines().next(), Some("x1,x2,x3"));
    assert_stratified(&rows(&out), 25, 3);
}

#[test]
fn bad_design_arguments_exit_non_zero_with_one_clear_line() {
    for (args, expect) in [
        (
            vec![
                "design",
                "--samples",
                "4",
                "--dims",
                "2",
                "--bounds",
                "5:1,0:1",
            ],
            "lower bound of x1 (5) must be below its upper bound (1)",
        ),
        (
            vec!["design", "--samples", "4", "--dims", "2", "--bounds", "0:1"],
            "--bounds has 1 entries but --dims is 2",
        ),
        (
            vec![
                "design",
                "--samples",
                "4",
                "--dims",
                "2",
                "--bounds",
                "0:1,a:b",
            ],
            "--bounds entry 2 ('a:b') is not of the form lo:hi",
        ),
        (
            vec![
                "design",
                "--samples",
                "4",
                "--dims",
                "2",
                "--criterion",
                "entropy",
            ],
            "'entropy' is not one of: maximin, correlation, discrepancy, random, centered",
        ),
        (
            vec!["design", "--samples", "20000", "--dims", "2"],
            "--samples 20000 is above 10000, the most the maximin optimiser plans",
        ),
        (
            vec!["check", "--db", "/nonexistent/x.db"],
            "no database at /nonexistent/x.db",
        ),
        (
            vec![
                "fit", "--train", "a.csv", "--target", "y", "--test", "b.csv", "--nugget", "1e-20",
            ],
            "1e-20 is outside the allowed range [1e-14, 0.01]",
        ),
    ] {
        let (ok, _, err) = sprung(&args);
        assert!(!ok, "{args:?} should fail");
        assert!(err.contains(expect), "{args:?}: {err}");
        assert!(!err.contains("Stack backtrace"), "{args:?}: {err}");
    }
}

/// The function behind the `fit` tests, in real units: x1 in [0, 30], x2 in [-1, 2].
fn truth(x1: f64, x2: f64) -> f64 {
    (x1 / 8.0).sin() + 0.5 * x2 * x2
}

/// Writes `name` in `dir` and returns its path as a string.
fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

/// A 6×6 grid of training samples with the columns in a shuffled order and an unused one.
fn training_csv() -> String {
    let mut out = String::from("y,note,x2,x1\n");
    for i in 0..6 {
        for j in 0..6 {
            let (x1, x2) = (30.0 * i as f64 / 5.0, -1.0 + 3.0 * j as f64 / 5.0);
            out.push_str(&format!("{},7,{x2},{x1}\n", truth(x1, x2)));
        }
    }
    out
}

#[test]
fn fit_predicts_a_smooth_function_at_new_points() {
    let dir = tempfile::tempdir().unwrap();
    let train = write(&dir, "train.csv", &training_csv());
    let points: Vec<(f64, f64)> = (0..9)
        .map(|k| (3.0 + 3.1 * k as f64, -0.8 + 0.33 * k as f64))
        .collect();
    let mut test = String::from("x1,x2\n");
    for (a, b) in &points {
        test.push_str(&format!("{a},{b}\n"));
    }
    let test = write(&dir, "test.csv", &test);
    let diag = dir.path().join("diag.json");
    for extra in [
        vec![],
        vec!["--mean", "linear", "--noise", "estimated", "--kernel", "se"],
        vec!["--kernel", "matern52_product", "--nugget", "1e-12"],
    ] {
        let mut args = vec![
            "fit",
            "--train",
            &train,
            "--target",
            "y",
            "--test",
            &test,
            "--diagnostics",
            diag.to_str().unwrap(),
        ];
        args.extend(extra.iter());
        let (ok, out, err) = sprung(&args);
        assert!(ok, "{extra:?}: {err}");
        let mut lines = out.lines();
        assert_eq!(lines.next(), Some("mean,sd"));
        let preds: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        assert_eq!(preds.len(), points.len());
        for ((a, b), p) in points.iter().zip(&preds) {
            // 36 samples of a function that varies over tens of units along x1 and over the
            // whole range along x2: interpolation error ~1e-3 of the output range (~2.5).
            assert!(
                (p[0] - truth(*a, *b)).abs() < 0.02,
                "{extra:?} at ({a}, {b}): {} vs {}",
                p[0],
                truth(*a, *b)
            );
            assert!(p[1] >= 0.0 && p[1] < 0.1, "{extra:?}: sd {}", p[1]);
        }
        let d: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&diag).unwrap()).unwrap();
        assert_eq!(d["n_samples"], 36);
        assert_eq!(d["starts"], 5, "--restarts 4 by default: 5 starts");
        assert!(d["loo_q2"].as_f64().unwrap() > 0.99, "{d}");
        assert_eq!(d["length_scales_unit_box"].as_array().unwrap().len(), 2);
        if extra.is_empty() {
            // truth is additive, so S_i = ST_i = Var(f_i) / (Var(f_1) + Var(f_2)) with the
            // inputs uniform on the training box: f_1 = sin(x1/8) on [0, 30] has mean
            // (8/30)(1 - cos(3.75)) and mean square 1/2 - (8/120) sin(7.5); f_2 = x2²/2 on
            // [-1, 2] has mean 1/2 and mean square 33/60 (E[x2⁴] = 33/15).
            let m1 = 8.0 / 30.0 * (1.0 - (3.75f64).cos());
            let v1 = 0.5 - 8.0 / 120.0 * (7.5f64).sin() - m1 * m1;
            let v2 = 33.0 / 60.0 - 0.25;
            let want = [v1 / (v1 + v2), v2 / (v1 + v2)];
            let sens = &d["sensitivity"];
            for (i, w) in want.iter().enumerate() {
                for key in ["first_order", "total"] {
                    let got = sens[key][i].as_f64().unwrap();
                    assert!(
                        (got - w).abs() < 0.03,
                        "{key} x{}: {got} vs {w}: {sens}",
                        i + 1
                    );
                }
            }
            // The main effect of x1 is reported in x1's units, over the training range.
            let x = sens["main_effects"][0]["x"].as_array().unwrap();
            assert_eq!(
                (x[0].as_f64(), x[x.len() - 1].as_f64()),
                (Some(0.0), Some(30.0))
            );
        } else {
            assert!(d["sensitivity"].is_object(), "{d}");
        }
        if extra.contains(&"--nugget") {
            // The jitter asked for is the one used (it only grows if a factorisation fails).
            assert!(d["nugget"].as_f64().unwrap() <= 1e-10, "{d}");
        }
    }
    // Without --diagnostics the text goes to stderr.
    let (ok, _, err) = sprung(&[
        "fit",
        "--train",
        &train,
        "--target",
        "y",
        "--test",
        &test,
        "--restarts",
        "1",
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("2 starts") && err.contains("LOO: Q2"), "{err}");
    assert!(err.contains("Sobol indices"), "{err}");
    // --no-sensitivity leaves it out.
    let (ok, _, err) = sprung(&[
        "fit",
        "--train",
        &train,
        "--target",
        "y",
        "--test",
        &test,
        "--no-sensitivity",
        "--diagnostics",
        diag.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let d: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&diag).unwrap()).unwrap();
    assert!(d.get("sensitivity").is_none(), "{d}");
}

#[test]
fn bad_fit_files_exit_non_zero_naming_the_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let good_train = write(&dir, "train.csv", &training_csv());
    let good_test = write(&dir, "test.csv", "x1,x2\n1,0.5\n");
    let cases: Vec<(&str, String, String, &str, String)> = vec![
        (
            "missing file",
            "/nonexistent/train.csv".into(),
            good_test.clone(),
            "y",
            "reading /nonexistent/train.csv".into(),
        ),
        (
            "missing target column",
            good_train.clone(),
            good_test.clone(),
            "z",
            "train.csv: no column 'z' in the header".into(),
        ),
        (
            "non-numeric cell",
            write(&dir, "t1.csv", "x1,x2,y\n1,2,3\n4,abc,6\n7,8,9\n"),
            good_test.clone(),
            "y",
            "t1.csv: line 3, column x2: 'abc' is not a number".into(),
        ),
        (
            "NaN",
            write(&dir, "t2.csv", "x1,x2,y\n1,2,3\n4,5,6\n7,8,NaN\n"),
            good_test.clone(),
            "y",
            "t2.csv: line 4, column y: 'NaN' is not finite".into(),
        ),
        (
            "infinity",
            write(&dir, "t3.csv", "x1,x2,y\n1,inf,3\n4,5,6\n7,8,9\n"),
            good_test.clone(),
            "y",
            "t3.csv: line 2, column x2: 'inf' is not finite".into(),
        ),
        (
            "ragged row",
            write(&dir, "t4.csv", "x1,x2,y\n1,2,3\n4,5\n7,8,9\n"),
            good_test.clone(),
            "y",
            "t4.csv: line 3 has 2 cells but the header has 3 columns".into(),
        ),
        (
            "too few rows",
            write(&dir, "t5.csv", "x1,x2,y\n1,2,3\n4,5,6\n"),
            good_test.clone(),
            "y",
            "t5.csv: 2 data rows; a fit needs at least 3".into(),
        ),
        (
            "a gap in the inputs",
            write(&dir, "t6.csv", "x1,x3,y\n1,2,3\n4,5,6\n7,8,9\n"),
            good_test.clone(),
            "y",
            "t6.csv: no column 'x2' in the header (x1,x3,y)".into(),
        ),
        (
            "test with fewer inputs",
            good_train.clone(),
            write(&dir, "s1.csv", "x1\n0.5\n"),
            "y",
            "s1.csv: has inputs x1..x1 but".into(),
        ),
        (
            "test without x1",
            good_train.clone(),
            write(&dir, "s2.csv", "x2,x3\n0.5,1\n"),
            "y",
            "s2.csv: no column 'x1' in the header (x2,x3)".into(),
        ),
        (
            "bad test cell",
            good_train.clone(),
            write(&dir, "s3.csv", "x1,x2\n0.5,1\n0.5,-\n"),
            "y",
            "s3.csv: line 3, column x2: '-' is not a number".into(),
        ),
    ];
    for (what, train, test, target, expect) in cases {
        let (ok, out, err) = sprung(&[
            "fit", "--train", &train, "--target", target, "--test", &test,
        ]);
        assert!(!ok, "{what} should fail, printed {out}");
        assert!(err.contains(&expect), "{what}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{what}: one line, got {err}");
    }
}
