//! Gmsh MSH files: writing 4.1 (ASCII and binary), reading 2.2 and 4.1 (ASCII and binary).
//!
//! Follows the file format chapter of the Gmsh reference manual. fascicle writes one volume
//! entity per 3D physical group and one surface entity per 2D group, `$PhysicalNames`,
//! `$Entities`, `$Nodes` (all nodes in the first volume's block) and `$Elements` (tetrahedra,
//! type 4; boundary triangles, type 2). Its groups are Body (3D, tag 1), Origin (2), Insertion
//! (3) and Surface (4), which play the paper's Body / Electrode / Ground.
//!
//! Reading keeps linear tetrahedra and the triangles on physical surfaces; other element types
//! are skipped with a note, and a file without linear tetrahedra is an error saying what is
//! supported. Node and element tags are kept (`node_tags`, `tet_tags`); tets are reordered to
//! positive volume. The boundary is recomputed from the tets; tagged triangles give its faces
//! their group (a tagged triangle not on the boundary is reported), untagged boundary faces
//! join the Surface group. Labels come from group names (Origin/Electrode, Insertion/Ground)
//! and can be chosen again with [`relabel`]. Everything is O(n log n); sizes read from the file
//! are capped by the file's length before anything is allocated.
//!
//! One file per concept: `write.rs` (MSH 4.1), `read.rs` (2.2 and 4.1 into a tet mesh) and
//! `relabel.rs` (attachment labels from physical group names or specs). The parsing itself is
//! [`crate::io::msh`], shared with the surface reader (a file of triangles only is a surface).

mod read;
mod relabel;
mod write;

pub use read::{read_msh, read_msh_file, MshReadReport};
pub use relabel::{label_of_group, relabel};
pub use write::{write_msh, write_msh_file};

pub use crate::io::msh::{MSH_TETRA, MSH_TRIANGLE};

#[cfg(test)]
mod tests;
