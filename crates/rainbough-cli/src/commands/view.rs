//! `rainbough view`: the scene in a window, live (a build with the
//! `viewer` feature; the window itself is in `viewer/`).

use crate::args::ViewArgs;
#[cfg(not(feature = "viewer"))]
use crate::bad_input;

#[cfg(feature = "viewer")]
pub fn view(args: &ViewArgs) -> anyhow::Result<()> {
    use super::{build_world, load_scene};
    use crate::args::check_size;
    use crate::viewer::{Options, script};

    check_size((args.width, args.height))?;
    let (mut scene, origin) = load_scene(&args.scene)?;
    if let Some(s) = args.seed {
        scene.simulation.seed = s;
    }
    let world = build_world(&scene, &origin)?;
    let script = match &args.script {
        Some(path) => script::load(path, world.leaves.len()).map_err(crate::bad_input)?,
        None => Vec::new(),
    };
    let options = Options {
        width: args.width,
        height: args.height,
        paused: args.paused,
        panel: !args.no_panel,
        vsync: !args.no_vsync,
        out: args.out.clone(),
        tip_csv: args.tip_csv.clone(),
        script,
    };
    crate::viewer::view(scene, origin, world, options)
}

#[cfg(not(feature = "viewer"))]
pub fn view(_: &ViewArgs) -> anyhow::Result<()> {
    Err(bad_input(
        "view: this rainbough was built without the viewer; build it with \
         `cargo build --release --features viewer` (it needs an X display and a Vulkan \
         driver: a GPU's, or Mesa's software one, apt-get install mesa-vulkan-drivers)",
    ))
}
