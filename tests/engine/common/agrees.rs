//! A tracer against the oracle on every ray of a workload. Shared by the
//! integration tests and the fuzz target `parse_and_trace`.

use ropebsp::lab::check::{Workload, check};
use ropebsp::scene::Scene;
use ropebsp::trace::Tracer;

/// `tracer` agrees with the oracle on every ray of `work`.
pub fn assert_agrees(scene: &Scene, work: &Workload, label: &str, tracer: &dyn Tracer) {
    for t in check(tracer, work) {
        assert!(
            t.disagreements == 0 && t.errors == 0,
            "{} {label} {} {}: {} disagreements, {} errors of {} rays; first: {}",
            scene.name,
            tracer.name(),
            t.kind.name(),
            t.disagreements,
            t.errors,
            t.rays,
            t.first.as_deref().unwrap_or("-")
        );
    }
}
