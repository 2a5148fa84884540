use rainbough::bench::speed::*;
fn main() {
    let scene = tree_scene(1000).unwrap();
    let o = FrameRateOptions {
        warmup_s: 1.0,
        measure_s: 2.0,
        ..Default::default()
    };
    let r = frame_rate(&scene, "tree", 256, 2000.0, &o, |_| {}).unwrap();
    println!("fps {:.1} {:?}", r.fps, r.stages_per_frame);
}
