//! Fast, deterministic text output for the text formats (CSV, Gmsh `.pos` and `.geo`).
//!
//! Numbers are appended to a byte buffer in their shortest round-trip decimal form (floats by
//! the Schubfach-based `zmij`, integers by `itoa`), so a file reads back to the exact values,
//! without going through `fmt` for every number. Files whose items are independent (one
//! fascicle after another) are formatted in parallel, a fixed number of items per chunk, and
//! written chunk by chunk in item order: the bytes never depend on the number of threads, and
//! at most [`CHUNKS_IN_FLIGHT`] chunks are held at once.

use std::io::{self, Write};

use glam::DVec3;
use rayon::prelude::*;

/// A growing text buffer with number formatting.
#[derive(Default)]
pub struct Text {
    /// The text so far.
    pub bytes: Vec<u8>,
}

impl Text {
    /// An empty buffer.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends `s`.
    pub fn str(&mut self, s: &str) -> &mut Self {
        self.bytes.extend_from_slice(s.as_bytes());
        self
    }

    /// Appends `x` in its shortest round-trip form, integers without a fraction as Rust prints
    /// them (`1`, `0.25`, `-2`, `1e-7`, `1e+21`; `NaN`, `inf`, `-inf` for the non-finite).
    pub fn f64(&mut self, x: f64) -> &mut Self {
        let mut b = zmij::Buffer::new();
        let s = b.format(x);
        let s = s.strip_suffix(".0").unwrap_or(s);
        self.bytes.extend_from_slice(s.as_bytes());
        self
    }

    /// Appends `bytes` as they are.
    pub fn raw(&mut self, bytes: &[u8]) -> &mut Self {
        self.bytes.extend_from_slice(bytes);
        self
    }

    /// Appends `n` in decimal.
    pub fn uint(&mut self, n: usize) -> &mut Self {
        let mut b = itoa::Buffer::new();
        self.bytes.extend_from_slice(b.format(n).as_bytes());
        self
    }

    /// Appends the coordinates of `p` separated by `sep`.
    pub fn point(&mut self, p: DVec3, sep: &str) -> &mut Self {
        self.f64(p.x).str(sep).f64(p.y).str(sep).f64(p.z)
    }

    /// Appends `values` separated by commas.
    pub fn f64s(&mut self, values: &[f64]) -> &mut Self {
        for (i, &v) in values.iter().enumerate() {
            if i > 0 {
                self.str(",");
            }
            self.f64(v);
        }
        self
    }

    /// Appends the coordinates of `points`, all separated by commas.
    pub fn points(&mut self, points: &[DVec3]) -> &mut Self {
        for (i, &p) in points.iter().enumerate() {
            if i > 0 {
                self.str(",");
            }
            self.point(p, ",");
        }
        self
    }

    /// Writes the buffer to `w` and empties it.
    pub fn flush_to(&mut self, w: &mut dyn Write) -> io::Result<()> {
        w.write_all(&self.bytes)?;
        self.bytes.clear();
        Ok(())
    }
}

/// Items formatted per parallel chunk.
pub const CHUNK_ITEMS: usize = 64;
/// Chunks formatted before they are written.
pub const CHUNKS_IN_FLIGHT: usize = 64;

/// Writes the text of every item of `items` to `w`, in order: `render(text, index, item)`
/// appends item `index`'s text. Chunks of [`CHUNK_ITEMS`] items are formatted in parallel,
/// so `render` must depend on its item and index only. O(items / threads) time.
pub fn write_items<T, F>(w: &mut dyn Write, items: &[T], render: F) -> io::Result<()>
where
    T: Sync,
    F: Fn(&mut Text, usize, &T) + Sync,
{
    let batch = CHUNK_ITEMS * CHUNKS_IN_FLIGHT;
    // Bytes per item (the first item's, then the slab before's), so that a chunk's buffer
    // rarely grows and copies itself.
    let mut per_item = items.first().map_or(0, |first| {
        let mut probe = Text::new();
        render(&mut probe, 0, first);
        probe.bytes.len()
    });
    for (b, slab) in items.chunks(batch).enumerate() {
        let texts: Vec<Text> = slab
            .par_chunks(CHUNK_ITEMS)
            .enumerate()
            .map(|(c, chunk)| {
                let expected = per_item * chunk.len();
                let mut text = Text {
                    bytes: Vec::with_capacity(expected + expected / 8),
                };
                for (i, item) in chunk.iter().enumerate() {
                    render(&mut text, b * batch + c * CHUNK_ITEMS + i, item);
                }
                text
            })
            .collect();
        for t in &texts {
            w.write_all(&t.bytes)?;
        }
        per_item = texts.iter().map(|t| t.bytes.len()).sum::<usize>() / slab.len();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_back_exactly() {
        let values = [
            0.0,
            -0.0,
            1.0,
            0.1,
            1.0 / 3.0,
            -2.5e-300,
            1.7976931348623157e308,
            123456.789,
            5e-324,
        ];
        for v in values {
            let mut t = Text::new();
            t.f64(v);
            let s = String::from_utf8(t.bytes).unwrap();
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{v} as {s}");
        }
        let mut t = Text::new();
        t.f64(f64::NAN)
            .str(" ")
            .f64(f64::INFINITY)
            .str(" ")
            .uint(1234567);
        t.str(" ").f64(-2.0).str(" ").f64(0.0).str(" ").f64(1e21);
        assert_eq!(
            String::from_utf8(t.bytes).unwrap(),
            "NaN inf 1234567 -2 0 1e+21"
        );
    }

    #[test]
    fn items_are_written_in_order_for_any_thread_count() {
        let items: Vec<usize> = (0..10_000).collect();
        let render = |t: &mut Text, i: usize, &x: &usize| {
            t.uint(i).str(",").f64(x as f64 / 7.0).str("\n");
        };
        let mut reference = Vec::new();
        for (i, x) in items.iter().enumerate() {
            let mut t = Text::new();
            render(&mut t, i, x);
            reference.extend(t.bytes);
        }
        for threads in [1, 2, 5] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut out = Vec::new();
            pool.install(|| write_items(&mut out, &items, render))
                .unwrap();
            assert_eq!(out, reference, "{threads} threads");
        }
    }
}
