//! Gmsh post-processing views (`.pos`, the "parsed" format): what Gmsh's `View "name" {...};`
//! files contain, opened by `gmsh file.pos` or merged over a mesh.
//!
//! Elements carry their coordinates inline, so a view stands alone. Numbers are written in
//! their shortest round-trip form ([`crate::io::text`]): deterministic and exact.

use std::io::{self, Write};

use glam::DVec3;

use crate::io::text::Text;

/// One element of a view.
#[derive(Debug, Clone, PartialEq)]
pub enum PosElement {
    /// Scalar point (`SP`).
    ScalarPoint { at: DVec3, value: f64 },
    /// Vector point (`VP`).
    VectorPoint { at: DVec3, value: DVec3 },
    /// Scalar line (`SL`): two ends and a value at each.
    ScalarLine { ends: [DVec3; 2], values: [f64; 2] },
    /// Vector line (`VL`).
    VectorLine {
        ends: [DVec3; 2],
        values: [DVec3; 2],
    },
    /// Scalar triangle (`ST`).
    ScalarTriangle {
        corners: [DVec3; 3],
        values: [f64; 3],
    },
    /// Scalar tetrahedron (`SS`).
    ScalarTet {
        corners: [DVec3; 4],
        values: [f64; 4],
    },
}

/// Appends one element line, e.g. `SL(0.0,0.0,0.0,1.0,0.0,0.0){1.0,0.0};`.
pub fn element_text(t: &mut Text, e: &PosElement) {
    match e {
        PosElement::ScalarPoint { at, value } => {
            t.str("SP(").points(&[*at]).str("){").f64s(&[*value]);
        }
        PosElement::VectorPoint { at, value } => {
            t.str("VP(").points(&[*at]).str("){").points(&[*value]);
        }
        PosElement::ScalarLine { ends, values } => {
            t.str("SL(").points(ends).str("){").f64s(values);
        }
        PosElement::VectorLine { ends, values } => {
            t.str("VL(").points(ends).str("){").points(values);
        }
        PosElement::ScalarTriangle { corners, values } => {
            t.str("ST(").points(corners).str("){").f64s(values);
        }
        PosElement::ScalarTet { corners, values } => {
            t.str("SS(").points(corners).str("){").f64s(values);
        }
    }
    t.str("};\n");
}

/// Writes one element line ([`element_text`]).
pub fn write_element(w: &mut dyn Write, e: &PosElement) -> io::Result<()> {
    let mut t = Text::new();
    element_text(&mut t, e);
    t.flush_to(w)
}

/// The first line of a view named `name` (quotes and newlines dropped from the name).
pub fn view_header(name: &str) -> String {
    let safe: String = name.chars().filter(|c| *c != '"' && *c != '\n').collect();
    format!("View \"{safe}\" {{\n")
}

/// The last line of a view.
pub const VIEW_FOOTER: &str = "};\n";

/// Bytes buffered before a sequential view is written out.
const FLUSH_BYTES: usize = 1 << 20;

/// Writes a whole view named `name` from its elements.
pub fn write_view<I>(w: &mut dyn Write, name: &str, elements: I) -> io::Result<()>
where
    I: IntoIterator<Item = PosElement>,
{
    let mut t = Text::new();
    t.str(&view_header(name));
    for e in elements {
        element_text(&mut t, &e);
        if t.bytes.len() >= FLUSH_BYTES {
            t.flush_to(w)?;
        }
    }
    t.str(VIEW_FOOTER);
    t.flush_to(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn view_text_matches_gmsh_syntax() {
        let mut out = Vec::new();
        write_view(
            &mut out,
            "u \"x\"",
            [
                PosElement::ScalarLine {
                    ends: [DVec3::ZERO, DVec3::new(1.0, 0.5, -2.0)],
                    values: [1.0, 0.25],
                },
                PosElement::ScalarTet {
                    corners: [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
                    values: [0.0, 1.0, 0.5, 0.1],
                },
            ],
        )
        .unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(
            text,
            "View \"u x\" {\nSL(0,0,0,1,0.5,-2){1,0.25};\nSS(0,0,0,1,0,0,0,1,0,0,0,1){0,1,0.5,0.1};\n};\n"
        );
    }
}
