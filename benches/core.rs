//! Criterion benchmarks of the numerical core and of a whole job. Constant seeds throughout.
//! Run with `cargo bench`; medians are recorded in docs/BENCHMARKS.md.

// The unit tests use more of these functions than the benches do.
#[allow(dead_code)]
#[path = "../src/core/gp/test_functions.rs"]
mod test_functions;

use std::hint::black_box;
use std::sync::atomic::AtomicBool;

use criterion::{Criterion, criterion_group, criterion_main};
use sprung::core::doe::{
    Dimension, LhsCriterion, LhsSettings, Space, Stall, latin_hypercube,
    latin_hypercube_until_stall,
};
use sprung::core::gp::linalg::Factor;
use sprung::core::gp::{
    Gp, GpSettings, Hyperparameters, Kernel, MeanFunction, Noise, lml_with_gradient,
};
use sprung::core::sim::find_model;
use sprung::core::sim::integrate::{Method, integrate};
use sprung::core::study::{
    Evaluated, RecommendOptions, Scalarisation, SurrogateMode, fit_surrogates, paper_ratios,
    pareto_front, recommend,
};
use sprung::runner::execute_job;
use sprung::runner::spec::JobRequest;
use test_functions::borehole;

fn paper_space() -> Space {
    let d = |name: &str, low, high| Dimension::linear(name, low, high);
    Space::new(vec![
        d("kf", 18_000.0, 35_000.0),
        d("kr", 18_000.0, 35_000.0),
        d("cf", 1_500.0, 2_500.0),
        d("cr", 1_500.0, 2_500.0),
    ])
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let model = find_model("ev-cornering").unwrap();
    let vehicle: Vec<f64> = model.info().vehicle.iter().map(|v| v.default).collect();
    let space = paper_space();

    c.bench_function("ev_cornering_one_simulation_10s_at_1ms", |b| {
        b.iter(|| {
            model
                .evaluate(black_box(&[26_500.0, 26_500.0, 2_000.0, 2_000.0]), &vehicle)
                .unwrap()
        })
    });

    let plan = LhsSettings {
        samples: 20,
        dims: 4,
        criterion: LhsCriterion::Maximin,
        iterations: 10_000,
        seed: 2025,
    };
    c.bench_function("lhs_maximin_20x4_10000_swaps", |b| {
        b.iter(|| latin_hypercube(black_box(&plan)))
    });

    // One ESE run at the `design` command's default budget.
    let ese_plan = LhsSettings {
        samples: 100,
        dims: 6,
        criterion: LhsCriterion::Maximin,
        iterations: sprung::cli::DESIGN_ITERATIONS,
        seed: 2025,
    };
    c.bench_function("lhs_ese_maximin_100x6", |b| {
        b.iter(|| latin_hypercube(black_box(&ese_plan)))
    });
    // The same with the `design` command's stall rule, and both at 500 x 8.
    c.bench_function("lhs_ese_maximin_100x6_until_stall", |b| {
        b.iter(|| latin_hypercube_until_stall(black_box(&ese_plan), Stall::DEFAULT))
    });
    let ese_500 = LhsSettings {
        samples: 500,
        dims: 8,
        ..ese_plan
    };
    c.bench_function("lhs_ese_maximin_500x8", |b| {
        b.iter(|| latin_hypercube(black_box(&ese_500)))
    });
    c.bench_function("lhs_ese_maximin_500x8_until_stall", |b| {
        b.iter(|| latin_hypercube_until_stall(black_box(&ese_500), Stall::DEFAULT))
    });

    let x = latin_hypercube(&plan);
    let responses: Vec<Vec<f64>> = x
        .iter()
        .map(|u| model.evaluate(&space.to_real(u), &vehicle).unwrap())
        .collect();
    let ev = Evaluated {
        index: (0..20).collect(),
        unit_x: x.clone(),
        responses,
    };
    let names: Vec<&str> = model
        .info()
        .default_scenario()
        .responses
        .iter()
        .map(|r| r.name)
        .collect();
    let obj = model
        .info()
        .default_scenario()
        .default_objectives
        .resolve(&names)
        .unwrap();
    let y: Vec<f64> = ev.responses.iter().map(|r| r[2]).collect();
    c.bench_function("gp_fit_matern52_20x4_8_starts", |b| {
        b.iter(|| Gp::fit(black_box(&x), black_box(&y), &GpSettings::default()).unwrap())
    });

    c.bench_function(
        "study_core_20_samples_plan_simulate_fit_recommend_front",
        |b| {
            b.iter(|| {
                let x = latin_hypercube(&plan);
                let responses: Vec<Vec<f64>> = x
                    .iter()
                    .map(|u| model.evaluate(&space.to_real(u), &vehicle).unwrap())
                    .collect();
                let ev = Evaluated {
                    index: (0..20).collect(),
                    unit_x: x,
                    responses,
                };
                let sur =
                    fit_surrogates(&ev, &obj, &GpSettings::default(), SurrogateMode::PerScore)
                        .unwrap();
                let f = |p: &[f64]| model.evaluate(&[p[0], p[1], p[2], p[3]], &vehicle).ok();
                let recs = recommend(
                    &sur,
                    &obj,
                    &space,
                    &ev,
                    &paper_ratios(),
                    RecommendOptions {
                        seed: 1,
                        method: Scalarisation::WeightedSum,
                        reference: None,
                    },
                    Some(&f),
                );
                let front = pareto_front(&sur, &space, &ev, 1);
                (recs, front)
            })
        },
    );

    // Recommendations for the nine ratios on fitted surrogates (no verification runs):
    // unconstrained, then with a cap on the yaw-rate gain at the samples' median bounding
    // the mean (confidence 0.5) or mean + 1.645 sd (0.95, whose penalty also needs the sd
    // and its gradient: one more n × n solve per evaluation).
    let yaw = names
        .iter()
        .position(|n| *n == "yaw_rate_gain_rms")
        .unwrap();
    let mut yaws: Vec<f64> = ev.responses.iter().map(|r| r[yaw]).collect();
    yaws.sort_by(f64::total_cmp);
    let mut group = c.benchmark_group("recommend_9_ratios_ev_20_samples");
    group.sample_size(20);
    for (label, confidence) in [
        ("unconstrained", None),
        ("cap_mean", Some(0.5)),
        ("cap_0.95", Some(0.95)),
    ] {
        let obj = match confidence {
            None => obj.clone(),
            Some(confidence) => {
                obj.clone()
                    .with_constraints(vec![sprung::core::score::Constraint {
                        response: yaw,
                        bound: yaws[10],
                        upper: true,
                        confidence,
                    }])
            }
        };
        let sur =
            fit_surrogates(&ev, &obj, &GpSettings::default(), SurrogateMode::PerScore).unwrap();
        group.bench_function(label, |b| {
            b.iter(|| {
                recommend(
                    &sur,
                    &obj,
                    &space,
                    &ev,
                    &paper_ratios(),
                    RecommendOptions {
                        seed: 1,
                        method: Scalarisation::WeightedSum,
                        reference: None,
                    },
                    None,
                )
            })
        });
    }
    group.finish();

    let req: JobRequest =
        serde_json::from_str(include_str!("../examples/ev-cornering.json")).unwrap();
    let spec = req
        .validate(&sprung::runner::spec::Limits::default(), || 0)
        .unwrap();
    let mut group = c.benchmark_group("whole_job");
    group.sample_size(20);
    group.bench_function("ev_cornering_20_samples_in_memory_db_2_workers", |b| {
        b.iter(|| {
            let db = sprung::store::in_memory().unwrap();
            let (job, _) =
                sprung::runner::create_job(&db, &spec, sprung::runner::Submission::default())
                    .unwrap();
            execute_job(&db, job.id, 2, &AtomicBool::new(false), &|_, _| {}).unwrap()
        })
    });
    group.finish();
}

fn random_points(n: usize, d: usize, seed: u64) -> Vec<Vec<f64>> {
    latin_hypercube(&LhsSettings {
        samples: n,
        dims: d,
        criterion: LhsCriterion::Random,
        iterations: 0,
        seed,
    })
}

/// Large-model fitting: the linear algebra on its own, one likelihood evaluation, a whole fit
/// of 1000 points and a batch prediction.
fn bench_gp_scale(c: &mut Criterion) {
    let mut group = c.benchmark_group("gp_scale");
    group.sample_size(10);
    for n in [200, 1000] {
        let x = random_points(n, 8, 3);
        let l = [0.5; 8];
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i + j * n] = Kernel::Matern52.corr(Kernel::scaled_distance(&x[i], &x[j], &l))
                    + if i == j { 1e-8 } else { 0.0 };
            }
        }
        group.bench_function(format!("cholesky_inverse_nalgebra_{n}"), |b| {
            b.iter(|| {
                Factor::new_nalgebra(black_box(a.clone()), n)
                    .unwrap()
                    .inverse()
            })
        });
        group.bench_function(format!("cholesky_inverse_faer_{n}"), |b| {
            b.iter(|| Factor::new_faer(black_box(&a), n).unwrap().inverse())
        });
    }
    let x = random_points(200, 8, 4);
    let y: Vec<f64> = x.iter().map(|u| borehole(u)).collect();
    let h = Hyperparameters {
        kernel: Kernel::Matern52,
        mean: MeanFunction::Constant,
        length_scales: vec![0.8, 2.0, 3.0, 1.5, 3.0, 1.5, 1.5, 3.0],
        nugget: 1e-8,
        noise: Noise::Fixed,
        variance_factor: 1.0,
    };
    group.bench_function("gp_lml_grad_200x8", |b| {
        b.iter(|| lml_with_gradient(black_box(&x), black_box(&y), &h).unwrap())
    });
    let gp = Gp::from_hyperparameters(&x, &y, &h).unwrap();
    let pts = random_points(2000, 8, 5);
    group.bench_function("gp_predict_batch_2000", |b| {
        b.iter(|| gp.predict_batch(black_box(&pts)))
    });
    group.bench_function("gp_predict_loop_2000", |b| {
        b.iter(|| {
            pts.iter()
                .map(|p| gp.predict(black_box(p)))
                .collect::<Vec<_>>()
        })
    });
    let x = random_points(1000, 8, 6);
    let y: Vec<f64> = x.iter().map(|u| borehole(u)).collect();
    let settings = GpSettings {
        starts: 5,
        ..GpSettings::default()
    };
    group.bench_function("gp_fit_borehole_1000x8_5_starts", |b| {
        b.iter(|| Gp::fit(black_box(&x), black_box(&y), &settings).unwrap())
    });
    group.finish();
}

/// One evaluation of each `three-axle-ihp` scenario at its default settings (5 s random road
/// at 1 kHz after a 1 s warm-up; lane change of 27 m at 60 km/h plus 3 s; the default
/// 2.5 s steering series plus 3 s). The loop takes every scenario, so new ones are benched.
fn bench_three_axle(c: &mut Criterion) {
    let model = find_model("three-axle-ihp").unwrap();
    let info = model.info();
    let params: Vec<f64> = info.parameters.iter().map(|p| p.nominal).collect();
    let vehicle: Vec<f64> = info.vehicle.iter().map(|v| v.default).collect();
    let mut group = c.benchmark_group("three_axle_ihp");
    group.sample_size(10);
    for (i, sc) in info.scenarios.iter().enumerate() {
        let run = info.default_run(i);
        group.bench_function(sc.name, |b| {
            b.iter(|| model.simulate(black_box(&run), &params, &vehicle).unwrap())
        });
    }
    group.finish();
}

/// DP54 against the stiff Rosenbrock method on two stiff problems: the linear system with
/// eigenvalues -1 and -1e6 over 0.05 s (DP54 is held to |hλ| ≲ 3.3 by stability) and
/// Robertson's chemical kinetics to t = 40. Same tolerances for both methods.
fn bench_integrators(c: &mut Criterion) {
    let mut group = c.benchmark_group("integrate");
    group.sample_size(10);
    let linear = |_t: f64, y: &[f64], d: &mut [f64]| {
        d[0] = -y[0];
        d[1] = -1e6 * (y[1] - y[0]) - y[0];
    };
    let robertson = |_t: f64, y: &[f64], d: &mut [f64]| {
        d[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
        d[1] = 0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] * y[1];
        d[2] = 3e7 * y[1] * y[1];
    };
    let dp = Method::DormandPrince54 {
        rtol: 1e-6,
        atol: 1e-10,
        max_step_s: 100.0,
    };
    let stiff = Method::Stiff {
        rtol: 1e-6,
        atol: 1e-10,
        max_step_s: 100.0,
    };
    for (name, m) in [("dp54", &dp), ("stiff", &stiff)] {
        group.bench_function(format!("stiff_linear_0.05s_{name}"), |b| {
            b.iter(|| integrate(m, linear, 0.0, black_box(&[1.0, 2.0]), 0.05, 0.01).unwrap())
        });
        group.bench_function(format!("robertson_40s_{name}"), |b| {
            b.iter(|| integrate(m, robertson, 0.0, black_box(&[1.0, 0.0, 0.0]), 40.0, 1.0).unwrap())
        });
    }
    group.finish();
}

/// One evaluation of each `quarter-car-hp` scenario at its default settings (the road step
/// includes the five reference runs of eq. 17's normalisation; road-profile is one 7 s run over
/// the default bump at 5 m/s).
fn bench_quarter_car_hp(c: &mut Criterion) {
    let model = find_model("quarter-car-hp").unwrap();
    let info = model.info();
    let vehicle: Vec<f64> = info.vehicle.iter().map(|v| v.default).collect();
    let params: Vec<f64> = info.parameters.iter().map(|p| p.nominal).collect();
    for (index, scenario) in info.scenarios.iter().enumerate() {
        let run = info.default_run(index);
        c.bench_function(&format!("quarter_car_hp_{}", scenario.name), |b| {
            b.iter(|| model.simulate(&run, black_box(&params), &vehicle).unwrap())
        });
    }
}

/// One evaluation of each `his-full-car` scenario at its default settings (nominal design; the
/// slalom with paper 002's 40-bar precharge).
fn bench_his_full_car(c: &mut Criterion) {
    let model = find_model("his-full-car").unwrap();
    let info = model.info();
    let vehicle: Vec<f64> = info.vehicle.iter().map(|v| v.default).collect();
    let mut params: Vec<f64> = info.parameters.iter().map(|p| p.nominal).collect();
    for (i, sc) in info.scenarios.iter().enumerate() {
        if sc.name == "slalom" {
            params[4] = 4.0e6;
        }
        let run = info.default_run(i);
        c.bench_function(&format!("his_full_car_{}", sc.name), |b| {
            b.iter(|| model.simulate(black_box(&run), &params, &vehicle).unwrap())
        });
    }
}

criterion_group!(
    benches,
    bench,
    bench_gp_scale,
    bench_integrators,
    bench_quarter_car_hp,
    bench_three_axle,
    bench_his_full_car
);
criterion_main!(benches);
