//! Dataset layouts: how a view's relative path names its category and instance.
//!
//! * category folders, `<cat>/<cat>_<i>.pcd` (the paper's synthetic set; also under a
//!   `categories/` folder, and inside `<cat>.tar.xz` archives as in the Restaurant copy in
//!   `shared/datasets/restaurant/`);
//! * the Restaurant object dataset, `<Category>/<Category>_Object<n>.pcd`;
//! * Washington RGB-D, `<cat>/<cat>_<inst>/<cat>_<inst>_<video>_<frame>.pcd`, the instance
//!   being the second folder.

use std::fmt;

/// A dataset layout, or [`Layout::Auto`] to pick the one that matches the most views.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Layout {
    /// Detect: the layout matching the most files (ties: Washington, Restaurant, folders).
    Auto,
    /// `<cat>/<cat>_<i>.pcd`, optionally under `categories/`.
    CategoryFolders,
    /// `<Category>/<Category>_Object<n>.pcd`.
    Restaurant,
    /// `<cat>/<cat>_<inst>/<cat>_<inst>_<video>_<frame>.pcd`.
    Washington,
}

impl Layout {
    /// The concrete layouts, in the order that wins ties in detection.
    pub const CONCRETE: [Layout; 3] = [
        Layout::Washington,
        Layout::Restaurant,
        Layout::CategoryFolders,
    ];
}

impl fmt::Display for Layout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Layout::Auto => "auto",
            Layout::CategoryFolders => "category folders",
            Layout::Restaurant => "Restaurant object dataset",
            Layout::Washington => "Washington RGB-D",
        })
    }
}

/// What a layout reads from one relative path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Labels {
    /// Category name.
    pub category: String,
    /// Instance name (Washington only).
    pub instance: Option<String>,
    /// The numbers in the file name, for natural ordering (`_2` before `_10`).
    pub numbers: Vec<u64>,
}

/// Reads `path` (`/`-separated, relative to the dataset root) under `layout`; `None` when
/// the path does not follow it or is not a `.pcd`/`.ply` file.
pub fn classify(layout: Layout, path: &str) -> Option<Labels> {
    let (dirs, file) = path.rsplit_once('/')?;
    let stem = file
        .strip_suffix(".pcd")
        .or_else(|| file.strip_suffix(".ply"))?;
    let dirs: Vec<&str> = dirs.split('/').collect();
    match (layout, dirs.as_slice()) {
        (Layout::CategoryFolders, [cat] | ["categories", cat]) => {
            let i = number(stem.strip_prefix(cat)?.strip_prefix('_')?)?;
            Some(Labels {
                category: cat.to_string(),
                instance: None,
                numbers: vec![i],
            })
        }
        (Layout::Restaurant, [cat]) => {
            let n = number(stem.strip_prefix(cat)?.strip_prefix("_Object")?)?;
            Some(Labels {
                category: cat.to_string(),
                instance: None,
                numbers: vec![n],
            })
        }
        (Layout::Washington, [cat, inst]) => {
            inst.strip_prefix(cat)?
                .strip_prefix('_')
                .filter(|s| !s.is_empty())?;
            let (video, frame) = stem
                .strip_prefix(inst)?
                .strip_prefix('_')?
                .split_once('_')?;
            Some(Labels {
                category: cat.to_string(),
                instance: Some(inst.to_string()),
                numbers: vec![number(video)?, number(frame)?],
            })
        }
        _ => None,
    }
}

/// True for a `.pcd` or `.ply` file name (case-sensitive, as the layouts are).
pub fn is_cloud_file(path: &str) -> bool {
    path.ends_with(".pcd") || path.ends_with(".ply")
}

/// A non-empty all-digit string as a number.
fn number(s: &str) -> Option<u64> {
    if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    s.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(category: &str, instance: Option<&str>, numbers: &[u64]) -> Option<Labels> {
        Some(Labels {
            category: category.into(),
            instance: instance.map(Into::into),
            numbers: numbers.to_vec(),
        })
    }

    #[test]
    fn each_layout_reads_its_own_paths() {
        use Layout::*;
        assert_eq!(
            classify(CategoryFolders, "bowl/bowl_12.pcd"),
            labels("bowl", None, &[12])
        );
        assert_eq!(
            classify(CategoryFolders, "categories/mug/mug_0.ply"),
            labels("mug", None, &[0])
        );
        assert_eq!(
            classify(Restaurant, "Bottle/Bottle_Object7.pcd"),
            labels("Bottle", None, &[7])
        );
        assert_eq!(
            classify(Washington, "apple/apple_1/apple_1_4_123.pcd"),
            labels("apple", Some("apple_1"), &[4, 123])
        );
    }

    #[test]
    fn paths_of_other_layouts_or_files_do_not_match() {
        use Layout::*;
        for (layout, path) in [
            (CategoryFolders, "bowl/cup_1.pcd"),
            (CategoryFolders, "bowl/bowl_1.txt"),
            (CategoryFolders, "bowl/bowl_x.pcd"),
            (CategoryFolders, "bowl_1.pcd"),
            (CategoryFolders, "a/bowl/bowl_1.pcd"),
            (CategoryFolders, "Bottle/Bottle_Object7.pcd"),
            (Restaurant, "bowl/bowl_1.pcd"),
            (Washington, "apple/apple_1.pcd"),
            (Washington, "apple/pear_1/pear_1_1_1.pcd"),
            (Washington, "apple/apple_1/apple_1_1.pcd"),
            (Washington, "apple/apple_/apple__1_1.pcd"),
        ] {
            assert_eq!(classify(layout, path), None, "{layout:?} {path}");
        }
    }
}
