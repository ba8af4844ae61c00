//! MRtrix `.tck`: a text header (`mrtrix tracks`, `key: value` lines, `END`), then from the
//! byte offset of its `file: . OFFSET` line, points as float triplets in the header's
//! `datatype` (Float32LE/BE, Float64LE/BE); a NaN triplet ends a tract and an Inf triplet
//! ends the file. Points are in world millimetres. O(n).

use glam::DVec3;

use super::Tracts;
use crate::error::{Error, Result};

/// The header fields fascicle uses.
struct Header {
    offset: usize,
    double: bool,
    big_endian: bool,
    count: Option<usize>,
}

fn parse_header(bytes: &[u8]) -> Result<Header> {
    let end = find(bytes, b"\nEND\n")
        .or_else(|| find(bytes, b"\nEND\r\n"))
        .ok_or_else(|| Error::format(None, "the .tck header has no END line (truncated?)"))?;
    let text = String::from_utf8_lossy(&bytes[..end]);
    let mut lines = text.lines();
    if lines.next().map(str::trim) != Some("mrtrix tracks") {
        return Err(Error::at_line(
            1,
            "not an MRtrix .tck file: expected 'mrtrix tracks'",
        ));
    }
    let (mut offset, mut datatype, mut count) = (None, None, None);
    for (n, line) in lines.enumerate() {
        let Some((key, value)) = line.split_once(':') else {
            continue;
        };
        let value = value.trim();
        match key.trim() {
            "file" => {
                let number = value.strip_prefix('.').map(str::trim).unwrap_or("");
                offset = Some(number.parse::<usize>().map_err(|_| {
                    Error::at_line(
                        n + 2,
                        format!("file: expected '. OFFSET' (data in this file), found '{value}'"),
                    )
                })?);
            }
            "datatype" => datatype = Some(value.to_string()),
            "count" => count = value.parse::<usize>().ok(),
            _ => {}
        }
    }
    let offset =
        offset.ok_or_else(|| Error::format(None, "the .tck header has no 'file:' line"))?;
    let datatype =
        datatype.ok_or_else(|| Error::format(None, "the .tck header has no 'datatype:' line"))?;
    let (double, big_endian) = match datatype.as_str() {
        "Float32LE" => (false, false),
        "Float32BE" => (false, true),
        "Float64LE" => (true, false),
        "Float64BE" => (true, true),
        other => {
            return Err(Error::format(
                None,
                format!(
                    "datatype '{other}': expected Float32LE, Float32BE, Float64LE or Float64BE"
                ),
            ))
        }
    };
    if offset < end || offset > bytes.len() {
        return Err(Error::format(
            None,
            format!(
                "the data offset {offset} lies outside the file ({} bytes)",
                bytes.len()
            ),
        ));
    }
    Ok(Header {
        offset,
        double,
        big_endian,
        count,
    })
}

fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

fn value(bytes: &[u8], h: &Header) -> f64 {
    match (h.double, h.big_endian) {
        (false, false) => f32::from_le_bytes(bytes.try_into().unwrap_or_default()) as f64,
        (false, true) => f32::from_be_bytes(bytes.try_into().unwrap_or_default()) as f64,
        (true, false) => f64::from_le_bytes(bytes.try_into().unwrap_or_default()),
        (true, true) => f64::from_be_bytes(bytes.try_into().unwrap_or_default()),
    }
}

/// Reads a `.tck` file (see the module documentation).
pub fn read_tck(bytes: &[u8]) -> Result<Tracts> {
    let h = parse_header(bytes)?;
    let size = if h.double { 8 } else { 4 };
    let mut tracts = Tracts::default();
    let mut current: Vec<DVec3> = Vec::new();
    let mut finished = false;
    for (k, triplet) in bytes[h.offset..].chunks(3 * size).enumerate() {
        if triplet.len() < 3 * size {
            return Err(Error::at_byte(
                (h.offset + k * 3 * size) as u64,
                "the file ends inside a point (truncated)",
            ));
        }
        let p = DVec3::new(
            value(&triplet[..size], &h),
            value(&triplet[size..2 * size], &h),
            value(&triplet[2 * size..], &h),
        );
        if p.x.is_infinite() && p.y.is_infinite() && p.z.is_infinite() {
            finished = true;
            break;
        }
        if p.x.is_nan() && p.y.is_nan() && p.z.is_nan() {
            tracts.push(&current);
            current.clear();
        } else if !p.is_finite() {
            return Err(Error::at_byte(
                (h.offset + k * 3 * size) as u64,
                format!(
                    "tract {} has a non-finite point ({}, {}, {})",
                    tracts.len() + 1,
                    p.x,
                    p.y,
                    p.z
                ),
            ));
        } else {
            current.push(p);
        }
    }
    if !current.is_empty() || (!finished && h.count.is_some_and(|c| c != tracts.len())) {
        return Err(Error::format(
            None,
            format!(
                "the file ends inside tract {} without the end marker (truncated)",
                tracts.len() + 1
            ),
        ));
    }
    if let Some(count) = h.count.filter(|&c| c != tracts.len()) {
        return Err(Error::format(
            None,
            format!(
                "the header announces {count} tracts but the file holds {}",
                tracts.len()
            ),
        ));
    }
    Ok(tracts)
}

/// The bytes of a `.tck` file of `tracts` (Float32LE): for tests and for writing tracts.
pub fn write_tck(tracts: &Tracts) -> Vec<u8> {
    let mut header = format!(
        "mrtrix tracks\ncount: {:010}\ndatatype: Float32LE\nfile: . ",
        tracts.len()
    );
    let offset = header.len() + 10;
    header.push_str(&format!("{offset}\nEND\n"));
    let mut out = header.into_bytes();
    out.resize(offset, 0);
    let mut put = |p: DVec3| {
        for v in [p.x, p.y, p.z] {
            out.extend_from_slice(&(v as f32).to_le_bytes());
        }
    };
    for t in tracts.iter() {
        t.iter().for_each(|&p| put(p));
        put(DVec3::splat(f64::NAN));
    }
    put(DVec3::splat(f64::INFINITY));
    out
}
