//! Puts memory.x where the cortex-m-rt linker script finds it, and turns the embedded views
//! (data/*.bin: x, y, z as f32 LE, then r, g, b; see tools/extract_views.py) into `Point`
//! arrays, so the firmware reads each view in place from flash instead of decoding it into
//! RAM.
use std::{env, fmt::Write as _, fs, path::PathBuf};

/// Views per category and the categories, in the order main.rs expects them.
const CATEGORIES: [&str; 3] = ["bowl", "milk", "mug"];
const PER_CATEGORY: usize = 7;
const RECORD: usize = 15;

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::copy("memory.x", out.join("memory.x")).expect("memory.x is readable");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");

    let mut src =
        String::from("/// The embedded views: (category, points), `PER_CATEGORY` per category.\n");
    let _ = writeln!(
        src,
        "pub static VIEWS: [(&str, &[Point]); {}] = [",
        CATEGORIES.len() * PER_CATEGORY
    );
    for category in CATEGORIES {
        for i in 0..PER_CATEGORY {
            let path = format!("data/{category}_{i}.bin");
            println!("cargo:rerun-if-changed={path}");
            let bytes = fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
            assert!(
                bytes.len() % RECORD == 0,
                "{path}: {} bytes is not a whole number of 15-byte points",
                bytes.len()
            );
            let _ = write!(src, "    (\"{category}\", &[");
            for rec in bytes.chunks_exact(RECORD) {
                let f = |k: usize| u32::from_le_bytes([rec[k], rec[k + 1], rec[k + 2], rec[k + 3]]);
                let _ = write!(
                    src,
                    "Point::xyz_rgb(f32::from_bits({:#x}), f32::from_bits({:#x}), f32::from_bits({:#x}), {}, {}, {}),",
                    f(0),
                    f(4),
                    f(8),
                    rec[12],
                    rec[13],
                    rec[14]
                );
            }
            src.push_str("]),\n");
        }
    }
    src.push_str("];\n");
    fs::write(out.join("views.rs"), src).expect("OUT_DIR is writable");
}
