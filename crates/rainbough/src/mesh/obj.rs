//! Wavefront OBJ loading (through `tobj`), with checks that name the line.

use std::path::Path;

use glam::DVec3;

use super::{MeshError, MeshImport, TriMesh};

/// One object, group or material run of a file.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshPart {
    /// Object or group name.
    pub name: String,
    /// Material name, if the file's MTL names one.
    pub material: Option<String>,
    /// Triangles after triangulation.
    pub triangles: usize,
    /// Whether it was taken as foliage.
    pub foliage: bool,
}

/// A mesh file split into bark and foliage, in world coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedMesh {
    /// The file, as given.
    pub path: String,
    /// Bark (branch) triangles.
    pub bark: TriMesh,
    /// Foliage triangles (may be empty).
    pub foliage: TriMesh,
    /// The parts of the file.
    pub parts: Vec<MeshPart>,
    /// `v` lines in the file.
    pub file_vertices: usize,
    /// `f` lines in the file.
    pub file_faces: usize,
    /// Things worth telling the user (bark pieces dropped).
    pub warnings: Vec<String>,
}

/// Checks what `tobj` reports only vaguely: non-finite coordinates and face
/// indices out of range, with the line that has them.
fn prescan(path: &str, text: &str) -> Result<(usize, usize), MeshError> {
    let mut vertices = 0usize;
    let mut faces = 0usize;
    let parse_error = |line: usize, message: String| MeshError::Parse {
        path: path.to_string(),
        message: format!("line {line}: {message}"),
    };
    for (n, raw) in text.lines().enumerate() {
        let line = raw.trim_start();
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                vertices += 1;
                let parsed: Vec<Result<f64, _>> = words.take(3).map(str::parse::<f64>).collect();
                if parsed.len() < 3 || parsed.iter().any(Result::is_err) {
                    return Err(parse_error(
                        n + 1,
                        format!("vertex {vertices} needs three numbers: {raw:?}"),
                    ));
                }
                if parsed.iter().flatten().any(|c| !c.is_finite()) {
                    return Err(MeshError::NonFinite {
                        path: path.to_string(),
                        line: n + 1,
                        vertex: vertices,
                    });
                }
            }
            Some("f") => {
                faces += 1;
                let corners: Vec<&str> = words.collect();
                if corners.len() < 3 {
                    return Err(parse_error(
                        n + 1,
                        format!(
                            "a face needs at least 3 vertices, this one has {}",
                            corners.len()
                        ),
                    ));
                }
                for w in corners {
                    let first = w.split('/').next().unwrap_or("");
                    let Ok(i) = first.parse::<i64>() else {
                        return Err(parse_error(
                            n + 1,
                            format!("face vertex {w:?} is not an index"),
                        ));
                    };
                    let resolved = if i < 0 { vertices as i64 + i + 1 } else { i };
                    if resolved < 1 || resolved > vertices as i64 {
                        return Err(MeshError::IndexOutOfRange {
                            path: path.to_string(),
                            line: n + 1,
                            index: i,
                            count: vertices,
                        });
                    }
                }
            }
            _ => {}
        }
    }
    Ok((vertices, faces))
}

/// Loads an OBJ file: triangulates, converts to the world with `import`,
/// and splits bark from foliage by part names.
pub fn load_obj(path: impl AsRef<Path>, import: &MeshImport) -> Result<LoadedMesh, MeshError> {
    let path = path.as_ref();
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|reason| MeshError::Io {
        path: shown.clone(),
        reason,
    })?;
    let (file_vertices, file_faces) = prescan(&shown, &text)?;
    if file_faces == 0 {
        return Err(MeshError::NoFaces {
            path: shown,
            what: "",
            hint: String::new(),
        });
    }
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..tobj::LoadOptions::default()
    };
    let (models, materials) = tobj::load_obj(path, &options).map_err(|e| MeshError::Parse {
        path: shown.clone(),
        message: e.to_string(),
    })?;
    // A missing MTL file only costs the material names.
    let materials = materials.unwrap_or_default();
    let mut bark = TriMesh::default();
    let mut foliage = TriMesh::default();
    let mut parts = Vec::new();
    for model in &models {
        let m = &model.mesh;
        let material = m
            .material_id
            .and_then(|i| materials.get(i))
            .map(|mat| mat.name.clone());
        let is_foliage = import.is_foliage(&model.name)
            || material.as_deref().is_some_and(|n| import.is_foliage(n));
        let positions: Vec<DVec3> = m
            .positions
            .chunks_exact(3)
            .map(|c| {
                import.to_world(DVec3::new(
                    f64::from(c[0]),
                    f64::from(c[1]),
                    f64::from(c[2]),
                ))
            })
            .collect();
        let uvs: Vec<[f64; 2]> = if m.texcoords.len() / 2 == positions.len() {
            m.texcoords
                .chunks_exact(2)
                .map(|c| [f64::from(c[0]), f64::from(c[1])])
                .collect()
        } else {
            Vec::new()
        };
        let triangles: Vec<[u32; 3]> = m
            .indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        // A part with vertices but no faces (an OBJ "g default" that only
        // declares vertices) is not a part.
        if triangles.is_empty() {
            continue;
        }
        parts.push(MeshPart {
            name: model.name.clone(),
            material,
            triangles: triangles.len(),
            foliage: is_foliage,
        });
        let part = TriMesh {
            positions,
            uvs,
            triangles,
        };
        if is_foliage {
            foliage.append(&part);
        } else {
            bark.append(&part);
        }
    }
    if bark.triangles.is_empty() {
        let names: Vec<String> = parts.iter().map(|p| p.name.clone()).collect();
        return Err(MeshError::NoFaces {
            path: shown,
            what: "bark ",
            hint: format!(
                ": every part was taken as foliage ({}); change branch.source.mesh.import.foliage_names",
                names.join(", ")
            ),
        });
    }
    // Drop vertices no triangle uses (tobj keeps a group's declared
    // vertices even when another group's faces use them).
    compact(&mut bark);
    compact(&mut foliage);
    // Bark in pieces: keep what holds together.
    let mut warnings = Vec::new();
    let (kept, left) = super::pieces::attached_pieces(&bark);
    if !left.is_empty() {
        let listed = super::pieces::describe(&left);
        match import.pieces {
            super::pieces::PiecePolicy::Attached => {
                return Err(MeshError::Pieces {
                    path: shown,
                    count: left.len(),
                    pieces: listed,
                });
            }
            super::pieces::PiecePolicy::Largest => {
                warnings.push(format!(
                    "{shown}: dropped {} bark piece(s) that touch nothing kept: {listed}",
                    left.len()
                ));
                bark = super::pieces::keep(&bark, &kept);
                compact(&mut bark);
            }
        }
    }
    Ok(LoadedMesh {
        path: shown,
        bark,
        foliage,
        parts,
        file_vertices,
        file_faces,
        warnings,
    })
}

/// Removes unreferenced vertices.
fn compact(mesh: &mut TriMesh) {
    let mut map = vec![u32::MAX; mesh.positions.len()];
    let mut positions = Vec::new();
    let mut uvs = Vec::new();
    for t in &mut mesh.triangles {
        for i in t.iter_mut() {
            let old = *i as usize;
            if map[old] == u32::MAX {
                map[old] = positions.len() as u32;
                positions.push(mesh.positions[old]);
                if !mesh.uvs.is_empty() {
                    uvs.push(mesh.uvs[old]);
                }
            }
            *i = map[old];
        }
    }
    mesh.positions = positions;
    mesh.uvs = uvs;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prescan_names_the_line() {
        let text = "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n";
        match prescan("x.obj", text) {
            Err(MeshError::NonFinite {
                line: 3, vertex: 3, ..
            }) => {}
            other => panic!("{other:?}"),
        }
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\n# c\nf 1 2 4\n";
        match prescan("x.obj", text) {
            Err(MeshError::IndexOutOfRange {
                line: 5,
                index: 4,
                count: 3,
                ..
            }) => {}
            other => panic!("{other:?}"),
        }
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n";
        assert_eq!(prescan("x.obj", text).unwrap(), (3, 1));
    }
}
