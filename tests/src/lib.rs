//! Helpers shared by the cross-crate integration tests in `tests/`.

use std::path::PathBuf;

/// The shared data folder: `$LENSE_SHARED` if set, else `../shared` beside the repository.
///
/// Tests that need it are `#[ignore]`d for a plain `cargo test` and run in CI with
/// `--include-ignored`; there a missing folder must fail the test, so this panics with a
/// message naming the path it looked for.
pub fn shared_dir() -> PathBuf {
    let dir = std::env::var_os("LENSE_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("..")
                .join("..")
                .join("shared")
        });
    assert!(
        dir.join("README.md").is_file(),
        "shared data not found at {} (set LENSE_SHARED)",
        dir.display()
    );
    dir
}

/// The bin where `got` and `want` differ most, and by how much (`(0, 0.0)` when equal).
pub fn worst_bin(got: &[f32], want: &[f32]) -> (usize, f32) {
    got.iter()
        .zip(want)
        .map(|(a, b)| (a - b).abs())
        .enumerate()
        .fold(
            (0, 0.0f32),
            |acc, (i, d)| if d > acc.1 { (i, d) } else { acc },
        )
}
