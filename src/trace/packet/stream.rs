//! The stream query: many rays in any order, grouped by the octant of their
//! directions, traced in packets where a group's rays run together and one by one
//! where they do not.

use super::{MAX_LANES, octant};
use crate::geom::Ray;
use crate::trace::TraceError;

/// Do the rays run together: directions within about 18° of the first's, and
/// origins within `spread` of each other on every axis?
fn coherent(rays: &[Ray], spread: f32) -> bool {
    let d0 = rays[0].dir.normalize_or_zero();
    let o0 = rays[0].origin;
    rays.iter()
        .all(|r| r.dir.normalize_or_zero().dot(d0) >= 0.95 && (r.origin - o0).abs().max_element() <= spread)
}

/// The rays' indices in groups of one octant each, the order within a group kept.
fn by_octant(rays: &[Ray]) -> Vec<u32> {
    let mut count = [0usize; 9];
    for r in rays {
        count[octant(r) as usize + 1] += 1;
    }
    for o in 1..9 {
        count[o] += count[o - 1];
    }
    let mut order = vec![0u32; rays.len()];
    for (i, r) in rays.iter().enumerate() {
        let slot = &mut count[octant(r) as usize];
        order[*slot] = i as u32;
        *slot += 1;
    }
    order
}

/// Traces `rays` in groups of at most [`MAX_LANES`] of one octant, consecutive in
/// the caller's order: a coherent group (origins within `spread`) by `packet`, the
/// others ray by ray by `single`; each answer into `put(index, answer)`.
pub(crate) fn trace<T: Copy + Default>(
    rays: &[Ray],
    spread: f32,
    mut packet: impl FnMut(&[Ray], &mut [T]) -> Result<(), TraceError>,
    mut single: impl FnMut(&Ray) -> Result<T, TraceError>,
    mut put: impl FnMut(usize, T),
) -> Result<(), TraceError> {
    let order = by_octant(rays);
    let mut group = Vec::with_capacity(MAX_LANES);
    let mut answers = [T::default(); MAX_LANES];
    let mut i = 0;
    while i < order.len() {
        let o = octant(&rays[order[i] as usize]);
        let mut end = i + 1;
        while end < order.len() && end - i < MAX_LANES && octant(&rays[order[end] as usize]) == o {
            end += 1;
        }
        let ids = &order[i..end];
        group.clear();
        group.extend(ids.iter().map(|&k| rays[k as usize]));
        if group.len() > 1 && coherent(&group, spread) {
            packet(&group, &mut answers[..group.len()])?;
            for (&k, a) in ids.iter().zip(&answers) {
                put(k as usize, *a);
            }
        } else {
            for (&k, r) in ids.iter().zip(&group) {
                put(k as usize, single(r)?);
            }
        }
        i = end;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn groups_keep_one_octant_and_the_callers_order() {
        let ray = |x: f32, y: f32| Ray::new(Vec3::ZERO, Vec3::new(x, y, 1.0));
        let rays = [ray(1.0, 1.0), ray(-1.0, 1.0), ray(1.0, 2.0), ray(-1.0, 3.0)];
        let order = by_octant(&rays);
        let octants: Vec<u32> = order.iter().map(|&i| octant(&rays[i as usize])).collect();
        assert!(octants.windows(2).all(|w| w[0] <= w[1]));
        assert_eq!(order, [1, 3, 0, 2]);
    }

    #[test]
    fn a_group_is_coherent_only_when_its_rays_run_together() {
        let near = [Ray::new(Vec3::ZERO, Vec3::Z), Ray::new(Vec3::X * 0.1, Vec3::new(0.1, 0.0, 1.0))];
        assert!(coherent(&near, 0.5));
        assert!(!coherent(&near, 0.05));
        let apart = [Ray::new(Vec3::ZERO, Vec3::Z), Ray::new(Vec3::ZERO, Vec3::new(1.0, 0.0, 1.0))];
        assert!(!coherent(&apart, 1.0));
    }
}
