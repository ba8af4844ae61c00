//! `fascicles.csv`: one row per fascicle point, `fascicle,point,x,y,z,potential,arc_length`,
//! both indices 0-based, numbers in their shortest exact decimal form. O(points).

use std::io::{self, Write};
use std::path::Path;

use crate::error::Result;
use crate::io::text::write_items;
use crate::io::write_atomic;
use crate::trace::Fascicles;

/// The header row.
pub const CSV_HEADER: &str = "fascicle,point,x,y,z,potential,arc_length";

/// Writes the rows of `fascicles` under [`CSV_HEADER`] (fascicles formatted in parallel,
/// written in order: [`write_items`]).
pub fn write_fascicles_csv(w: &mut dyn Write, fascicles: &Fascicles) -> io::Result<()> {
    writeln!(w, "{CSV_HEADER}")?;
    write_items(w, &fascicles.lines, |t, k, l| {
        for (i, p) in l.points.iter().enumerate() {
            let u = l.potential.get(i).copied().unwrap_or(f64::NAN);
            let s = l.arc_length.get(i).copied().unwrap_or(f64::NAN);
            t.uint(k).str(",").uint(i).str(",").point(*p, ",");
            t.str(",").f64(u).str(",").f64(s).str("\n");
        }
    })
}

/// Writes `fascicles.csv` to `path` atomically.
pub fn write_fascicles_csv_file(path: &Path, fascicles: &Fascicles) -> Result<()> {
    write_atomic(path, |w| write_fascicles_csv(w, fascicles))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::streamlines_geo::tests::sample;

    #[test]
    fn csv_has_a_row_per_point_with_parseable_numbers() {
        let f = sample();
        let mut out = Vec::new();
        write_fascicles_csv(&mut out, &f).unwrap();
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
                assert_eq!(r.len(), 7);
                assert_eq!((r[0], r[1]), (k as f64, j as f64));
                assert_eq!([r[2], r[3], r[4]], p.to_array());
                assert_eq!((r[5], r[6]), (l.potential[j], l.arc_length[j]));
                i += 1;
            }
        }
    }
}
