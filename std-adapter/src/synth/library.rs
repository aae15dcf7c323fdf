//! The built-in procedural household-object library (issue 3): fourteen categories, each a
//! recipe that draws a new instance's sizes, proportions and colours from the instance's
//! random generator. Several categories are deliberately alike (mug/cup/can, bowl/plate,
//! ball/apple, spoon/fork/knife), the fine-grained pairs the paper's synthetic set has
//! (§4.1: "spoon vs. fork").

use std::f32::consts::{FRAC_PI_2, PI};

use rand::RngExt;
use rand::rngs::Xoshiro256PlusPlus;

use super::mesh::{Mesh, Model};
use super::shapes::{arc, cuboid, ellipsoid, lathe, tube};

/// The random generator an instance is drawn from.
pub type InstanceRng = Xoshiro256PlusPlus;

/// A category's recipe: one instance per call.
pub type Recipe = fn(&mut InstanceRng) -> Model;

/// The library: category names and their recipes, in a fixed order.
pub const CATEGORIES: [(&str, Recipe); 14] = [
    ("can", can),
    ("bottle", bottle),
    ("mug", mug),
    ("bowl", bowl),
    ("plate", plate),
    ("cereal_box", cereal_box),
    ("ball", ball),
    ("cup", cup),
    ("cone", cone),
    ("spoon", spoon),
    ("fork", fork),
    ("knife", knife),
    ("banana", banana),
    ("apple", apple),
];

const METAL: [u8; 3] = [180, 182, 188];
const BRIGHT: [[u8; 3]; 8] = [
    [200, 30, 35],
    [30, 90, 190],
    [240, 200, 30],
    [40, 150, 60],
    [230, 120, 20],
    [130, 50, 160],
    [235, 235, 230],
    [30, 30, 35],
];

fn uniform(rng: &mut InstanceRng, lo: f32, hi: f32) -> f32 {
    lo + (hi - lo) * rng.random::<f32>()
}

/// One colour of `palette`, each channel shifted by up to ±20.
fn colour(rng: &mut InstanceRng, palette: &[[u8; 3]]) -> [u8; 3] {
    let base = palette
        .get(rng.random_range(0..palette.len().max(1)))
        .copied()
        .unwrap_or(METAL);
    base.map(|c| (f32::from(c) + uniform(rng, -20.0, 20.0)).clamp(0.0, 255.0) as u8)
}

fn model(parts: Vec<Mesh>) -> Model {
    Model { parts }
}

fn can(rng: &mut InstanceRng) -> Model {
    let (r, h) = (uniform(rng, 0.03, 0.05), uniform(rng, 0.08, 0.16));
    let rim = 0.006;
    let body = lathe(&[[r, rim], [r, h - rim]], colour(rng, &BRIGHT));
    let bottom = lathe(&[[0.0, 0.0], [r * 0.92, 0.0], [r, rim]], METAL);
    let top = lathe(&[[r, h - rim], [r * 0.92, h], [0.0, h]], METAL);
    model(vec![body, bottom, top])
}

fn bottle(rng: &mut InstanceRng) -> Model {
    let (r, h) = (uniform(rng, 0.028, 0.045), uniform(rng, 0.18, 0.3));
    let neck = uniform(rng, 0.01, 0.016);
    let shoulder = h * uniform(rng, 0.5, 0.68);
    let neck_start = h * uniform(rng, 0.78, 0.86);
    let mut profile = vec![[0.0, 0.0], [r, 0.0]];
    profile.extend((0..=6).map(|i| {
        let s = i as f32 / 6.0;
        let blend = 0.5 - 0.5 * (PI * s).cos();
        [
            r + (neck - r) * blend,
            shoulder + (neck_start - shoulder) * s,
        ]
    }));
    let cap_start = h - 0.022;
    profile.extend([[neck, cap_start], [0.0, cap_start]]);
    let glass = [
        [40, 120, 50],
        [110, 60, 25],
        [60, 110, 190],
        [200, 210, 215],
        [220, 60, 40],
    ];
    let body = lathe(&profile, colour(rng, &glass));
    let cap_r = neck * 1.2;
    let cap = lathe(
        &[[0.0, cap_start], [cap_r, cap_start], [cap_r, h], [0.0, h]],
        colour(rng, &BRIGHT),
    );
    model(vec![body, cap])
}

/// A thin-walled vessel whose outside runs from radius `bottom` to `top` over height `h`.
fn vessel(bottom: f32, top: f32, h: f32, wall: f32, rgb: [u8; 3]) -> Mesh {
    lathe(
        &[
            [0.0, 0.0],
            [bottom, 0.0],
            [top, h],
            [top - wall, h],
            [bottom - wall, wall],
            [0.0, wall],
        ],
        rgb,
    )
}

fn mug(rng: &mut InstanceRng) -> Model {
    let (r, h) = (uniform(rng, 0.035, 0.05), uniform(rng, 0.08, 0.115));
    let rgb = colour(rng, &BRIGHT);
    let body = vessel(r, r, h, 0.005, rgb);
    let reach = h * uniform(rng, 0.28, 0.38);
    let path = arc([r - 0.002, 0.0, h * 0.52], reach, -FRAC_PI_2, FRAC_PI_2, 12);
    let handle = tube(&path, &[uniform(rng, 0.005, 0.008); 13], rgb);
    model(vec![body, handle])
}

fn cup(rng: &mut InstanceRng) -> Model {
    let bottom = uniform(rng, 0.022, 0.03);
    let top = bottom * uniform(rng, 1.3, 1.6);
    let h = uniform(rng, 0.08, 0.12);
    model(vec![vessel(bottom, top, h, 0.003, colour(rng, &BRIGHT))])
}

fn bowl(rng: &mut InstanceRng) -> Model {
    let (r, depth, wall) = (uniform(rng, 0.06, 0.1), uniform(rng, 0.035, 0.07), 0.005);
    let foot = r * uniform(rng, 0.35, 0.5);
    let outside: Vec<[f32; 2]> = (0..=8)
        .map(|i| {
            let phi = FRAC_PI_2 * i as f32 / 8.0;
            [foot + (r - foot) * phi.sin(), depth * (1.0 - phi.cos())]
        })
        .collect();
    let mut profile = vec![[0.0, 0.0]];
    profile.extend(outside.iter().copied());
    profile.extend(outside.iter().rev().map(|&[x, z]| [x - wall, z + wall]));
    profile.push([0.0, wall]);
    model(vec![lathe(&profile, colour(rng, &BRIGHT))])
}

fn plate(rng: &mut InstanceRng) -> Model {
    let (r, rim) = (uniform(rng, 0.09, 0.13), uniform(rng, 0.012, 0.022));
    let flat = r * uniform(rng, 0.55, 0.7);
    let profile = [
        [0.0, 0.0],
        [flat, 0.0],
        [r, rim],
        [r - 0.004, rim],
        [flat, 0.004],
        [0.0, 0.004],
    ];
    model(vec![lathe(&profile, colour(rng, &BRIGHT))])
}

fn cereal_box(rng: &mut InstanceRng) -> Model {
    let size = [
        uniform(rng, 0.14, 0.22),
        uniform(rng, 0.05, 0.08),
        uniform(rng, 0.2, 0.3),
    ];
    model(vec![cuboid(
        [0.0, 0.0, size[2] / 2.0],
        size,
        colour(rng, &BRIGHT),
    )])
}

fn ball(rng: &mut InstanceRng) -> Model {
    let r = uniform(rng, 0.03, 0.11);
    model(vec![ellipsoid([0.0, 0.0, r], [r; 3], colour(rng, &BRIGHT))])
}

fn apple(rng: &mut InstanceRng) -> Model {
    let r = uniform(rng, 0.035, 0.048);
    let squash = uniform(rng, 0.82, 0.95);
    let skin = [[190, 25, 30], [120, 180, 50], [220, 170, 40]];
    let body = ellipsoid(
        [0.0, 0.0, r * squash],
        [r, r, r * squash],
        colour(rng, &skin),
    );
    let top = 2.0 * r * squash;
    let stem = tube(
        &[[0.0, 0.0, top - 0.01], [0.002, 0.0, top + 0.012]],
        &[0.0025; 2],
        [90, 60, 30],
    );
    model(vec![body, stem])
}

fn cone(rng: &mut InstanceRng) -> Model {
    let (r, h) = (uniform(rng, 0.04, 0.07), uniform(rng, 0.1, 0.22));
    let rgb = colour(rng, &[[240, 100, 20], [230, 200, 30], [230, 230, 225]]);
    let body = lathe(&[[0.0, 0.01], [r, 0.01], [r * 0.12, h], [0.0, h]], rgb);
    let base = cuboid([0.0, 0.0, 0.005], [2.3 * r, 2.3 * r, 0.01], rgb);
    model(vec![body, base])
}

/// A cutlery handle along +x from the origin, rising slightly, with a length drawn from
/// `length` and a radius from `radius` (metres, `[lo, hi]`).
fn handle(rng: &mut InstanceRng, length: [f32; 2], radius: [f32; 2], rgb: [u8; 3]) -> Mesh {
    let length = uniform(rng, length[0], length[1]);
    let radius = uniform(rng, radius[0], radius[1]);
    let rise = uniform(rng, 0.005, 0.015);
    let path: Vec<[f32; 3]> = (0..=8)
        .map(|i| {
            let s = i as f32 / 8.0;
            [length * s, 0.0, radius + rise * s * s]
        })
        .collect();
    let radii: Vec<f32> = (0..=8)
        .map(|i| radius * (1.0 - 0.25 * i as f32 / 8.0))
        .collect();
    tube(&path, &radii, rgb)
}

fn cutlery_colour(rng: &mut InstanceRng) -> [u8; 3] {
    colour(rng, &[METAL, METAL, [235, 235, 230], [30, 30, 35]])
}

fn spoon(rng: &mut InstanceRng) -> Model {
    let rgb = cutlery_colour(rng);
    let stick = handle(rng, [0.11, 0.16], [0.0035, 0.0045], rgb);
    let a = uniform(rng, 0.022, 0.03);
    let bowl = ellipsoid(
        [-a, 0.0, 0.006],
        [a, a * uniform(rng, 0.55, 0.7), 0.006],
        rgb,
    );
    model(vec![stick, bowl])
}

fn fork(rng: &mut InstanceRng) -> Model {
    let rgb = cutlery_colour(rng);
    let stick = handle(rng, [0.11, 0.16], [0.0035, 0.0045], rgb);
    let (width, tine) = (uniform(rng, 0.02, 0.026), uniform(rng, 0.03, 0.04));
    let mut parts = vec![
        stick,
        cuboid([-0.01, 0.0, 0.004], [0.022, width, 0.003], rgb),
    ];
    for k in 0..4 {
        let y = width * (k as f32 / 3.0 - 0.5) * 0.85;
        parts.push(cuboid(
            [-0.021 - tine / 2.0, y, 0.004],
            [tine, 0.0028, 0.0028],
            rgb,
        ));
    }
    model(parts)
}

fn knife(rng: &mut InstanceRng) -> Model {
    let rgb = cutlery_colour(rng);
    let stick = handle(rng, [0.08, 0.11], [0.006, 0.008], rgb);
    let (blade, width) = (uniform(rng, 0.09, 0.13), uniform(rng, 0.016, 0.024));
    let edge = cuboid([-blade / 2.0, 0.0, 0.006], [blade, width, 0.0025], METAL);
    model(vec![stick, edge])
}

fn banana(rng: &mut InstanceRng) -> Model {
    let bend = uniform(rng, 0.1, 0.16);
    let span = uniform(rng, 1.0, 1.4);
    let thick = uniform(rng, 0.015, 0.021);
    // The arc lies in the x–z plane; swap y and z so the banana lies curved on the table.
    let path: Vec<[f32; 3]> = arc(
        [0.0; 3],
        bend,
        FRAC_PI_2 - span / 2.0,
        FRAC_PI_2 + span / 2.0,
        16,
    )
    .into_iter()
    .map(|[x, y, z]| [x, z - bend, thick + y])
    .collect();
    let radii: Vec<f32> = (0..=16)
        .map(|i| (thick * (PI * i as f32 / 16.0).sin().powf(0.6)).max(0.004))
        .collect();
    let skin = [[230, 200, 50], [200, 210, 60], [225, 180, 40]];
    model(vec![tube(&path, &radii, colour(rng, &skin))])
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::super::mesh::Colouring;
    use super::*;

    #[test]
    fn every_recipe_gives_a_valid_tabletop_sized_object() {
        for (name, recipe) in CATEGORIES {
            let mut rng = InstanceRng::seed_from_u64(7);
            let m = recipe(&mut rng);
            m.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
            let (lo, hi) = m.bounds();
            let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f32::max);
            assert!((0.05..0.35).contains(&extent), "{name}: {extent}");
            assert!(lo[2] > -1e-4, "{name} goes below the table: {lo:?}");
        }
    }

    #[test]
    fn at_least_twelve_distinct_categories() {
        let mut names: Vec<&str> = CATEGORIES.iter().map(|(name, _)| *name).collect();
        assert!(names.len() >= 12);
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), CATEGORIES.len());
    }

    #[test]
    fn instances_vary_in_colour_and_proportion() {
        for (name, recipe) in CATEGORIES {
            let instances: Vec<Model> = (0..6)
                .map(|seed| recipe(&mut InstanceRng::seed_from_u64(seed)))
                .collect();
            let colours: Vec<[u8; 3]> = instances
                .iter()
                .map(|m| match m.parts.first().map(|p| &p.colouring) {
                    Some(Colouring::Uniform(rgb)) => *rgb,
                    other => panic!("{name}: {other:?}"),
                })
                .collect();
            assert!(
                colours.iter().any(|c| *c != colours[0]),
                "{name}: one colour {colours:?}"
            );
            // Proportion: the ratio of the largest to the smallest extent (a ball is round).
            let ratio = |m: &Model| {
                let (lo, hi) = m.bounds();
                let e = [0, 1, 2].map(|k| hi[k] - lo[k]);
                e.iter().copied().fold(0.0, f32::max) / e.iter().copied().fold(f32::MAX, f32::min)
            };
            let ratios: Vec<f32> = instances.iter().map(ratio).collect();
            let spread = ratios.iter().copied().fold(0.0, f32::max)
                / ratios.iter().copied().fold(f32::MAX, f32::min);
            if name == "ball" {
                assert!(spread < 1.01, "{name}: {ratios:?}");
            } else {
                assert!(spread > 1.02, "{name}: proportions {ratios:?}");
            }
        }
    }

    #[test]
    fn instances_vary_and_repeat_with_the_seed() {
        for (name, recipe) in CATEGORIES {
            let bounds = |seed| recipe(&mut InstanceRng::seed_from_u64(seed)).bounds();
            assert_eq!(bounds(1), bounds(1), "{name}");
            assert_ne!(bounds(1), bounds(2), "{name}");
        }
    }
}
