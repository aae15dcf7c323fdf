//! The shared Restaurant copy (`datasets/restaurant/`: 20 `<category>.tar.xz` archives of
//! `<cat>/<cat>_<i>.pcd`) opens without unpacking, in a deterministic order, and every one
//! of its 1200 views parses.

use lense::dataset::{Dataset, Layout, ViewSource};
use lense_tests::shared_dir;

#[test]
#[ignore = "needs ../shared"]
fn restaurant_archives_list_and_load_every_view() {
    let root = shared_dir().join("datasets/restaurant");
    let dataset = Dataset::open(&root, Layout::Auto).unwrap();
    assert_eq!(dataset.layout(), Layout::CategoryFolders);
    assert_eq!((dataset.archives(), dataset.ignored()), (20, 0));
    assert_eq!(dataset.categories().len(), 20);
    assert_eq!(dataset.categories()[0], "bowl");
    assert_eq!(dataset.views().len(), 1200);
    for category in dataset.categories() {
        let views: Vec<_> = dataset
            .views()
            .iter()
            .filter(|v| &v.category == category)
            .collect();
        assert_eq!(views.len(), 60, "{category}");
        // Natural order: <cat>_0 ... <cat>_59.
        for (i, view) in views.iter().enumerate() {
            let ViewSource::Archive { archive, member } = &view.source else {
                panic!("{:?}", view.source)
            };
            assert_eq!(member, &format!("{category}/{category}_{i}.pcd"));
            assert_eq!(archive, &root.join(format!("{category}.tar.xz")));
            assert_eq!(view.instance, None);
        }
    }
    let clouds = dataset.load_all().unwrap();
    assert_eq!(clouds.len(), 1200);
    assert!(
        clouds
            .iter()
            .all(|c| c.points.len() > 100 && c.dropped_non_finite == 0)
    );
    // Real colour: no view is all grey or all black.
    assert!(clouds.iter().all(|c| {
        c.points
            .iter()
            .any(|p| (p.r, p.g, p.b) != (128, 128, 128) && (p.r, p.g, p.b) != (0, 0, 0))
    }));
    // The lazy single-view load gives the same cloud as the parallel bulk load.
    for i in [0, 599, 1199] {
        assert_eq!(
            dataset.load(&dataset.views()[i]).unwrap(),
            clouds[i],
            "view {i}"
        );
    }
    // Re-opening gives the same order.
    assert_eq!(
        Dataset::open(&root, Layout::Auto).unwrap().views(),
        dataset.views()
    );
}

#[test]
#[ignore = "needs ../shared"]
fn one_archive_opens_as_a_dataset_with_its_summary() {
    let root = shared_dir().join("datasets/restaurant/fork.tar.xz");
    let fork = Dataset::open(&root, Layout::Auto).unwrap();
    assert_eq!(
        (fork.categories(), fork.views().len()),
        (&["fork".to_string()][..], 60)
    );
    let summary = fork.summary().unwrap();
    assert_eq!(
        (
            summary.views_per_category.min,
            summary.views_per_category.max
        ),
        (60, 60)
    );
    assert!(summary.points_per_view.min <= summary.points_per_view.median);
    assert!(summary.points_per_view.median <= summary.points_per_view.max);
    let text = summary.to_string();
    assert!(
        text.starts_with(
            "layout: category folders, in 1 .tar.xz archive\ncategories: 1\nviews: 60"
        ),
        "{text}"
    );
}
