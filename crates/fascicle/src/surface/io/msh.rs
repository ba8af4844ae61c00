//! Gmsh MSH surfaces: a file of triangles (element type 2), MSH 2.2 or 4.1, ASCII or binary,
//! parsed by [`crate::io::msh`] (the parser the volume reader uses).
//!
//! The triangles' physical surfaces become face groups, named by `$PhysicalNames` or
//! `physical_N` (N the physical tag) when unnamed, so `--origin group:NAME` chooses them;
//! triangles on no physical surface are in the unnamed group. A triangle written once per
//! physical group it belongs to (MSH 2.2 repeats the element) is kept once, in its first group.
//! Points and lines (types 15, 1) and other element types are ignored; only the nodes the
//! triangles use become vertices, in the file's node order. A file with tetrahedra is a volume
//! mesh and is refused with what to do instead (`fascicle solve` reads it). O(n log n).

use std::collections::HashMap;

use super::finish_mesh;
use crate::error::{Error, Result};
use crate::io::msh::{parse, NodeIndex};
use crate::options::OptionName;
use crate::surface::{TriMesh, UNNAMED_GROUP};

/// The name of the face group of physical surface `tag` when `$PhysicalNames` has none.
pub fn unnamed_physical_group(tag: i32) -> String {
    format!("physical_{tag}")
}

/// Reads an MSH file of triangles as a surface (see the module documentation).
pub fn read_msh_surface(bytes: &[u8]) -> Result<TriMesh> {
    let raw = parse(bytes)?;
    if !raw.tets.is_empty() {
        return Err(Error::format(
            None,
            format!(
                "this Gmsh MSH file is a volume mesh ({} tetrahedra, {} triangles), not a \
                 surface: solve it as it is (`fascicle solve FILE.msh` with {} group:NAME and \
                 {} group:NAME), or save its surface alone from Gmsh (mesh in 2D, `gmsh -2`, or \
                 export the physical surfaces only) to give it to `run`",
                raw.tets.len(),
                raw.triangles.len(),
                OptionName::Origin,
                OptionName::Insertion
            ),
        ));
    }
    if raw.triangles.is_empty() {
        let skipped: Vec<String> = raw
            .skipped
            .iter()
            .map(|(kind, count)| format!("{count} of type {kind}"))
            .collect();
        let elements = if skipped.is_empty() {
            "no elements".to_string()
        } else {
            format!("elements {}", skipped.join(", "))
        };
        return Err(Error::format(
            None,
            format!(
                "no triangles: the Gmsh MSH file holds {} nodes and {elements}; fascicle reads \
                 a surface of linear triangles (element type 2; in Gmsh: Mesh.ElementOrder = 1, \
                 then mesh in 2D)",
                raw.nodes.len()
            ),
        ));
    }
    let nodes = NodeIndex::new(&raw.node_tags)?;
    // Nodes the triangles use, numbered in the file's node order.
    let mut corners = Vec::with_capacity(raw.triangles.len());
    let mut used = vec![false; raw.nodes.len()];
    for e in &raw.triangles {
        let mut t = [0u32; 3];
        for (k, &n) in e.nodes[..3].iter().enumerate() {
            t[k] = nodes.index(n, e.tag)?;
            used[t[k] as usize] = true;
        }
        corners.push(t);
    }
    let mut new_index = vec![u32::MAX; raw.nodes.len()];
    let mut vertices = Vec::new();
    for (i, p) in raw.nodes.iter().enumerate() {
        if used[i] {
            new_index[i] = vertices.len() as u32;
            vertices.push(*p);
        }
    }
    let name_of = |tag: i32| -> String {
        raw.names
            .iter()
            .find(|(dim, t, _)| *dim == 2 && *t == tag)
            .map(|(_, _, n)| n.clone())
            .unwrap_or_else(|| unnamed_physical_group(tag))
    };
    let mut mesh = TriMesh::new(vertices, Vec::with_capacity(corners.len()));
    mesh.face_groups.clear();
    let mut group_of_tag: HashMap<i32, u32> = HashMap::new();
    // The group of each triangle seen, by its rotation-normalised corners.
    let mut seen: HashMap<[u32; 3], i32> = HashMap::with_capacity(corners.len());
    for (e, t) in raw.triangles.iter().zip(&corners) {
        let t = t.map(|i| new_index[i as usize]);
        let r = t
            .iter()
            .enumerate()
            .min_by_key(|(_, &v)| v)
            .map_or(0, |x| x.0);
        let key = [t[r], t[(r + 1) % 3], t[(r + 2) % 3]];
        match seen.get(&key) {
            Some(&physical) if physical != e.physical => continue,
            _ => {
                seen.insert(key, e.physical);
            }
        }
        let group = if e.physical == 0 {
            0
        } else {
            *group_of_tag.entry(e.physical).or_insert_with(|| {
                let name = name_of(e.physical);
                mesh.group_index_or_insert(&name)
            })
        };
        mesh.triangles.push(t);
        mesh.face_groups.push(group);
    }
    debug_assert_eq!(mesh.groups[0], UNNAMED_GROUP);
    finish_mesh(mesh, true)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit tetrahedron's surface in MSH 2.2: faces 1-2 on "Origin" (tag 5), face 3 on
    /// physical 7 (unnamed), face 4 on none; a point and a line element besides.
    const TET_SURFACE_22: &str = "$MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
2
2 5 \"Origin\"
1 9 \"Edge\"
$EndPhysicalNames
$Nodes
5
1 0 0 0
2 1 0 0
3 0 1 0
4 0 0 1
9 7 7 7
$EndNodes
$Elements
6
1 15 2 0 1 1
2 1 2 9 1 1 2
3 2 2 5 1 1 3 2
4 2 2 5 1 1 2 4
5 2 2 7 2 1 4 3
6 2 2 0 3 2 3 4
$EndElements
";

    /// The same surface in MSH 4.1: entity 1 on "Origin" (tag 5), entity 2 on physical 7
    /// (unnamed), entity 3 on none.
    const TET_SURFACE_41: &str = "$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
1
2 5 \"Origin\"
$EndPhysicalNames
$Entities
0 0 3 0
1 0 0 0 1 1 1 1 5 0
2 0 0 0 1 1 1 1 7 0
3 0 0 0 1 1 1 0 0
$EndEntities
$Nodes
1 4 1 4
2 1 0 4
1
2
3
4
0 0 0
1 0 0
0 1 0
0 0 1
$EndNodes
$Elements
3 4 1 4
2 1 2 2
1 1 3 2
2 1 2 4
2 2 2 1
3 1 4 3
2 3 2 1
4 2 3 4
$EndElements
";

    fn check_tet_surface(m: &TriMesh) {
        assert_eq!(m.vertices.len(), 4, "the unused node is dropped");
        assert_eq!(m.len(), 4);
        let names: Vec<&str> = m
            .face_groups
            .iter()
            .map(|&g| m.groups[g as usize].as_str())
            .collect();
        assert_eq!(names, ["Origin", "Origin", "physical_7", UNNAMED_GROUP]);
        let e = crate::surface::topology::EdgeMap::new(&m.triangles).counts();
        assert_eq!((e.boundary, e.non_manifold, e.inconsistent), (0, 0, 0));
        assert!(m.signed_volume() > 0.0);
    }

    #[test]
    fn msh22_triangles_read_with_named_and_unnamed_physical_groups() {
        check_tet_surface(&read_msh_surface(TET_SURFACE_22.as_bytes()).unwrap());
    }

    #[test]
    fn msh41_triangles_read_with_named_and_unnamed_physical_groups() {
        check_tet_surface(&read_msh_surface(TET_SURFACE_41.as_bytes()).unwrap());
    }

    #[test]
    fn a_triangle_in_two_physical_groups_is_kept_once() {
        let text = TET_SURFACE_22
            .replace("6\n1 15", "7\n1 15")
            .replace("$EndElements", "7 2 2 8 1 2 4 1\n$EndElements");
        let m = read_msh_surface(text.as_bytes()).unwrap();
        assert_eq!(m.len(), 4);
        assert!(m.group_index("physical_8").is_none());
    }

    #[test]
    fn a_file_with_tetrahedra_is_refused_as_a_volume_mesh() {
        let text = TET_SURFACE_22
            .replace("6\n1 15", "7\n1 15")
            .replace("$EndElements", "7 4 2 1 1 1 2 3 4\n$EndElements");
        let e = read_msh_surface(text.as_bytes()).unwrap_err().to_string();
        assert!(
            e.contains("volume mesh") && e.contains("fascicle solve"),
            "{e}"
        );
    }

    #[test]
    fn a_file_without_triangles_says_what_it_holds() {
        let text = TET_SURFACE_22.replace("6\n1 15", "2\n1 15").replace(
            "3 2 2 5 1 1 3 2\n4 2 2 5 1 1 2 4\n5 2 2 7 2 1 4 3\n6 2 2 0 3 2 3 4\n",
            "",
        );
        let e = read_msh_surface(text.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("no triangles") && e.contains("type 15"), "{e}");
    }

    #[test]
    fn truncated_and_garbage_files_are_errors_not_panics() {
        for text in [TET_SURFACE_22, TET_SURFACE_41] {
            for cut in 0..text.len() {
                let _ = read_msh_surface(&text.as_bytes()[..cut]);
            }
            let half = &text[..text.len() / 2];
            assert!(read_msh_surface(half.as_bytes()).is_err());
        }
        let e = read_msh_surface(b"$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\nmany\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 5") && e.contains("number of nodes"), "{e}");
        let e = read_msh_surface(TET_SURFACE_22.replace("1 1 2 4", "1 1 2 44").as_bytes())
            .unwrap_err()
            .to_string();
        assert!(e.contains("node 44"), "{e}");
        let mut bytes = TET_SURFACE_41.as_bytes().to_vec();
        for (i, b) in bytes.iter_mut().enumerate().skip(60) {
            *b = (i as u8).wrapping_mul(37);
        }
        assert!(read_msh_surface(&bytes).is_err());
    }
}
