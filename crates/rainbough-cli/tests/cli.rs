//! End-to-end tests of the `rainbough` command: output format, exit codes.

mod common;

use common::{last_json, rainbough, temp_path};

#[test]
fn bench_rod_sag_json_has_the_documented_keys() {
    let out = rainbough(&[
        "bench",
        "rod",
        "--mode",
        "sag",
        "--elements",
        "20",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = last_json(&out);
    for key in [
        "mode",
        "elements",
        "dt",
        "sim_time",
        "wall_s",
        "tip_deflection_m",
        "reference",
        "rel_error",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert_eq!(v["mode"], "sag");
    assert_eq!(v["elements"], 20);
    // The physics, not just the format: within 3 % of mu g L^4 / (8 EI).
    assert!(v["rel_error"].as_f64().unwrap().abs() < 0.03, "{v}");
}

#[test]
fn bench_rod_freq_reports_f1() {
    let out = rainbough(&[
        "bench",
        "rod",
        "--mode",
        "freq",
        "--elements",
        "10",
        "--time",
        "0.5",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = last_json(&out);
    let f1 = v["f1_hz"].as_f64().expect("f1_hz");
    assert!((f1 - 8.19).abs() < 0.25, "{v}");
    assert!(v.get("tip_deflection_m").is_none());
}

#[test]
fn bad_values_exit_with_code_2_and_name_the_value() {
    for (args, needle) in [
        (vec!["bench", "rod", "--elements", "1"], "elements"),
        (vec!["bench", "rod", "--dt", "0"], "dt"),
        (vec!["bench", "rod", "--time", "-1"], "sim_time"),
        (vec!["bench", "rod", "--damping", "-0.5"], "damping_ratio"),
        (vec!["bench", "rod", "--integrator", "rk4"], "rk4"),
        (vec!["bench", "rod", "--elements", "many"], "many"),
    ] {
        let out = rainbough(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

#[test]
fn a_blow_up_exits_with_code_1_and_says_what_to_do() {
    let out = rainbough(&[
        "bench",
        "rod",
        "--mode",
        "freq",
        "--integrator",
        "explicit-euler",
        "--time",
        "0.5",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("unstable") && stderr.contains("ros34"),
        "{stderr}"
    );
}

#[test]
fn help_lists_the_commands() {
    let out = rainbough(&["--help"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("bench"));
    let out = rainbough(&["bench", "rod", "--help"]);
    let text = String::from_utf8_lossy(&out.stdout);
    for word in [
        "--mode",
        "--elements",
        "--integrator",
        "--json",
        "symplectic-euler",
    ] {
        assert!(text.contains(word), "help lacks {word}");
    }
}

#[test]
fn bench_terminal_velocity_json_matches_gunn_kinzer() {
    // Gunn and Kinzer (1949): 2 mm falls at 6.49 m/s; within 3 %.
    let out = rainbough(&["bench", "terminal-velocity", "--diameter-mm", "2", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = last_json(&out);
    assert_eq!(v["diameter_mm"], 2.0);
    assert_eq!(v["reference_m_s"], 6.49);
    let measured = v["terminal_velocity_m_s"].as_f64().unwrap();
    let rel = v["rel_error"].as_f64().unwrap();
    eprintln!("2 mm: {measured} m/s, {:+.3} %", rel * 100.0);
    assert!((measured / 6.49 - 1.0 - rel).abs() < 1e-12);
    assert!(rel.abs() < 0.03);
    let out = rainbough(&["bench", "terminal-velocity", "--diameter-mm", "-1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--diameter-mm -1"));
}

#[test]
fn run_gives_the_same_summary_bytes_on_one_and_two_threads() {
    let dir = temp_path("threads");
    let mut bytes = Vec::new();
    for threads in ["1", "2"] {
        let out_dir = dir.join(threads);
        let out = rainbough(&[
            "run",
            "--render",
            "none",
            "--duration",
            "0.5",
            "--seed",
            "7",
            "--threads",
            threads,
            "--quiet",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let summary = std::fs::read(out_dir.join("summary.json")).unwrap();
        let v: serde_json::Value = serde_json::from_slice(&summary).unwrap();
        for key in [
            "spawned",
            "in_air",
            "on_leaves",
            "hanging",
            "splashed",
            "fallen",
        ] {
            assert!(v["ledger"][key].is_number(), "ledger.{key}");
        }
        for key in ["spawned", "landed", "splashed", "fallen", "impacts"] {
            assert!(v["events"][key].is_u64(), "events.{key}");
        }
        assert!(v["events"]["spawned"].as_u64().unwrap() > 0);
        bytes.push(summary);
    }
    assert!(
        bytes[0] == bytes[1],
        "summary.json differs between 1 and 2 threads"
    );
    let out = rainbough(&["run", "--threads", "0", "--quiet"]);
    assert_eq!(out.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_table1_json_has_the_documented_shape_and_the_papers_figure() {
    let out = rainbough(&[
        "bench",
        "table1",
        "--scenes",
        "table1-2",
        "--resolutions",
        "128",
        "--densities",
        "20",
        "--integrator",
        "backward-euler",
        "--warmup",
        "0.1",
        "--seconds",
        "0.2",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = last_json(&out);
    assert!(
        v["definition"]
            .as_str()
            .unwrap()
            .contains("per simulated second")
    );
    assert!(v["threads"].as_u64().unwrap() >= 1);
    let cells = v["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 1);
    let c = &cells[0];
    assert_eq!(c["scene"], "table1-2");
    assert_eq!(c["resolution"], 128);
    assert_eq!(c["density"], 20.0);
    // SPEC.md section 10: scene 2, 128 texels, 20 drops.
    assert_eq!(c["paper_fps"], 13.57);
    let fps = c["fps"].as_f64().unwrap();
    assert!(fps > 0.0);
    let ratio = c["ratio"].as_f64().unwrap();
    assert!((ratio - fps / 13.57).abs() <= 1e-9 * ratio);
    // Backward Euler as asked, at the scenes' 4 steps a frame.
    assert_eq!(c["integrator"], "backward-euler");
    assert_eq!(c["rod_substeps_per_frame"], 4.0);
}

#[test]
fn bench_tree_reports_rate_memory_and_stages() {
    let out = rainbough(&[
        "bench",
        "tree",
        "--leaves",
        "50",
        "--resolution",
        "64",
        "--density",
        "500",
        "--warmup",
        "0.1",
        "--seconds",
        "0.2",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = last_json(&out);
    assert_eq!(v["leaves"], 50);
    assert_eq!(v["resolution"], 64);
    assert_eq!(v["frames"], 6);
    assert!(v["fps"].as_f64().unwrap() > 0.0);
    assert!(v["peak_memory_bytes"].as_u64().unwrap() > 1 << 20);
    for stage in [
        "rain",
        "collide",
        "impacts",
        "water",
        "forces",
        "integrate",
        "refit",
        "maps",
    ] {
        assert!(
            v["stages_per_frame"][stage].as_f64().unwrap() >= 0.0,
            "{stage}"
        );
    }
}

#[test]
fn speed_benches_refuse_bad_input_with_code_2() {
    for (args, needle) in [
        (&["bench", "table1", "--scenes", "table9"][..], "table9"),
        (&["bench", "table1", "--resolutions", "4"][..], "4"),
        (&["bench", "table1", "--densities", "-5"][..], "-5"),
        (&["bench", "tree", "--leaves", "0"][..], "--leaves 0"),
        (&["bench", "tree", "--seconds", "0"][..], "--seconds 0"),
    ] {
        let out = rainbough(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

/// Without the `gpu` feature, `--render gpu` is refused with how to get it.
#[cfg(not(feature = "gpu"))]
#[test]
fn render_gpu_without_the_feature_says_how_to_build_it() {
    let dir = temp_path("gpu");
    let out = rainbough(&[
        "run",
        "--render",
        "gpu",
        "--duration",
        "0.1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--features gpu"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
