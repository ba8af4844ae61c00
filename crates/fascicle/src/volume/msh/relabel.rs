//! Attachment labels of a read mesh: from its physical group names (Origin/Electrode,
//! Insertion/Ground), or chosen again from `group:NAME` / `group:NUMBER` specs.

use crate::error::{Error, Result};
use crate::geom::Label;
use crate::surface::AttachmentSpec;
use crate::volume::TetMesh;

/// The label a group name implies: Origin/Electrode, Insertion/Ground, else Free.
pub fn label_of_group(name: &str) -> Label {
    let n = name.trim().to_ascii_lowercase();
    match n.as_str() {
        "origin" | "electrode" => Label::Origin,
        "insertion" | "ground" => Label::Insertion,
        _ => Label::Free,
    }
}

/// Relabels the boundary faces of a read mesh from `group:NAME` or `group:NUMBER` specs (a
/// number matches a physical tag of dimension 2; `auto` keeps the name rule). Faces of the
/// chosen groups become Origin / Insertion, the rest Free.
pub fn relabel(
    mesh: &mut TetMesh,
    origin: &[AttachmentSpec],
    insertion: &[AttachmentSpec],
) -> Result<()> {
    let names = || -> String {
        mesh.groups
            .iter()
            .filter(|g| g.dim == 2)
            .map(|g| format!("{} ({})", g.name, g.tag))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let resolve = |side: &str, specs: &[AttachmentSpec], want: Label| -> Result<Vec<bool>> {
        let mut chosen = vec![false; mesh.groups.len()];
        let specs: Vec<AttachmentSpec> = if specs.is_empty() {
            vec![AttachmentSpec::Auto]
        } else {
            specs.to_vec()
        };
        for spec in &specs {
            let matched: Vec<usize> = match spec {
                AttachmentSpec::Auto => (0..mesh.groups.len())
                    .filter(|&g| {
                        mesh.groups[g].dim == 2 && label_of_group(&mesh.groups[g].name) == want
                    })
                    .collect(),
                AttachmentSpec::Group(name) => (0..mesh.groups.len())
                    .filter(|&g| {
                        let gr = &mesh.groups[g];
                        gr.dim == 2
                            && (gr.name.eq_ignore_ascii_case(name)
                                || name.parse::<i32>().ok() == Some(gr.tag))
                    })
                    .collect(),
                other => {
                    return Err(Error::input(format!(
                        "{side} spec '{other}': a mesh read from a file takes group:NAME or \
                         group:NUMBER attachments; its surface groups: {}",
                        names()
                    )))
                }
            };
            let faces: usize = mesh
                .face_group
                .iter()
                .filter(|&&g| matched.contains(&(g as usize)))
                .count();
            if faces == 0 {
                return Err(Error::input(format!(
                    "{side} spec '{spec}' matched no boundary faces; surface groups in the \
                     mesh: {}",
                    names()
                )));
            }
            for g in matched {
                chosen[g] = true;
            }
        }
        Ok(chosen)
    };
    let o = resolve("origin", origin, Label::Origin)?;
    let i = resolve("insertion", insertion, Label::Insertion)?;
    if let Some(g) = (0..o.len()).find(|&g| o[g] && i[g]) {
        return Err(Error::input(format!(
            "group '{}' was chosen as both origin and insertion",
            mesh.groups[g].name
        )));
    }
    mesh.face_label = mesh
        .face_group
        .iter()
        .map(|&g| {
            if o[g as usize] {
                Label::Origin
            } else if i[g as usize] {
                Label::Insertion
            } else {
                Label::Free
            }
        })
        .collect();
    Ok(())
}
