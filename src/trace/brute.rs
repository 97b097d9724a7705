//! The oracle: test every primitive.

use super::Counters;
use crate::geom::{GeometryView, Hit, Ray};

/// The closest hit of `ray`, ties broken by the smaller primitive index.
pub fn closest<C: Counters>(geometry: &GeometryView<'_>, ray: &Ray, counters: &mut C) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    for prim in 0..geometry.len() as u32 {
        counters.intersection_test();
        if let Some(t) = geometry.intersect(prim, ray) {
            best = Hit::closest(best, Some(Hit { t, prim }));
        }
    }
    best
}

/// Does anything block `ray` in its interval?
pub fn occluded<C: Counters>(geometry: &GeometryView<'_>, ray: &Ray, counters: &mut C) -> bool {
    (0..geometry.len() as u32).any(|prim| {
        counters.intersection_test();
        geometry.intersect(prim, ray).is_some()
    })
}
