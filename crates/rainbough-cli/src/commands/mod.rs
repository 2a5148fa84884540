//! One module per subcommand (or family), and what they share: loading the
//! scene the arguments name, and the worker threads.

pub mod bench;
pub mod init;
pub mod render;
pub mod run;
pub mod scenes;
pub mod validate;
pub mod view;

use anyhow::Context as _;
use rainbough::mesh::MeshImport;
use rainbough::scene::{BranchSource, MeshBranch, Scene, builtin};
use rainbough::world::World;

use crate::args::SceneArgs;
use crate::bad_input;

/// The scene the arguments name, and how to name it in messages.
fn load_scene(args: &SceneArgs) -> anyhow::Result<(Scene, String)> {
    if let Some(path) = &args.scene {
        let scene = Scene::load(path)?;
        return Ok((scene, path.display().to_string()));
    }
    if let Some(path) = &args.mesh {
        let mut scene = builtin::builtin("default")?;
        scene.name = path
            .file_stem()
            .map_or("mesh".into(), |s| s.to_string_lossy().into_owned());
        scene.branch.source = BranchSource::Mesh(MeshBranch {
            file: path.clone(),
            import: MeshImport::from(args),
            skeleton: Default::default(),
        });
        return Ok((scene, path.display().to_string()));
    }
    let name = args.builtin.as_deref().unwrap_or("default");
    let scene = builtin::builtin(name)?;
    Ok((scene, format!("built-in scene {name}")))
}

/// Builds the world of `scene`, printing its warnings.
fn build_world(scene: &Scene, origin: &str) -> anyhow::Result<World> {
    let world = World::build(scene, origin)?;
    for w in &world.warnings {
        eprintln!("warning: {origin}: {w}");
    }
    Ok(world)
}

/// Starts the worker threads (once, before any parallel work): `threads`
/// of them, or one per core. They get the main thread's usual stack of
/// 8 MiB, since whole commands run on them ([`on_pool`]).
fn set_threads(threads: Option<usize>) -> anyhow::Result<()> {
    if threads == Some(0) {
        return Err(bad_input("--threads 0: give at least one thread"));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .stack_size(8 << 20)
        .build_global()
        .with_context(|| match threads {
            Some(n) => format!("cannot start {n} threads"),
            None => "cannot start the worker threads".to_string(),
        })
}

/// Runs `f` on a worker thread of the global pool ([`set_threads`]), so
/// that the parallel loops of every step start there. From the main
/// thread each would be handed to the pool and waited for, and on a
/// machine with few cores the waiting main thread and the pool's idle
/// workers take turns with the work: on the 1000-leaf tree on two CPUs
/// the frame rate went from 21 to 27 frames per second.
pub(crate) fn on_pool<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    rayon::scope(|_| f())
}
