//! `rainbough scenes`: the built-in scenes.

use rainbough::scene::builtin::BUILTIN;

pub fn scenes() -> anyhow::Result<()> {
    for (name, about) in BUILTIN {
        out!("{name:<12} {about}");
    }
    Ok(())
}
