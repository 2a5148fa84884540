use rainbough::scene::builtin::builtin;
use rainbough::world::World;
fn main() {
    for name in ["table1-1", "table1-2", "table1-3", "single-leaf"] {
        let scene = builtin(name).unwrap();
        let mut w = World::build(&scene, name).unwrap();
        let lim = w.rods.explicit_stability_limit();
        println!(
            "{name}: limit {lim:.3e} s, substeps/frame {:.0}",
            (1.0 / 30.0) / (lim * 0.9)
        );
    }
}
