//! Checking a scene's numbers and limits before anything is built, and the
//! memory estimate that guards the build.

use super::*;

impl Scene {
    /// Checks numbers and limits (files are checked when the world is
    /// built). `origin` names the scene in errors.
    pub fn validate(&self, origin: &str) -> Result<(), SceneError> {
        self.check_params().map_err(|e| SceneError::Invalid {
            path: origin.to_string(),
            field: e.field,
            value: e.value,
            expected: e.expected,
        })
    }

    /// [`Scene::validate`]'s checks, the field a dotted path from the top.
    fn check_params(&self) -> Result<(), ParamError> {
        // The name goes into summaries, plot titles, POV-Ray and glTF
        // files: printable text of a sensible length.
        let chars = self.name.chars().count();
        let shown: String = self.name.chars().take(40).collect();
        check(
            chars <= MAX_NAME_CHARS && !self.name.chars().any(char::is_control),
            "name",
            format!("{shown:?}{}", if chars > 40 { "..." } else { "" }),
            format!("at most {MAX_NAME_CHARS} printable characters (no control characters)"),
        )?;
        let sim = &self.simulation;
        check(
            sim.duration.is_finite() && sim.duration > 0.0 && sim.duration <= 1e5,
            "simulation.duration",
            sim.duration,
            "a time in (0, 1e5] s",
        )?;
        check(
            sim.frame_rate.is_finite() && sim.frame_rate >= 1.0 && sim.frame_rate <= 10_000.0,
            "simulation.frame_rate",
            sim.frame_rate,
            "a rate in [1, 10000] per s",
        )?;
        check(
            self.output.checkpoint_every.is_finite() && self.output.checkpoint_every >= 0.0,
            "output.checkpoint_every",
            self.output.checkpoint_every,
            "a time >= 0 s (0: no checkpoints)",
        )?;
        if let Some(steps) = sim.steps_per_frame {
            check(
                (1..=100_000).contains(&steps),
                "simulation.steps_per_frame",
                steps,
                "1 to 100000",
            )?;
        }
        check(
            sim.gravity.iter().all(|g| g.is_finite()),
            "simulation.gravity",
            format!("{:?}", sim.gravity),
            "three finite numbers",
        )?;
        for (i, p) in sim.pokes.iter().enumerate() {
            check(
                p.time.is_finite() && p.time >= 0.0,
                &format!("simulation.pokes[{i}].time"),
                p.time,
                "a time >= 0 s",
            )?;
            check(
                p.impulse.iter().all(|x| x.is_finite()),
                &format!("simulation.pokes[{i}].impulse"),
                format!("{:?}", p.impulse),
                "finite",
            )?;
            check(
                p.leaf < self.leaf_count(),
                &format!("simulation.pokes[{i}].leaf"),
                p.leaf,
                format!("a leaf index below {}", self.leaf_count()),
            )?;
        }
        if let Some(r) = self.model.back_spring_ratio {
            non_negative("model.back_spring_ratio", r)?;
        }
        for (name, m) in [("wood", &self.wood), ("petiole", &self.petiole)] {
            m.validate().map_err(|e| match e {
                crate::rod::RodError::InvalidParameter(e) => e.under(name),
                other => ParamError::new(name, "", other.to_string()),
            })?;
        }
        self.rain.validate().map_err(|e| e.under("rain"))?;
        self.water.validate().map_err(|e| e.under("water"))?;
        check(
            self.leaf_count() <= MAX_LEAVES,
            "leaves[].count",
            self.leaf_count(),
            format!("at most {MAX_LEAVES} leaves in all"),
        )?;
        for (i, k) in self.leaves.iter().enumerate() {
            k.validate().map_err(|e| e.under(&format!("leaves[{i}]")))?;
        }
        for (field, v) in [
            ("branch.bark_sides", self.branch.bark_sides),
            ("branch.petiole_sides", self.branch.petiole_sides),
        ] {
            check((3..=64).contains(&v), field, v, "3 to 64")?;
        }
        // Skeleton parameters name their own field; prefix it with the table.
        let skeleton_field = |table: &str, e: crate::skeleton::SkeletonError| match e {
            crate::skeleton::SkeletonError::InvalidParameter(e) => e.under(table),
            other => ParamError::new(table, "", other.to_string()),
        };
        match &self.branch.source {
            BranchSource::Procedural(p) => p
                .validate()
                .map_err(|e| skeleton_field("branch.source.procedural", e))?,
            BranchSource::Mesh(m) => positive("branch.source.mesh.import.scale", m.import.scale)?,
        }
        self.branch
            .petioles
            .validate()
            .map_err(|e| skeleton_field("branch.petioles", e))?;
        let cam = &self.camera;
        check(
            cam.fov_deg.is_finite() && cam.fov_deg > 1.0 && cam.fov_deg < 179.0,
            "camera.fov_deg",
            cam.fov_deg,
            "an angle in (1, 179) degrees",
        )?;
        for (field, v) in [("camera.width", cam.width), ("camera.height", cam.height)] {
            check((16..=16384).contains(&v), field, v, "16 to 16384 pixels")?;
        }
        check(
            cam.aperture.is_finite() && (0.0..=1.0).contains(&cam.aperture),
            "camera.aperture",
            cam.aperture,
            "a lens aperture in [0, 1] m (0: no focal blur)",
        )?;
        for (field, v) in [
            ("camera.position", cam.position),
            ("camera.look_at", cam.look_at),
            ("camera.focus", cam.focus),
        ] {
            if let Some(p) = v {
                check(
                    p.iter().all(|x| x.is_finite()),
                    field,
                    format!("{p:?}"),
                    "three finite numbers",
                )?;
            }
        }
        for (i, l) in self.lights.iter().enumerate() {
            check(
                l.position.iter().chain(&l.colour).all(|x| x.is_finite())
                    && l.colour.iter().all(|c| *c >= 0.0),
                &format!("lights[{i}]"),
                format!("position {:?}, colour {:?}", l.position, l.colour),
                "a finite position and a colour of finite numbers >= 0",
            )?;
        }
        let estimate = self.memory_estimate();
        check(
            estimate <= MAX_MEMORY_BYTES,
            "leaves",
            format!("{} leaves", self.leaf_count()),
            format!(
                "a scene that fits in memory: this one needs about {:.1} GiB, the limit is {} GiB",
                estimate as f64 / f64::from(1 << 30),
                MAX_MEMORY_BYTES >> 30
            ),
        )
    }

    /// Estimated peak memory, bytes: leaf textures per kind, meshes and
    /// rods, and the wet traces of each leaf (allocated in tiles where
    /// water has been) as if a twentieth of every leaf's cells were wet.
    #[must_use]
    pub fn memory_estimate(&self) -> u64 {
        let mut total: u64 = 0;
        for k in &self.leaves {
            let n = k.resolution as u64;
            // Four texture layers shared by the kind, 13 bytes a texel.
            total += n * n * 13;
            // Wet traces: 8 bytes a cell, on a twentieth of each leaf.
            total += k.count as u64 * n * n * 8 / 20;
            let verts = ((k.mesh_rows + 1) * (k.mesh_cols + 1)) as u64;
            total += k.count as u64 * (verts * 48 + 3 * 2000);
        }
        total + (50 << 20)
    }
}
