//! `bspc stats`: the numbers of a tree.

use crate::methods::{GridArgs, print_stats};
use crate::options::{BuildArgs, Outcome, TerminationArg, describe, load_scene};
use clap::Args as ClapArgs;
use ropebsp::build::stats::TreeStats;
use ropebsp::build::{Bsp, ropes::add_ropes, sah};
use ropebsp::view::RopeMode;
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `bspc stats`.
#[derive(ClapArgs)]
pub struct Args {
    /// The scene: a .nff or .obj file, or a built-in generator such as spd:balls:4.
    scene: String,
    /// When a node becomes a leaf.
    #[arg(long, value_enum, default_value = "paper")]
    termination: TerminationArg,
    /// Print the structure part of Table 2 for every method (A, B, BC, C, CC, G)
    /// instead of the SAH tree's numbers.
    #[arg(long)]
    all_methods: bool,
    #[command(flatten)]
    build: BuildArgs,
    #[command(flatten)]
    grid: GridArgs,
}

pub fn run(a: Args) -> Outcome {
    a.build.init_threads()?;
    let scene = load_scene(&a.scene)?;
    println!("{}", describe(&scene));
    if a.all_methods {
        return print_stats(&scene, &a.build, &a.grid);
    }
    let g = scene.view();
    for termination in a.termination.modes() {
        let t = Instant::now();
        let mut bsp = sah::build(&g, &a.build.sah(termination));
        let built = t.elapsed().as_secs_f64();
        let bare = bytes(&bsp);
        let t = Instant::now();
        add_ropes(&mut bsp, RopeMode::Trees);
        let roped = t.elapsed().as_secs_f64();
        let s = TreeStats::of(&bsp, scene.len(), &a.build.cost());
        println!("termination {termination:?}:");
        println!("  build            {:.1} ms (+ {:.1} ms ropes and rope trees)", built * 1e3, roped * 1e3);
        println!("  nodes            {} ({} interior)", s.nodes, s.nodes - s.leaves);
        println!(
            "  leaves (NC)      {} ({} empty, {:.1}%; {:.1}% of the volume)",
            s.leaves,
            s.empty_leaves,
            100.0 * s.empty_leaves as f64 / s.leaves.max(1) as f64,
            100.0 * s.empty_volume
        );
        println!("  depth            {}", s.depth);
        println!("  references       {} ({:.3} per primitive)", s.refs, s.refs_per_primitive());
        println!("  SAH cost         {:.3}", s.sah_cost);
        println!("  neighbours/face  {:.3} (C(x) of Table 2)", s.neighbours_per_face());
        println!(
            "  rope-tree nodes  {} interior, {:.3} per interior BSP node",
            s.rope_tree_interior,
            s.rope_tree_ratio()
        );
        let all = bytes(&bsp);
        println!(
            "  bytes            {} without ropes, {} with rope trees ({:.2}×)",
            bare.iter().map(|x| x.1).sum::<usize>(),
            all.iter().map(|x| x.1).sum::<usize>(),
            all.iter().map(|x| x.1).sum::<usize>() as f64
                / bare.iter().map(|x| x.1).sum::<usize>().max(1) as f64
        );
        for (name, b) in all {
            println!("    {name:<14} {b:>10} bytes");
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The bytes of each array of a tree.
fn bytes(bsp: &Bsp) -> Vec<(&'static str, usize)> {
    use std::mem::size_of_val;
    vec![
        ("nodes", size_of_val(&bsp.nodes[..])),
        ("leaves", size_of_val(&bsp.leaves[..])),
        ("references", size_of_val(&bsp.refs[..])),
        ("ropes", size_of_val(&bsp.ropes[..])),
        ("leaf boxes", size_of_val(&bsp.leaf_boxes[..])),
        ("rope trees", size_of_val(&bsp.rope_nodes[..])),
    ]
}
