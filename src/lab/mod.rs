//! The experiment harness, apart from the engine: the agreement check against
//! brute force ([`check`]), the <Λ,Δ> measure of Table 2 ([`measure`]) with
//! confidence intervals for its timings ([`ci`]), the textbook 3D-DDA beside ours
//! ([`dda`]), and the baseline accelerators of other libraries ([`baseline`]).

#[cfg(any(feature = "obvhs", feature = "embree"))]
pub mod baseline;
pub mod check;
pub mod ci;
pub mod dda;
pub mod measure;
