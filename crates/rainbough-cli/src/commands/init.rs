//! `rainbough init`: a commented starter scene.

use rainbough::scene::STARTER;

use crate::args::InitArgs;
use crate::bad_input;

pub fn init(args: &InitArgs) -> anyhow::Result<()> {
    let path = args.path.display();
    if args.path.is_dir() {
        return Err(bad_input(format!("{path} is a folder; give a file name")));
    }
    if args.path.exists() && !args.force {
        return Err(bad_input(format!(
            "{path} exists; pass --force to overwrite it"
        )));
    }
    // --force replaces a regular file only: never a link's target, a FIFO
    // or a device.
    if let Ok(meta) = std::fs::symlink_metadata(&args.path)
        && !meta.file_type().is_file()
    {
        return Err(bad_input(format!(
            "{path} is not a regular file (a link, a FIFO or a device); init writes only regular files"
        )));
    }
    rainbough::files::write_atomic(&args.path, STARTER.as_bytes())?;
    eprintln!("wrote {path}; check it with: rainbough validate {path}");
    Ok(())
}
