use rainbough::bench::rod::*;
use rainbough::rod::*;
fn main() {
    let mut cfg = CantileverConfig::new(CantileverMode::Freq, 10, Integrator::SymplecticEuler);
    cfg.material.damping_ratio = 0.0;
    let (mut sys, _) = build_cantilever(&cfg).unwrap();
    set_first_mode_shape(&mut sys, &cfg).unwrap();
    let e0 = sys.energy().total();
    println!("limit {:e}", sys.explicit_stability_limit());
    for sec in 0..10 {
        let (mut lo, mut hi, mut mean) = (f64::MAX, f64::MIN, 0.0);
        for _ in 0..100 {
            let s = sys.step(1e-2).unwrap();
            let e = sys.energy().total() / e0 - 1.0;
            lo = lo.min(e);
            hi = hi.max(e);
            mean += e / 100.0;
            if sec == 0 && lo == e {
                println!("sub {}", s.substeps);
            }
        }
        println!("{sec}: min {lo:+.5} max {hi:+.5} mean {mean:+.5}");
    }
}
