//! Geometry core, the ground layer every stage builds on: vectors, bounding boxes, the mesh
//! types (triangles: `TriMesh`; tetrahedra: `TetMesh`), their edges and incidence, the
//! triangle BVH and the queries built on it.

pub mod aabb;
pub mod bvh;
pub mod edges;
pub mod farthest_point;
pub mod incidence;
pub mod kuhn;
pub mod label;
pub mod polyline;
pub mod pseudo_normal;
pub mod segment_triangle;
pub mod surface_index;
pub mod symmetric_eigen;
pub mod tet_mesh;
pub mod tetrahedron;
pub mod tri_mesh;
pub mod triangle;
pub mod triangle_intersection;
pub mod winding_number;

pub use aabb::Aabb;
pub use bvh::Bvh;
pub use glam::DVec3;
pub use label::Label;
pub use surface_index::{Closest, SurfaceIndex};
pub use tet_mesh::{PhysicalGroup, TetMesh};
pub use tri_mesh::{TriMesh, UNNAMED_GROUP};
pub use winding_number::FastWindingNumber;
