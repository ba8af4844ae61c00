//! Attachment labels of boundary faces, shared by every stage (surface, volume, field, trace).

/// What a boundary face is: part of the origin attachment (potential 1), of the insertion
/// (potential 0), or of the free muscle surface (zero normal flux).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub enum Label {
    #[default]
    Free,
    Origin,
    Insertion,
}

impl Label {
    /// The Gmsh physical-group name fascicle writes for the label.
    pub fn group_name(self) -> &'static str {
        match self {
            Label::Free => "Surface",
            Label::Origin => "Origin",
            Label::Insertion => "Insertion",
        }
    }
}
