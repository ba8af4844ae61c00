//! Attachment labels of boundary faces.

pub use crate::geom::Label;

/// A closed surface whose every triangle carries a [`Label`]: the input of the mesher.
#[derive(Debug, Clone, Default)]
pub struct LabelledSurface {
    pub mesh: super::TriMesh,
    /// One label per triangle of `mesh`.
    pub labels: Vec<Label>,
}

impl LabelledSurface {
    /// Number of triangles with label `l`.
    pub fn count(&self, l: Label) -> usize {
        self.labels.iter().filter(|&&x| x == l).count()
    }
}
