//! The methods of Table 2 — A (Kaplan's median BSP, stack traversal), B (SAH BSP,
//! stack), BC (B cleaned), C (SAH BSP, rope trees), CC (C cleaned), G (uniform
//! grid, 3D-DDA) — and two the paper does not measure, R (plain ropes) and GC (G
//! cleaned), as presets: [`METHODS`], each built by [`Method::build`] or, several
//! sharing their base structures, by [`build_all`].

use crate::Accel;
use crate::build::clean::{clean_bsp, clean_grid};
use crate::build::grid::{self, Grid, GridError, Resolution};
use crate::build::{Bsp, CostModel, median, ropes::set_ropes, sah};
use crate::geom::{GeometryView, Ray};
use crate::layout::BuildRecord;
use crate::rays::eye_rays;
use crate::scene::SceneView;
use crate::trace::{Stats, Tracer};
use crate::view::RopeMode;
use std::time::Instant;

/// The structure a method starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Base {
    /// Kaplan's spatial-median tree.
    Median,
    /// The SAH tree of formula 3.
    Sah,
    /// The uniform grid.
    Grid,
}

/// A variant of the configuration a method's base structure is built in,
/// reported beside the paper's rows, never instead of them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// As the [`Settings`] say.
    AsSet,
    /// The same structure as the method it copies, measured as another method: the
    /// null control of a timing comparison.
    Copy,
    /// Kaplan's tree over the scene box grown by [`EPS_BOX`] of its extent at its
    /// maximum corner.
    EpsBox,
    /// The SAH tree evaluated on section 2's sampled planes
    /// ([`sah::SahOptions::sampled_planes`], [`SAMPLED_PLANES`] per axis).
    SampledPlanes,
    /// The grid of the fastest density, timed ([`GridChoice::Fastest`]).
    FastestGrid,
}

/// The growth of the scene box at its maximum corner, relative to its extent, of
/// [`Variant::EpsBox`].
pub const EPS_BOX: f32 = 1e-3;

/// The planes per axis of [`Variant::SampledPlanes`].
pub const SAMPLED_PLANES: u32 = 8;

/// A method: its base structure, whether it is cleaned up (section 5), the ropes
/// a tree gets (none: the stack traversal), and the configuration's variant.
#[derive(Debug)]
pub struct Method {
    /// The paper's letter, or a name of our own for a method it does not have.
    pub name: &'static str,
    /// One line about it.
    pub about: &'static str,
    /// The structure it starts from.
    pub base: Base,
    /// Is it cleaned up (section 5)?
    pub clean: bool,
    /// The ropes a tree gets.
    pub ropes: RopeMode,
    /// The variant of the configuration.
    pub variant: Variant,
    /// The paper's method it is compared with (its own name for the paper's,
    /// empty for a method of our own).
    pub paper: &'static str,
}

impl Method {
    const fn new(
        name: &'static str,
        base: Base,
        clean: bool,
        ropes: RopeMode,
        about: &'static str,
    ) -> Method {
        Method { name, about, base, clean, ropes, variant: Variant::AsSet, paper: name }
    }

    const fn variant(self, variant: Variant, paper: &'static str) -> Method {
        Method { variant, paper, ..self }
    }

    /// A method of our own, which no row of the paper's compares with.
    const fn ours(self) -> Method {
        Method { paper: "", ..self }
    }

    /// What its base structure is built as: methods of the same key share one.
    fn base_key(&self) -> (Base, Variant) {
        match self.variant {
            Variant::Copy => (self.base, Variant::AsSet),
            v => (self.base, v),
        }
    }

    /// Is it one of the paper's methods as the paper built it?
    pub fn in_paper(&self) -> bool {
        self.variant == Variant::AsSet && self.paper == self.name
    }

    /// Builds the method over `scene`.
    pub fn build(&'static self, scene: &SceneView<'_>, s: &Settings) -> Result<Built, MethodError> {
        let mut all = build_all(scene, &[self], s)?;
        Ok(all.built.pop().expect("one method built"))
    }
}

impl Accel<'_> {
    /// Builds `method` over `scene` in memory, with the default [`Settings`], a
    /// tree with its triangle blocks ([`Bsp::add_triangle_blocks`]);
    /// [`Structure::accel`] then borrows it.
    pub fn build(scene: &SceneView<'_>, method: &'static Method) -> Result<Structure, MethodError> {
        let mut structure = method.build(scene, &Settings::default())?.structure;
        if let Structure::Tree(b) = &mut structure {
            b.add_triangle_blocks(scene.geometry.triangles);
        }
        Ok(structure)
    }
}

/// Every method. A new method is one more entry here.
pub const METHODS: &[Method] = &[
    Method::new("A", Base::Median, false, RopeMode::None, "Kaplan's spatial-median BSP, stack traversal"),
    Method::new("B", Base::Sah, false, RopeMode::None, "SAH BSP tree (formula 3), stack traversal"),
    Method::new("BC", Base::Sah, true, RopeMode::None, "B, cleaned up (section 5)"),
    Method::new("R", Base::Sah, false, RopeMode::Ropes, "SAH BSP tree, plain ropes (not in the paper)")
        .ours(),
    Method::new("C", Base::Sah, false, RopeMode::Trees, "SAH BSP tree, rope-tree traversal (section 4)"),
    Method::new("CC", Base::Sah, true, RopeMode::Trees, "C, cleaned up (section 5)"),
    Method::new("G", Base::Grid, false, RopeMode::None, "uniform grid, 3D-DDA"),
    Method::new("GC", Base::Grid, true, RopeMode::None, "G, cleaned up (not in Table 2)").ours(),
    Method::new(
        "Ae",
        Base::Median,
        false,
        RopeMode::None,
        "A over the scene box grown by 0.1% at its maximum corner",
    )
    .variant(Variant::EpsBox, "A"),
    Method::new("Bs", Base::Sah, false, RopeMode::None, "B on section 2's 8 sampled planes per axis")
        .variant(Variant::SampledPlanes, "B"),
    Method::new("GF", Base::Grid, false, RopeMode::None, "G of the fastest density, timed")
        .variant(Variant::FastestGrid, "G"),
    Method::new("B'", Base::Sah, false, RopeMode::None, "B again: the null control of the TTR ratios")
        .variant(Variant::Copy, "B"),
];

/// The method called `name` (in any case).
pub fn find(name: &str) -> Result<&'static Method, MethodError> {
    METHODS
        .iter()
        .find(|m| m.name.eq_ignore_ascii_case(name.trim()))
        .ok_or_else(|| MethodError::Unknown(name.to_string()))
}

/// Why a method could not be built.
#[derive(Debug, thiserror::Error)]
pub enum MethodError {
    /// No method has this name.
    #[error("unknown method '{0}' (known: A, B, BC, R, C, CC, G, GC, Ae, Bs, GF, B')")]
    Unknown(String),
    /// The grid could not be built.
    #[error(transparent)]
    Grid(#[from] GridError),
}

/// How the resolution of a grid is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GridChoice {
    /// Cells per axis.
    Cells([u32; 3]),
    /// About K · N cells.
    Density(f32),
    /// The one of [`grid::DENSITIES`] of least counted cost on the scene's 65 × 65
    /// eye rays: the cells stepped through and the intersection tests made,
    /// weighed by [`CostModel::AUTO`]; the same grid on every run.
    LeastCost,
    /// The fastest of [`grid::DENSITIES`] on the scene's 65 × 65 eye rays, timed
    /// (section 6: the paper chose each grid by measurement); it may differ from
    /// run to run.
    Fastest,
}

/// A grid built as a [`GridChoice`] asks.
pub struct ChosenGrid {
    /// The grid.
    pub grid: Grid,
    /// The density it was built with, if it was built by density.
    pub density: Option<f32>,
    /// How its resolution was chosen, in words.
    pub how: String,
    /// The seconds its build took (not the search for the fastest density).
    pub build_seconds: f64,
}

impl GridChoice {
    /// Builds the grid over `scene`. `Fastest` builds and times a grid of every
    /// density and keeps the fastest.
    pub fn build(self, scene: &SceneView<'_>) -> Result<ChosenGrid, GridError> {
        let g = scene.geometry;
        let timed = |resolution, density, how| {
            let t = Instant::now();
            let grid = grid::build(&g, resolution)?;
            Ok(ChosenGrid { grid, density, how, build_seconds: t.elapsed().as_secs_f64() })
        };
        match self {
            GridChoice::Cells(r) => timed(Resolution::Cells(r), None, "as given".to_string()),
            GridChoice::Density(k) => timed(Resolution::Density(k), Some(k), format!("density K = {k}")),
            GridChoice::LeastCost => chosen(scene, &grid::DENSITIES, "the least counted cost", counted_cost),
            GridChoice::Fastest => chosen(scene, &grid::DENSITIES, "the fastest", timed_cost),
        }
    }
}

/// The counted cost of `rays` through `accel`: cell steps and intersection tests,
/// weighed by [`CostModel::AUTO`].
fn counted_cost(accel: &Accel<'_>, rays: &[Ray]) -> f64 {
    let mut stats = Stats::default();
    for r in rays {
        let _ = accel.closest(r, None, Some(&mut stats));
    }
    let cost = CostModel::AUTO;
    stats.traversal_steps as f64 * f64::from(cost.traversal)
        + stats.intersection_tests as f64 * f64::from(cost.intersection)
}

/// The seconds `rays` take through `accel`, single-threaded, the best of two runs.
fn timed_cost(accel: &Accel<'_>, rays: &[Ray]) -> f64 {
    (0..2)
        .map(|_| {
            let t = Instant::now();
            let hits =
                rays.iter().filter(|r| accel.closest(r, None, None).is_ok_and(|h| h.hit.is_some())).count();
            std::hint::black_box(hits);
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// The grid of the density among `densities` whose traversal of the scene's
/// 65 × 65 eye rays has the least `cost` (`what`, in words); on a tie the smaller
/// density.
fn chosen(
    scene: &SceneView<'_>,
    densities: &[f32],
    what: &str,
    cost: fn(&Accel<'_>, &[Ray]) -> f64,
) -> Result<ChosenGrid, GridError> {
    let rays = eye_rays(&scene.camera_or_default(), 64);
    let mut best: Option<(f64, ChosenGrid)> = None;
    for &density in densities {
        let t = Instant::now();
        let grid = grid::build(&scene.geometry, Resolution::Density(density))?;
        let build_seconds = t.elapsed().as_secs_f64();
        let c = cost(&Accel::grid(grid.view(scene.geometry)), &rays);
        if best.as_ref().is_none_or(|b| c < b.0) {
            let how = format!("density K = {density} of {densities:?}, {what} on {} eye rays", rays.len());
            best = Some((c, ChosenGrid { grid, density: Some(density), how, build_seconds }));
        }
    }
    best.map(|(_, b)| b).ok_or(GridError::NoDensity)
}

/// What the methods are built with.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The SAH tree's options: its termination and cost model.
    pub sah: sah::SahOptions,
    /// Kaplan's tree's options.
    pub median: median::MedianOptions,
    /// The grid's resolution.
    pub grid: GridChoice,
}

impl Default for Settings {
    /// The paper's configuration: its termination and whole boxes for B, its
    /// termination for A, and the grid density of least counted cost.
    fn default() -> Self {
        Settings {
            sah: sah::SahOptions::paper(),
            median: median::MedianOptions::default(),
            grid: GridChoice::LeastCost,
        }
    }
}

impl Settings {
    /// The cost model of the SAH tree's cost.
    pub fn cost(&self) -> CostModel {
        self.sah.cost
    }
}

/// A method's structure, built in memory.
#[derive(Clone)]
pub enum Structure {
    /// A tree, with the ropes its method uses.
    Tree(Bsp),
    /// A grid.
    Grid(Grid),
}

impl Structure {
    /// The structure over `geometry` (the primitives it was built on), with its
    /// traversal.
    pub fn accel<'a>(&'a self, geometry: GeometryView<'a>) -> Accel<'a> {
        match self {
            Structure::Tree(b) => Accel::tree(b.view(geometry)),
            Structure::Grid(g) => Accel::grid(g.view(geometry)),
        }
    }
}

/// A method built over a scene.
pub struct Built {
    /// The method.
    pub method: &'static Method,
    /// Its structure.
    pub structure: Structure,
    /// TCB: the seconds its base structure took to build, and then its cleaning
    /// and ropes (not the copy of the base, nor a grid's choice of density).
    pub tcb: f64,
    /// The references cleaning removed.
    pub removed: usize,
    /// A grid's resolution and how it was chosen, in words.
    pub grid: Option<String>,
    /// The density a grid was built with, if it was built by density.
    pub grid_density: Option<f32>,
}

impl Built {
    /// The build record of a file holding this structure, built with `s` over
    /// `primitives` primitives, written by `tool`.
    pub fn record(&self, s: &Settings, primitives: usize, tool: &str) -> BuildRecord {
        match (&self.structure, self.method.base) {
            (Structure::Grid(g), _) => {
                BuildRecord::grid(g.header.resolution, self.grid_density, primitives, tool)
            }
            (Structure::Tree(_), Base::Median) => BuildRecord::median(&s.median, primitives, tool),
            (Structure::Tree(_), _) => BuildRecord::sah(&s.sah, primitives, tool),
        }
    }
}

/// Methods built over one scene.
pub struct Methods {
    /// Each method, in the order asked.
    pub built: Vec<Built>,
    /// The grid's resolution and how it was chosen, in words, if a method has one.
    pub grid: Option<String>,
}

/// A base structure built for [`build_all`]: its key, the structure (until its
/// last method takes it), its build's seconds, and for a grid how its resolution
/// was chosen and its density.
type BaseBuilt = ((Base, Variant), Option<Structure>, f64, Option<(String, Option<f32>)>);

/// Builds `methods` over `scene`. Each base structure is built once; each
/// method cleans and ropes a copy of it, the last to use it the base itself.
pub fn build_all(
    scene: &SceneView<'_>,
    methods: &[&'static Method],
    s: &Settings,
) -> Result<Methods, MethodError> {
    let g = scene.geometry;
    let mut bases: Vec<BaseBuilt> = Vec::new();
    let mut out = Methods { built: Vec::new(), grid: None };
    for (m, &method) in methods.iter().enumerate() {
        let key = method.base_key();
        let i = bases.iter().position(|b| b.0 == key).unwrap_or(bases.len());
        if i == bases.len() {
            let t = Instant::now();
            let mut grid = None;
            let (base, seconds) = match key {
                (Base::Median, v) => {
                    let box_epsilon = if v == Variant::EpsBox { EPS_BOX } else { s.median.box_epsilon };
                    let b = median::build(&g, &median::MedianOptions { box_epsilon, ..s.median });
                    (Structure::Tree(b), t.elapsed().as_secs_f64())
                }
                (Base::Sah, v) => {
                    let sampled =
                        if v == Variant::SampledPlanes { Some(SAMPLED_PLANES) } else { s.sah.sampled_planes };
                    let b = sah::build(&g, &sah::SahOptions { sampled_planes: sampled, ..s.sah });
                    (Structure::Tree(b), t.elapsed().as_secs_f64())
                }
                (Base::Grid, v) => {
                    let choice = if v == Variant::FastestGrid { GridChoice::Fastest } else { s.grid };
                    let c = choice.build(scene)?;
                    let [x, y, z] = c.grid.header.resolution;
                    let how = format!("{x}x{y}x{z} ({})", c.how);
                    if v == Variant::AsSet {
                        out.grid = Some(how.clone());
                    }
                    grid = Some((how, c.density));
                    (Structure::Grid(c.grid), c.build_seconds)
                }
            };
            bases.push((key, Some(base), seconds, grid));
        }
        let last = !methods[m + 1..].iter().any(|later| later.base_key() == key);
        let (_, base, base_s, grid) = &mut bases[i];
        let base =
            if last { base.take() } else { base.clone() }.expect("a base is taken by its last method only");
        let t = Instant::now();
        let (structure, removed) = match base {
            Structure::Tree(mut b) => {
                let removed = if method.clean { clean_bsp(&mut b, &g) } else { 0 };
                set_ropes(&mut b, method.ropes);
                (Structure::Tree(b), removed)
            }
            Structure::Grid(mut grid) => {
                let removed = if method.clean { clean_grid(&mut grid, &g) } else { 0 };
                (Structure::Grid(grid), removed)
            }
        };
        let tcb = *base_s + t.elapsed().as_secs_f64();
        let (grid, grid_density) = grid.clone().map_or((None, None), |(how, k)| (Some(how), k));
        out.built.push(Built { method, structure, tcb, removed, grid, grid_density });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::build::median::MedianOptions;

    fn same_tree(a: &Bsp, b: &Bsp) -> bool {
        (a.bounds, a.rope_mode) == (b.bounds, b.rope_mode)
            && a.nodes[..] == b.nodes[..]
            && a.leaves[..] == b.leaves[..]
            && a.refs[..] == b.refs[..]
            && a.ropes[..] == b.ropes[..]
            && a.leaf_boxes[..] == b.leaf_boxes[..]
            && a.rope_nodes[..] == b.rope_nodes[..]
    }

    /// Whether a method copies its base or takes it (the last to use it), it gets
    /// the base as built, cleaned and roped as the method says.
    #[test]
    fn every_method_gets_its_base_as_built_then_its_own_steps() {
        let scene = crate::scene::load("spd:balls:2").unwrap();
        let view = scene.view();
        let g = view.geometry;
        let names = ["C", "B", "A", "CC", "G", "BC", "GC", "R"];
        let methods: Vec<_> = names.iter().map(|n| find(n).unwrap()).collect();
        let settings = Settings { grid: GridChoice::Density(4.0), ..Settings::default() };
        let m = build_all(&view, &methods, &settings).unwrap();
        assert_eq!(m.built.iter().map(|b| b.method.name).collect::<Vec<_>>(), names);
        let sah = sah::build(&g, &settings.sah);
        let median = median::build(&g, &MedianOptions::default());
        let grid = grid::build(&g, Resolution::Density(4.0)).unwrap();
        let mut cleaned = 0;
        for b in &m.built {
            let method = b.method;
            match &b.structure {
                Structure::Tree(t) => {
                    let mut want = if method.base == Base::Median { median.clone() } else { sah.clone() };
                    let removed = if method.clean { clean_bsp(&mut want, &g) } else { 0 };
                    set_ropes(&mut want, method.ropes);
                    assert!(same_tree(t, &want), "method {}", method.name);
                    assert_eq!(b.removed, removed, "method {}", method.name);
                    cleaned += removed;
                }
                Structure::Grid(got) => {
                    let mut want = grid.clone();
                    let removed = if method.clean { clean_grid(&mut want, &g) } else { 0 };
                    assert_eq!(got.header, want.header);
                    assert_eq!((&got.cell_start[..], &got.refs[..]), (&want.cell_start[..], &want.refs[..]));
                    assert_eq!(b.removed, removed, "method {}", method.name);
                    cleaned += removed;
                }
            }
        }
        assert!(cleaned > 0, "cleaning removed nothing: the cleaned methods are not told apart");
    }

    #[test]
    fn the_fastest_grid_is_the_grid_of_its_density() {
        let mut b = crate::scene::SceneBuilder::default();
        for i in 0..20 {
            b.sphere(crate::layout::Sphere { center: [i as f32, (i * 7 % 5) as f32, 0.0], radius: 0.5 }, 0);
        }
        let scene = b.finish("row");
        let view = scene.view();
        let res = |k| grid::build(&view.geometry, Resolution::Density(k)).unwrap().header.resolution;
        assert_ne!(res(1.0), res(4.0));
        let best = chosen(&view, &[1.0, 4.0], "fastest", timed_cost).unwrap();
        let k = best.density.unwrap();
        assert!([1.0, 4.0].contains(&k));
        let again = grid::build(&view.geometry, Resolution::Density(k)).unwrap();
        assert_eq!(best.grid.header, again.header);
        assert_eq!(
            (&best.grid.cell_start[..], &best.grid.refs[..]),
            (&again.cell_start[..], &again.refs[..])
        );
        assert!(matches!(chosen(&view, &[], "fastest", timed_cost), Err(GridError::NoDensity)));
    }

    #[test]
    fn unknown_names_are_refused_with_the_known_ones() {
        assert_eq!(find(" cc ").unwrap().name, "CC");
        let e = find("D").unwrap_err().to_string();
        assert!(e.contains("'D'") && e.contains("GC"), "{e}");
    }
}
