//! `rainbough scenes`: the built-in scenes, listed or printed as a scene
//! file.

use rainbough::scene::builtin::{BUILTIN, builtin};

use crate::args::ScenesArgs;

pub fn scenes(args: &ScenesArgs) -> anyhow::Result<()> {
    if let Some(name) = &args.toml {
        let scene = builtin(name)?;
        out!(
            "# The built-in scene `{name}` (rainbough {}): every field that is set; a field left\n# out takes its default (docs/scene-format.md).\n{}",
            env!("CARGO_PKG_VERSION"),
            scene.to_toml()
        );
        return Ok(());
    }
    for (name, about) in BUILTIN {
        out!("{name:<12} {about}");
    }
    Ok(())
}
