//! The papers' studies of the built-in models, embedded from `examples/`: what the browser's
//! study form starts from, so that submitting it unchanged runs the paper's study.

/// One paper's study: a job body as `POST /v1/jobs` takes it.
#[derive(Debug, Clone, Copy)]
pub struct PaperStudy {
    /// The example file's stem, e.g. `004-quarter-car-hp`.
    pub name: &'static str,
    /// The built-in model it runs.
    pub model: &'static str,
    /// What the study reproduces.
    pub title: &'static str,
    /// The job body (JSON text).
    pub job: &'static str,
}

macro_rules! studies {
    ($($name:literal, $model:literal, $title:literal;)*) => {
        &[$(PaperStudy {
            name: $name,
            model: $model,
            title: $title,
            job: include_str!(concat!("../../examples/", $name, ".json")),
        }),*]
    };
}

/// Every paper study, the model's main one first.
pub const PAPER_STUDIES: &[PaperStudy] = studies! {
    "ev-cornering", "ev-cornering", "paper 003: spring and damper rates of the Formula-style EV, 20 samples, nine ratios (Table 2)";
    "004-quarter-car-hp", "quarter-car-hp", "paper 004: damping holes of the hydro-pneumatic strut on a road step, no load and full load";
    "004-quarter-car-hp-road-profile", "quarter-car-hp", "paper 004's truck driven over a haul-road profile";
    "000-three-axle-ihp", "three-axle-ihp", "paper 000: comfort under an 8 degree roll limit, interconnected struts";
    "000-three-axle-ihp-interconnected-4deg", "three-axle-ihp", "paper 000: comfort under a 4 degree roll limit, interconnected struts";
    "000-three-axle-ihp-unconnected-4deg", "three-axle-ihp", "paper 000: comfort under a 4 degree roll limit, unconnected struts";
    "000-three-axle-ihp-unconnected-8deg", "three-axle-ihp", "paper 000: comfort under an 8 degree roll limit, unconnected struts";
    "000-three-axle-ihp-per-axle-interconnected-8deg", "three-axle-ihp", "paper 000: per-axle strut settings under an 8 degree roll limit, interconnected";
    "000-three-axle-ihp-per-axle-unconnected-8deg", "three-axle-ihp", "paper 000: per-axle strut settings under an 8 degree roll limit, unconnected";
    "000-three-axle-ihp-steering-series", "three-axle-ihp", "paper 000's lane change steered by a road-wheel angle series";
    "001-his-full-car", "his-full-car", "paper 001: HIS valve and accumulator settings on a left-front step";
    "002-his-full-car", "his-full-car", "paper 002: HIS settings in a slalom";
};

/// The studies of one model, its main one first.
pub fn paper_studies(model: &str) -> impl Iterator<Item = &'static PaperStudy> + '_ {
    PAPER_STUDIES.iter().filter(move |s| s.model == model)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runner::spec::{JobRequest, Limits};

    #[test]
    fn every_study_is_a_valid_job_of_its_model() {
        for s in PAPER_STUDIES {
            let req: JobRequest = serde_json::from_str(s.job)
                .unwrap_or_else(|e| panic!("{}: not a job body: {e}", s.name));
            assert_eq!(req.model, s.model, "{}", s.name);
            let spec = req
                .validate(&Limits::default(), || 1)
                .unwrap_or_else(|e| panic!("{}: {} {}", s.name, e.field, e.message));
            assert_eq!(spec.model, s.model);
        }
    }

    #[test]
    fn every_built_in_model_has_a_study_and_every_example_of_one_is_listed() {
        // The template model comes from a textbook, not a paper: it has no paper study.
        for m in crate::core::sim::models()
            .iter()
            .filter(|m| !m.info().source.starts_with("textbook"))
        {
            assert!(
                paper_studies(m.info().name).next().is_some(),
                "{} has no paper study",
                m.info().name
            );
        }
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/examples");
        for entry in std::fs::read_dir(dir).unwrap() {
            let name = entry.unwrap().file_name().into_string().unwrap();
            let Some(stem) = name.strip_suffix(".json") else {
                continue;
            };
            let body: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(format!("{dir}/{name}")).unwrap())
                    .unwrap();
            let model = body["model"].as_str().unwrap_or("");
            if crate::core::sim::find_model(model).is_some() {
                assert!(
                    PAPER_STUDIES.iter().any(|s| s.name == stem),
                    "examples/{name} is not in PAPER_STUDIES"
                );
            }
        }
    }
}
