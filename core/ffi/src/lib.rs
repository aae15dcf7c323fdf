//! The C ABI of lense-core (`include/lense.h`): one agent of the paper's handcrafted-only
//! ensemble (ESF, GOOD, VFH; paper §3.1–3.2) created in memory the caller provides, taught,
//! asked, saved and loaded through `extern "C"` functions that return error codes.
//!
//! No heap; nothing panics across the boundary: the core never panics on any input, and
//! every pointer and length is checked here before use. `unsafe` is confined to this crate,
//! each block with the reason it holds: turning the caller's pointers into slices, and
//! placing the agent in the caller's memory. `#![no_std]`; on a host the staticlib links
//! std only for its panic runtime.
#![no_std]

#[cfg(not(target_os = "none"))]
extern crate std;

use core::{ffi::c_char, mem, ptr, slice};
use lense_core::{
    Agent, AgentConfig, Distance, Error, Esf, EsfParams, FixedMemory, Good, GoodParams,
    KnnParams, Learner, Member, Members, NormalParams, Point, SurfaceScratch, UnknownThreshold, Vfh,
    descriptor::{esf, good, vfh},
    geometry::{
        normals::Normal,
        spatial::{Cell, Slot},
    },
};

/// Most points of a view (`LENSE_MAX_POINTS`).
pub const MAX_POINTS: usize = 1500;
/// Grid cells of 3 cm lent to normal estimation (an object view occupies far fewer).
pub const MAX_CELLS: usize = 256;
/// Instances per member (`LENSE_CAPACITY`).
pub const CAPACITY: usize = 16;
/// Categories (`LENSE_CATEGORIES`) and bytes per name (`LENSE_NAME_BYTES`).
pub const CATEGORIES: usize = 8;
/// Bytes of a category name.
pub const NAME_BYTES: usize = 16;
const GOOD_DIM: usize = good::len(9);

/// Success.
pub const LENSE_OK: i32 = 0;
/// A null pointer or a length that does not describe the data.
pub const LENSE_E_ARGUMENT: i32 = -1;
/// A caller buffer is too small (the agent's memory, a save buffer, a label buffer).
pub const LENSE_E_BUFFER: i32 = -2;
/// A view of more than `LENSE_MAX_POINTS` points, or a memory or category table full.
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
    normals: [Normal; MAX_POINTS],
    slots: [Slot; MAX_POINTS],
    cells: [Cell; MAX_CELLS],
}

type EsfLearner = Learner<Esf<'static>, FixedMemory<CAPACITY, { esf::LEN }>, [f32; esf::LEN]>;
type GoodLearner = Learner<Good, FixedMemory<CAPACITY, GOOD_DIM>, [f32; GOOD_DIM]>;
type VfhLearner = Learner<Vfh<'static>, FixedMemory<CAPACITY, { vfh::LEN }>, [f32; vfh::LEN]>;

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

/// The agent behind `lense_agent *`: the ensemble and a view buffer.
pub struct LenseAgent {
    agent: Agent<[Point], Learners, CATEGORIES, NAME_BYTES>,
    view: [Point; MAX_POINTS],
}

/// Both parts of the caller's memory, in order.
#[repr(C)]
struct Layout {
    scratch: Scratch,
    agent: LenseAgent,
}

/// Bytes of memory `lense_agent_init` needs (alignment padding included).
#[unsafe(no_mangle)]
pub extern "C" fn lense_agent_size() -> usize {
    mem::size_of::<Layout>() + mem::align_of::<Layout>()
}

fn new_agent(s: &'static mut Scratch) -> Result<Agent<[Point], Learners, CATEGORIES, NAME_BYTES>, Error> {
    let params = KnnParams {
        k: 3,
        distance: Distance::Motyka,
        unknown: UnknownThreshold::Auto,
    };
    let surface = SurfaceScratch::new(&mut s.normals, &mut s.slots, &mut s.cells)?;
    let learners = Learners {
        esf: Learner::new(
            Esf::new(EsfParams::default(), &mut s.esf)?,
            FixedMemory::new(),
            params,
            [0.0; esf::LEN],
        )?,
        good: Learner::new(
            Good::new(GoodParams::default())?,
            FixedMemory::new(),
            params,
            [0.0; GOOD_DIM],
        )?,
        vfh: Learner::new(
            Vfh::new(NormalParams::default(), surface)?,
            FixedMemory::new(),
            params,
            [0.0; vfh::LEN],
        )?,
    };
    Agent::new(learners, AgentConfig::default())
}

/// Creates an agent in `memory` (`len` bytes, at least `lense_agent_size()`), which the
/// caller keeps, unmoved, for as long as it uses `*out`.
///
/// # Safety
/// `memory` must be valid for writes of `len` bytes and not used otherwise while the agent
/// lives; `out` must be valid for one pointer write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn lense_agent_init(
    memory: *mut u8,
    len: usize,
    out: *mut *mut LenseAgent,
) -> i32 {
    if memory.is_null() || out.is_null() {
        return LENSE_E_ARGUMENT;
    }
    let offset = memory.align_offset(mem::align_of::<Layout>());
    if offset == usize::MAX || len < offset.saturating_add(mem::size_of::<Layout>()) {
        return LENSE_E_BUFFER;
    }
    // SAFETY: `memory + offset` is aligned for `Layout` and `size_of::<Layout>()` bytes of
    // it are the caller's (checked above). Every field of `Scratch` is plain numbers, for
    // which all-zero bytes are a valid value, so the zeroed scratch is initialised; the
    // caller gives the memory to the agent for its life, so `'static` borrows of it are
    // never aliased.
    let layout = unsafe { &mut *memory.add(offset).cast::<mem::MaybeUninit<Layout>>() };
    let base = layout.as_mut_ptr();
    let scratch: &'static mut Scratch = unsafe {
        let s = ptr::addr_of_mut!((*base).scratch);
        ptr::write_bytes(s, 0, 1);
        &mut *s
    };
    let agent = match new_agent(scratch) {
        Ok(a) => a,
        Err(e) => return code(e),
    };
    // SAFETY: the agent field is inside the checked region and aligned; it is written
    // whole before the pointer to it is handed out.
    unsafe {
        let a = ptr::addr_of_mut!((*base).agent);
        ptr::write(
            a,
            LenseAgent {
                agent,
                view: [Point::default(); MAX_POINTS],
            },
        );
        *out = a;
    }
    LENSE_OK
}

/// The agent behind a caller's pointer.
///
/// # Safety
/// `agent` is null or came from `lense_agent_init` and its memory is still the caller's.
unsafe fn agent_mut<'a>(agent: *mut LenseAgent) -> Option<&'a mut LenseAgent> {
    // SAFETY: as the caller promises.
    unsafe { agent.as_mut() }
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

/// Teaches the view `xyz` (`n` points, x y z each) as an instance of `label`.
///
/// # Safety
/// `agent` from `lense_agent_init`; `label` a NUL-terminated string; `xyz` valid for `3 n`
/// floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn lense_teach(
    agent: *mut LenseAgent,
    label: *const c_char,
    xyz: *const f32,
    n: usize,
) -> i32 {
    // SAFETY: forwarded from this function's contract.
    let (Some(a), Ok(label)) = (unsafe { agent_mut(agent) }, unsafe { read_str(label) }) else {
        return LENSE_E_ARGUMENT;
    };
    let LenseAgent { agent, view } = a;
    let mut tmp = LenseAgentView { view };
    // SAFETY: forwarded.
    let points = match unsafe { tmp.read(xyz, n) } {
        Ok(p) => p,
        Err(c) => return c,
    };
    match agent.teach(label, &[points]) {
        Ok(_) => LENSE_OK,
        Err(e) => code(e),
    }
}

/// Recognises the view `xyz`: writes the category's name (NUL-terminated, `unknown` when
/// nothing is known) into `label` (`label_len` bytes) and the winner's votes into `votes`.
///
/// # Safety
/// `agent` from `lense_agent_init`; `xyz` valid for `3 n` floats; `label` valid for
/// `label_len` bytes; `votes` null or valid for one write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn lense_recognize(
    agent: *mut LenseAgent,
    xyz: *const f32,
    n: usize,
    label: *mut c_char,
    label_len: usize,
    votes: *mut u32,
) -> i32 {
    // SAFETY: forwarded from this function's contract.
    let Some(a) = (unsafe { agent_mut(agent) }) else {
        return LENSE_E_ARGUMENT;
    };
    if label.is_null() {
        return LENSE_E_ARGUMENT;
    }
    let LenseAgent { agent, view } = a;
    let mut tmp = LenseAgentView { view };
    // SAFETY: forwarded.
    let points = match unsafe { tmp.read(xyz, n) } {
        Ok(p) => p,
        Err(c) => return c,
    };
    let r = match agent.ask(points) {
        Ok(r) => r,
        Err(e) => return code(e),
    };
    let name = r
        .verdict
        .label
        .and_then(|id| agent.labels().name(id))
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

/// Saves the agent into `buf` (`len` bytes) and its length into `written`: the core's image
/// (the format `lense memory export` writes and the firmware loads).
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
    let Some(a) = (unsafe { agent_mut(agent) }) else {
        return LENSE_E_ARGUMENT;
    };
    if buf.is_null() || written.is_null() {
        return LENSE_E_ARGUMENT;
    }
    // SAFETY: `buf` is valid for `len` bytes (contract).
    let out = unsafe { slice::from_raw_parts_mut(buf, len) };
    match a.agent.save(out) {
        Ok(n) => {
            // SAFETY: `written` is valid for one write (contract).
            unsafe { *written = n };
            LENSE_OK
        }
        Err(e) => code(e),
    }
}

/// Replaces the agent's state by the image in `buf` (`len` bytes); on error it is unchanged.
///
/// # Safety
/// `agent` from `lense_agent_init`; `buf` valid for `len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn lense_load(agent: *mut LenseAgent, buf: *const u8, len: usize) -> i32 {
    // SAFETY: forwarded from this function's contract.
    let Some(a) = (unsafe { agent_mut(agent) }) else {
        return LENSE_E_ARGUMENT;
    };
    if buf.is_null() {
        return LENSE_E_ARGUMENT;
    }
    // SAFETY: `buf` is valid for `len` bytes (contract).
    let image = unsafe { slice::from_raw_parts(buf, len) };
    match a.agent.load(image) {
        Ok(()) => LENSE_OK,
        Err(e) => code(e),
    }
}

/// The view buffer, borrowed apart from the agent.
struct LenseAgentView<'a> {
    view: &'a mut [Point; MAX_POINTS],
}

impl LenseAgentView<'_> {
    /// `n` points of `xyz` into the buffer.
    ///
    /// # Safety
    /// `xyz` is null or valid for reads of `3 n` floats.
    unsafe fn read(&mut self, xyz: *const f32, n: usize) -> Result<&[Point], i32> {
        if xyz.is_null() {
            return Err(LENSE_E_ARGUMENT);
        }
        let slots = self.view.get_mut(..n).ok_or(LENSE_E_CAPACITY)?;
        // SAFETY: as the caller promises; n ≤ MAX_POINTS so 3 n does not overflow.
        let coords = unsafe { slice::from_raw_parts(xyz, 3 * n) };
        for (p, c) in slots.iter_mut().zip(coords.chunks_exact(3)) {
            if let [x, y, z] = *c {
                *p = Point::xyz(x, y, z);
            }
        }
        Ok(slots)
    }
}

#[cfg(target_os = "none")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // Unreachable by construction (the core never panics, this crate checks every input);
    // a firmware links its own handler when it links this crate as an rlib.
    loop {}
}
