//! The unit meshes (sphere, box, cylinder) that a glTF file scales onto each
//! segment and object.

use crate::geometry::contact::ContactShape;
use glam::Vec3;

/// Subdivisions of the unit sphere (rings) and of round meshes (segments).
pub const SPHERE_RINGS: usize = 12;
pub const ROUND_SEGMENTS: usize = 24;

/// A triangle mesh with per-vertex normals.
#[derive(Default)]
pub(super) struct UnitMesh {
    pub(super) positions: Vec<[f32; 3]>,
    pub(super) normals: Vec<[f32; 3]>,
    pub(super) indices: Vec<u16>,
}

pub(super) fn sphere() -> UnitMesh {
    let (rings, segs) = (SPHERE_RINGS, ROUND_SEGMENTS);
    let mut m = UnitMesh::default();
    for r in 0..=rings {
        let phi = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..=segs {
            let theta = std::f32::consts::TAU * s as f32 / segs as f32;
            let p = [phi.sin() * theta.cos(), phi.cos(), phi.sin() * theta.sin()];
            m.positions.push(p);
            m.normals.push(p);
        }
    }
    let row = (segs + 1) as u16;
    for r in 0..rings as u16 {
        for s in 0..segs as u16 {
            let (a, b) = (r * row + s, (r + 1) * row + s);
            m.indices.extend_from_slice(&[a, a + 1, b, b, a + 1, b + 1]);
        }
    }
    m
}

/// Faces of the unit box (-1..1), each with its own normal.
pub(super) fn cube() -> UnitMesh {
    let mut m = UnitMesh::default();
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let mut n = [0.0; 3];
            n[axis] = sign;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = m.positions.len() as u16;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut p = [0.0; 3];
                p[axis] = sign;
                p[u] = a;
                p[v] = b * sign;
                m.positions.push(p);
                m.normals.push(n);
            }
            m.indices
                .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    m
}

/// The unit cylinder: radius 1 about y, y from -1 to 1, with caps.
pub(super) fn cylinder() -> UnitMesh {
    let segs = ROUND_SEGMENTS;
    let mut m = UnitMesh::default();
    for s in 0..=segs {
        let t = std::f32::consts::TAU * s as f32 / segs as f32;
        let (x, z) = (t.cos(), -t.sin());
        for y in [-1.0, 1.0] {
            m.positions.push([x, y, z]);
            m.normals.push([x, 0.0, z]);
        }
    }
    for s in 0..segs as u16 {
        let (a, b) = (2 * s, 2 * s + 2);
        m.indices.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
    }
    for y in [-1.0f32, 1.0] {
        let centre = m.positions.len() as u16;
        m.positions.push([0.0, y, 0.0]);
        m.normals.push([0.0, y, 0.0]);
        for s in 0..=segs {
            let t = std::f32::consts::TAU * s as f32 / segs as f32;
            m.positions.push([t.cos(), y, -t.sin()]);
            m.normals.push([0.0, y, 0.0]);
        }
        for s in 0..segs as u16 {
            let (a, b) = (centre + 1 + s, centre + 2 + s);
            if y > 0.0 {
                m.indices.extend_from_slice(&[centre, a, b]);
            } else {
                m.indices.extend_from_slice(&[centre, b, a]);
            }
        }
    }
    m
}

/// Which unit mesh draws a shape, and the scale that fits it.
pub(super) fn mesh_for(shape: &ContactShape) -> (usize, Vec3) {
    match *shape {
        ContactShape::Ellipsoid { semi_axes } => (0, semi_axes),
        ContactShape::Sphere { radius } => (0, Vec3::splat(radius)),
        ContactShape::RoundBox { half_extents, radius } => (1, half_extents + Vec3::splat(radius)),
        ContactShape::Cuboid { half_extents } => (1, half_extents),
        ContactShape::Cylinder { radius, half_height } => (2, Vec3::new(radius, half_height, radius)),
    }
}
