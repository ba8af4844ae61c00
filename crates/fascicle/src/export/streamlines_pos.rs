//! `streamlines.pos`: the fascicles as a Gmsh post-processing view, one scalar line (`SL`)
//! per polyline segment carrying the potential at its ends, as Gmsh's own streamline plugin
//! shows them. O(points).

use std::io::{self, Write};
use std::path::Path;

use super::pos::{view_header, VIEW_FOOTER};
use crate::error::Result;
use crate::io::text::{write_items, Text};
use crate::io::write_atomic;
use crate::trace::Fascicles;

/// Writes the view `streamlines` of `fascicles` (see the module documentation), fascicles
/// formatted in parallel and written in order ([`write_items`]). Every point and value is
/// formatted once, though each inner one ends a segment and starts the next: the text of
/// [`element_text`](super::pos::element_text)'s `SL` elements, at half the formatting.
pub fn write_streamlines_pos(w: &mut dyn Write, fascicles: &Fascicles) -> io::Result<()> {
    w.write_all(view_header("streamlines").as_bytes())?;
    write_items(w, &fascicles.lines, |t, _, l| {
        let n = l.points.len().min(l.potential.len());
        let mut numbers = Text::new();
        let mut ends = Vec::with_capacity(2 * n + 1);
        ends.push(0);
        for i in 0..n {
            numbers.point(l.points[i], ",");
            ends.push(numbers.bytes.len());
            numbers.f64(l.potential[i]);
            ends.push(numbers.bytes.len());
        }
        let point = |i: usize| &numbers.bytes[ends[2 * i]..ends[2 * i + 1]];
        let value = |i: usize| &numbers.bytes[ends[2 * i + 1]..ends[2 * i + 2]];
        for i in 1..n {
            t.str("SL(").raw(point(i - 1)).str(",").raw(point(i));
            t.str("){")
                .raw(value(i - 1))
                .str(",")
                .raw(value(i))
                .str("};\n");
        }
    })?;
    w.write_all(VIEW_FOOTER.as_bytes())
}

/// Writes `streamlines.pos` to `path` atomically.
pub fn write_streamlines_pos_file(path: &Path, fascicles: &Fascicles) -> Result<()> {
    write_atomic(path, |w| write_streamlines_pos(w, fascicles))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::streamlines_geo::tests::sample;

    #[test]
    fn each_segment_is_the_text_of_its_scalar_line_element() {
        use crate::export::pos::{element_text, PosElement};
        let f = sample();
        let mut out = Vec::new();
        write_streamlines_pos(&mut out, &f).unwrap();
        let mut expected = Text::new();
        expected.str(&view_header("streamlines"));
        for l in &f.lines {
            for (p, u) in l.points.windows(2).zip(l.potential.windows(2)) {
                let e = PosElement::ScalarLine {
                    ends: [p[0], p[1]],
                    values: [u[0], u[1]],
                };
                element_text(&mut expected, &e);
            }
        }
        expected.str(VIEW_FOOTER);
        assert_eq!(out, expected.bytes);
    }

    #[test]
    fn view_has_one_scalar_line_per_segment() {
        let f = sample();
        let mut out = Vec::new();
        write_streamlines_pos(&mut out, &f).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "View \"streamlines\" {");
        assert_eq!(*lines.last().unwrap(), "};");
        let segments: usize = f
            .lines
            .iter()
            .map(|l| l.points.len().saturating_sub(1))
            .sum();
        let sl: Vec<&&str> = lines.iter().filter(|l| l.starts_with("SL(")).collect();
        assert_eq!(sl.len(), segments);
        for l in sl {
            let coords = &l[3..l.find(')').unwrap()];
            let values = &l[l.find('{').unwrap() + 1..l.find('}').unwrap()];
            assert_eq!(
                coords
                    .split(',')
                    .map(|x| x.parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
                    .len(),
                6
            );
            assert_eq!(
                values
                    .split(',')
                    .map(|x| x.parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
                    .len(),
                2
            );
        }
    }
}
