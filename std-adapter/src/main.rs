//! The `lense` command line.

fn main() -> anyhow::Result<()> {
    Ok(())
}
