//! A bipennate muscle with its central aponeurosis as a separate closed surface, built so
//! that the flux condition gives straight fibres at a chosen pennation angle: the check of
//! internal attachments (`inside:PATH`).
//!
//! Geometry (mm; depth along y over `DEPTH`): the muscle is a chevron prism. Each half is a
//! parallelepiped between its outer wall (the origin, the plane `x = ±(THICKNESS/2 + WIDTH)`)
//! and the sheet plane `x = ±THICKNESS/2`, sheared along z so that its other faces are
//! parallel to the fibre direction `d` at `angle` to the sheet; a web of the muscle between
//! the halves, `WEB` tall, runs under the sheet. The sheet is the box `|x| ≤ THICKNESS/2`
//! from `z = WEB` up through the muscle's top (which it pierces) and through both y faces:
//! inside the muscle along its lower border, reaching out of it elsewhere. With a uniform
//! flux on the walls and on the sheet and none elsewhere, the potential in each half is
//! linear along `d`: every fascicle is straight, `WIDTH / sin(angle)` long, and meets the
//! sheet at `angle`, except near the web.
//!
//! [`phantom`] is the pair as `fascicle phantom sheet-pennate` writes it: welded, the walls
//! in the face group `origin`.

use std::ops::RangeInclusive;

use glam::DVec3;

use super::{MAX_RESOLUTION, MIN_RESOLUTION, ORIGIN_GROUP, SURFACE_GROUP};
use crate::error::{Error, Result};
use crate::geom::TriMesh;
use crate::options::OptionName;

/// Normal distance from each outer wall to the sheet (mm).
pub const WIDTH: f64 = 10.0;
/// The sheet's thickness (mm).
pub const THICKNESS: f64 = 1.5;
/// The muscle's depth along y (mm).
pub const DEPTH: f64 = 12.0;
/// The height of the sheet and of each wall along z (mm).
pub const HEIGHT: f64 = 80.0;
/// The web of muscle under the sheet (mm).
pub const WEB: f64 = 1.0;
/// How far the sheet reaches out of the muscle (mm).
const OVERHANG: f64 = 2.0;

/// The pennation angles [`phantom`] builds (degrees).
pub const ANGLES: RangeInclusive<f64> = 10.0..=80.0;
/// The pennation angle `fascicle phantom sheet-pennate` builds by default (degrees).
pub const DEFAULT_ANGLE: f64 = 20.0;
/// The longest edge [`phantom`] makes at any resolution (mm): the sheet, 1.5 mm thick, keeps
/// at least one edge across.
const MAX_EDGE: f64 = 1.0;

/// The fascicles' length for `angle_deg`.
pub fn fibre_length(angle_deg: f64) -> f64 {
    WIDTH / angle_deg.to_radians().sin()
}

/// The x of the outer walls (the origin planes are `x >= WALL_X` and `x <= -WALL_X`).
pub const WALL_X: f64 = THICKNESS / 2.0 + WIDTH;

/// The muscle and the sheet (both closed, outward) for fibres at `angle_deg` (10-80) to the
/// sheet, triangles about `h` across.
pub fn build(angle_deg: f64, h: f64) -> (TriMesh, TriMesh) {
    let cot = 1.0 / angle_deg.clamp(10.0, 80.0).to_radians().tan();
    let (t, w, l) = (THICKNESS / 2.0, WIDTH, HEIGHT);
    // The chevron in the xz plane, counter-clockwise.
    let outline = [
        (-t - w, w * cot),
        (-t, 0.0),
        (t, 0.0),
        (t + w, w * cot),
        (t + w, w * cot + l),
        (t, l),
        (-t, l),
        (-t - w, w * cot + l),
    ];
    let (y0, y1) = (-DEPTH / 2.0, DEPTH / 2.0);
    let mut soup = Soup {
        h,
        tris: Vec::new(),
    };
    for k in 0..outline.len() {
        let (x0, z0) = outline[k];
        let (x1, z1) = outline[(k + 1) % outline.len()];
        soup.quad(
            [
                DVec3::new(x0, y0, z0),
                DVec3::new(x1, y0, z1),
                DVec3::new(x1, y1, z1),
                DVec3::new(x0, y1, z0),
            ],
            DVec3::new(z1 - z0, 0.0, x0 - x1),
        );
    }
    // Each cap in three quads that meet along the sheet's planes.
    for piece in [[0, 1, 6, 7], [1, 2, 5, 6], [2, 3, 4, 5]] {
        for (y, normal) in [(y0, -DVec3::Y), (y1, DVec3::Y)] {
            let corners = piece.map(|i| DVec3::new(outline[i].0, y, outline[i].1));
            soup.quad(corners, normal);
        }
    }
    let muscle = soup.mesh();
    let mut sheet = Soup {
        h,
        tris: Vec::new(),
    };
    let lo = DVec3::new(-t, y0 - OVERHANG, WEB);
    let hi = DVec3::new(t, y1 + OVERHANG, l + OVERHANG);
    sheet.cuboid(lo, hi);
    (muscle, sheet.mesh())
}

/// The muscle and its sheet for fibres at `angle_deg` to the sheet, welded, edges about
/// `DEPTH / resolution` (at most 1 mm): the muscle's two outer walls are the face group
/// `origin`, the rest `surface`; the sheet has no groups. Its runs take the walls as origin
/// (`plane:x>=WALL_X`, `plane:x<=-WALL_X` or the group) and the sheet as an internal insertion
/// (`inside:`), with the flux condition.
pub fn phantom(angle_deg: f64, resolution: usize) -> Result<(TriMesh, TriMesh)> {
    if !ANGLES.contains(&angle_deg) {
        let problem = format!(
            "must be from {} to {} degrees, not {angle_deg}",
            ANGLES.start(),
            ANGLES.end()
        );
        return Err(Error::option(OptionName::PhantomAngle, problem));
    }
    if !(MIN_RESOLUTION..=MAX_RESOLUTION).contains(&resolution) {
        let problem =
            format!("must be from {MIN_RESOLUTION} to {MAX_RESOLUTION}, not {resolution}");
        return Err(Error::option(OptionName::PhantomResolution, problem));
    }
    let h = (DEPTH / resolution as f64).min(MAX_EDGE);
    let (muscle, sheet) = build(angle_deg, h);
    let (mut muscle, _) = crate::surface::weld::weld(&muscle, 0.0);
    let (sheet, _) = crate::surface::weld::weld(&sheet, 0.0);
    muscle.groups = vec![SURFACE_GROUP.to_string(), ORIGIN_GROUP.to_string()];
    muscle.face_groups = muscle
        .triangles
        .iter()
        .map(|t| {
            let on_wall = t
                .iter()
                .all(|&v| muscle.vertices[v as usize].x.abs() >= WALL_X - 1e-9);
            u32::from(on_wall)
        })
        .collect();
    Ok((muscle, sheet))
}

/// Triangles as a soup (the pipeline's repair welds them), each oriented to a normal.
struct Soup {
    h: f64,
    tris: Vec<[DVec3; 3]>,
}

impl Soup {
    /// The quad `c` (corners in order around it) in a grid of cells about `h` across, its
    /// triangles facing `normal`.
    fn quad(&mut self, c: [DVec3; 4], normal: DVec3) {
        let nu = ((c[1] - c[0]).length() / self.h).round().max(1.0) as usize;
        let nv = ((c[3] - c[0]).length() / self.h).round().max(1.0) as usize;
        let at = |i: usize, j: usize| {
            let (u, v) = (i as f64 / nu as f64, j as f64 / nv as f64);
            c[0] * (1.0 - u) * (1.0 - v)
                + c[1] * u * (1.0 - v)
                + c[2] * u * v
                + c[3] * (1.0 - u) * v
        };
        for i in 0..nu {
            for j in 0..nv {
                let (a, b, d, e) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                for tri in [[a, b, d], [a, d, e]] {
                    let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
                    self.tris.push(if n.dot(normal) < 0.0 {
                        [tri[0], tri[2], tri[1]]
                    } else {
                        tri
                    });
                }
            }
        }
    }

    /// The six faces of the box from `lo` to `hi`, outward.
    fn cuboid(&mut self, lo: DVec3, hi: DVec3) {
        let p = |x: bool, y: bool, z: bool| {
            DVec3::new(
                if x { hi.x } else { lo.x },
                if y { hi.y } else { lo.y },
                if z { hi.z } else { lo.z },
            )
        };
        let f = false;
        let t = true;
        self.quad([p(f, f, f), p(t, f, f), p(t, t, f), p(f, t, f)], -DVec3::Z);
        self.quad([p(f, f, t), p(t, f, t), p(t, t, t), p(f, t, t)], DVec3::Z);
        self.quad([p(f, f, f), p(t, f, f), p(t, f, t), p(f, f, t)], -DVec3::Y);
        self.quad([p(f, t, f), p(t, t, f), p(t, t, t), p(f, t, t)], DVec3::Y);
        self.quad([p(f, f, f), p(f, t, f), p(f, t, t), p(f, f, t)], -DVec3::X);
        self.quad([p(t, f, f), p(t, t, f), p(t, t, t), p(t, f, t)], DVec3::X);
    }

    fn mesh(&self) -> TriMesh {
        let vertices: Vec<DVec3> = self.tris.iter().flatten().copied().collect();
        let triangles = (0..self.tris.len() as u32)
            .map(|k| [3 * k, 3 * k + 1, 3 * k + 2])
            .collect();
        TriMesh::new(vertices, triangles)
    }
}
