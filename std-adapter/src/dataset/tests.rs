//! Dataset tests on small datasets written to temporary folders in every layout, as plain
//! files and as `.tar.xz` archives.

use std::io::Write as _;
use std::path::Path;

use lense_core::Point;

use super::*;
use crate::io::pcd::{self, Encoding};

/// A cloud of `n` points, so each test view is recognisable by its size.
fn cloud(n: usize) -> PointCloud {
    PointCloud::from_points((0..n).map(|i| Point::xyz(i as f32, 1.0, 2.0)).collect())
}

fn bytes(n: usize) -> Vec<u8> {
    pcd::to_bytes(&cloud(n), Encoding::Binary).unwrap()
}

/// Writes each (relative path, point count) under `root`.
fn write_files(root: &Path, files: &[(&str, usize)]) {
    for (rel, n) in files {
        let path = root.join(rel);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, bytes(*n)).unwrap();
    }
}

/// Writes `<name>.tar.xz` under `root` holding each (member, point count).
fn write_archive(root: &Path, name: &str, members: &[(&str, usize)]) {
    let file = std::fs::File::create(root.join(format!("{name}.tar.xz"))).unwrap();
    let mut tar = tar::Builder::new(liblzma::write::XzEncoder::new(file, 6));
    for (member, n) in members {
        let mut header = tar::Header::new_gnu();
        if member.ends_with('/') {
            header.set_entry_type(tar::EntryType::Directory);
            header.set_size(0);
            header.set_cksum();
            tar.append_data(&mut header, member, &[][..]).unwrap();
            continue;
        }
        let data = bytes(*n);
        header.set_size(data.len() as u64);
        header.set_mode(0o644);
        header.set_cksum();
        tar.append_data(&mut header, member, data.as_slice())
            .unwrap();
    }
    tar.into_inner().unwrap().finish().unwrap().flush().unwrap();
}

/// (category, instance, point count) of every view, in order, from `load_all`.
fn summary(dataset: &Dataset) -> Vec<(String, Option<String>, usize)> {
    let clouds = dataset.load_all().unwrap();
    dataset
        .views()
        .iter()
        .zip(clouds)
        .map(|(v, c)| (v.category.clone(), v.instance.clone(), c.points.len()))
        .collect()
}

fn owned(rows: &[(&str, Option<&str>, usize)]) -> Vec<(String, Option<String>, usize)> {
    rows.iter()
        .map(|(c, i, n)| (c.to_string(), i.map(str::to_string), *n))
        .collect()
}

#[test]
fn category_folders_in_natural_order_with_strays_ignored() {
    let dir = tempfile::tempdir().unwrap();
    write_files(
        dir.path(),
        &[
            ("cup/cup_1.pcd", 5),
            ("bowl/bowl_10.pcd", 3),
            ("bowl/bowl_2.pcd", 2),
            ("bowl/bowl_0.pcd", 1),
            ("bowl/other.pcd", 9),
        ],
    );
    std::fs::write(dir.path().join("README.txt"), "not a view").unwrap();
    let dataset = Dataset::open(dir.path(), Layout::Auto).unwrap();
    assert_eq!(dataset.layout(), Layout::CategoryFolders);
    assert_eq!((dataset.archives(), dataset.ignored()), (0, 1));
    assert_eq!(dataset.categories(), ["bowl", "cup"]);
    assert_eq!(
        summary(&dataset),
        owned(&[
            ("bowl", None, 1),
            ("bowl", None, 2),
            ("bowl", None, 3),
            ("cup", None, 5)
        ])
    );
    let one = dataset.load(&dataset.views()[1]).unwrap();
    assert_eq!(one, cloud(2));
    assert_eq!(
        dataset.views()[1].source,
        ViewSource::File(dir.path().join("bowl/bowl_2.pcd"))
    );
}

/// Regression: links were neither folders nor files to the walk, so a dataset assembled
/// from symbolic links lost those views without a word.
#[cfg(unix)]
#[test]
fn symbolic_links_to_folders_and_views_are_followed() {
    let store = tempfile::tempdir().unwrap();
    write_files(store.path(), &[("bowl/bowl_0.pcd", 1), ("cup_1.pcd", 2)]);
    let dir = tempfile::tempdir().unwrap();
    let link = |target: &Path, rel: &str| {
        let at = dir.path().join(rel);
        std::fs::create_dir_all(at.parent().unwrap()).unwrap();
        std::os::unix::fs::symlink(target, at).unwrap();
    };
    link(&store.path().join("bowl"), "bowl");
    link(&store.path().join("cup_1.pcd"), "cup/cup_1.pcd");
    write_files(dir.path(), &[("cup/cup_0.pcd", 3)]);
    // A link back to the root does not loop for ever: the walk stops at its depth limit.
    link(dir.path(), "cup/again");
    let dataset = Dataset::open(dir.path(), Layout::Auto).unwrap();
    assert_eq!(
        summary(&dataset),
        owned(&[("bowl", None, 1), ("cup", None, 3), ("cup", None, 2)])
    );
    // A dangling link is an error naming it, not a silently missing view.
    std::fs::remove_file(dir.path().join("cup/again")).unwrap();
    link(&store.path().join("gone.pcd"), "cup/cup_2.pcd");
    let err = Dataset::open(dir.path(), Layout::Auto)
        .unwrap_err()
        .to_string();
    let dangling = dir.path().join("cup/cup_2.pcd");
    assert!(
        err.starts_with(&format!("{}: ", dangling.display())),
        "{err}"
    );
}

#[test]
fn each_layout_is_detected() {
    let dir = tempfile::tempdir().unwrap();
    let under = |name: &str| {
        let p = dir.path().join(name);
        std::fs::create_dir_all(&p).unwrap();
        p
    };
    let synthetic = under("synthetic");
    write_files(
        &synthetic,
        &[
            ("categories/mug/mug_0.pcd", 1),
            ("categories/mug/mug_1.pcd", 2),
        ],
    );
    let restaurant = under("restaurant");
    write_files(
        &restaurant,
        &[
            ("Bottle/Bottle_Object7.pcd", 1),
            ("Bottle/Bottle_Object12.pcd", 2),
            ("Knife/Knife_Object0.pcd", 3),
        ],
    );
    let washington = under("washington");
    write_files(
        &washington,
        &[
            ("apple/apple_2/apple_2_1_5.pcd", 1),
            ("apple/apple_1/apple_1_1_10.pcd", 2),
            ("apple/apple_1/apple_1_1_9.pcd", 3),
        ],
    );
    let open = |p: &Path| Dataset::open(p, Layout::Auto).unwrap();
    let s = open(&synthetic);
    assert_eq!(
        (s.layout(), summary(&s)),
        (
            Layout::CategoryFolders,
            owned(&[("mug", None, 1), ("mug", None, 2)])
        )
    );
    let r = open(&restaurant);
    assert_eq!(r.layout(), Layout::Restaurant);
    assert_eq!(
        summary(&r),
        owned(&[("Bottle", None, 1), ("Bottle", None, 2), ("Knife", None, 3)])
    );
    let w = open(&washington);
    assert_eq!(w.layout(), Layout::Washington);
    assert_eq!(
        summary(&w),
        owned(&[
            ("apple", Some("apple_1"), 3),
            ("apple", Some("apple_1"), 2),
            ("apple", Some("apple_2"), 1)
        ])
    );
    // Only Washington names instances, so only its summary has that column.
    let text = w.summary().unwrap().to_string();
    assert!(text.contains("category  views  instances  points per view\napple         3          2  min 1 / median 2 / max 3\n"), "{text}");
    let text = r.summary().unwrap().to_string();
    assert!(
        text.contains(
            "category  views  points per view\nBottle        2  min 1 / median 1 / max 2\n"
        ),
        "{text}"
    );
    let err = Dataset::open(&restaurant, Layout::Washington)
        .unwrap_err()
        .to_string();
    assert_eq!(
        err,
        format!(
            "{}: no views in the Washington RGB-D layout found",
            restaurant.display()
        )
    );
}

#[test]
fn archives_are_read_without_unpacking() {
    let dir = tempfile::tempdir().unwrap();
    write_archive(
        dir.path(),
        "cup",
        &[("cup/cup_1.pcd", 4), ("cup/cup_0.pcd", 3)],
    );
    write_archive(
        dir.path(),
        "bowl",
        &[("bowl/", 0), ("bowl/bowl_0.pcd", 1), ("bowl/bowl_1.pcd", 2)],
    );
    let dataset = Dataset::open(dir.path(), Layout::Auto).unwrap();
    assert_eq!(
        (dataset.layout(), dataset.archives()),
        (Layout::CategoryFolders, 2)
    );
    assert_eq!(
        summary(&dataset),
        owned(&[
            ("bowl", None, 1),
            ("bowl", None, 2),
            ("cup", None, 3),
            ("cup", None, 4)
        ])
    );
    let last = dataset.views().last().unwrap();
    assert_eq!(dataset.load(last).unwrap(), cloud(4));
    assert_eq!(
        last.source.to_string(),
        format!("{}:cup/cup_1.pcd", dir.path().join("cup.tar.xz").display())
    );
    // One archive on its own is a dataset too.
    let single = Dataset::open(&dir.path().join("cup.tar.xz"), Layout::Auto).unwrap();
    assert_eq!(single.views().len(), 2);
}

#[test]
fn broken_views_and_archives_are_named_in_errors() {
    let dir = tempfile::tempdir().unwrap();
    write_archive(dir.path(), "bowl", &[("bowl/bowl_0.pcd", 1)]);
    // A member that is not a PCD file.
    let file = std::fs::File::create(dir.path().join("cup.tar.xz")).unwrap();
    let mut tar = tar::Builder::new(liblzma::write::XzEncoder::new(file, 6));
    let mut header = tar::Header::new_gnu();
    header.set_size(5);
    header.set_cksum();
    tar.append_data(&mut header, "cup/cup_0.pcd", &b"hello"[..])
        .unwrap();
    tar.into_inner().unwrap().finish().unwrap();
    let dataset = Dataset::open(dir.path(), Layout::Auto).unwrap();
    let err = dataset.load_all().unwrap_err().to_string();
    let member = format!("{}:cup/cup_0.pcd", dir.path().join("cup.tar.xz").display());
    assert!(
        err.starts_with(&format!("{member}: PCD header line 1")),
        "{err}"
    );
    // A file named .tar.xz that is not one.
    std::fs::write(dir.path().join("fork.tar.xz"), b"not xz").unwrap();
    let err = Dataset::open(dir.path(), Layout::Auto)
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with(&format!(
            "{}: not a readable .tar.xz archive",
            dir.path().join("fork.tar.xz").display()
        )),
        "{err}"
    );
    let missing = dir.path().join("nope");
    assert!(
        Dataset::open(&missing, Layout::Auto)
            .unwrap_err()
            .to_string()
            .starts_with(&format!("{}: ", missing.display()))
    );
}
