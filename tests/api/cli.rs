//! The command line's `design` and error reporting.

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
    ] {
        let (ok, _, err) = sprung(&args);
        assert!(!ok, "{args:?} should fail");
        assert!(err.contains(expect), "{args:?}: {err}");
        assert!(!err.contains("Stack backtrace"), "{args:?}: {err}");
    }
}
