//! glTF 2.0 binary (`fibers.glb`): the muscle surface as a semi-transparent mesh and the
//! fascicles as coloured lines, for any 3D viewer or Blender.
//!
//! Layout (glTF 2.0 specification, Khronos 2021): node 0 `surface` (triangles with POSITION,
//! NORMAL and indices; material `muscle`, alphaMode BLEND, doubleSided), node 1 `fascicles`
//! (one LINES primitive over every polyline segment, POSITION and COLOR_0 from the value
//! through the viridis colormap, converted to linear RGB as COLOR_0 requires). Every accessor
//! carries min/max bounds computed from the stored f32/u32 values. The GLB container is a
//! 12-byte header and a JSON and a BIN chunk, each padded to 4 bytes (spaces and zeros).
//! The JSON keys are sorted (serde_json's map), so the bytes are deterministic.

use std::path::Path;

use glam::DVec3;
use serde_json::{json, Value};

use crate::error::{Error, Result};
use crate::io::write_bytes_atomic;
use crate::render::colormap::ColorScale;
use crate::surface::TriMesh;
use crate::trace::Fascicles;

/// GLB magic `glTF`.
pub const GLB_MAGIC: u32 = 0x4654_6C67;
/// Chunk type of the JSON chunk.
pub const CHUNK_JSON: u32 = 0x4E4F_534A;
/// Chunk type of the binary chunk.
pub const CHUNK_BIN: u32 = 0x004E_4942;

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;
const MODE_LINES: u32 = 1;
const MODE_TRIANGLES: u32 = 4;

/// What goes into the GLB.
#[derive(Debug, Clone)]
pub struct GltfScene<'a> {
    pub surface: Option<&'a TriMesh>,
    pub fascicles: &'a Fascicles,
    /// Per fascicle point values for the colours (default: the potential), one slice per line.
    pub values: Option<&'a [Vec<f64>]>,
    /// Base colour and alpha of the surface (sRGB, 0..1).
    pub surface_rgba: [f32; 4],
}

impl<'a> GltfScene<'a> {
    /// A scene with a light, 30 % opaque surface coloured by the potential.
    pub fn new(surface: Option<&'a TriMesh>, fascicles: &'a Fascicles) -> Self {
        GltfScene {
            surface,
            fascicles,
            values: None,
            surface_rgba: [0.85, 0.72, 0.68, 0.3],
        }
    }
}

/// The GLB bytes of `scene`.
///
/// Errors: a value slice whose length differs from its line, or more than 2³² vertices.
pub fn glb_bytes(scene: &GltfScene) -> Result<Vec<u8>> {
    let mut b = Builder::default();
    let mut nodes = Vec::new();
    let mut meshes = Vec::new();
    if let Some(s) = scene.surface.filter(|s| !s.is_empty()) {
        let positions: Vec<[f32; 3]> = s.vertices.iter().map(|p| to_f32(*p)).collect();
        let normals: Vec<[f32; 3]> = vertex_normals(s).into_iter().map(to_f32).collect();
        let indices: Vec<u32> = s.triangles.iter().flatten().copied().collect();
        let pos = b.vec3(&positions);
        let nor = b.vec3(&normals);
        let idx = b.indices(&indices);
        meshes.push(json!({
            "name": "surface",
            "primitives": [{
                "attributes": {"POSITION": pos, "NORMAL": nor},
                "indices": idx,
                "material": 0,
                "mode": MODE_TRIANGLES,
            }],
        }));
        nodes.push(json!({"name": "surface", "mesh": meshes.len() - 1}));
    }
    let lines = &scene.fascicles.lines;
    if let Some(values) = scene.values {
        if values.len() != lines.len() {
            return Err(Error::input(format!(
                "{} value lists for {} fascicles",
                values.len(),
                lines.len()
            )));
        }
        if let Some(k) = (0..lines.len()).find(|&k| values[k].len() != lines[k].points.len()) {
            return Err(Error::input(format!(
                "fascicle {k}: {} values for {} points",
                values[k].len(),
                lines[k].points.len()
            )));
        }
    }
    let value_of = |k: usize, i: usize| match scene.values {
        Some(v) => v[k][i],
        None => lines[k].potential.get(i).copied().unwrap_or(f64::NAN),
    };
    let scale = ColorScale::spanning(
        (0..lines.len())
            .flat_map(|k| (0..lines[k].points.len()).map(move |i| (k, i)))
            .map(|(k, i)| value_of(k, i)),
    );
    let mut positions = Vec::new();
    let mut colors = Vec::new();
    let mut indices = Vec::new();
    for (k, l) in lines.iter().enumerate() {
        if l.points.len() < 2 || l.points.iter().any(|p| !p.is_finite()) {
            continue;
        }
        let base = u32::try_from(positions.len())
            .map_err(|_| Error::Limit("too many fascicle points for one glTF buffer".into()))?;
        for (i, p) in l.points.iter().enumerate() {
            positions.push(to_f32(*p));
            colors.push(srgb_to_linear(scale.color(value_of(k, i))));
        }
        for i in 0..l.points.len() as u32 - 1 {
            indices.extend_from_slice(&[base + i, base + i + 1]);
        }
    }
    if !indices.is_empty() {
        let pos = b.vec3(&positions);
        let col = b.vec3(&colors);
        let idx = b.indices(&indices);
        meshes.push(json!({
            "name": "fascicles",
            "primitives": [{
                "attributes": {"POSITION": pos, "COLOR_0": col},
                "indices": idx,
                "material": 1,
                "mode": MODE_LINES,
            }],
        }));
        nodes.push(json!({"name": "fascicles", "mesh": meshes.len() - 1}));
    }
    let [r, g, bl, a] = scene.surface_rgba.map(|x| x.clamp(0.0, 1.0));
    let rgb = srgb_to_linear([r, g, bl].map(|x| (x * 255.0).round() as u8));
    let scene_nodes: Vec<usize> = (0..nodes.len()).collect();
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": format!("fascicle {}", crate::VERSION)},
        "scene": 0,
        "scenes": [if scene_nodes.is_empty() { json!({}) } else { json!({"nodes": scene_nodes}) }],
        "materials": [
            {
                "name": "muscle",
                "alphaMode": "BLEND",
                "doubleSided": true,
                "pbrMetallicRoughness": {
                    "baseColorFactor": [rgb[0], rgb[1], rgb[2], a],
                    "metallicFactor": 0.0,
                    "roughnessFactor": 0.8,
                },
            },
            {
                "name": "fascicles",
                "pbrMetallicRoughness": {
                    "baseColorFactor": [1.0, 1.0, 1.0, 1.0],
                    "metallicFactor": 0.0,
                    "roughnessFactor": 1.0,
                },
            },
        ],
    });
    // glTF arrays, when present, hold at least one item.
    if !nodes.is_empty() {
        doc["nodes"] = Value::from(nodes);
        doc["meshes"] = Value::from(meshes);
        doc["accessors"] = Value::from(std::mem::take(&mut b.accessors));
        doc["bufferViews"] = Value::from(std::mem::take(&mut b.views));
        doc["buffers"] = json!([{"byteLength": b.bin.len()}]);
    }
    let json = serde_json::to_vec(&doc).map_err(|e| Error::input(format!("glTF JSON: {e}")))?;
    Ok(container(json, b.bin))
}

/// Writes [`glb_bytes`] atomically to `path`.
pub fn write_glb(path: &Path, scene: &GltfScene) -> Result<()> {
    let bytes = glb_bytes(scene).map_err(|e| e.with_path(path))?;
    write_bytes_atomic(path, &bytes)
}

/// The GLB container around a JSON document and a binary buffer.
fn container(mut json: Vec<u8>, mut bin: Vec<u8>) -> Vec<u8> {
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(&GLB_MAGIC.to_le_bytes());
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(&CHUNK_JSON.to_le_bytes());
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
        out.extend_from_slice(&bin);
    }
    out
}

/// Accumulates the binary buffer, its views and accessors.
#[derive(Default)]
struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Builder {
    fn view(&mut self, bytes: &[u8], target: u32) -> usize {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        self.views.push(json!({
            "buffer": 0,
            "byteOffset": self.bin.len(),
            "byteLength": bytes.len(),
            "target": target,
        }));
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }

    fn vec3(&mut self, data: &[[f32; 3]]) -> usize {
        let bytes: Vec<u8> = data
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let view = self.view(&bytes, ARRAY_BUFFER);
        let mut min = [f32::INFINITY; 3];
        let mut max = [f32::NEG_INFINITY; 3];
        for v in data {
            for k in 0..3 {
                min[k] = min[k].min(v[k]);
                max[k] = max[k].max(v[k]);
            }
        }
        self.accessors.push(json!({
            "bufferView": view,
            "componentType": FLOAT,
            "count": data.len(),
            "type": "VEC3",
            "min": min,
            "max": max,
        }));
        self.accessors.len() - 1
    }

    fn indices(&mut self, data: &[u32]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes, ELEMENT_ARRAY_BUFFER);
        let min = data.iter().copied().min().unwrap_or(0);
        let max = data.iter().copied().max().unwrap_or(0);
        self.accessors.push(json!({
            "bufferView": view,
            "componentType": UNSIGNED_INT,
            "count": data.len(),
            "type": "SCALAR",
            "min": [min],
            "max": [max],
        }));
        self.accessors.len() - 1
    }
}

fn to_f32(p: DVec3) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

/// sRGB bytes to linear RGB floats (IEC 61966-2-1 transfer function).
fn srgb_to_linear(c: [u8; 3]) -> [f32; 3] {
    c.map(|v| {
        let s = v as f32 / 255.0;
        if s <= 0.04045 {
            s / 12.92
        } else {
            ((s + 0.055) / 1.055).powf(2.4)
        }
    })
}

/// Area-weighted vertex normals (unit; zero for isolated vertices).
fn vertex_normals(m: &TriMesh) -> Vec<DVec3> {
    let mut n = vec![DVec3::ZERO; m.vertices.len()];
    for (t, tri) in m.triangles.iter().enumerate() {
        let [a, b, c] = m.corners(t);
        let w = (b - a).cross(c - a);
        for &v in tri {
            n[v as usize] += w;
        }
    }
    n.into_iter().map(|v| v.normalize_or_zero()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{capped_cylinder, parallel_fascicles};

    fn u32_at(b: &[u8], at: usize) -> u32 {
        u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
    }

    /// Parses a GLB back, checking the container; returns the JSON and the BIN chunk.
    fn parse(b: &[u8]) -> (Value, Vec<u8>) {
        assert_eq!(u32_at(b, 0), GLB_MAGIC);
        assert_eq!(u32_at(b, 4), 2);
        assert_eq!(u32_at(b, 8) as usize, b.len());
        let json_len = u32_at(b, 12) as usize;
        assert_eq!(u32_at(b, 16), CHUNK_JSON);
        assert_eq!(json_len % 4, 0);
        let json: Value = serde_json::from_slice(&b[20..20 + json_len]).unwrap();
        let at = 20 + json_len;
        let bin_len = u32_at(b, at) as usize;
        assert_eq!(u32_at(b, at + 4), CHUNK_BIN);
        assert_eq!(bin_len % 4, 0);
        assert_eq!(at + 8 + bin_len, b.len());
        (json, b[at + 8..].to_vec())
    }

    #[test]
    fn glb_container_and_accessor_bounds_validate() {
        let surface = capped_cylinder(5.0, 20.0, 24, 4);
        let f = Fascicles {
            lines: parallel_fascicles(5.0, 20.0, 2.0, 10),
        };
        let bytes = glb_bytes(&GltfScene::new(Some(&surface), &f)).unwrap();
        let (json, bin) = parse(&bytes);
        assert_eq!(json["asset"]["version"], "2.0");
        assert_eq!(
            json["buffers"][0]["byteLength"].as_u64().unwrap() as usize,
            bin.len()
        );
        assert_eq!(json["materials"][0]["alphaMode"], "BLEND");
        assert!(
            json["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"][3]
                .as_f64()
                .unwrap()
                < 1.0
        );
        let meshes = json["meshes"].as_array().unwrap();
        assert_eq!(meshes.len(), 2);
        assert_eq!(meshes[1]["primitives"][0]["mode"], MODE_LINES);
        // Every accessor: its view lies in the buffer, min/max are the data's bounds.
        for acc in json["accessors"].as_array().unwrap() {
            let view = &json["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
            let off = view["byteOffset"].as_u64().unwrap() as usize;
            let len = view["byteLength"].as_u64().unwrap() as usize;
            assert_eq!(off % 4, 0);
            assert!(off + len <= bin.len());
            let count = acc["count"].as_u64().unwrap() as usize;
            let comps = if acc["type"] == "VEC3" { 3 } else { 1 };
            assert_eq!(len, count * comps * 4);
            let data = &bin[off..off + len];
            for k in 0..comps {
                let vals: Vec<f64> = (0..count)
                    .map(|i| {
                        let at = (i * comps + k) * 4;
                        let raw: [u8; 4] = data[at..at + 4].try_into().unwrap();
                        if acc["componentType"] == FLOAT {
                            f32::from_le_bytes(raw) as f64
                        } else {
                            u32::from_le_bytes(raw) as f64
                        }
                    })
                    .collect();
                let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                // JSON holds the shortest f32 text: equal as f32.
                assert_eq!(acc["min"][k].as_f64().unwrap() as f32, lo as f32);
                assert_eq!(acc["max"][k].as_f64().unwrap() as f32, hi as f32);
            }
        }
        // Surface positions count and fascicle segments.
        let pos = &json["accessors"][0];
        assert_eq!(
            pos["count"].as_u64().unwrap() as usize,
            surface.vertices.len()
        );
        let seg_idx =
            &json["accessors"][meshes[1]["primitives"][0]["indices"].as_u64().unwrap() as usize];
        let segments: usize = f.lines.iter().map(|l| l.points.len() - 1).sum();
        assert_eq!(seg_idx["count"].as_u64().unwrap() as usize, 2 * segments);
        assert_eq!(
            bytes,
            glb_bytes(&GltfScene::new(Some(&surface), &f)).unwrap()
        );
    }

    #[test]
    fn mismatched_values_are_refused_and_empty_scenes_still_write() {
        let f = Fascicles {
            lines: parallel_fascicles(5.0, 20.0, 2.0, 10),
        };
        let bad = vec![vec![0.0; 3]; f.lines.len()];
        let mut scene = GltfScene::new(None, &f);
        scene.values = Some(&bad);
        assert!(glb_bytes(&scene).is_err());
        let empty = Fascicles::default();
        let bytes = glb_bytes(&GltfScene::new(None, &empty)).unwrap();
        assert_eq!(u32_at(&bytes, 8) as usize, bytes.len());
        let json: Value = serde_json::from_slice(&bytes[20..]).unwrap();
        assert!(json.get("buffers").is_none() && json.get("accessors").is_none());
        let dir = tempfile::tempdir().unwrap();
        write_glb(&dir.path().join("fibers.glb"), &GltfScene::new(None, &f)).unwrap();
    }
}
