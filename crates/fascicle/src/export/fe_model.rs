//! A complete, runnable finite-element model of a solved muscle, shared by the CalculiX and
//! FEBio writers: the elements (linear or quadratic tets), the node sets of the attachments,
//! a transversely isotropic linear material along the fibre for the belly and one for the
//! tendon, and a uniaxial stretch along the muscle's line of action.
//!
//! Units are those of the mesh, millimetres; forces in newtons, so moduli are in MPa.
//!
//! The stretch: the line of action `L` runs from the origin's area centroid to the
//! insertion's; its length `ℓ` is the distance between them. The origin's nodes are held
//! along `L` only, the insertion's are moved `strain · ℓ` along it, and two pins remove the
//! rigid motions the origin leaves free: the origin node nearest the origin's centroid is held
//! across `L` (both transverse directions), and the origin node farthest from it across `L` is
//! held in the direction that would turn the muscle about `L`. Every other node is free, so a
//! prism whose fibres run along `L` is in uniaxial stress, and the reaction at the insertion is
//! `E · area · strain` exactly.
//!
//! Default constants (MPa), all overridable: the belly's moduli along and across the fibre
//! are the linear moduli of passive muscle under longitudinal and transverse extension,
//! 0.447 and 0.0224 (Morrow, Haut Donahue, Odegard & Kaufman 2010, J Mech Behav Biomed Mater
//! 3:124, rabbit extensor digitorum longus); the tendon's modulus along the fibre is 1200, that
//! of human tendon in vivo (Maganaris & Paul 1999, J Physiol 521:307); the tendon's modulus
//! across, 10, and every Poisson ratio, 0.45 (nearly incompressible tissue, kept below 0.5 so
//! that linear tets do not lock), are assumptions, as is the shear modulus between the fibre
//! and the plane across it, which is taken equal to the shear modulus in that plane,
//! `E_across / (2 (1 + ν_across))`, unless it is given.

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::fiber_frame::{element_fibers, element_parts};
use crate::error::{Error, Result};
use crate::field::Field;
use crate::geom::Label;
use crate::options::OptionName;

/// Linear elastic constants of a transversely isotropic material whose axis is the fibre
/// (MPa; `nu_fibre_across` is the contraction across under a stretch along the fibre).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TransverselyIsotropic {
    pub e_fibre: f64,
    pub e_across: f64,
    pub nu_fibre_across: f64,
    pub nu_across: f64,
    /// The shear modulus between the fibre and the plane across it; `None`: the in-plane one.
    pub g_fibre_across: Option<f64>,
}

impl TransverselyIsotropic {
    /// The belly's defaults (module docs).
    pub const MUSCLE: TransverselyIsotropic = TransverselyIsotropic {
        e_fibre: 0.447,
        e_across: 0.0224,
        nu_fibre_across: 0.45,
        nu_across: 0.45,
        g_fibre_across: None,
    };
    /// The tendon's defaults (module docs).
    pub const TENDON: TransverselyIsotropic = TransverselyIsotropic {
        e_fibre: 1200.0,
        e_across: 10.0,
        nu_fibre_across: 0.45,
        nu_across: 0.45,
        g_fibre_across: None,
    };

    /// One isotropic material (a test's or a user's reference).
    pub fn isotropic(e: f64, nu: f64) -> Self {
        TransverselyIsotropic {
            e_fibre: e,
            e_across: e,
            nu_fibre_across: nu,
            nu_across: nu,
            g_fibre_across: None,
        }
    }

    /// The shear modulus in the plane across the fibre.
    pub fn g_across(&self) -> f64 {
        self.e_across / (2.0 * (1.0 + self.nu_across))
    }

    /// The shear modulus between the fibre and the plane across it.
    pub fn g_fibre(&self) -> f64 {
        self.g_fibre_across.unwrap_or_else(|| self.g_across())
    }

    /// The Poisson ratio of a contraction along the fibre under a stretch across it.
    pub fn nu_across_fibre(&self) -> f64 {
        self.nu_fibre_across * self.e_across / self.e_fibre
    }

    /// Checks that the constants are numbers and make a stable material: positive moduli,
    /// `|ν_across| < 1` and `1 - ν_across - 2 ν_fibre_across ν_across_fibre > 0` (a positive
    /// definite compliance).
    /// `option` is the one that set the constants (the muscle's or the tendon's).
    pub fn validate(&self, option: OptionName) -> Result<()> {
        let what = if option == OptionName::ModelTendon {
            "tendon"
        } else {
            "muscle"
        };
        let bad = |msg: String| Err(Error::option(option, msg));
        for (name, v) in [
            ("e_fibre", self.e_fibre),
            ("e_across", self.e_across),
            ("g_fibre_across", self.g_fibre()),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!(
                    "the {what}'s {name} must be a modulus > 0 MPa, not {v}"
                ));
            }
        }
        for (name, v) in [
            ("nu_fibre_across", self.nu_fibre_across),
            ("nu_across", self.nu_across),
        ] {
            if !v.is_finite() {
                return bad(format!("the {what}'s {name} must be a number, not {v}"));
            }
        }
        if self.nu_across.abs() >= 1.0
            || 1.0 - self.nu_across - 2.0 * self.nu_fibre_across * self.nu_across_fibre() <= 0.0
        {
            return bad(format!(
                "the {what}'s Poisson ratios {} (fibre-across) and {} (across) make an unstable \
                 material: |nu_across| must be < 1 and 1 - nu_across - 2 nu_fibre_across² \
                 e_across / e_fibre > 0",
                self.nu_fibre_across, self.nu_across
            ));
        }
        Ok(())
    }

    /// The constants with the given ones replaced.
    pub fn with(self, o: &MaterialOverride) -> Self {
        TransverselyIsotropic {
            e_fibre: o.e_fibre.unwrap_or(self.e_fibre),
            e_across: o.e_across.unwrap_or(self.e_across),
            nu_fibre_across: o.nu_fibre_across.unwrap_or(self.nu_fibre_across),
            nu_across: o.nu_across.unwrap_or(self.nu_across),
            g_fibre_across: o.g_fibre_across.or(self.g_fibre_across),
        }
    }
}

/// Some of a material's constants, the rest left at their defaults: a `[muscle]` or
/// `[tendon]` table of a material TOML file, or `KEY=VALUE,...` on the command line.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialOverride {
    pub e_fibre: Option<f64>,
    pub e_across: Option<f64>,
    pub nu_fibre_across: Option<f64>,
    pub nu_across: Option<f64>,
    pub g_fibre_across: Option<f64>,
}

impl MaterialOverride {
    /// Parses `KEY=VALUE,KEY=VALUE` (keys as the TOML file's), given as `option`.
    pub fn parse(s: &str, option: OptionName) -> Result<Self> {
        let mut o = MaterialOverride::default();
        for pair in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let bad = |msg: String| Error::option(option, msg);
            let (key, value) = pair
                .split_once('=')
                .ok_or_else(|| bad(format!("'{pair}' is not KEY=VALUE")))?;
            let v: f64 = value
                .trim()
                .parse()
                .map_err(|_| bad(format!("'{}' in '{pair}' is not a number", value.trim())))?;
            let slot = match key.trim() {
                "e_fibre" => &mut o.e_fibre,
                "e_across" => &mut o.e_across,
                "nu_fibre_across" => &mut o.nu_fibre_across,
                "nu_across" => &mut o.nu_across,
                "g_fibre_across" => &mut o.g_fibre_across,
                other => {
                    return Err(bad(format!(
                        "unknown constant '{other}': expected e_fibre, e_across, \
                         nu_fibre_across, nu_across or g_fibre_across"
                    )))
                }
            };
            *slot = Some(v);
        }
        Ok(o)
    }
}

/// The element order of a model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Elements {
    /// Linear tets (C3D4, tet4): the mesh as it is.
    #[default]
    Tet4,
    /// Quadratic tets (C3D10, tet10): a node added at the middle of every edge.
    Tet10,
}

crate::named_choices!(Elements, "element type", [
    Tet4 => "tet4": "linear tets, the mesh's own nodes",
    Tet10 => "tet10": "quadratic tets, a node at the middle of every edge (no locking)",
]);

/// How a model holds its origin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Hold {
    /// `line` where the origin faces the line of action (its area-weighted mean `|n·L|` is at
    /// least [`FACING`]), else `fixed`.
    #[default]
    Auto,
    /// Held along the line of action only, plus two pins: a uniaxial stretch.
    Line,
    /// Held in all three directions: for attachments that run along the line of action (the
    /// walls and sheets of a pennate muscle), where a hold along the line alone would leave the
    /// muscle free to turn.
    Fixed,
}

crate::named_choices!(Hold, "origin hold", [
    Auto => "auto": "line where the origin faces the line of action, else fixed",
    Line => "line": "held along the line of action only, two pins against rigid motion",
    Fixed => "fixed": "held in every direction",
]);

/// The area-weighted mean `|n·L|` of the origin faces from which `Hold::Auto` holds the origin
/// along the line only: an origin at the end of the muscle faces along it (1 for a flat cap),
/// an aponeurosis beside the fibres runs along it (0 for a wall parallel to the line).
pub const FACING: f64 = 0.5;

/// What a runnable model holds beyond the mesh and fibres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ModelOptions {
    /// The stretch along the line of action (0.01: 1 %; negative compresses).
    pub strain: f64,
    pub elements: Elements,
    pub hold: Hold,
    pub muscle: TransverselyIsotropic,
    pub tendon: TransverselyIsotropic,
}

impl Default for ModelOptions {
    fn default() -> Self {
        ModelOptions {
            strain: 0.01,
            elements: Elements::Tet4,
            hold: Hold::Auto,
            muscle: TransverselyIsotropic::MUSCLE,
            tendon: TransverselyIsotropic::TENDON,
        }
    }
}

/// A material TOML file: `[muscle]` and `[tendon]` tables of constants.
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialFile {
    #[serde(default)]
    pub muscle: MaterialOverride,
    #[serde(default)]
    pub tendon: MaterialOverride,
}

impl MaterialFile {
    /// Parses the TOML text of a material file.
    pub fn parse(text: &str) -> Result<Self> {
        toml::from_str(text)
            .map_err(|e| Error::option(OptionName::ModelMaterial, e.message().to_string()))
    }
}

impl ModelOptions {
    /// Checks the strain (a number, nonzero, under 1 in size) and both materials.
    pub fn validate(&self) -> Result<()> {
        if !(self.strain.is_finite() && self.strain != 0.0 && self.strain.abs() < 1.0) {
            return Err(Error::option(
                OptionName::ModelStrain,
                format!(
                    "must be a nonzero number between -1 and 1 (0.01 stretches by 1%), not {}",
                    self.strain
                ),
            ));
        }
        self.muscle.validate(OptionName::ModelMuscle)?;
        self.tendon.validate(OptionName::ModelTendon)
    }
}

/// The line the model is stretched along.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineOfAction {
    /// The origin's area centroid.
    pub origin: DVec3,
    /// The insertion's area centroid.
    pub insertion: DVec3,
    /// The unit vector from the origin's centroid to the insertion's.
    pub axis: DVec3,
    /// The distance between the centroids (mm).
    pub length: f64,
    /// A unit vector across `axis`: the second axis of the attachments' local frame, towards
    /// the turning pin.
    pub across: DVec3,
    /// The area-weighted mean `|n·axis|` of the origin faces (1: the origin faces along the
    /// line; 0: it runs along it).
    pub origin_facing: f64,
}

impl LineOfAction {
    /// How `hold` holds the origin on this line (`Auto` resolved).
    pub fn hold(&self, hold: Hold) -> Hold {
        match hold {
            Hold::Auto if self.origin_facing >= FACING => Hold::Line,
            Hold::Auto => Hold::Fixed,
            other => other,
        }
    }
}

/// A finite-element model of a solved field, ready to be written.
#[derive(Debug, Clone)]
pub struct FeModel<'a> {
    pub field: &'a Field,
    pub elements: Elements,
    /// The unit fibre of every tet (global x where undefined) and how many were undefined.
    pub fibers: Vec<DVec3>,
    pub undefined_fibers: usize,
    /// The element sets (`Muscle`, and `Tendon` on a classified mesh) with their tets.
    pub parts: Vec<(&'static str, Vec<usize>)>,
    /// Every tet edge `(lo, hi)` (mesh node indices), sorted; with tet10, edge `k`'s middle
    /// node has number `first_midside_tag + k`.
    pub edges: Vec<(u32, u32)>,
    pub first_midside_tag: u64,
    /// Named node sets (node numbers, ascending): ORIGIN, INSERTION (and one per patch when an
    /// attachment has several), SURFACE, one per other face group, and the pins, PIN_CENTRE
    /// and PIN_TURN.
    pub node_sets: Vec<(String, Vec<u64>)>,
    pub line: LineOfAction,
    /// The origin nodes held across the line of action: `[centre, turn]`.
    pub pins: [u64; 2],
}

impl<'a> FeModel<'a> {
    /// Builds the model of `field` (O(n log n) in the mesh size). Fails when the field has no
    /// origin or no insertion faces, or when their centroids coincide (no line of action).
    pub fn new(field: &'a Field, elements: Elements) -> Result<Self> {
        let mesh = &field.mesh;
        let (fibers, undefined_fibers) = element_fibers(field);
        let edges = if elements == Elements::Tet10 {
            crate::volume::refine::unique_edges(&mesh.tets)
        } else {
            Vec::new()
        };
        let first_midside_tag = mesh.node_tags.iter().max().map_or(1, |t| t + 1);
        let mut model = FeModel {
            field,
            elements,
            fibers,
            undefined_fibers,
            parts: element_parts(mesh),
            edges,
            first_midside_tag,
            node_sets: Vec::new(),
            line: line_of_action(field)?,
            pins: [0, 0],
        };
        model.node_sets = model.face_node_sets();
        model.pins = model.choose_pins();
        for (name, pin) in ["PIN_CENTRE", "PIN_TURN"].into_iter().zip(model.pins) {
            model.node_sets.push((name.into(), vec![pin]));
        }
        Ok(model)
    }

    /// The number of nodes, middle nodes included.
    pub fn node_count(&self) -> usize {
        self.field.mesh.nodes.len() + self.edges.len()
    }

    /// Every node's number and position: the mesh's, then the middle nodes in edge order.
    pub fn nodes(&self) -> impl Iterator<Item = (u64, DVec3)> + '_ {
        let mesh = &self.field.mesh;
        let corners = mesh
            .node_tags
            .iter()
            .copied()
            .zip(mesh.nodes.iter().copied());
        let middles = self.edges.iter().enumerate().map(|(k, &(a, b))| {
            let p = 0.5 * (mesh.nodes[a as usize] + mesh.nodes[b as usize]);
            (self.first_midside_tag + k as u64, p)
        });
        corners.chain(middles)
    }

    /// The node numbers of tet `t` in the solvers' order: the corners, then with tet10 the
    /// middles of edges 1-2, 2-3, 3-1, 1-4, 2-4, 3-4 (Abaqus C3D10, CalculiX and FEBio tet10).
    pub fn element_nodes(&self, t: usize) -> Vec<u64> {
        let mesh = &self.field.mesh;
        let tet = mesh.tets[t];
        let mut out: Vec<u64> = tet.iter().map(|&v| mesh.node_tags[v as usize]).collect();
        if self.elements == Elements::Tet10 {
            for (i, j) in [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)] {
                out.push(self.midside_tag(tet[i], tet[j]));
            }
        }
        out
    }

    /// The insertion's displacement along the line of action (mm).
    pub fn displacement(&self, strain: f64) -> f64 {
        strain * self.line.length
    }

    /// The node set called `name`, if any.
    pub fn node_set(&self, name: &str) -> Option<&[u64]> {
        self.node_sets
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, s)| s.as_slice())
    }

    fn midside_tag(&self, a: u32, b: u32) -> u64 {
        let key = crate::geom::edges::undirected(a, b);
        let k = self
            .edges
            .binary_search(&key)
            .expect("every tet edge is in the edge list");
        self.first_midside_tag + k as u64
    }

    /// The node numbers of the faces `faces` (their middle nodes too with tet10), ascending.
    fn face_nodes(&self, faces: impl Iterator<Item = usize>) -> Vec<u64> {
        let mesh = &self.field.mesh;
        let mut out = Vec::new();
        for f in faces {
            let [a, b, c] = mesh.faces[f];
            out.extend([a, b, c].map(|v| mesh.node_tags[v as usize]));
            if self.elements == Elements::Tet10 {
                out.extend([(a, b), (b, c), (c, a)].map(|(x, y)| self.midside_tag(x, y)));
            }
        }
        out.par_sort_unstable();
        out.dedup();
        out
    }

    fn face_node_sets(&self) -> Vec<(String, Vec<u64>)> {
        let mesh = &self.field.mesh;
        let mut sets = Vec::new();
        for label in [Label::Origin, Label::Insertion, Label::Free] {
            let faces = || (0..mesh.faces.len()).filter(move |&f| mesh.face_label[f] == label);
            let name = label.group_name().to_uppercase();
            sets.push((name.clone(), self.face_nodes(faces())));
            if label == Label::Free {
                continue;
            }
            let patches = crate::volume::boundary_labels::patches(&mesh.faces, |f| {
                mesh.face_label[f] == label
            });
            if patches.len() > 1 {
                for (k, patch) in patches.iter().enumerate() {
                    sets.push((
                        format!("{name}_{}", k + 1),
                        self.face_nodes(patch.iter().copied()),
                    ));
                }
            }
        }
        let standard = ["Origin", "Insertion", "Surface"];
        for (g, group) in mesh.groups.iter().enumerate() {
            if group.dim != 2 || standard.contains(&group.name.as_str()) {
                continue;
            }
            let faces = (0..mesh.faces.len()).filter(|&f| mesh.face_group[f] as usize == g);
            let nodes = self.face_nodes(faces);
            if !nodes.is_empty() {
                sets.push((set_name(&group.name), nodes));
            }
        }
        sets
    }

    /// The centre pin (the origin's corner node nearest its centroid) and the turning pin (the
    /// origin's corner node farthest from the centre pin across the line of action); sets
    /// `line.across` towards the turning pin. Lowest number on ties.
    fn choose_pins(&mut self) -> [u64; 2] {
        let mesh = &self.field.mesh;
        let mut origin: Vec<u32> = (0..mesh.faces.len())
            .filter(|&f| mesh.face_label[f] == Label::Origin)
            .flat_map(|f| mesh.faces[f])
            .collect();
        origin.sort_unstable_by_key(|&v| mesh.node_tags[v as usize]);
        origin.dedup();
        // The origin node with the least `score` (the first in number order on ties).
        let best = |score: &dyn Fn(DVec3) -> f64| -> Option<u32> {
            origin
                .iter()
                .copied()
                .fold(None, |best: Option<(f64, u32)>, v| {
                    let s = score(mesh.nodes[v as usize]);
                    match best {
                        Some((b, _)) if b <= s => best,
                        _ => Some((s, v)),
                    }
                })
                .map(|(_, v)| v)
        };
        let axis = self.line.axis;
        let centre = best(&|p| p.distance_squared(self.line.origin));
        let c = centre.map_or(self.line.origin, |v| mesh.nodes[v as usize]);
        let across = |p: DVec3| {
            let d = p - c;
            d - axis * d.dot(axis)
        };
        let turn = best(&|p| -across(p).length_squared());
        let d = turn.map_or(DVec3::ZERO, |v| across(mesh.nodes[v as usize]));
        self.line.across = if d.length() > 1e-9 * self.line.length {
            d.normalize()
        } else {
            super::fiber_frame::orthonormal_to(axis)
        };
        let tag = |v: Option<u32>| v.map_or(0, |v| mesh.node_tags[v as usize]);
        [tag(centre), tag(turn)]
    }
}

/// A set name solvers accept: the group's name in capitals, anything but letters, digits and
/// `_` turned into `_` (`inside:sheet` → `INSIDE_SHEET`).
fn set_name(group: &str) -> String {
    group
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_uppercase()
            } else {
                '_'
            }
        })
        .collect()
}

/// The line of action from the origin's area centroid to the insertion's.
fn line_of_action(field: &Field) -> Result<LineOfAction> {
    let mesh = &field.mesh;
    let centroid = |label: Label| -> Result<DVec3> {
        let (mut sum, mut area) = (DVec3::ZERO, 0.0);
        for (f, _) in mesh
            .faces
            .iter()
            .zip(&mesh.face_label)
            .filter(|(_, &l)| l == label)
        {
            let [a, b, c] = f.map(|v| mesh.nodes[v as usize]);
            let w = 0.5 * (b - a).cross(c - a).length();
            sum += w * (a + b + c) / 3.0;
            area += w;
        }
        if area > 0.0 {
            Ok(sum / area)
        } else {
            Err(Error::input(format!(
                "the field has no {} faces: a model is held at the origin and stretched at \
                 the insertion, so it needs both",
                label.group_name().to_lowercase()
            )))
        }
    };
    let (origin, insertion) = (centroid(Label::Origin)?, centroid(Label::Insertion)?);
    let length = origin.distance(insertion);
    let size = mesh
        .nodes
        .iter()
        .fold(crate::geom::Aabb::empty(), |b, &p| b.include_point(p))
        .diagonal();
    if length.is_nan() || length <= 1e-6 * size {
        return Err(Error::input(format!(
            "the origin's and the insertion's centroids coincide at ({:.3}, {:.3}, {:.3}): \
             the line of action along which the model is stretched is undefined",
            origin.x, origin.y, origin.z
        )));
    }
    let axis = (insertion - origin) / length;
    let (mut facing, mut area) = (0.0, 0.0);
    for (f, _) in mesh
        .faces
        .iter()
        .zip(&mesh.face_label)
        .filter(|(_, &l)| l == Label::Origin)
    {
        let [a, b, c] = f.map(|v| mesh.nodes[v as usize]);
        let n = 0.5 * (b - a).cross(c - a);
        facing += n.dot(axis).abs();
        area += n.length();
    }
    Ok(LineOfAction {
        origin,
        insertion,
        axis,
        length,
        across: super::fiber_frame::orthonormal_to(axis),
        origin_facing: facing / area,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::vtu::tests::solved_box;

    #[test]
    fn the_line_of_action_joins_the_attachments_centroids() {
        let f = solved_box();
        let m = FeModel::new(&f, Elements::Tet4).unwrap();
        // Origin: the top faces with x < 0.6 of the 1 x 1 x 2 box (cells 0.5 wide: x in 0-0.5).
        assert!((m.line.origin - DVec3::new(0.25, 0.5, 2.0)).length() < 1e-12);
        assert!((m.line.insertion - DVec3::new(0.5, 0.5, 0.0)).length() < 1e-12);
        assert!((m.line.length - (0.25f64 * 0.25 + 4.0).sqrt()).abs() < 1e-12);
        assert!(m.line.axis.dot(m.line.across).abs() < 1e-12);
        let facing = 2.0 / (0.25f64 * 0.25 + 4.0).sqrt();
        assert!((m.line.origin_facing - facing).abs() < 1e-12);
        assert_eq!(m.line.hold(Hold::Auto), Hold::Line);
        assert_eq!(m.line.hold(Hold::Fixed), Hold::Fixed);
        assert_eq!(m.node_count(), f.mesh.nodes.len());
        let origin = m.node_set("ORIGIN").unwrap();
        assert_eq!(
            origin.len(),
            2 * 4,
            "a 1 x 3 patch of top cells has 2 x 4 corners"
        );
        assert!(origin.contains(&m.pins[0]) && origin.contains(&m.pins[1]));
        assert_ne!(m.pins[0], m.pins[1]);
        let surface = m.node_set("SURFACE").unwrap();
        assert!(surface.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn quadratic_tets_get_one_shared_middle_node_per_edge() {
        let f = solved_box();
        let m = FeModel::new(&f, Elements::Tet10).unwrap();
        let nodes: Vec<(u64, DVec3)> = m.nodes().collect();
        assert_eq!(nodes.len(), m.node_count());
        // Euler for a tet mesh of a ball: V - E + F - T = 1.
        let faces = {
            let mut all: Vec<[u32; 3]> = f
                .mesh
                .tets
                .iter()
                .flat_map(|t| {
                    [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]].map(|ix| {
                        let mut k = ix.map(|i| t[i]);
                        k.sort_unstable();
                        k
                    })
                })
                .collect();
            all.sort_unstable();
            all.dedup();
            all.len()
        };
        let (v, e, t) = (f.mesh.nodes.len(), m.edges.len(), f.mesh.tets.len());
        assert_eq!(v as i64 - e as i64 + faces as i64 - t as i64, 1);
        let position: std::collections::HashMap<u64, DVec3> = nodes.into_iter().collect();
        for t in 0..f.mesh.tets.len() {
            let n = m.element_nodes(t);
            assert_eq!(n.len(), 10);
            let p: Vec<DVec3> = n.iter().map(|k| position[k]).collect();
            for (k, (i, j)) in [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]
                .into_iter()
                .enumerate()
            {
                assert!((p[4 + k] - 0.5 * (p[i] + p[j])).length() < 1e-12);
            }
        }
        // The origin's set holds its faces' corners and the middles of their edges.
        let origin_faces: Vec<[u32; 3]> = (0..f.mesh.faces.len())
            .filter(|&k| f.mesh.face_label[k] == Label::Origin)
            .map(|k| f.mesh.faces[k])
            .collect();
        let mut face_edges: Vec<(u32, u32)> = origin_faces
            .iter()
            .flat_map(|&[a, b, c]| [(a, b), (b, c), (c, a)].map(|(x, y)| (x.min(y), x.max(y))))
            .collect();
        face_edges.sort_unstable();
        face_edges.dedup();
        let corners = FeModel::new(&f, Elements::Tet4).unwrap();
        assert_eq!(
            m.node_set("ORIGIN").unwrap().len(),
            corners.node_set("ORIGIN").unwrap().len() + face_edges.len()
        );
    }

    #[test]
    fn materials_parse_validate_and_override() {
        let o =
            MaterialOverride::parse("e_fibre=10, nu_across=0.3", OptionName::ModelMuscle).unwrap();
        let m = TransverselyIsotropic::MUSCLE.with(&o);
        assert_eq!((m.e_fibre, m.nu_across, m.e_across), (10.0, 0.3, 0.0224));
        assert!((m.g_fibre() - 0.0224 / 2.6).abs() < 1e-15);
        for bad in ["e_fibre", "e_fibre=x", "young=3"] {
            let e = MaterialOverride::parse(bad, OptionName::ModelTendon)
                .unwrap_err()
                .to_string();
            assert!(e.contains("model.tendon"), "{e}");
        }
        let unstable = TransverselyIsotropic::isotropic(1.0, 0.5);
        assert!(unstable
            .validate(OptionName::ModelMuscle)
            .unwrap_err()
            .to_string()
            .contains("unstable"));
        let negative = TransverselyIsotropic::MUSCLE.with(&MaterialOverride {
            e_across: Some(-1.0),
            ..Default::default()
        });
        assert!(negative.validate(OptionName::ModelMuscle).is_err());
        TransverselyIsotropic::MUSCLE
            .validate(OptionName::ModelMuscle)
            .unwrap();
        TransverselyIsotropic::TENDON
            .validate(OptionName::ModelTendon)
            .unwrap();
        let file =
            MaterialFile::parse("[muscle]\ne_fibre = 2.0\n[tendon]\ne_across = 5.0\n").unwrap();
        assert_eq!(
            (file.muscle.e_fibre, file.tendon.e_across),
            (Some(2.0), Some(5.0))
        );
        assert!(MaterialFile::parse("[bone]\ne = 1\n").is_err());
        for strain in [0.0, f64::NAN, 1.5] {
            let o = ModelOptions {
                strain,
                ..Default::default()
            };
            assert!(o
                .validate()
                .unwrap_err()
                .to_string()
                .contains("model.strain"));
        }
    }
}
