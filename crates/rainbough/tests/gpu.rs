//! The GPU preview (feature `gpu`) against the software preview: the same
//! scene, camera and light give the same picture up to rasterisation
//! rules. Needs a Vulkan adapter (lavapipe from `mesa-vulkan-drivers` will
//! do); without one the test says so and passes, unless
//! `RAINBOUGH_REQUIRE_TOOLS` is set, as in CI.
#![cfg(feature = "gpu")]

use rainbough::render::gpu::{GpuError, GpuPreview};
use rainbough::render::preview::render_frame;
use rainbough::scene::builtin::builtin;
use rainbough::world::World;

#[test]
fn the_gpu_preview_draws_what_the_software_preview_draws() {
    let mut gpu = match GpuPreview::new(320, 240) {
        Ok(g) => g,
        Err(e @ GpuError::NoAdapter(_))
            if std::env::var_os("RAINBOUGH_REQUIRE_TOOLS").is_none() =>
        {
            eprintln!("skipped: {e}");
            return;
        }
        Err(e) => panic!("{e}"),
    };
    eprintln!("adapter: {}", gpu.adapter());
    let scene = builtin("default").unwrap();
    let mut world = World::build(&scene, "default").unwrap();
    for frame in 0..45 {
        world.step_frame().unwrap();
        if frame % 15 != 14 {
            continue;
        }
        let a = gpu.render_frame(&world).unwrap();
        let b = render_frame(&world, 320, 240);
        let (mut sum, mut far) = (0u64, 0usize);
        for (p, q) in a.pixels().zip(b.pixels()) {
            let d = (0..3)
                .map(|c| (i32::from(p[c]) - i32::from(q[c])).unsigned_abs())
                .max()
                .unwrap();
            sum += u64::from(d);
            far += usize::from(d > 32);
        }
        let n = (320 * 240) as f64;
        let mean = sum as f64 / n;
        eprintln!(
            "t = {:.1} s: mean largest-channel difference {mean:.3} of 255, {:.3} % of pixels off by more than 32",
            world.time(),
            100.0 * far as f64 / n
        );
        // Edges may fall on either side of a pixel centre; the rest must
        // agree.
        assert!(mean < 1.5, "mean difference {mean}");
        assert!(
            (far as f64) < 0.01 * n,
            "{far} pixels differ by more than 32"
        );
    }
}
