//! The agreement check finds a wrong answer: a traversal that loses some hits,
//! reports the wrong primitive or distance, never sees a blocker, or fails, is
//! reported with disagreements (or errors) on the kinds of ray it gets wrong,
//! while the same traversal unchanged agrees on every ray.

use crate::common;

use glam::Vec3;
use ropebsp::build::sah;
use ropebsp::geom::{Hit, Ray};
use ropebsp::lab::check::{RayKind, check};
use ropebsp::scene::load;
use ropebsp::{Accel, Stats, TraceError, Traced, Tracer};

/// What a faulty traversal gets wrong.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Fault {
    /// Nothing.
    None,
    /// Loses every hit on an odd primitive.
    LosesOddHits,
    /// Reports the next primitive for the one hit.
    WrongPrimitive,
    /// Reports the hit one ulp farther.
    FartherByAnUlp,
    /// Never finds a blocker.
    NeverBlocked,
    /// Cannot answer a ray whose direction's x is negative.
    Fails,
}

struct Faulty<'a> {
    inner: Accel<'a>,
    fault: Fault,
}

impl Faulty<'_> {
    /// The error of [`Fault::Fails`], on a ray going −x.
    fn refuses(&self, ray: &Ray) -> Result<(), TraceError> {
        match self.fault {
            Fault::Fails if ray.dir.x < 0.0 => Err(TraceError::StepLimit { limit: 0 }),
            _ => Ok(()),
        }
    }
}

impl Tracer for Faulty<'_> {
    fn name(&self) -> &str {
        "faulty"
    }

    fn closest(
        &self,
        ray: &Ray,
        start: Option<u32>,
        stats: Option<&mut Stats>,
    ) -> Result<Traced, TraceError> {
        self.refuses(ray)?;
        let mut traced = self.inner.closest(ray, start, stats)?;
        traced.hit = traced.hit.and_then(|h| match self.fault {
            Fault::LosesOddHits if h.prim % 2 == 1 => None,
            Fault::WrongPrimitive => Some(Hit { prim: h.prim + 1, ..h }),
            Fault::FartherByAnUlp => Some(Hit { t: f32::from_bits(h.t.to_bits() + 1), ..h }),
            _ => Some(h),
        });
        Ok(traced)
    }

    fn occluded(&self, ray: &Ray, start: Option<u32>, stats: Option<&mut Stats>) -> Result<bool, TraceError> {
        self.refuses(ray)?;
        Ok(self.fault != Fault::NeverBlocked && self.inner.occluded(ray, start, stats)?)
    }

    fn leaf_at(&self, p: Vec3) -> Option<u32> {
        self.inner.leaf_at(p)
    }
}

#[test]
fn every_kind_of_wrong_answer_is_found() {
    let scene = load("spd:balls:2").unwrap();
    let work = common::workload(&scene, 32, 2_000, 7);
    let bsp = sah::build(&scene.geometry.view(), &sah::SahOptions::default());
    let closest = [RayKind::Eye, RayKind::Random, RayKind::Reflection];
    let cases: [(Fault, &[RayKind]); 6] = [
        (Fault::None, &[]),
        (Fault::LosesOddHits, &closest),
        (Fault::WrongPrimitive, &closest),
        (Fault::FartherByAnUlp, &closest),
        (Fault::NeverBlocked, &[RayKind::Shadow, RayKind::Segment]),
        (
            Fault::Fails,
            &[RayKind::Eye, RayKind::Random, RayKind::Shadow, RayKind::Segment, RayKind::Reflection],
        ),
    ];
    for (fault, wrong) in cases {
        let tracer = Faulty { inner: Accel::stack(bsp.view(scene.geometry.view())), fault };
        for t in check(&tracer, &work) {
            let found = t.disagreements + t.errors;
            if wrong.contains(&t.kind) {
                assert!(found > 0 && t.first.is_some(), "{fault:?}: nothing found on {} rays", t.kind.name());
            } else {
                assert_eq!(found, 0, "{fault:?} on {} rays: {}", t.kind.name(), t.first.unwrap_or_default());
            }
        }
    }
}
