//! `lense::synth` end to end (issue 3): a tiny generation has the asked-for categories,
//! instances and views in the category-folder layout, is byte-identical for the same seed,
//! matches the in-memory generation when read back through `lense::io`, varies along the
//! trajectory; the YCB meshes in ../shared render, the banana's colours coming from its
//! texture.

use std::collections::BTreeMap;
use std::path::Path;

use lense::dataset::{Dataset, Layout};
use lense::io::read_cloud;
use lense::synth::mesh::Colouring;
use lense::synth::{self, SynthConfig, generate, generate_to_dir, mesh_library};
use lense_tests::shared_dir;

fn tiny(seed: u64) -> SynthConfig {
    SynthConfig {
        categories: Some(3),
        instances: 2,
        views: 4,
        seed,
        ..SynthConfig::default()
    }
}

/// Every file under `dir` (relative path → bytes).
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let rel = path
                    .strip_prefix(dir)
                    .unwrap()
                    .to_string_lossy()
                    .into_owned();
                out.insert(rel, std::fs::read(&path).unwrap());
            }
        }
    }
    out
}

#[test]
fn tiny_generation_has_the_layout_and_counts_asked_for() {
    let dir = tempfile::tempdir().unwrap();
    let written = generate_to_dir(&tiny(5), dir.path()).unwrap();
    assert_eq!(written, 3 * 2 * 4);
    let names = ["can", "bottle", "mug"];
    for name in names {
        for i in 0..8 {
            let path = dir.path().join(name).join(format!("{name}_{i}.pcd"));
            let cloud = read_cloud(&path).unwrap_or_else(|e| panic!("{e}"));
            let bytes = std::fs::read(&path).unwrap();
            let header = String::from_utf8_lossy(&bytes[..bytes.len().min(400)]).into_owned();
            assert!(
                header.contains("\nDATA binary\n"),
                "{}: not binary PCD",
                path.display()
            );
            // A Kinect view of a tabletop object at about a metre.
            assert!(
                (200..20_000).contains(&cloud.points.len()),
                "{}: {}",
                path.display(),
                cloud.points.len()
            );
        }
    }
    let all = files(dir.path());
    assert_eq!(all.len(), 3 * 8 + 1, "{:?}", all.keys().collect::<Vec<_>>());
    let manifest = String::from_utf8(all[synth::MANIFEST].clone()).unwrap();
    let lines: Vec<&str> = manifest.lines().collect();
    assert_eq!(lines[0], "file,category,instance,view");
    assert_eq!(lines.len(), 1 + 24);
    assert_eq!(lines[1], "can/can_0.pcd,can,can_0,0");
    assert_eq!(lines[6], "can/can_5.pcd,can,can_1,1");
    assert_eq!(lines[24], "mug/mug_7.pcd,mug,mug_1,3");
}

#[test]
fn the_dataset_reader_takes_the_output_as_category_folders() {
    let dir = tempfile::tempdir().unwrap();
    generate_to_dir(&tiny(2), dir.path()).unwrap();
    let set = Dataset::open(dir.path(), Layout::Auto).unwrap();
    assert_eq!(set.layout(), Layout::CategoryFolders);
    assert_eq!(set.categories(), ["bottle", "can", "mug"]);
    assert_eq!(set.views().len(), 24);
    assert_eq!(set.ignored(), 0);
    let clouds = set.load_all().unwrap();
    assert!(clouds.iter().all(|c| c.points.len() >= 200));
}

#[test]
fn same_seed_gives_identical_files_and_another_seed_does_not() {
    let (a, b, c) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    generate_to_dir(&tiny(11), a.path()).unwrap();
    generate_to_dir(&tiny(11), b.path()).unwrap();
    generate_to_dir(&tiny(12), c.path()).unwrap();
    let (fa, fb, fc) = (files(a.path()), files(b.path()), files(c.path()));
    assert_eq!(fa, fb);
    assert_eq!(fa.keys().collect::<Vec<_>>(), fc.keys().collect::<Vec<_>>());
    let differing = fa.iter().filter(|(k, v)| fc[*k] != **v).count();
    assert!(differing >= 24, "only {differing} files differ");
}

#[test]
fn files_hold_exactly_the_in_memory_views() {
    let config = SynthConfig {
        categories: Some(2),
        instances: 1,
        views: 3,
        ..tiny(3)
    };
    let dir = tempfile::tempdir().unwrap();
    generate_to_dir(&config, dir.path()).unwrap();
    let views = generate(&config).unwrap();
    assert_eq!(views.len(), 6);
    for (k, v) in views.iter().enumerate() {
        let cat = if k < 3 { "can" } else { "bottle" };
        assert_eq!(
            (v.category.as_str(), v.instance.as_str(), v.view),
            (cat, format!("{cat}_0").as_str(), k % 3)
        );
        let file = dir.path().join(cat).join(format!("{cat}_{}.pcd", k % 3));
        let back = read_cloud(&file).unwrap();
        assert_eq!(back.points, v.cloud.points);
        assert_eq!(back.viewpoint, v.cloud.viewpoint);
    }
}

#[test]
fn kinect_noise_is_on_by_default_and_only_moves_the_points() {
    let clean = SynthConfig {
        noise: false,
        ..tiny(4)
    };
    assert!(SynthConfig::default().noise);
    let (a, b) = (generate(&tiny(4)).unwrap(), generate(&clean).unwrap());
    assert_eq!(a.len(), b.len());
    let mut moved = 0;
    for (noisy, exact) in a.iter().zip(&b) {
        // The same object at the same pose: only the measured depths differ.
        assert_eq!(noisy.cloud.viewpoint, exact.cloud.viewpoint);
        let n = noisy.cloud.points.len() as f32;
        assert!((n / exact.cloud.points.len() as f32 - 1.0).abs() < 0.05);
        moved += usize::from(noisy.cloud.points != exact.cloud.points);
    }
    assert_eq!(moved, a.len());
}

#[test]
fn views_along_the_trajectory_differ_in_distance_and_side_seen() {
    let config = SynthConfig {
        categories: Some(6),
        instances: 1,
        views: 12,
        noise: false,
        ..tiny(1)
    };
    let views = generate(&config).unwrap();
    let boxes: Vec<_> = views
        .iter()
        .filter(|v| v.category == "cereal_box")
        .collect();
    assert_eq!(boxes.len(), 12);
    let distance = |v: &[f32; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let d: Vec<f32> = boxes.iter().map(|v| distance(&v.cloud.viewpoint)).collect();
    let (near, far) = d
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(
        far - near > 0.25 && near > 0.4 && far < 3.0,
        "{near}..{far}"
    );
    // Nearer views hold more points: the same box looks bigger.
    let count = |i: usize| boxes[i].cloud.points.len() as f32;
    let (i_near, i_far) = (
        d.iter().position(|&x| x == near).unwrap(),
        d.iter().position(|&x| x == far).unwrap(),
    );
    assert!(
        count(i_near) > 1.3 * count(i_far),
        "{} vs {}",
        count(i_near),
        count(i_far)
    );
    // The object turns: the horizontal direction to the camera changes from view to view.
    for pair in boxes.windows(2) {
        let [a, b] = [pair[0].cloud.viewpoint, pair[1].cloud.viewpoint];
        let angle = (a[1].atan2(a[0]) - b[1].atan2(b[0])).rem_euclid(std::f32::consts::TAU);
        assert!(
            angle > 0.2 && angle < std::f32::consts::TAU - 0.2,
            "{angle}"
        );
    }
    // Every point lies on the box's surface (object frame, bottom on z = 0).
    let top = boxes[0]
        .cloud
        .points
        .iter()
        .map(|p| p.z)
        .fold(0.0, f32::max);
    assert!(
        boxes
            .iter()
            .flat_map(|v| &v.cloud.points)
            .all(|p| p.z > -1e-3 && p.z < top + 1e-3)
    );
}

#[test]
#[ignore = "needs ../shared"]
fn ycb_banana_is_coloured_from_its_texture_and_the_box_from_its_material() {
    let ycb = shared_dir().join("meshes/ycb");
    let banana =
        synth::obj::load_obj(&ycb.join("YcbBanana/textured_simple_reoriented.obj")).unwrap();
    assert!(matches!(
        banana.parts[0].colouring,
        Colouring::Textured { .. }
    ));
    let library = mesh_library(&ycb).unwrap();
    assert_eq!(library.len(), 10);
    assert_eq!(library[0].name, "YcbBanana");
    let config = SynthConfig {
        library,
        views: 2,
        noise: false,
        ..SynthConfig::default()
    };
    let views = generate(&config).unwrap();
    assert_eq!(views.len(), 10 * 2);
    let mean = |cat: &str| {
        let pts: Vec<_> = views
            .iter()
            .filter(|v| v.category == cat)
            .flat_map(|v| &v.cloud.points)
            .collect();
        assert!(pts.len() > 400, "{cat}: {}", pts.len());
        let n = pts.len() as f32;
        [
            pts.iter().map(|p| f32::from(p.r)).sum::<f32>() / n,
            pts.iter().map(|p| f32::from(p.g)).sum::<f32>() / n,
            pts.iter().map(|p| f32::from(p.b)).sum::<f32>() / n,
        ]
    };
    // The banana texture is yellow: much more red and green than blue.
    let [r, g, b] = mean("YcbBanana");
    assert!(
        r > b + 60.0 && g > b + 40.0,
        "banana mean colour {r} {g} {b}"
    );
    // The cracker box names a texture that is not shipped: its Kd 0.639 grey (163) is used.
    assert_eq!(mean("YcbCrackerBox"), [163.0; 3]);
}
