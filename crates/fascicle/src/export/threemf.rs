//! 3MF packages (3D Manufacturing Format, core specification 1.3): a zip with
//! `[Content_Types].xml`, `_rels/.rels` and `3D/3dmodel.model`, here with two mesh objects and
//! two base materials for a dual-extrusion printer: the paper's clear muscle around red fibers.
//!
//! The muscle body must not overlap the fibers. When the tubes lie strictly inside the muscle
//! and do not touch each other (what `fit` guarantees), the exact boolean difference
//! `muscle − tubes` is the muscle shell plus every tube shell reversed: a body with closed
//! cavities, which 3MF allows (its fill rule makes inward shells voids). [`two_material_model`]
//! verifies that precondition with exact triangle–triangle tests ([`super::overlap`]) and
//! refuses otherwise, rather than writing overlapping bodies. No general mesh boolean is needed
//! (the pure-Rust boolean crates are not robust on coplanar and near-degenerate input, and a
//! cavity is exact).
//!
//! Output is deterministic: fixed zip timestamps and permissions, fixed part order, shortest
//! round-trip number formatting.

use std::io::{Cursor, Write};
use std::path::Path;

use serde::Serialize;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

use crate::error::{Error, Result};
use crate::export::overlap::check_shells;
use crate::io::write_bytes_atomic;
use crate::options::OptionName;
use crate::surface::TriMesh;

/// One mesh object of a 3MF model with its material.
#[derive(Debug, Clone)]
pub struct ModelObject<'a> {
    pub name: &'a str,
    pub mesh: &'a TriMesh,
    /// Index into the materials.
    pub material: usize,
}

/// A base material: a name and an sRGB colour with alpha.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Material {
    pub name: String,
    pub rgba: [u8; 4],
}

/// The two bodies of a two-material print and their volumes.
#[derive(Debug, Clone)]
pub struct TwoMaterialModel {
    /// The muscle with the tubes as cavities.
    pub muscle: TriMesh,
    /// The tubes.
    pub fibers: TriMesh,
    pub report: TwoMaterialReport,
}

/// Volumes of a two-material model (units³).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct TwoMaterialReport {
    pub surface_volume: f64,
    pub muscle_volume: f64,
    pub fibers_volume: f64,
}

/// The default materials: a clear (white, translucent) muscle and red fibers.
pub fn default_materials() -> Vec<Material> {
    vec![
        Material {
            name: "muscle".to_string(),
            rgba: [242, 242, 242, 128],
        },
        Material {
            name: "fibers".to_string(),
            rgba: [200, 30, 30, 255],
        },
    ]
}

/// The muscle body (`surface` with the tubes as cavities) and the fiber body (`tubes`, whose
/// triangle `t` belongs to tube `tube_of[t]`).
///
/// Errors when a tube crosses or touches another tube or the surface, or lies outside it: the
/// difference would not be a cavity (use `fit`).
pub fn two_material_model(
    surface: &TriMesh,
    tubes: &TriMesh,
    tube_of: &[u32],
) -> Result<TwoMaterialModel> {
    if tube_of.len() != tubes.len() {
        return Err(Error::input(format!(
            "{} tube labels for {} tube triangles",
            tube_of.len(),
            tubes.len()
        )));
    }
    let overlap = check_shells(tubes, tube_of, Some(surface));
    if !overlap.is_clear() {
        return Err(Error::input(format!(
            "cannot subtract the fibers from the muscle: {} pairs of tubes cross, {} tubes cross the muscle surface and {} lie outside it; thin the tubes or use {} first",
            overlap.crossing_shells.len(),
            overlap.crossing_container.len(),
            overlap.outside_container.len(),
            OptionName::Fit
        )));
    }
    let mut muscle = surface.clone();
    let mut cavities = tubes.clone();
    cavities.flip();
    muscle.append(&cavities);
    let report = TwoMaterialReport {
        surface_volume: surface.signed_volume(),
        muscle_volume: muscle.signed_volume(),
        fibers_volume: tubes.signed_volume(),
    };
    Ok(TwoMaterialModel {
        muscle,
        fibers: tubes.clone(),
        report,
    })
}

/// The bytes of a 3MF package with `objects` (each a `type="model"` object with its base
/// material) and a build item per object. Unit: millimetre (fascicle keeps the input's units;
/// phantoms are in mm).
///
/// Errors: an object without triangles, a material index out of range, or a mesh with an
/// invalid index.
pub fn threemf_bytes(objects: &[ModelObject], materials: &[Material]) -> Result<Vec<u8>> {
    for o in objects {
        if o.mesh.is_empty() {
            return Err(Error::input(format!(
                "the 3MF object '{}' has no triangles",
                o.name
            )));
        }
        if o.material >= materials.len() {
            return Err(Error::input(format!(
                "the 3MF object '{}' uses material {} of {}",
                o.name,
                o.material,
                materials.len()
            )));
        }
        o.mesh
            .validate()
            .map_err(|e| Error::input(format!("the 3MF object '{}': {e}", o.name)))?;
    }
    let mut model = Vec::new();
    write_model(&mut model, objects, materials).map_err(|e| Error::input(e.to_string()))?;
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    let mut zip = ZipWriter::new(Cursor::new(Vec::new()));
    let parts: [(&str, &[u8]); 3] = [
        ("[Content_Types].xml", CONTENT_TYPES.as_bytes()),
        ("_rels/.rels", RELS.as_bytes()),
        ("3D/3dmodel.model", &model),
    ];
    for (name, data) in parts {
        zip.start_file(name, options)
            .and_then(|_| zip.write_all(data).map_err(Into::into))
            .map_err(|e| Error::input(format!("cannot build the 3MF package: {e}")))?;
    }
    let cursor = zip
        .finish()
        .map_err(|e| Error::input(format!("cannot build the 3MF package: {e}")))?;
    Ok(cursor.into_inner())
}

/// Writes the two-material package (muscle and fibers) atomically to `path`.
pub fn write_two_material_3mf(path: &Path, model: &TwoMaterialModel) -> Result<()> {
    let materials = default_materials();
    let objects = [
        ModelObject {
            name: "muscle",
            mesh: &model.muscle,
            material: 0,
        },
        ModelObject {
            name: "fibers",
            mesh: &model.fibers,
            material: 1,
        },
    ];
    let bytes = threemf_bytes(&objects, &materials).map_err(|e| e.with_path(path))?;
    write_bytes_atomic(path, &bytes)
}

const CONTENT_TYPES: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">
 <Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>
 <Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>
</Types>
"#;

const RELS: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">
 <Relationship Target="/3D/3dmodel.model" Id="rel0" Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>
</Relationships>
"#;

/// Escapes text for an XML attribute.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

fn write_model(
    w: &mut Vec<u8>,
    objects: &[ModelObject],
    materials: &[Material],
) -> std::io::Result<()> {
    writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#)?;
    writeln!(
        w,
        r#"<model unit="millimeter" xml:lang="en-US" xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02">"#
    )?;
    writeln!(
        w,
        r#" <metadata name="Application">fascicle {}</metadata>"#,
        crate::VERSION
    )?;
    writeln!(w, " <resources>")?;
    writeln!(w, r#"  <basematerials id="1">"#)?;
    for m in materials {
        let [r, g, b, a] = m.rgba;
        writeln!(
            w,
            r##"   <base name="{}" displaycolor="#{r:02X}{g:02X}{b:02X}{a:02X}"/>"##,
            escape(&m.name)
        )?;
    }
    writeln!(w, "  </basematerials>")?;
    for (k, o) in objects.iter().enumerate() {
        writeln!(
            w,
            r#"  <object id="{}" type="model" name="{}" pid="1" pindex="{}">"#,
            k + 2,
            escape(o.name),
            o.material
        )?;
        writeln!(w, "   <mesh>\n    <vertices>")?;
        for v in &o.mesh.vertices {
            writeln!(w, r#"     <vertex x="{}" y="{}" z="{}"/>"#, v.x, v.y, v.z)?;
        }
        writeln!(w, "    </vertices>\n    <triangles>")?;
        for t in &o.mesh.triangles {
            writeln!(
                w,
                r#"     <triangle v1="{}" v2="{}" v3="{}"/>"#,
                t[0], t[1], t[2]
            )?;
        }
        writeln!(w, "    </triangles>\n   </mesh>\n  </object>")?;
    }
    writeln!(w, " </resources>\n <build>")?;
    for k in 0..objects.len() {
        writeln!(w, r#"  <item objectid="{}"/>"#, k + 2)?;
    }
    writeln!(w, " </build>\n</model>")?;
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::export::tubes::{tubes, FitMode, TubeGroups, TubeOptions};
    use crate::test_support::{assert_closed_outward, capped_cylinder, parallel_fascicles};
    use crate::trace::Fascicles;
    use crate::Silent;
    use glam::DVec3;
    use quick_xml::events::Event;
    use std::io::Read;

    /// A parsed-back 3MF model: per object, its name, vertices and triangles.
    pub(crate) struct Parsed {
        pub parts: Vec<String>,
        pub objects: Vec<(String, TriMesh)>,
        pub materials: Vec<(String, String)>,
        pub build_items: usize,
        pub unit: String,
    }

    pub(crate) fn parse_3mf(bytes: &[u8]) -> Parsed {
        let mut zip = zip::ZipArchive::new(Cursor::new(bytes)).unwrap();
        let parts: Vec<String> = zip.file_names().map(str::to_string).collect();
        let mut xml = String::new();
        zip.by_name("3D/3dmodel.model")
            .unwrap()
            .read_to_string(&mut xml)
            .unwrap();
        let mut reader = quick_xml::Reader::from_str(&xml);
        let mut objects: Vec<(String, TriMesh)> = Vec::new();
        let mut materials = Vec::new();
        let (mut build_items, mut unit) = (0, String::new());
        loop {
            match reader.read_event().unwrap() {
                Event::Eof => break,
                Event::Start(e) | Event::Empty(e) => {
                    let attr = |k: &str| {
                        e.attributes()
                            .flatten()
                            .find(|a| a.key.as_ref() == k.as_bytes())
                            .map(|a| String::from_utf8(a.value.to_vec()).unwrap())
                    };
                    match e.name().as_ref() {
                        b"model" => unit = attr("unit").unwrap(),
                        b"base" => {
                            materials.push((attr("name").unwrap(), attr("displaycolor").unwrap()))
                        }
                        b"object" => {
                            objects.push((attr("name").unwrap(), TriMesh::new(vec![], vec![])))
                        }
                        b"vertex" => {
                            let p = DVec3::new(
                                attr("x").unwrap().parse().unwrap(),
                                attr("y").unwrap().parse().unwrap(),
                                attr("z").unwrap().parse().unwrap(),
                            );
                            objects.last_mut().unwrap().1.vertices.push(p);
                        }
                        b"triangle" => {
                            let t = ["v1", "v2", "v3"]
                                .map(|k| attr(k).unwrap().parse::<u32>().unwrap());
                            let m = &mut objects.last_mut().unwrap().1;
                            m.triangles.push(t);
                            m.face_groups.push(0);
                        }
                        b"item" => build_items += 1,
                        _ => {}
                    }
                }
                _ => {}
            }
        }
        Parsed {
            parts,
            objects,
            materials,
            build_items,
            unit,
        }
    }

    fn fitted_tubes(surface: &TriMesh) -> (TriMesh, Vec<u32>) {
        let f = Fascicles {
            lines: parallel_fascicles(5.0, 20.0, 1.6, 20),
        };
        let opts = TubeOptions {
            radius: 0.6,
            fit: Some(FitMode::PerFascicle),
            groups: TubeGroups::PerFascicle,
            ..TubeOptions::default()
        };
        let (m, rep) = tubes(&f, Some(surface), &opts, &Silent).unwrap();
        assert!(rep.tubes > 10);
        let of = m.face_groups.clone();
        (m, of)
    }

    #[test]
    fn two_material_package_has_closed_bodies_whose_volumes_add_up() {
        let surface = capped_cylinder(5.0, 20.0, 48, 10);
        let (t, of) = fitted_tubes(&surface);
        let model = two_material_model(&surface, &t, &of).unwrap();
        let bytes = {
            let materials = default_materials();
            let objects = [
                ModelObject {
                    name: "muscle",
                    mesh: &model.muscle,
                    material: 0,
                },
                ModelObject {
                    name: "fibers",
                    mesh: &model.fibers,
                    material: 1,
                },
            ];
            threemf_bytes(&objects, &materials).unwrap()
        };
        let p = parse_3mf(&bytes);
        assert_eq!(
            p.parts,
            vec!["[Content_Types].xml", "_rels/.rels", "3D/3dmodel.model"]
        );
        assert_eq!(p.objects.len(), 2);
        assert_eq!(p.build_items, 2);
        assert_eq!(p.unit, "millimeter");
        assert_eq!(p.materials.len(), 2);
        assert_eq!(p.materials[0].0, "muscle");
        assert_eq!(p.materials[1].1, "#C81E1EFF");
        let (muscle, fibers) = (&p.objects[0].1, &p.objects[1].1);
        assert_closed_outward(muscle, "3MF muscle body");
        assert_closed_outward(fibers, "3MF fiber body");
        let v = surface.signed_volume();
        let sum = muscle.signed_volume() + fibers.signed_volume();
        assert!((sum - v).abs() < 0.01 * v, "{sum} vs {v}");
        assert!(fibers.signed_volume() > 0.02 * v);
        // Deterministic bytes.
        let again = threemf_bytes(
            &[
                ModelObject {
                    name: "muscle",
                    mesh: &model.muscle,
                    material: 0,
                },
                ModelObject {
                    name: "fibers",
                    mesh: &model.fibers,
                    material: 1,
                },
            ],
            &default_materials(),
        )
        .unwrap();
        assert_eq!(bytes, again);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("print.3mf");
        write_two_material_3mf(&path, &model).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), bytes);
    }

    #[test]
    fn overlapping_tubes_are_refused() {
        let surface = capped_cylinder(5.0, 20.0, 48, 10);
        let f = Fascicles {
            lines: parallel_fascicles(5.0, 20.0, 1.0, 20),
        };
        let opts = TubeOptions {
            radius: 0.6,
            groups: TubeGroups::PerFascicle,
            ..TubeOptions::default()
        };
        let (t, _) = tubes(&f, Some(&surface), &opts, &Silent).unwrap();
        let of = t.face_groups.clone();
        let e = two_material_model(&surface, &t, &of)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cross") && e.contains("`tubes.fit`"), "{e}");
        assert!(two_material_model(&surface, &t, &of[1..]).is_err());
        let empty = TriMesh::default();
        let r = threemf_bytes(
            &[ModelObject {
                name: "x",
                mesh: &empty,
                material: 0,
            }],
            &default_materials(),
        );
        assert!(r.is_err());
    }
}
