//! `fascicles.csv`: one row per fascicle point,
//! `fascicle,point,x,y,z,potential,arc_length,muscle_arc_length`, both indices 0-based,
//! numbers in their shortest exact decimal form. `muscle_arc_length` is the length from the
//! first point inside the belly ([`crate::trace::tendon::muscle_arc_length`]): at a line's
//! last point, its muscle length; equal to `arc_length` when no belly is given (the tets were
//! not classified). O(points).

use std::io::{self, Write};
use std::path::Path;

use crate::error::Result;
use crate::io::text::write_items;
use crate::io::write_atomic;
use crate::trace::tendon::Belly;
use crate::trace::Fascicles;

/// The header row.
pub const CSV_HEADER: &str = "fascicle,point,x,y,z,potential,arc_length,muscle_arc_length";

/// Writes the rows of `fascicles` under [`CSV_HEADER`] (fascicles formatted in parallel,
/// written in order: [`write_items`]), the muscle length measured as `belly` does when given.
pub fn write_fascicles_csv(
    w: &mut dyn Write,
    fascicles: &Fascicles,
    belly: Option<&Belly>,
) -> io::Result<()> {
    writeln!(w, "{CSV_HEADER}")?;
    write_items(w, &fascicles.lines, |t, k, l| {
        let muscle = belly.map(|b| b.muscle_arc_length(k, l));
        for (i, p) in l.points.iter().enumerate() {
            let u = l.potential.get(i).copied().unwrap_or(f64::NAN);
            let s = l.arc_length.get(i).copied().unwrap_or(f64::NAN);
            let m = muscle
                .as_ref()
                .map_or(s, |m| m.get(i).copied().unwrap_or(f64::NAN));
            t.uint(k).str(",").uint(i).str(",").point(*p, ",");
            t.str(",").f64(u).str(",").f64(s).str(",").f64(m).str("\n");
        }
    })
}

/// Writes `fascicles.csv` to `path` atomically (see [`write_fascicles_csv`]).
pub fn write_fascicles_csv_file(
    path: &Path,
    fascicles: &Fascicles,
    belly: Option<&Belly>,
) -> Result<()> {
    write_atomic(path, |w| write_fascicles_csv(w, fascicles, belly))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::streamlines_geo::tests::sample;

    #[test]
    fn csv_has_a_row_per_point_with_parseable_numbers() {
        let f = sample();
        let mut out = Vec::new();
        write_fascicles_csv(&mut out, &f, None).unwrap();
        let text = String::from_utf8(out).unwrap();
        let mut rows = text.lines();
        assert_eq!(rows.next(), Some(CSV_HEADER));
        let rows: Vec<Vec<f64>> = rows
            .map(|r| r.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(
            rows.len(),
            f.lines.iter().map(|l| l.points.len()).sum::<usize>()
        );
        let mut i = 0;
        for (k, l) in f.lines.iter().enumerate() {
            for (j, p) in l.points.iter().enumerate() {
                let r = &rows[i];
                assert_eq!(r.len(), 8);
                assert_eq!((r[0], r[1]), (k as f64, j as f64));
                assert_eq!([r[2], r[3], r[4]], p.to_array());
                assert_eq!((r[5], r[6]), (l.potential[j], l.arc_length[j]));
                assert_eq!(r[7], r[6], "no belly: all muscle");
                i += 1;
            }
        }
    }

    #[test]
    fn muscle_arc_length_counts_only_the_belly() {
        use crate::trace::tendon::muscle_arc_length;
        // A straight line from potential 1 down to 0 over 10 mm, the belly 0.2-0.7.
        let points: Vec<glam::DVec3> = (0..=10)
            .map(|i| glam::DVec3::new(0.0, 0.0, i as f64))
            .collect();
        let potential: Vec<f64> = (0..=10).map(|i| 1.0 - i as f64 / 10.0).collect();
        let arc = muscle_arc_length(&points, &potential, [0.2, 0.7]);
        assert_eq!(arc.len(), 11);
        assert!((arc[10] - 5.0).abs() < 1e-12, "{arc:?}");
        assert!(arc[3].abs() < 1e-12 && (arc[5] - 2.0).abs() < 1e-12);
        let m = crate::trace::tendon::muscle_length(&points, &potential, [0.2, 0.7]);
        assert_eq!(m, arc[10]);
    }
}
