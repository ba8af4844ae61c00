//! 3MF packages (3D Manufacturing Format, core specification 1.3): a zip with
//! `[Content_Types].xml`, `_rels/.rels` and `3D/3dmodel.model`, here a model of several parts
//! (the paper's clear muscle around red fibers) for a dual-extrusion printer.
//!
//! The core spec's base materials colour the parts for any reader, but slicers assign
//! extruders their own way, and the two common ones disagree on what an object of several
//! parts is, so there are two forms ([`Form`]):
//! - [`Form::OneObject`] for PrusaSlicer (and its descendants, OrcaSlicer and Bambu Studio):
//!   one mesh object holding every part's triangles (the fibres' triangles carry their base
//!   material as a per-triangle property), and `Metadata/Slic3r_PE_model.config` splitting it
//!   into volumes by triangle range, each with its `extruder` (1-based). PrusaSlicer loads one
//!   object of two parts, each on its extruder. (It loads the components of a group as
//!   separate objects, not as parts.)
//! - [`Form::Group`] for Cura: one mesh object per part, each with a `cura:extruder_nr`
//!   (0-based) in its `metadatagroup`, and a group object whose components are the parts:
//!   Cura loads a group of two meshes on their extruders. (Cura reads neither PrusaSlicer's
//!   config nor per-triangle properties, so one mesh object would print on one extruder.)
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

/// One part of a 3MF model with its material and extruder.
#[derive(Debug, Clone)]
pub struct ModelObject<'a> {
    pub name: &'a str,
    pub mesh: &'a TriMesh,
    /// Index into the materials.
    pub material: usize,
    /// The extruder that prints it, from 1.
    pub extruder: u32,
}

/// How the parts are laid out in the package (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// One object of several volumes (PrusaSlicer's model config).
    OneObject,
    /// A group of one object per part (Cura's extruder metadata).
    Group,
}

/// The file name of the two-material package in `form` (`muscle_fibers.3mf` for PrusaSlicer
/// and other readers, `muscle_fibers_cura.3mf` for Cura).
pub fn two_material_file_name(form: Form) -> &'static str {
    match form {
        Form::OneObject => "muscle_fibers.3mf",
        Form::Group => "muscle_fibers_cura.3mf",
    }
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

/// The bytes of a 3MF package of the parts `objects` named `name`, in `form`, with one build
/// item. Unit: millimetre (fascicle keeps the input's units; phantoms are in mm).
///
/// Errors: no part, a part without triangles, a material index out of range, an extruder 0,
/// or a mesh with an invalid index.
pub fn threemf_bytes(
    name: &str,
    objects: &[ModelObject],
    materials: &[Material],
    form: Form,
) -> Result<Vec<u8>> {
    if objects.is_empty() {
        return Err(Error::input("a 3MF model needs at least one part"));
    }
    for o in objects {
        if o.extruder == 0 {
            return Err(Error::input(format!(
                "the 3MF part '{}' has extruder 0 (extruders count from 1)",
                o.name
            )));
        }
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
    let mut config = Vec::new();
    match form {
        Form::OneObject => write_one_object(&mut model, name, objects, materials)
            .and_then(|_| write_prusa_config(&mut config, name, objects)),
        Form::Group => write_group(&mut model, name, objects, materials),
    }
    .map_err(|e| Error::input(e.to_string()))?;
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    let mut zip = ZipWriter::new(Cursor::new(Vec::new()));
    let mut parts: Vec<(&str, &[u8])> = vec![
        ("[Content_Types].xml", CONTENT_TYPES.as_bytes()),
        ("_rels/.rels", RELS.as_bytes()),
        ("3D/3dmodel.model", &model),
    ];
    if !config.is_empty() {
        parts.push((PRUSA_CONFIG, &config));
    }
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

/// The parts of the two-material model: the muscle on extruder 1, the fibers on extruder 2.
pub fn two_material_parts(model: &TwoMaterialModel) -> [ModelObject<'_>; 2] {
    [
        ModelObject {
            name: "muscle",
            mesh: &model.muscle,
            material: 0,
            extruder: 1,
        },
        ModelObject {
            name: "fibers",
            mesh: &model.fibers,
            material: 1,
            extruder: 2,
        },
    ]
}

/// Writes the two-material package (muscle and fibers) in `form` atomically to `path`.
pub fn write_two_material_3mf(path: &Path, model: &TwoMaterialModel, form: Form) -> Result<()> {
    let parts = two_material_parts(model);
    let bytes = threemf_bytes("muscle_fibers", &parts, &default_materials(), form)
        .map_err(|e| e.with_path(path))?;
    write_bytes_atomic(path, &bytes)
}

/// Where PrusaSlicer keeps its model config in the package.
const PRUSA_CONFIG: &str = "Metadata/Slic3r_PE_model.config";

const CONTENT_TYPES: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">
 <Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>
 <Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>
 <Default Extension="config" ContentType="text/xml"/>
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

fn write_header(w: &mut Vec<u8>, extra_ns: &str, materials: &[Material]) -> std::io::Result<()> {
    writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#)?;
    writeln!(
        w,
        r#"<model unit="millimeter" xml:lang="en-US" xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02"{extra_ns}>"#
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
    writeln!(w, "  </basematerials>")
}

fn write_footer(w: &mut Vec<u8>, item: usize) -> std::io::Result<()> {
    writeln!(w, " </resources>\n <build>")?;
    writeln!(w, r#"  <item objectid="{item}"/>"#)?;
    writeln!(w, " </build>\n</model>")
}

/// The `<mesh>` of `parts` concatenated; a part whose material differs from `material`
/// carries its own on every triangle (`pid`, `p1`).
fn write_mesh(w: &mut Vec<u8>, parts: &[ModelObject], material: usize) -> std::io::Result<()> {
    writeln!(w, "   <mesh>\n    <vertices>")?;
    for o in parts {
        for v in &o.mesh.vertices {
            writeln!(w, r#"     <vertex x="{}" y="{}" z="{}"/>"#, v.x, v.y, v.z)?;
        }
    }
    writeln!(w, "    </vertices>\n    <triangles>")?;
    let mut offset = 0u32;
    for o in parts {
        let property = if o.material == material {
            String::new()
        } else {
            format!(r#" pid="1" p1="{}""#, o.material)
        };
        for t in &o.mesh.triangles {
            let [a, b, c] = t.map(|v| v + offset);
            writeln!(
                w,
                r#"     <triangle v1="{a}" v2="{b}" v3="{c}"{property}/>"#
            )?;
        }
        offset += o.mesh.vertices.len() as u32;
    }
    writeln!(w, "    </triangles>\n   </mesh>")
}

/// [`Form::OneObject`]: one object (id 2) of every part.
fn write_one_object(
    w: &mut Vec<u8>,
    name: &str,
    parts: &[ModelObject],
    materials: &[Material],
) -> std::io::Result<()> {
    write_header(
        w,
        r#" xmlns:slic3rpe="http://schemas.slic3r.org/3mf/2017/06""#,
        materials,
    )?;
    let material = parts[0].material;
    writeln!(
        w,
        r#"  <object id="2" type="model" name="{}" pid="1" pindex="{material}">"#,
        escape(name)
    )?;
    write_mesh(w, parts, material)?;
    writeln!(w, "  </object>")?;
    write_footer(w, 2)
}

/// PrusaSlicer's model config of [`write_one_object`]'s object: a volume per part over its
/// triangle range, with its name and extruder.
fn write_prusa_config(w: &mut Vec<u8>, name: &str, parts: &[ModelObject]) -> std::io::Result<()> {
    writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#)?;
    writeln!(w, "<config>")?;
    writeln!(w, r#" <object id="2" instances_count="1">"#)?;
    writeln!(
        w,
        r#"  <metadata type="object" key="name" value="{}"/>"#,
        escape(name)
    )?;
    let mut first = 0usize;
    for o in parts {
        let last = first + o.mesh.len() - 1;
        writeln!(w, r#"  <volume firstid="{first}" lastid="{last}">"#)?;
        writeln!(
            w,
            r#"   <metadata type="volume" key="name" value="{}"/>"#,
            escape(o.name)
        )?;
        writeln!(
            w,
            r#"   <metadata type="volume" key="volume_type" value="ModelPart"/>"#
        )?;
        writeln!(
            w,
            r#"   <metadata type="volume" key="extruder" value="{}"/>"#,
            o.extruder
        )?;
        writeln!(w, "  </volume>")?;
        first = last + 1;
    }
    writeln!(w, " </object>\n</config>")
}

/// [`Form::Group`]: an object per part (ids 2, 3, ...) with Cura's extruder number, and a
/// group object of them all.
fn write_group(
    w: &mut Vec<u8>,
    name: &str,
    parts: &[ModelObject],
    materials: &[Material],
) -> std::io::Result<()> {
    write_header(
        w,
        r#" xmlns:cura="http://software.ultimaker.com/xml/cura/3mf/2015/10""#,
        materials,
    )?;
    for (k, o) in parts.iter().enumerate() {
        writeln!(
            w,
            r#"  <object id="{}" type="model" name="{}" pid="1" pindex="{}">"#,
            k + 2,
            escape(o.name),
            o.material
        )?;
        writeln!(w, "   <metadatagroup>")?;
        writeln!(
            w,
            r#"    <metadata name="cura:extruder_nr" preserve="1" type="xs:string">{}</metadata>"#,
            o.extruder - 1
        )?;
        writeln!(w, "   </metadatagroup>")?;
        write_mesh(w, std::slice::from_ref(o), o.material)?;
        writeln!(w, "  </object>")?;
    }
    let group = parts.len() + 2;
    writeln!(
        w,
        r#"  <object id="{group}" type="model" name="{}">"#,
        escape(name)
    )?;
    writeln!(w, "   <components>")?;
    for k in 0..parts.len() {
        writeln!(w, r#"    <component objectid="{}"/>"#, k + 2)?;
    }
    writeln!(w, "   </components>\n  </object>")?;
    write_footer(w, group)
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

    /// A parsed-back 3MF model: per object, its name, vertices and triangles, and each
    /// triangle's material (its `p1`, or the object's `pindex`); the components
    /// of group objects, the objects' `cura:extruder_nr`, and PrusaSlicer's volumes
    /// `(first, last, extruder)` from its config.
    pub(crate) struct Parsed {
        pub parts: Vec<String>,
        pub objects: Vec<(String, TriMesh)>,
        pub triangle_materials: Vec<Vec<u32>>,
        pub materials: Vec<(String, String)>,
        pub build_items: usize,
        pub unit: String,
        pub components: usize,
        pub cura_extruders: Vec<String>,
        pub volumes: Vec<(usize, usize, u32)>,
    }

    pub(crate) fn parse_3mf(bytes: &[u8]) -> Parsed {
        let mut zip = zip::ZipArchive::new(Cursor::new(bytes)).unwrap();
        let parts: Vec<String> = zip.file_names().map(str::to_string).collect();
        let mut xml = String::new();
        zip.by_name("3D/3dmodel.model")
            .unwrap()
            .read_to_string(&mut xml)
            .unwrap();
        let volumes = prusa_volumes(&mut zip);
        let mut reader = quick_xml::Reader::from_str(&xml);
        let mut objects: Vec<(String, TriMesh)> = Vec::new();
        let mut triangle_materials: Vec<Vec<u32>> = Vec::new();
        let mut materials = Vec::new();
        let (mut build_items, mut unit) = (0, String::new());
        let (mut components, mut cura_extruders) = (0, Vec::new());
        let (mut pindex, mut in_cura_extruder) = (0u32, false);
        loop {
            match reader.read_event().unwrap() {
                Event::Eof => break,
                Event::Start(e) | Event::Empty(e) => {
                    let attr = |k: &str| attribute(&e, k);
                    match e.name().as_ref() {
                        b"model" => unit = attr("unit").unwrap(),
                        b"base" => {
                            materials.push((attr("name").unwrap(), attr("displaycolor").unwrap()))
                        }
                        b"object" => {
                            pindex = attr("pindex").map_or(0, |p| p.parse().unwrap());
                            triangle_materials.push(Vec::new());
                            objects.push((attr("name").unwrap(), TriMesh::new(vec![], vec![])))
                        }
                        b"component" => components += 1,
                        b"metadata" => {
                            in_cura_extruder = attr("name").as_deref() == Some("cura:extruder_nr")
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
                            triangle_materials
                                .last_mut()
                                .unwrap()
                                .push(attr("p1").map_or(pindex, |p| p.parse().unwrap()));
                        }
                        b"item" => build_items += 1,
                        _ => {}
                    }
                }
                Event::Text(t) if in_cura_extruder => {
                    cura_extruders.push(String::from_utf8(t.to_vec()).unwrap());
                    in_cura_extruder = false;
                }
                _ => {}
            }
        }
        Parsed {
            parts,
            objects,
            triangle_materials,
            materials,
            build_items,
            unit,
            components,
            cura_extruders,
            volumes,
        }
    }

    /// The value of the attribute `key` of an XML element.
    fn attribute(e: &quick_xml::events::BytesStart, key: &str) -> Option<String> {
        e.attributes()
            .flatten()
            .find(|a| a.key.as_ref() == key.as_bytes())
            .map(|a| String::from_utf8(a.value.to_vec()).unwrap())
    }

    /// The volumes of PrusaSlicer's model config, `(firstid, lastid, extruder)`.
    fn prusa_volumes(zip: &mut zip::ZipArchive<Cursor<&[u8]>>) -> Vec<(usize, usize, u32)> {
        let Ok(mut f) = zip.by_name(PRUSA_CONFIG) else {
            return Vec::new();
        };
        let mut xml = String::new();
        f.read_to_string(&mut xml).unwrap();
        let mut reader = quick_xml::Reader::from_str(&xml);
        let mut out = Vec::new();
        loop {
            match reader.read_event().unwrap() {
                Event::Eof => break,
                Event::Start(e) | Event::Empty(e) => {
                    let attr = |k: &str| attribute(&e, k);
                    match e.name().as_ref() {
                        b"volume" => out.push((
                            attr("firstid").unwrap().parse().unwrap(),
                            attr("lastid").unwrap().parse().unwrap(),
                            0,
                        )),
                        b"metadata" if attr("key").as_deref() == Some("extruder") => {
                            out.last_mut().unwrap().2 = attr("value").unwrap().parse().unwrap()
                        }
                        _ => {}
                    }
                }
                _ => {}
            }
        }
        out
    }

    /// The triangles of `m` whose material is `g`, as a mesh over the same vertices.
    fn group_of(m: &TriMesh, material: &[u32], g: u32) -> TriMesh {
        let tris = m
            .triangles
            .iter()
            .zip(material)
            .filter(|(_, &k)| k == g)
            .map(|(t, _)| *t)
            .collect();
        TriMesh::new(m.vertices.clone(), tris)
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
        let parts = two_material_parts(&model);
        let bytes = |form| threemf_bytes("muscle_fibers", &parts, &default_materials(), form);
        let v = surface.signed_volume();
        let check_bodies = |muscle: &TriMesh, fibers: &TriMesh| {
            assert_closed_outward(muscle, "3MF muscle body");
            assert_closed_outward(fibers, "3MF fiber body");
            let sum = muscle.signed_volume() + fibers.signed_volume();
            assert!((sum - v).abs() < 0.01 * v, "{sum} vs {v}");
            assert!(fibers.signed_volume() > 0.02 * v);
        };
        // PrusaSlicer's form: one object, the fibres' triangles in material 1, two volumes
        // on extruders 1 and 2 covering the triangles in order.
        let one = bytes(Form::OneObject).unwrap();
        let p = parse_3mf(&one);
        assert_eq!(
            p.parts,
            vec![
                "[Content_Types].xml",
                "_rels/.rels",
                "3D/3dmodel.model",
                PRUSA_CONFIG
            ]
        );
        assert_eq!((p.objects.len(), p.build_items, p.components), (1, 1, 0));
        assert_eq!(p.unit, "millimeter");
        assert_eq!(p.materials.len(), 2);
        assert_eq!(p.materials[0].0, "muscle");
        assert_eq!(p.materials[1].1, "#C81E1EFF");
        let all = &p.objects[0].1;
        let m = model.muscle.len();
        assert_eq!(
            p.volumes,
            [(0, m - 1, 1), (m, m + model.fibers.len() - 1, 2)]
        );
        let material = &p.triangle_materials[0];
        assert!(material[..m].iter().all(|&g| g == 0));
        assert!(material[m..].iter().all(|&g| g == 1));
        check_bodies(&group_of(all, material, 0), &group_of(all, material, 1));
        // Cura's form: a group of two objects with extruder numbers 0 and 1.
        let group = bytes(Form::Group).unwrap();
        let p = parse_3mf(&group);
        assert_eq!((p.objects.len(), p.build_items, p.components), (3, 1, 2));
        assert_eq!(p.cura_extruders, ["0", "1"]);
        assert!(p.volumes.is_empty());
        check_bodies(&p.objects[0].1, &p.objects[1].1);
        assert!(p.triangle_materials[1].iter().all(|&g| g == 1));
        assert!(
            p.objects[2].1.is_empty(),
            "the group holds no mesh of its own"
        );
        // Deterministic bytes, and the written files are these bytes.
        assert_eq!(one, bytes(Form::OneObject).unwrap());
        let dir = tempfile::tempdir().unwrap();
        for (form, expected) in [(Form::OneObject, &one), (Form::Group, &group)] {
            let path = dir.path().join(two_material_file_name(form));
            write_two_material_3mf(&path, &model, form).unwrap();
            assert_eq!(&std::fs::read(&path).unwrap(), expected);
        }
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
        let part = |mesh, extruder| ModelObject {
            name: "x",
            mesh,
            material: 0,
            extruder,
        };
        let r = threemf_bytes("x", &[part(&empty, 1)], &default_materials(), Form::Group);
        assert!(r.is_err());
        let r = threemf_bytes("x", &[part(&surface, 0)], &default_materials(), Form::Group);
        assert!(r.unwrap_err().to_string().contains("extruder 0"));
        assert!(threemf_bytes("x", &[], &default_materials(), Form::OneObject).is_err());
    }

    /// Per tool, the XY box `[xmin, ymin, xmax, ymax]` and count of the extruding moves of
    /// `gcode` outside the skirt (absolute E: a move extrudes when E grows).
    fn extrusion_by_tool(gcode: &str) -> std::collections::BTreeMap<u32, ([f64; 4], usize)> {
        let mut out = std::collections::BTreeMap::new();
        let (mut tool, mut e_last, mut skirt) = (0u32, 0.0f64, false);
        for line in gcode.lines() {
            if let Some(kind) = line.strip_prefix(";TYPE:") {
                skirt = kind.starts_with("Skirt");
                continue;
            }
            let code = line.split(';').next().unwrap_or("").trim();
            if let Some(t) = code.strip_prefix('T').and_then(|t| t.parse().ok()) {
                tool = t;
                continue;
            }
            if code.starts_with("G92") && code.contains('E') {
                e_last = 0.0;
                continue;
            }
            if !code.starts_with("G1 ") {
                continue;
            }
            let word = |c: char| {
                code.split_whitespace()
                    .find_map(|w| w.strip_prefix(c).and_then(|v| v.parse::<f64>().ok()))
            };
            let Some(e) = word('E') else { continue };
            let grows = e > e_last;
            e_last = e;
            if let (Some(x), Some(y), true, false) = (word('X'), word('Y'), grows, skirt) {
                let entry = out.entry(tool).or_insert((
                    [
                        f64::INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::NEG_INFINITY,
                    ],
                    0,
                ));
                let b = &mut entry.0;
                *b = [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)];
                entry.1 += 1;
            }
        }
        out
    }

    /// The two-material package of a 10 mm x 20 mm cylinder with fitted tubes, written in
    /// `dir` in `form`, and its model.
    fn fitted_cylinder_package(
        dir: &std::path::Path,
        form: Form,
    ) -> (std::path::PathBuf, TwoMaterialModel) {
        let surface = capped_cylinder(5.0, 20.0, 48, 10);
        let (t, of) = fitted_tubes(&surface);
        let model = two_material_model(&surface, &t, &of).unwrap();
        let package = dir.join(two_material_file_name(form));
        write_two_material_3mf(&package, &model, form).unwrap();
        (package, model)
    }

    #[test]
    fn prusaslicer_slices_the_package_with_the_fibres_on_the_second_extruder() {
        let slicer = "prusa-slicer";
        if std::process::Command::new(slicer)
            .arg("--help")
            .output()
            .is_err()
        {
            eprintln!(
                "skipped: {slicer} not found (apt-get install prusa-slicer to run this test)"
            );
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        let (package, _) = fitted_cylinder_package(dir.path(), Form::OneObject);
        let gcode = dir.path().join("two.gcode");
        // A printer with two extruders (the length of the per-extruder lists).
        let run = std::process::Command::new(slicer)
            .args([
                "--export-gcode",
                "--nozzle-diameter",
                "0.4,0.4",
                "--filament-diameter",
                "1.75,1.75",
                "--temperature",
                "210,215",
                "--first-layer-temperature",
                "210,215",
                "--layer-height",
                "0.3",
                "--first-layer-height",
                "0.3",
                "--output",
            ])
            .arg(&gcode)
            .arg(&package)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{slicer} failed: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        let text = std::fs::read_to_string(&gcode).unwrap();
        let by_tool = extrusion_by_tool(&text);
        // Both tools extrude, and the slicer switches between them on many layers.
        let (muscle, fibres) = (by_tool[&0], by_tool[&1]);
        assert!(muscle.1 > 100 && fibres.1 > 100, "{by_tool:?}");
        let changes = text.lines().filter(|l| l.starts_with("T1")).count();
        assert!(changes > 10, "{changes} changes to the second tool");
        // In place: the fibres lie inside the muscle's outline, within their own radius of
        // its centre (parallel tubes across the cylinder's middle).
        let ([mx0, my0, mx1, my1], _) = muscle;
        let ([fx0, fy0, fx1, fy1], _) = fibres;
        assert!(
            fx0 > mx0 && fy0 > my0 && fx1 < mx1 && fy1 < my1,
            "{by_tool:?}"
        );
        let (cx, cy) = (0.5 * (mx0 + mx1), 0.5 * (my0 + my1));
        assert!((0.5 * (fx0 + fx1) - cx).abs() < 1.5 && (0.5 * (fy0 + fy1) - cy).abs() < 1.5);
        assert!(
            (mx1 - mx0 - 10.0).abs() < 1.0,
            "the muscle is 10 mm across: {by_tool:?}"
        );
    }

    /// Cura's own 3MF parser (Savitar, Debian's python3-savitar) reads the Cura form as one
    /// group of two parts with extruders 0 and 1 and every triangle of each part.
    #[test]
    fn curas_parser_reads_the_cura_package_as_a_group_of_two_parts_on_two_extruders() {
        let python = "/usr/bin/python3";
        let probe = std::process::Command::new(python)
            .args(["-c", "import Savitar"])
            .output();
        if !probe.is_ok_and(|o| o.status.success()) {
            eprintln!(
                "skipped: Savitar not importable by {python} (apt-get install python3-savitar)"
            );
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        let (package, model) = fitted_cylinder_package(dir.path(), Form::Group);
        let script = "import sys, zipfile, Savitar\n\
            z = zipfile.ZipFile(sys.argv[1])\n\
            scene = Savitar.ThreeMFParser().parse(z.open('3D/3dmodel.model').read())\n\
            for node in scene.getSceneNodes():\n\
            \x20   print('group', node.getName(), len(node.getChildren()))\n\
            \x20   for c in node.getChildren():\n\
            \x20       faces = len(c.getMeshData().getFlatVerticesAsBytes()) // 36\n\
            \x20       print('part', c.getName(), c.getSettings()['extruder_nr'].value, faces)\n";
        let out = std::process::Command::new(python)
            .args(["-c", script])
            .arg(&package)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let expected = format!(
            "group muscle_fibers 2\npart muscle 0 {}\npart fibers 1 {}\n",
            model.muscle.len(),
            model.fibers.len()
        );
        assert_eq!(text, expected);
    }
}
