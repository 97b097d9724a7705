//! Ray traversal: every method answers the closest-hit and any-hit queries over a
//! borrowed view, generic over a [`Counters`] type.

pub mod brute;
mod counters;

pub use counters::{Counters, NoCounters, Stats};
