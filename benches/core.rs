//! Criterion benchmarks of the numerical core and of a whole job. Constant seeds throughout.
//! Run with `cargo bench`; medians are recorded in docs/BENCHMARKS.md.

use std::hint::black_box;
use std::sync::atomic::AtomicBool;

use criterion::{Criterion, criterion_group, criterion_main};
use sprung::core::doe::{Dimension, LhsCriterion, LhsSettings, Space, latin_hypercube};
use sprung::core::gp::{Gp, GpSettings};
use sprung::core::sim::find_model;
use sprung::core::study::{
    Evaluated, RecommendOptions, Scalarisation, SurrogateMode, fit_surrogates, paper_ratios,
    pareto_front, recommend,
};
use sprung::runner::execute_job;
use sprung::runner::spec::JobRequest;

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
    let names: Vec<&str> = model.info().responses.iter().map(|r| r.name).collect();
    let obj = model.info().default_objectives.resolve(&names).unwrap();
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

criterion_group!(benches, bench);
criterion_main!(benches);
