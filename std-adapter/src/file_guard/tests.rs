use super::*;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::sync::{Arc, Barrier};

fn names(dir: &Path) -> Vec<String> {
    let mut n: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    n.sort();
    n
}

#[test]
fn a_second_writer_times_out_naming_the_holder() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("agent.lense");
    let _held = MemoryFileLock::acquire(&path, Duration::ZERO).unwrap();
    let other = path.clone();
    let started = Instant::now();
    let err = std::thread::spawn(move || {
        MemoryFileLock::acquire(&other, Duration::from_millis(200)).unwrap_err()
    })
    .join()
    .unwrap();
    let waited = started.elapsed();
    let msg = err.to_string();
    assert!(waited >= Duration::from_millis(200), "{waited:?}");
    assert!(waited < Duration::from_secs(5), "{waited:?}");
    assert!(
        msg.contains(&format!("pid {} on ", std::process::id()))
            && msg.contains("agent.lense")
            && msg.contains("--lock-timeout"),
        "{msg}"
    );
}

#[test]
fn a_second_writer_waits_until_the_first_is_done() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("agent.lense");
    let held = MemoryFileLock::acquire(&path, Duration::ZERO).unwrap();
    let other = path.clone();
    let waiter = std::thread::spawn(move || {
        let started = Instant::now();
        let lock = MemoryFileLock::acquire(&other, Duration::from_secs(20)).unwrap();
        lock.replace(b"second").unwrap();
        started.elapsed()
    });
    std::thread::sleep(Duration::from_millis(300));
    held.replace(b"first").unwrap();
    drop(held);
    let waited = waiter.join().unwrap();
    assert!(waited >= Duration::from_millis(250), "{waited:?}");
    assert_eq!(fs::read(&path).unwrap(), b"second");
}

#[test]
fn the_holding_thread_may_lock_again_without_waiting_for_itself() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("agent.lense");
    let outer = MemoryFileLock::acquire(&path, Duration::ZERO).unwrap();
    let inner = MemoryFileLock::acquire(&path, Duration::ZERO).unwrap();
    inner.replace(b"inner").unwrap();
    drop(inner);
    // Still held by `outer`: another thread must wait.
    let other = path.clone();
    let refused =
        std::thread::spawn(move || MemoryFileLock::acquire(&other, Duration::ZERO).is_err())
            .join()
            .unwrap();
    assert!(refused);
    drop(outer);
    let other = path.clone();
    let granted =
        std::thread::spawn(move || MemoryFileLock::acquire(&other, Duration::ZERO).is_ok())
            .join()
            .unwrap();
    assert!(granted);
}

/// One version of the shared file: the updates so far, one per line, then a trailer
/// counting them, so a reader can tell a complete version from a half-written one.
fn version(lines: &[String]) -> Vec<u8> {
    let mut text = lines.join("");
    text.push_str(&format!("end {}\n", lines.len()));
    text.into_bytes()
}

fn parse_version(bytes: &[u8]) -> Vec<String> {
    let text = std::str::from_utf8(bytes).expect("a version is text");
    let mut lines: Vec<String> = text.split_inclusive('\n').map(str::to_owned).collect();
    let trailer = lines.pop().expect("a trailer");
    assert_eq!(
        trailer,
        format!("end {}\n", lines.len()),
        "half-written version"
    );
    lines
}

#[test]
fn concurrent_read_modify_write_loses_no_acknowledged_update() {
    const WRITERS: usize = 8;
    const UPDATES: usize = 12;
    let dir = tempfile::tempdir().unwrap();
    let path = Arc::new(dir.path().join("agent.lense"));
    fs::write(&*path, version(&[])).unwrap();
    let start = Arc::new(Barrier::new(WRITERS + 1));
    let done = Arc::new(std::sync::atomic::AtomicBool::new(false));
    // A reader without the lock: every version it sees is complete.
    let reader = {
        let (path, done) = (path.clone(), done.clone());
        std::thread::spawn(move || {
            let mut seen = 0usize;
            while !done.load(std::sync::atomic::Ordering::Relaxed) {
                parse_version(&fs::read(&*path).unwrap());
                seen += 1;
            }
            seen
        })
    };
    let writers: Vec<_> = (0..WRITERS)
        .map(|w| {
            let (path, start) = (path.clone(), start.clone());
            std::thread::spawn(move || {
                start.wait();
                let mut acknowledged = Vec::new();
                for u in 0..UPDATES {
                    let lock = MemoryFileLock::acquire(&path, Duration::from_secs(60)).unwrap();
                    let mut lines = parse_version(&fs::read(lock.target()).unwrap());
                    let line = format!("writer {w} update {u}\n");
                    lines.push(line.clone());
                    lock.replace(&version(&lines)).unwrap();
                    acknowledged.push(line);
                }
                acknowledged
            })
        })
        .collect();
    start.wait();
    let acknowledged: Vec<String> = writers
        .into_iter()
        .flat_map(|w| w.join().unwrap())
        .collect();
    done.store(true, std::sync::atomic::Ordering::Relaxed);
    assert!(reader.join().unwrap() > 0);
    let mut stored = parse_version(&fs::read(&*path).unwrap());
    stored.sort();
    let mut expected = acknowledged;
    expected.sort();
    assert_eq!(stored.len(), WRITERS * UPDATES);
    assert_eq!(stored, expected);
    assert_eq!(names(dir.path()), [".agent.lense.lock", "agent.lense"]);
}

#[test]
fn writing_through_a_symlink_updates_its_target() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("real.lense");
    let link = dir.path().join("link.lense");
    fs::write(&real, b"old").unwrap();
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let lock = MemoryFileLock::acquire(&link, Duration::ZERO).unwrap();
    assert_eq!(lock.target(), fs::canonicalize(&real).unwrap());
    lock.replace(b"new").unwrap();
    assert!(
        fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(fs::read(&real).unwrap(), b"new");
    assert_eq!(fs::read(&link).unwrap(), b"new");
    // Through the lock-free entry point too.
    replace(&link, b"newer").unwrap();
    assert!(
        fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(fs::read(&real).unwrap(), b"newer");
}

#[test]
fn a_dangling_symlink_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("link.lense");
    std::os::unix::fs::symlink(dir.path().join("nowhere"), &link).unwrap();
    let err = replace(&link, b"x").unwrap_err().to_string();
    assert!(err.contains("symlink"), "{err}");
    assert!(!dir.path().join("nowhere").exists());
}

#[test]
fn the_mode_of_an_existing_file_is_kept() {
    let dir = tempfile::tempdir().unwrap();
    for mode in [0o600, 0o640, 0o664] {
        let path = dir.path().join(format!("m{mode:o}.lense"));
        fs::write(&path, b"old").unwrap();
        fs::set_permissions(&path, fs::Permissions::from_mode(mode)).unwrap();
        replace(&path, b"new").unwrap();
        let meta = fs::metadata(&path).unwrap();
        assert_eq!(meta.mode() & 0o7777, mode, "{mode:o}");
        assert_eq!(fs::read(&path).unwrap(), b"new");
    }
}

#[test]
fn the_owner_of_an_existing_file_is_kept() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("agent.lense");
    fs::write(&path, b"old").unwrap();
    let me = fs::metadata(&path).unwrap();
    // Only root can hand a file to another user; otherwise the owner is this process's.
    let (uid, gid) = if me.uid() == 0 {
        (4321, 4322)
    } else {
        (me.uid(), me.gid())
    };
    std::os::unix::fs::chown(&path, Some(uid), Some(gid)).unwrap();
    replace(&path, b"new").unwrap();
    let meta = fs::metadata(&path).unwrap();
    assert_eq!((meta.uid(), meta.gid()), (uid, gid));
    assert_eq!(fs::read(&path).unwrap(), b"new");
}

#[test]
fn a_read_only_file_is_refused_not_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("agent.lense");
    fs::write(&path, b"protected").unwrap();
    fs::set_permissions(&path, fs::Permissions::from_mode(0o444)).unwrap();
    let err = replace(&path, b"new").unwrap_err().to_string();
    assert!(
        err.contains("read-only") && err.contains("agent.lense"),
        "{err}"
    );
    assert_eq!(fs::read(&path).unwrap(), b"protected");
    assert_eq!(fs::metadata(&path).unwrap().mode() & 0o7777, 0o444);
    assert_eq!(names(dir.path()), ["agent.lense"]);
}

#[test]
fn a_planted_symlink_at_the_old_temporary_name_is_never_followed() {
    // lense used to write `.NAME.tmp-PID` following symlinks: another user could plant a
    // link there and have `teach` overwrite the file of their choosing.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("agent.lense");
    let victim = dir.path().join("victim");
    fs::write(&victim, b"victim").unwrap();
    let planted = dir
        .path()
        .join(format!(".agent.lense.tmp-{}", std::process::id()));
    std::os::unix::fs::symlink(&victim, &planted).unwrap();
    replace(&path, b"memory").unwrap();
    assert_eq!(fs::read(&victim).unwrap(), b"victim");
    assert_eq!(fs::read(&path).unwrap(), b"memory");
    assert!(
        !fs::symlink_metadata(&path)
            .unwrap()
            .file_type()
            .is_symlink()
    );
}

#[test]
fn temporaries_have_unpredictable_names_matching_the_stale_pattern() {
    // Two temporaries of the same file in the same process get different random names.
    let a = tempfile::Builder::new()
        .prefix(".agent.lense.")
        .suffix(TMP_SUFFIX)
        .rand_bytes(TMP_RANDOM)
        .tempfile_in(std::env::temp_dir())
        .unwrap();
    let b = tempfile::Builder::new()
        .prefix(".agent.lense.")
        .suffix(TMP_SUFFIX)
        .rand_bytes(TMP_RANDOM)
        .tempfile_in(std::env::temp_dir())
        .unwrap();
    let name =
        |f: &tempfile::NamedTempFile| f.path().file_name().unwrap().to_string_lossy().into_owned();
    assert_ne!(name(&a), name(&b));
    assert!(is_our_temporary(&name(&a), "agent.lense"), "{}", name(&a));
    assert!(!is_our_temporary(&name(&a), "agent"), "{}", name(&a));
}

#[test]
fn stale_temporaries_are_removed_once_the_lock_is_held_and_only_ours() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("agent.lense");
    fs::write(&path, b"memory").unwrap();
    let ours = [
        ".agent.lense.Ab3dE6gH9jK1.lense-tmp",
        ".agent.lense.tmp-4000000000", // an earlier lense, PID long gone
    ];
    let not_ours = [
        ".agent.lense.short.lense-tmp",
        ".other.lense.Ab3dE6gH9jK1.lense-tmp",
        "agent.lense.Ab3dE6gH9jK1.lense-tmp",
        "notes.txt",
    ];
    for name in ours.iter().chain(&not_ours) {
        fs::write(dir.path().join(name), b"x").unwrap();
    }
    // A live process's old-style temporary is not stale.
    let live = format!(".agent.lense.tmp-{}", std::process::id());
    fs::write(dir.path().join(&live), b"x").unwrap();
    // A symlink named like ours goes, its target stays.
    let target = dir.path().join("kept");
    fs::write(&target, b"kept").unwrap();
    std::os::unix::fs::symlink(
        &target,
        dir.path().join(".agent.lense.Zz9Zz9Zz9Zz9.lense-tmp"),
    )
    .unwrap();
    let lock = MemoryFileLock::acquire(&path, Duration::ZERO).unwrap();
    let mut expected: Vec<String> = not_ours.iter().map(|s| s.to_string()).collect();
    expected.extend([
        live,
        ".agent.lense.lock".into(),
        "agent.lense".into(),
        "kept".into(),
    ]);
    expected.sort();
    assert_eq!(names(dir.path()), expected);
    assert_eq!(fs::read(&target).unwrap(), b"kept");
    drop(lock);
}

#[test]
fn a_failed_replace_keeps_the_old_file_and_leaves_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let blocked = dir.path().join("blocked");
    fs::create_dir_all(blocked.join("inner")).unwrap();
    let err = replace(&blocked, b"new").unwrap_err().to_string();
    assert!(err.contains("not a regular file"), "{err}");
    assert_eq!(names(dir.path()), ["blocked"]);
}

#[test]
fn a_symlink_as_lock_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("agent.lense");
    let victim = dir.path().join("victim");
    fs::write(&victim, b"victim").unwrap();
    std::os::unix::fs::symlink(&victim, dir.path().join(".agent.lense.lock")).unwrap();
    let err = MemoryFileLock::acquire(&path, Duration::ZERO)
        .unwrap_err()
        .to_string();
    assert!(err.contains("lock file"), "{err}");
    assert_eq!(fs::read(&victim).unwrap(), b"victim");
}

fn memory_bytes(body: &[u8]) -> Vec<u8> {
    let mut bytes = lense_core::learning::persist::MAGIC.to_vec();
    bytes.extend(1u16.to_le_bytes());
    bytes.extend([0, 0]);
    bytes.extend((body.len() as u32).to_le_bytes());
    bytes.extend(lense_core::learning::persist::crc32(body).to_le_bytes());
    bytes.extend(body);
    bytes
}

#[test]
fn a_memory_is_read_to_its_declared_length_and_trailing_bytes_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("agent.lense");
    let exact = memory_bytes(b"body bytes");
    fs::write(&path, &exact).unwrap();
    assert_eq!(read_memory(&path).unwrap(), exact);
    let mut trailing = exact.clone();
    trailing.extend(b"junk");
    fs::write(&path, &trailing).unwrap();
    let err = read_memory(&path).unwrap_err().to_string();
    assert!(err.contains("4 trailing bytes"), "{err}");
    // Shorter than declared: returned for the parser to report the truncation.
    fs::write(&path, &exact[..exact.len() - 3]).unwrap();
    assert_eq!(read_memory(&path).unwrap().len(), exact.len() - 3);
    // Not a memory at all: only the header is read.
    fs::write(&path, vec![b'z'; 1 << 20]).unwrap();
    assert_eq!(read_memory(&path).unwrap().len(), 16);
}

#[test]
fn a_memory_declaring_more_than_the_cap_is_refused_before_reading() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("agent.lense");
    let mut header = memory_bytes(b"");
    header[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
    fs::write(&path, &header).unwrap();
    // The file is short, so it is no trailing-bytes case; the declared length is ~4 GiB.
    let err = read_memory(&path).unwrap_err().to_string();
    assert!(err.contains("read limit"), "{err}");
}

#[test]
fn special_files_as_memory_are_refused() {
    let err = read_memory(Path::new("/dev/zero")).unwrap_err().to_string();
    assert!(err.contains("character device"), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("agent.lense");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let err = read_memory(&fifo).unwrap_err().to_string();
    assert!(err.contains("FIFO"), "{err}");
}

/// A real saved agent (GOOD, two categories), as `lense teach` writes it.
fn saved_agent() -> Vec<u8> {
    use crate::representation::{Context, MemberSpec};
    use lense_core::{AgentConfig, Point};
    let good: MemberSpec = "good".parse().unwrap();
    let mut agent =
        crate::agent::new_agent(&[good], AgentConfig::default(), &Context::default()).unwrap();
    let arc = |r: f32| -> Vec<Point> {
        (0..200)
            .map(|i| {
                let a = i as f32 * 0.0157;
                Point::xyz(r * a.cos(), (i % 10) as f32 * 0.01, 0.8 - r * a.sin())
            })
            .collect()
    };
    let (a, b) = (arc(0.03), arc(0.1));
    agent.teach("can", &[&a]).unwrap();
    agent.teach("plate", &[&b]).unwrap();
    let mut buf = vec![0u8; agent.saved_len().unwrap()];
    let n = agent.save(&mut buf).unwrap();
    buf.truncate(n);
    buf
}

proptest::proptest! {
    // `$PROPTEST_CASES` for a long fuzzing run (RELIABILITY.md), else 300.
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(300)
    ))]

    /// A memory file with any bytes changed, cut or appended is read and loaded, or refused
    /// with a short message naming the file; never a panic.
    #[test]
    fn mutated_memory_files_are_refused_or_loaded_never_panic(
        edits in proptest::collection::vec((proptest::prelude::any::<proptest::sample::Index>(), proptest::prelude::any::<u8>()), 0..6),
        cut in proptest::prelude::any::<proptest::sample::Index>(),
        truncate in proptest::prelude::any::<bool>(),
        tail in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..4),
    ) {
        let mut bytes = saved_agent();
        for (at, byte) in edits {
            let i = at.index(bytes.len());
            bytes[i] = byte;
        }
        if truncate {
            bytes.truncate(cut.index(bytes.len()));
        }
        bytes.extend(tail);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("agent.lense");
        fs::write(&path, &bytes).unwrap();
        if let Err(e) = crate::agent::load(&path, &crate::representation::Context::default()) {
            let message = e.to_string();
            proptest::prop_assert!(message.contains("agent.lense"), "{message}");
            proptest::prop_assert!(message.len() < 400, "{message}");
        }
    }
}
