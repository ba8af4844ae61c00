//! Painted regions as a surface `fascicle run` reads: the painted surface with one face group
//! per region, and the `group:` specs that select them.

use serde::Serialize;

use super::{region_group, FREE, INSERTION, MAX_ORIGINS};
use crate::error::{Error, Result};
use crate::geom::{triangle, TriMesh};

/// One painted region: its code, face group, face count and area.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaintedRegion {
    pub code: u8,
    pub group: String,
    pub faces: usize,
    pub area: f64,
}

/// The regions of a painting, in code order (origins, then the insertion), with the specs that
/// select them on the painted surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaintedRegions {
    pub regions: Vec<PaintedRegion>,
    /// `group:origin-K`, one per origin region painted.
    pub origin_specs: Vec<String>,
    /// `group:insertion` when the insertion is painted.
    pub insertion_specs: Vec<String>,
}

/// Checks that `regions` holds one valid code per face of `surface`.
fn check_codes(surface: &TriMesh, regions: &[u8]) -> Result<()> {
    if regions.len() != surface.len() {
        return Err(Error::input(format!(
            "the painting has {} face codes but the surface has {} faces (was it painted on \
             another surface?)",
            regions.len(),
            surface.len()
        )));
    }
    if let Some((t, &c)) = regions.iter().enumerate().find(|(_, &c)| c > INSERTION) {
        return Err(Error::input(format!(
            "face {t} has region code {c}; codes are {FREE} (free), 1-{MAX_ORIGINS} (origins) \
             and {INSERTION} (insertion)"
        )));
    }
    Ok(())
}

/// The painted regions of `surface` (one code per face): faces and area per code present.
/// Errors: a code count that is not the face count, an unknown code.
pub fn region_areas(surface: &TriMesh, regions: &[u8]) -> Result<PaintedRegions> {
    check_codes(surface, regions)?;
    let mut faces = [0usize; INSERTION as usize + 1];
    let mut area = [0.0f64; INSERTION as usize + 1];
    for (t, &c) in regions.iter().enumerate() {
        let [a, b, c3] = surface.corners(t);
        faces[c as usize] += 1;
        area[c as usize] += triangle::area(a, b, c3);
    }
    let mut out = PaintedRegions {
        regions: Vec::new(),
        origin_specs: Vec::new(),
        insertion_specs: Vec::new(),
    };
    for code in 1..=INSERTION {
        let Some(group) = region_group(code) else {
            continue;
        };
        if faces[code as usize] == 0 {
            continue;
        }
        let spec = format!("group:{group}");
        if code == INSERTION {
            out.insertion_specs.push(spec);
        } else {
            out.origin_specs.push(spec);
        }
        out.regions.push(PaintedRegion {
            code,
            group,
            faces: faces[code as usize],
            area: area[code as usize],
        });
    }
    Ok(out)
}

/// `surface` with its faces regrouped by painted region: free faces in the unnamed group,
/// the others in `origin-1`, ..., `insertion` (vertices and face order kept, so a run on it
/// meshes the same surface), with its regions ([`region_areas`]). Errors: codes that do not
/// fit the surface, and a painting without an origin or without the insertion (a run needs
/// both).
pub fn painted_surface(surface: &TriMesh, regions: &[u8]) -> Result<(TriMesh, PaintedRegions)> {
    let painted = region_areas(surface, regions)?;
    if painted.origin_specs.is_empty() || painted.insertion_specs.is_empty() {
        return Err(Error::input(format!(
            "paint at least one origin region and the insertion before saving (painted: {})",
            if painted.regions.is_empty() {
                "nothing".to_string()
            } else {
                painted
                    .regions
                    .iter()
                    .map(|r| r.group.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        )));
    }
    let mut out = TriMesh::new(surface.vertices.clone(), surface.triangles.clone());
    let mut group_of_code = [0u32; INSERTION as usize + 1];
    for r in &painted.regions {
        group_of_code[r.code as usize] = out.group_index_or_insert(&r.group);
    }
    out.face_groups = regions.iter().map(|&c| group_of_code[c as usize]).collect();
    Ok((out, painted))
}
