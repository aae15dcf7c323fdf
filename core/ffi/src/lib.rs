//! The C ABI of lense-core (`include/lense.h`, generated from this file by cbindgen:
//! `tests/header.rs`): one agent of the paper's handcrafted-only ensemble (ESF, GOOD, VFH;
//! paper §3.1–3.2) created in memory the caller provides, taught, asked, saved and loaded
//! through `extern "C"` functions that return error codes, and the three descriptors of a
//! view computed into a caller buffer.
//!
//! No heap; nothing panics across the boundary: the core never panics on any input, and
//! every pointer and length is checked here before use. The caller provides two pieces of
//! memory: the agent's working memory (RAM) and the store of its instances' features
//! (`LENSE_STORE_FLOATS` floats; on a device memory-mapped storage such as flash under an
//! emulator, read in place). Views are arrays of `lense_point`, the core's `Point`, read in
//! place. `unsafe` is confined to this crate, each block with the reason it holds: turning
//! the caller's pointers into slices, and placing the agent in the caller's memory.
//! `#![no_std]`; on a host the staticlib links std only for its panic runtime.
#![no_std]

#[cfg(not(target_os = "none"))]
extern crate std;

use core::{ffi::c_char, mem, ptr, slice};
use lense_core::{
    Agent, AgentConfig, Distance, Error, Esf, EsfParams, FlashMemory, Good, GoodParams, KnnParams,
    Learner, Member, Members, NormalParams, Point, Representation, SurfaceScratch,
    UnknownThreshold, Vfh,
    descriptor::{esf, good, vfh},
    geometry::{
        normals::Normal,
        spatial::{Cell, Slot},
    },
};

/// Most points of a view.
pub const LENSE_MAX_POINTS: usize = 1500;
/// Grid cells of 3 cm lent to normal estimation: an object view of up to 2 600 points
/// occupies at most 66 (measured on the firmware example's views); a view that occupies more
/// is refused with `LENSE_E_CAPACITY`.
pub const LENSE_MAX_CELLS: usize = 96;
/// Instances per member.
pub const LENSE_CAPACITY: usize = 16;
/// Categories an agent knows at most.
pub const LENSE_CATEGORIES: usize = 8;
/// Bytes of a category name (without the terminating NUL).
pub const LENSE_NAME_BYTES: usize = 16;
/// Floats of an ESF descriptor (`lense_esf`).
pub const LENSE_ESF_LEN: usize = 640;
/// Floats of a GOOD descriptor (`lense_good`; 9 bins, three projections).
pub const LENSE_GOOD_LEN: usize = 243;
/// Floats of a VFH descriptor (`lense_vfh`).
pub const LENSE_VFH_LEN: usize = 308;
/// Floats of the instance store `lense_agent_init` takes: each member's
/// `LENSE_CAPACITY` instances, ESF's first, then GOOD's, then VFH's; instance `i` of a
/// member starts `i` descriptors into its part.
pub const LENSE_STORE_FLOATS: usize =
    LENSE_CAPACITY * (LENSE_ESF_LEN + LENSE_GOOD_LEN + LENSE_VFH_LEN);

// The header's numbers are the core's.
const _: () = assert!(LENSE_ESF_LEN == esf::LEN);
const _: () = assert!(LENSE_GOOD_LEN == good::len(9));
const _: () = assert!(LENSE_VFH_LEN == vfh::LEN);

/// One point of a view: position in metres (sensor frame, sensor at the origin), colour as
/// 8-bit RGB. 16 bytes; the layout of the core's `Point`, so views are read in place.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LensePoint {
    /// x coordinate in metres.
    pub x: f32,
    /// y coordinate in metres.
    pub y: f32,
    /// z coordinate in metres.
    pub z: f32,
    /// Red, 0-255.
    pub r: u8,
    /// Green, 0-255.
    pub g: u8,
    /// Blue, 0-255.
    pub b: u8,
}

// `LensePoint` and the core's `Point` (both `repr(C)`) have the same fields in the same
// order: the same size, alignment and offsets, which the casts of `points()` rely on.
const _: () = {
    assert!(mem::size_of::<LensePoint>() == mem::size_of::<Point>());
    assert!(mem::align_of::<LensePoint>() == mem::align_of::<Point>());
    assert!(mem::offset_of!(LensePoint, x) == mem::offset_of!(Point, x));
    assert!(mem::offset_of!(LensePoint, y) == mem::offset_of!(Point, y));
    assert!(mem::offset_of!(LensePoint, z) == mem::offset_of!(Point, z));
    assert!(mem::offset_of!(LensePoint, r) == mem::offset_of!(Point, r));
    assert!(mem::offset_of!(LensePoint, g) == mem::offset_of!(Point, g));
    assert!(mem::offset_of!(LensePoint, b) == mem::offset_of!(Point, b));
};

/// Success.
pub const LENSE_OK: i32 = 0;
/// A null or misaligned pointer, or a length that does not describe the data.
pub const LENSE_E_ARGUMENT: i32 = -1;
/// A caller buffer is too small (the agent's memory, its store, a save, label or descriptor
/// buffer).
pub const LENSE_E_BUFFER: i32 = -2;
/// A view of more than `LENSE_MAX_POINTS` points or more than `LENSE_MAX_CELLS` grid
/// cells, or a memory or category table full.
pub const LENSE_E_CAPACITY: i32 = -3;
/// A saved image that is not one, is corrupted, or does not fit this agent.
pub const LENSE_E_IMAGE: i32 = -4;
/// A view the descriptors cannot describe (empty, non-finite, degenerate, too few points).
pub const LENSE_E_VIEW: i32 = -5;
/// A category name that is empty, too long, not UTF-8 or already used.
pub const LENSE_E_NAME: i32 = -6;
/// Any other error of the core (a kind added after this header).
pub const LENSE_E_OTHER: i32 = -7;

fn code(e: Error) -> i32 {
    match e {
        Error::BufferTooSmall { .. } => LENSE_E_BUFFER,
        Error::CapacityExceeded { .. } => LENSE_E_CAPACITY,
        Error::BadMagic
        | Error::UnsupportedVersion { .. }
        | Error::Truncated { .. }
        | Error::ChecksumMismatch
        | Error::Malformed(_) => LENSE_E_IMAGE,
        Error::EmptyCloud
        | Error::TooFewPoints { .. }
        | Error::NonFinitePoint { .. }
        | Error::DegenerateCloud
        | Error::NonFiniteValue(_)
        | Error::NoConvergence(_) => LENSE_E_VIEW,
        Error::InvalidName | Error::DuplicateName | Error::UnknownCategory => LENSE_E_NAME,
        Error::DimensionMismatch { .. } | Error::InvalidParameter(_) => LENSE_E_ARGUMENT,
        _ => LENSE_E_OTHER,
    }
}

/// The descriptors' working memory.
struct Scratch {
    esf: [u32; esf::SCRATCH_LEN],
    normals: [Normal; LENSE_MAX_POINTS],
    slots: [Slot; LENSE_MAX_POINTS],
    cells: [Cell; LENSE_MAX_CELLS],
}

/// A member's instance features, in the caller's store.
type Store = FlashMemory<&'static mut [f32], LENSE_CAPACITY>;
type EsfLearner = Learner<Esf<'static>, Store, [f32; LENSE_ESF_LEN]>;
type GoodLearner = Learner<Good, Store, [f32; LENSE_GOOD_LEN]>;
type VfhLearner = Learner<Vfh<'static>, Store, [f32; LENSE_VFH_LEN]>;

/// The three members, owned.
struct Learners {
    esf: EsfLearner,
    good: GoodLearner,
    vfh: VfhLearner,
}

impl Members<[Point]> for Learners {
    type Member = dyn Member<[Point], Error = Error>;
    fn count(&self) -> usize {
        3
    }
    fn get(&self, i: usize) -> Option<&Self::Member> {
        match i {
            0 => Some(&self.esf),
            1 => Some(&self.good),
            2 => Some(&self.vfh),
            _ => None,
        }
    }
    fn get_mut(&mut self, i: usize) -> Option<&mut Self::Member> {
        match i {
            0 => Some(&mut self.esf),
            1 => Some(&mut self.good),
            2 => Some(&mut self.vfh),
            _ => None,
        }
    }
}

type CoreAgent = Agent<[Point], Learners, LENSE_CATEGORIES, LENSE_NAME_BYTES>;

/// An agent (`lense_agent`): ESF, GOOD and VFH members (k = 3, Motyka distance, automatic
/// unknown threshold) and their descriptors' working memory, in the caller's memory.
pub struct LenseAgent {
    agent: CoreAgent,
}

/// Both parts of the caller's memory, in order.
#[repr(C)]
struct Layout {
    scratch: Scratch,
    agent: LenseAgent,
}

/// Bytes of agent memory that suffice on every target (a static buffer of this size works;
/// checked when this crate compiles, for the target it compiles for); `lense_agent_size()`
/// is the exact need, a little less on a 32-bit target.
pub const LENSE_AGENT_BYTES: usize = 110_600;
const _: () = assert!(mem::size_of::<Layout>() + mem::align_of::<Layout>() <= LENSE_AGENT_BYTES);

/// Bytes of memory `lense_agent_init` needs (alignment padding included).
#[unsafe(no_mangle)]
pub extern "C" fn lense_agent_size() -> usize {
    mem::size_of::<Layout>() + mem::align_of::<Layout>()
}

/// Floats of the instance store `lense_agent_init` needs (`LENSE_STORE_FLOATS`).
#[unsafe(no_mangle)]
pub extern "C" fn lense_store_floats() -> usize {
    LENSE_STORE_FLOATS
}

fn new_agent(s: &'static mut Scratch, store: &'static mut [f32]) -> Result<CoreAgent, Error> {
    let params = KnnParams {
        k: 3,
        distance: Distance::Motyka,
        unknown: UnknownThreshold::Auto,
    };
    let (esf_words, rest) = store
        .split_at_mut_checked(LENSE_CAPACITY * LENSE_ESF_LEN)
        .ok_or(Error::BufferTooSmall {
            needed: LENSE_STORE_FLOATS,
            got: 0,
        })?;
    let (good_words, vfh_words) = rest
        .split_at_mut_checked(LENSE_CAPACITY * LENSE_GOOD_LEN)
        .ok_or(Error::BufferTooSmall {
            needed: LENSE_STORE_FLOATS,
            got: 0,
        })?;
    let surface = SurfaceScratch::new(&mut s.normals, &mut s.slots, &mut s.cells)?;
    let learners = Learners {
        esf: Learner::new(
            Esf::new(EsfParams::default(), &mut s.esf)?,
            FlashMemory::new(esf_words, LENSE_ESF_LEN)?,
            params,
            [0.0; LENSE_ESF_LEN],
        )?,
        good: Learner::new(
            Good::new(GoodParams::default())?,
            FlashMemory::new(good_words, LENSE_GOOD_LEN)?,
            params,
            [0.0; LENSE_GOOD_LEN],
        )?,
        vfh: Learner::new(
            Vfh::new(NormalParams::default(), surface)?,
            FlashMemory::new(vfh_words, LENSE_VFH_LEN)?,
            params,
            [0.0; LENSE_VFH_LEN],
        )?,
    };
    Agent::new(learners, AgentConfig::default())
}

/// Creates an agent in `memory` (`len` bytes, at least `lense_agent_size()`), its instances'
/// features in `store` (`store_floats` floats, at least `LENSE_STORE_FLOATS`; on a
/// microcontroller memory-mapped storage such as the part's flash, which the agent reads in
/// place and writes when it is taught or loaded). The caller keeps both, unmoved and
/// otherwise unused, for as long as it uses `*out`.
///
/// # Safety
/// `memory` must be valid for writes of `len` bytes and `store` (4-aligned) for reads and
/// writes of `store_floats` floats, neither used otherwise while the agent lives; `out`
/// must be valid for one pointer write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn lense_agent_init(
    memory: *mut u8,
    len: usize,
    store: *mut f32,
    store_floats: usize,
    out: *mut *mut LenseAgent,
) -> i32 {
    if memory.is_null() || out.is_null() || store.is_null() || !store.is_aligned() {
        return LENSE_E_ARGUMENT;
    }
    let offset = memory.align_offset(mem::align_of::<Layout>());
    if offset == usize::MAX || len < offset.saturating_add(mem::size_of::<Layout>()) {
        return LENSE_E_BUFFER;
    }
    if store_floats < LENSE_STORE_FLOATS {
        return LENSE_E_BUFFER;
    }
    // SAFETY: `store` is non-null and aligned (checked) and valid for `store_floats` ≥
    // LENSE_STORE_FLOATS floats, any bit pattern of which is a valid f32 (contract); the
    // caller gives it to the agent for its life, so the `'static` borrow is never aliased.
    let store: &'static mut [f32] = unsafe { slice::from_raw_parts_mut(store, LENSE_STORE_FLOATS) };
    // SAFETY: `memory + offset` is aligned for `Layout` and `size_of::<Layout>()` bytes of
    // it are the caller's (checked above). Every field of `Scratch` is plain numbers, for
    // which all-zero bytes are a valid value, so the zeroed scratch is initialised; the
    // caller gives the memory to the agent for its life, so `'static` borrows of it are
    // never aliased.
    let base = unsafe { memory.add(offset).cast::<Layout>() };
    // SAFETY: `base` points to the checked, aligned region (above); zeroing makes the
    // scratch a valid value before the reference to it exists.
    let scratch: &'static mut Scratch = unsafe {
        let s = ptr::addr_of_mut!((*base).scratch);
        ptr::write_bytes(s, 0, 1);
        &mut *s
    };
    let agent = match new_agent(scratch, store) {
        Ok(a) => a,
        Err(e) => return code(e),
    };
    // SAFETY: the agent field is inside the checked region and aligned; it is written
    // whole before the pointer to it is handed out.
    unsafe {
        let a = ptr::addr_of_mut!((*base).agent);
        ptr::write(a, LenseAgent { agent });
        *out = a;
    }
    LENSE_OK
}

/// The agent behind a caller's pointer.
///
/// # Safety
/// `agent` is null or came from `lense_agent_init` and its memory is still the caller's.
unsafe fn agent_mut<'a>(agent: *mut LenseAgent) -> Result<&'a mut CoreAgent, i32> {
    if !agent.is_aligned() {
        return Err(LENSE_E_ARGUMENT);
    }
    // SAFETY: aligned (checked); null or from `lense_agent_init`, as the caller promises.
    unsafe { agent.as_mut() }
        .map(|a| &mut a.agent)
        .ok_or(LENSE_E_ARGUMENT)
}

/// A NUL-terminated UTF-8 string.
///
/// # Safety
/// `s` is null or points to a NUL-terminated string.
unsafe fn read_str<'a>(s: *const c_char) -> Result<&'a str, i32> {
    if s.is_null() {
        return Err(LENSE_E_ARGUMENT);
    }
    // SAFETY: as the caller promises.
    let c = unsafe { core::ffi::CStr::from_ptr(s) };
    c.to_str().map_err(|_| LENSE_E_NAME)
}

/// `n` points at `points`, in place.
///
/// # Safety
/// `points` is null or valid for reads of `n` points, unchanged while the slice lives.
unsafe fn points<'a>(points: *const LensePoint, n: usize) -> Result<&'a [Point], i32> {
    if points.is_null() || !points.is_aligned() {
        return Err(LENSE_E_ARGUMENT);
    }
    if n > LENSE_MAX_POINTS {
        return Err(LENSE_E_CAPACITY);
    }
    // SAFETY: non-null and aligned (checked), valid for `n` points (contract), and
    // n ≤ LENSE_MAX_POINTS keeps the size far below isize::MAX; `LensePoint` has the layout
    // of `Point` (the const assertions above) and every bit pattern is valid for both.
    Ok(unsafe { slice::from_raw_parts(points.cast::<Point>(), n) })
}

/// Teaches the view `points` (`n` of them) as an instance of the category `label` (a
/// NUL-terminated name, created when new).
///
/// # Safety
/// `agent` from `lense_agent_init`; `label` a NUL-terminated string; `points` valid for `n`
/// points.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn lense_teach(
    agent: *mut LenseAgent,
    label: *const c_char,
    points: *const LensePoint,
    n: usize,
) -> i32 {
    // SAFETY: `agent` is null or from `lense_agent_init` (this function's contract).
    let a = match unsafe { agent_mut(agent) } {
        Ok(a) => a,
        Err(c) => return c,
    };
    // SAFETY: `label` is null or NUL-terminated (contract).
    let label = match unsafe { read_str(label) } {
        Ok(l) => l,
        Err(c) => return c,
    };
    // SAFETY: `points` is null or valid for `n` points (contract).
    let view = match unsafe { self::points(points, n) } {
        Ok(v) => v,
        Err(c) => return c,
    };
    match a.teach(label, &[view]) {
        Ok(_) => LENSE_OK,
        Err(e) => code(e),
    }
}

/// Recognises the view `points` (`n` of them): writes the category's name (NUL-terminated,
/// `unknown` when the agent does not know it) into `label` (`label_len` bytes) and the
/// winner's votes into `*votes`.
///
/// # Safety
/// `agent` from `lense_agent_init`; `points` valid for `n` points; `label` valid for
/// `label_len` bytes; `votes` null or valid for one write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn lense_recognize(
    agent: *mut LenseAgent,
    points: *const LensePoint,
    n: usize,
    label: *mut c_char,
    label_len: usize,
    votes: *mut u32,
) -> i32 {
    // SAFETY: `agent` is null or from `lense_agent_init` (this function's contract).
    let a = match unsafe { agent_mut(agent) } {
        Ok(a) => a,
        Err(c) => return c,
    };
    // SAFETY: `points` is null or valid for `n` points (contract).
    let view = match unsafe { self::points(points, n) } {
        Ok(v) => v,
        Err(c) => return c,
    };
    if label.is_null() {
        return LENSE_E_ARGUMENT;
    }
    let r = match a.ask(view) {
        Ok(r) => r,
        Err(e) => return code(e),
    };
    let name = r
        .verdict
        .label
        .and_then(|id| a.labels().name(id))
        .unwrap_or("unknown");
    if name.len() >= label_len {
        return LENSE_E_BUFFER;
    }
    // SAFETY: `label` is valid for `label_len` bytes (contract) and name.len() + 1 ≤ label_len.
    let out = unsafe { slice::from_raw_parts_mut(label.cast::<u8>(), label_len) };
    let Some((dst, rest)) = out.split_at_mut_checked(name.len()) else {
        return LENSE_E_BUFFER;
    };
    dst.copy_from_slice(name.as_bytes());
    if let Some(nul) = rest.first_mut() {
        *nul = 0;
    }
    // SAFETY: `votes` is null or valid for one write (contract).
    if let Some(v) = unsafe { votes.as_mut() } {
        *v = u32::try_from(r.verdict.votes).unwrap_or(u32::MAX);
    }
    LENSE_OK
}

/// Which descriptor `describe` computes.
#[derive(Clone, Copy)]
enum Which {
    Esf,
    Good,
    Vfh,
}

/// Writes member `which`'s descriptor of `n` points at `points` into `out` (`out_len`
/// floats); returns its length or an error code.
///
/// # Safety
/// `agent` from `lense_agent_init`; `points` valid for `n` points; `out` valid for writes of
/// `out_len` floats.
unsafe fn describe(
    agent: *mut LenseAgent,
    which: Which,
    points: *const LensePoint,
    n: usize,
    out: *mut f32,
    out_len: usize,
) -> i32 {
    // SAFETY: `agent` is null or from `lense_agent_init` (the caller's contract).
    let a = match unsafe { agent_mut(agent) } {
        Ok(a) => a,
        Err(c) => return c,
    };
    // SAFETY: `points` is null or valid for `n` points (contract).
    let view = match unsafe { self::points(points, n) } {
        Ok(v) => v,
        Err(c) => return c,
    };
    if out.is_null() || !out.is_aligned() {
        return LENSE_E_ARGUMENT;
    }
    let len = match which {
        Which::Esf => LENSE_ESF_LEN,
        Which::Good => LENSE_GOOD_LEN,
        Which::Vfh => LENSE_VFH_LEN,
    };
    if out_len < len {
        return LENSE_E_BUFFER;
    }
    // SAFETY: `out` is non-null, aligned (checked) and valid for `out_len` ≥ len floats
    // (contract); the slice covers the first `len` of them.
    let out = unsafe { slice::from_raw_parts_mut(out, len) };
    let learners = a.members_mut();
    let described = match which {
        Which::Esf => learners.esf.representation.describe(view, out),
        Which::Good => learners.good.representation.describe(view, out),
        Which::Vfh => learners.vfh.representation.describe(view, out),
    };
    match described {
        // len ≤ 640 fits an i32.
        Ok(()) => i32::try_from(len).unwrap_or(LENSE_E_OTHER),
        Err(e) => code(e),
    }
}

/// Computes the ESF descriptor (`LENSE_ESF_LEN` floats, the member's parameters) of the view
/// `points` (`n` of them) into `out` (`out_len` floats), in the agent's working memory;
/// returns its length, or an error code (`LENSE_E_BUFFER` when `out_len` is too small). The
/// agent's state is unchanged.
///
/// # Safety
/// `agent` from `lense_agent_init`; `points` valid for `n` points; `out` (4-aligned) valid
/// for writes of `out_len` floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn lense_esf(
    agent: *mut LenseAgent,
    points: *const LensePoint,
    n: usize,
    out: *mut f32,
    out_len: usize,
) -> i32 {
    // SAFETY: forwarded from this function's contract.
    unsafe { describe(agent, Which::Esf, points, n, out, out_len) }
}

/// Computes the GOOD descriptor (`LENSE_GOOD_LEN` floats) like `lense_esf`.
///
/// # Safety
/// As `lense_esf`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn lense_good(
    agent: *mut LenseAgent,
    points: *const LensePoint,
    n: usize,
    out: *mut f32,
    out_len: usize,
) -> i32 {
    // SAFETY: forwarded from this function's contract.
    unsafe { describe(agent, Which::Good, points, n, out, out_len) }
}

/// Computes the VFH descriptor (`LENSE_VFH_LEN` floats; normals estimated within 3 cm)
/// like `lense_esf`.
///
/// # Safety
/// As `lense_esf`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn lense_vfh(
    agent: *mut LenseAgent,
    points: *const LensePoint,
    n: usize,
    out: *mut f32,
    out_len: usize,
) -> i32 {
    // SAFETY: forwarded from this function's contract.
    unsafe { describe(agent, Which::Vfh, points, n, out, out_len) }
}

/// Saves the agent into `buf` (`len` bytes) and its length into `*written`: the core's
/// image (the format `lense memory export` writes and the firmware loads).
///
/// # Safety
/// `agent` from `lense_agent_init`; `buf` valid for `len` bytes; `written` valid for one
/// write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn lense_save(
    agent: *mut LenseAgent,
    buf: *mut u8,
    len: usize,
    written: *mut usize,
) -> i32 {
    // SAFETY: forwarded from this function's contract.
    let a = match unsafe { agent_mut(agent) } {
        Ok(a) => a,
        Err(c) => return c,
    };
    if buf.is_null() || written.is_null() {
        return LENSE_E_ARGUMENT;
    }
    // SAFETY: `buf` is valid for `len` bytes (contract).
    let out = unsafe { slice::from_raw_parts_mut(buf, len) };
    match a.save(out) {
        Ok(n) => {
            // SAFETY: `written` is valid for one write (contract).
            unsafe { *written = n };
            LENSE_OK
        }
        Err(e) => code(e),
    }
}

/// Replaces the agent's state by the image in `buf` (`len` bytes); on error it is
/// unchanged.
///
/// # Safety
/// `agent` from `lense_agent_init`; `buf` valid for `len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn lense_load(agent: *mut LenseAgent, buf: *const u8, len: usize) -> i32 {
    // SAFETY: forwarded from this function's contract.
    let a = match unsafe { agent_mut(agent) } {
        Ok(a) => a,
        Err(c) => return c,
    };
    if buf.is_null() {
        return LENSE_E_ARGUMENT;
    }
    // SAFETY: `buf` is valid for `len` bytes (contract).
    let image = unsafe { slice::from_raw_parts(buf, len) };
    match a.load(image) {
        Ok(()) => LENSE_OK,
        Err(e) => code(e),
    }
}

#[cfg(all(target_os = "none", not(test)))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // Unreachable by construction (the core never panics, this crate checks every input).
    loop {}
}
