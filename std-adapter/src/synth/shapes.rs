//! Procedural mesh primitives the built-in household-object library is made of: surfaces of
//! revolution (cans, bottles, cups, bowls, plates, cones, balls), boxes, and tubes swept
//! along a curve (handles, cutlery, bananas). Objects stand on z = 0 with z up, metres.

use super::mesh::{Colouring, Mesh};

/// Segments around the axis of revolved and swept shapes.
const SEGMENTS: usize = 32;

/// Revolves a profile of `(radius, height)` points (bottom to top) about the z axis. A
/// profile that starts and ends at radius 0 gives a closed surface; one that goes up the
/// outside and back down the inside gives a thin-walled vessel.
pub fn lathe(profile: &[[f32; 2]], rgb: [u8; 3]) -> Mesh {
    let mut positions = Vec::with_capacity(profile.len() * SEGMENTS);
    for &[r, z] in profile {
        for s in 0..SEGMENTS {
            let a = std::f32::consts::TAU * s as f32 / SEGMENTS as f32;
            positions.push([r * a.cos(), r * a.sin(), z]);
        }
    }
    let mut triangles = Vec::with_capacity(profile.len() * SEGMENTS * 2);
    for ring in 1..profile.len() {
        let (lo, hi) = ((ring - 1) * SEGMENTS, ring * SEGMENTS);
        for s in 0..SEGMENTS {
            let t = (s + 1) % SEGMENTS;
            let [a, b, c, d] = [lo + s, lo + t, hi + t, hi + s].map(|i| i as u32);
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    Mesh {
        positions,
        triangles,
        colouring: Colouring::Uniform(rgb),
    }
}

/// An axis-aligned box of `size` centred at `centre`.
pub fn cuboid(centre: [f32; 3], size: [f32; 3], rgb: [u8; 3]) -> Mesh {
    let h = size.map(|s| s / 2.0);
    let positions = (0..8)
        .map(|i| {
            let sign = |bit: usize| if i & bit == 0 { -1.0 } else { 1.0 };
            [
                centre[0] + sign(1) * h[0],
                centre[1] + sign(2) * h[1],
                centre[2] + sign(4) * h[2],
            ]
        })
        .collect();
    // Corner i has x from bit 0, y from bit 1, z from bit 2; two triangles per face.
    let faces = [
        [0, 2, 6, 4],
        [1, 5, 7, 3],
        [0, 4, 5, 1],
        [2, 3, 7, 6],
        [0, 1, 3, 2],
        [4, 6, 7, 5],
    ];
    let triangles = faces
        .iter()
        .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect();
    Mesh {
        positions,
        triangles,
        colouring: Colouring::Uniform(rgb),
    }
}

/// A sphere-topology ellipsoid with semi-axes `radii` centred at `centre`.
pub fn ellipsoid(centre: [f32; 3], radii: [f32; 3], rgb: [u8; 3]) -> Mesh {
    let profile: Vec<[f32; 2]> = (0..=16)
        .map(|i| {
            let polar = std::f32::consts::PI * i as f32 / 16.0;
            [polar.sin(), -polar.cos()]
        })
        .collect();
    let mut mesh = lathe(&profile, rgb);
    for p in &mut mesh.positions {
        *p = [0, 1, 2].map(|k| centre[k] + radii[k] * p[k]);
    }
    mesh
}

/// A tube of circular cross-section swept along the polyline `path` with one radius per
/// path point, its ends closed by flat caps. Extra points or radii beyond the shorter of
/// the two are ignored; fewer than two give an empty mesh.
pub fn tube(path: &[[f32; 3]], radii: &[f32], rgb: [u8; 3]) -> Mesh {
    let rings = path.len().min(radii.len());
    let path = &path[..rings];
    if rings < 2 {
        return Mesh {
            positions: vec![],
            triangles: vec![],
            colouring: Colouring::Uniform(rgb),
        };
    }
    let mut positions = Vec::with_capacity((path.len() + 1) * SEGMENTS);
    let mut triangles = Vec::new();
    let tangent = |i: usize| {
        let a = path[i.saturating_sub(1)];
        let b = path[(i + 1).min(path.len() - 1)];
        normalise(sub(b, a))
    };
    // Parallel transport of a normal along the path keeps the tube from twisting.
    let t0 = tangent(0);
    let helper = if t0[2].abs() < 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let mut normal = normalise(cross(cross(t0, helper), t0));
    for (i, (&centre, &r)) in path.iter().zip(radii).enumerate() {
        let t = tangent(i);
        normal = normalise(sub(normal, scale(t, dot(normal, t))));
        let binormal = cross(t, normal);
        for s in 0..SEGMENTS {
            let a = std::f32::consts::TAU * s as f32 / SEGMENTS as f32;
            let offset = add(scale(normal, r * a.cos()), scale(binormal, r * a.sin()));
            positions.push(add(centre, offset));
        }
        if i > 0 {
            let (lo, hi) = ((i - 1) * SEGMENTS, i * SEGMENTS);
            for s in 0..SEGMENTS {
                let n = (s + 1) % SEGMENTS;
                let [a, b, c, d] = [lo + s, lo + n, hi + n, hi + s].map(|v| v as u32);
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            }
        }
    }
    for (ring, &centre) in [(0, &path[0]), (rings - 1, &path[rings - 1])] {
        let hub = positions.len() as u32;
        positions.push(centre);
        for s in 0..SEGMENTS {
            let [a, b] = [s, (s + 1) % SEGMENTS].map(|v| (ring * SEGMENTS + v) as u32);
            triangles.push([hub, a, b]);
        }
    }
    Mesh {
        positions,
        triangles,
        colouring: Colouring::Uniform(rgb),
    }
}

/// Points of the circular arc in the x–z plane with `centre`, `radius`, from angle `from`
/// to `to` (radians, from +x towards +z), `n` + 1 points.
pub fn arc(centre: [f32; 3], radius: f32, from: f32, to: f32, n: usize) -> Vec<[f32; 3]> {
    (0..=n)
        .map(|i| {
            let a = from + (to - from) * i as f32 / n as f32;
            [
                centre[0] + radius * a.cos(),
                centre[1],
                centre[2] + radius * a.sin(),
            ]
        })
        .collect()
}

fn add(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn scale(a: [f32; 3], s: f32) -> [f32; 3] {
    a.map(|c| c * s)
}

fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn normalise(a: [f32; 3]) -> [f32; 3] {
    let n = dot(a, a).sqrt();
    if n > 0.0 {
        scale(a, 1.0 / n)
    } else {
        [1.0, 0.0, 0.0]
    }
}

#[cfg(test)]
mod tests {
    use super::super::mesh::Model;
    use super::*;

    fn bounds(mesh: Mesh) -> ([f32; 3], [f32; 3]) {
        mesh.validate().unwrap();
        Model { parts: vec![mesh] }.bounds()
    }

    fn close(a: [f32; 3], b: [f32; 3]) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-5)
    }

    #[test]
    fn lathe_spans_its_profile() {
        let (lo, hi) = bounds(lathe(
            &[[0.0, 0.0], [0.05, 0.0], [0.05, 0.1], [0.0, 0.1]],
            [0; 3],
        ));
        assert!(
            close(lo, [-0.05, -0.05, 0.0]) && close(hi, [0.05, 0.05, 0.1]),
            "{lo:?} {hi:?}"
        );
    }

    #[test]
    fn cuboid_and_ellipsoid_span_their_size() {
        let (lo, hi) = bounds(cuboid([1.0, 0.0, 0.5], [0.2, 0.4, 1.0], [0; 3]));
        assert!(close(lo, [0.9, -0.2, 0.0]) && close(hi, [1.1, 0.2, 1.0]));
        let (lo, hi) = bounds(ellipsoid([0.0, 0.0, 1.0], [0.1, 0.2, 0.3], [0; 3]));
        assert!(
            close(lo, [-0.1, -0.2, 0.7]) && close(hi, [0.1, 0.2, 1.3]),
            "{lo:?} {hi:?}"
        );
    }

    #[test]
    fn tube_follows_its_path_at_its_radius() {
        let path = arc([0.0; 3], 0.1, 0.0, std::f32::consts::PI, 12);
        let mesh = tube(&path, &[0.01; 13], [0; 3]);
        // Every ring vertex lies 0.01 from its path point.
        for (i, c) in path.iter().enumerate() {
            for v in &mesh.positions[i * SEGMENTS..(i + 1) * SEGMENTS] {
                assert!((dot(sub(*v, *c), sub(*v, *c)).sqrt() - 0.01).abs() < 1e-5);
            }
        }
        let (lo, hi) = bounds(mesh);
        assert!(
            (hi[2] - 0.11).abs() < 1e-3 && (lo[0] + 0.11).abs() < 1e-3,
            "{lo:?} {hi:?}"
        );
    }
}
