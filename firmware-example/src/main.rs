//! lense-core on a Cortex-M4F with the budget of a real part (an STM32F407VG: 1 MiB flash,
//! 128 KiB SRAM; memory.x), under QEMU (mps2-an386) with semihosting.
//!
//! Real object views (Restaurant dataset, SIMULATED, 1 327–1 500 points each, read in place
//! from flash) are described on the device with ESF, GOOD and VFH (the paper's
//! handcrafted-only ensemble, normals estimated on the device too), three categories are
//! taught with four views each, the held-out views are recognised, the agent is saved into
//! flash and loaded into a fresh agent, which must answer the same.
//!
//! RAM holds only working buffers: the descriptors' scratch (a static, so the linker
//! enforces it), each member's query vector and one category id per instance. The
//! instances themselves live in flash ([`FlashMemory`] over the STORE sectors, quantised to
//! u8 so that 10 categories × 10 instances of the three members fit beside a saved agent),
//! where the k-NN reads them in place; so does the saved agent. The peak stack is measured by
//! painting it and printed with the flash and RAM used; a check fails when the stack came
//! within [`STACK_MARGIN`] bytes of the statics. Every check is printed; the exit code is 0
//! only if all passed (a panic exits 1, a hang is killed by the runner's timeout).
#![no_std]
#![no_main]

use core::sync::atomic::{AtomicBool, Ordering};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use lense_core::{
    Agent, AgentConfig, Distance, Error, Esf, EsfParams, FlashMemory, Good, GoodParams, KnnParams,
    Learner, Member, Members as _, NormalParams, Point, SurfaceScratch, UnknownThreshold, Vfh,
    descriptor::{esf, good, vfh},
    geometry::{
        normals::Normal,
        spatial::{Cell, Slot},
    },
};
use panic_semihosting as _;

include!(concat!(env!("OUT_DIR"), "/views.rs"));

/// The image `lense memory export` wrote of a memory `lense teach` built on a host from
/// views 0–3 of each category (std-adapter/tests/firmware_image.rs rebuilds it and fails
/// when this one is stale). Loaded from flash into the flash memories, never into RAM.
static HOST_TAUGHT: &[u8] = include_bytes!("../data/host_taught.lense");
/// What `lense recognize` answers on the host with that memory for the held-out views, one
/// `<view index> <category>` line each.
static HOST_ANSWERS: &str = include_str!("../data/host_answers.txt");

const PER_CATEGORY: usize = 7;
const TAUGHT: usize = 4;
/// Most points a view may have: the surface scratch holds this many.
const MAX_POINTS: usize = 1500;
/// Grid cells of 3 cm (the normal radius) lent to normal estimation: an object view of up
/// to 2 600 points occupies at most 66 (measured on the embedded views before decimation).
const MAX_CELLS: usize = 96;
const GOOD_DIM: usize = good::len(9);
/// Held-out views whose cost is profiled: the largest (1 500 points) and the smallest
/// (1 391).
const PROFILED: [usize; 2] = [4, 13];
/// Instances each member's flash memory holds: 10 categories × 10 instances (issue 14).
const CAPACITY: usize = 100;
/// Categories the agent can name.
const CATEGORIES: usize = 10;
/// The stack must stay this many bytes clear of the statics.
const STACK_MARGIN: usize = 1024;

/// A member's memory: its features in flash, quantised to one byte a bin with an 8-byte scale
/// per instance (lense_core::learning::quantize; the accuracy this costs is measured in
/// REPRODUCTION.md), its category ids in RAM.
type Memory<'f> = FlashMemory<&'f mut [u8], CAPACITY, u8>;
type GoodLearner<'f> = Learner<Good, Memory<'f>, [f32; GOOD_DIM]>;
type EsfLearner<'s, 'f> = Learner<Esf<'s>, Memory<'f>, [f32; esf::LEN]>;
type VfhLearner<'s, 'f> = Learner<Vfh<'s>, Memory<'f>, [f32; vfh::LEN]>;
/// The members of this firmware's agent: ESF, GOOD and VFH.
type Members<'m> = [&'m mut dyn Member<[Point], Error = Error>; 3];
/// The agent of this firmware: its members, up to [`CATEGORIES`] categories of 16-byte names.
type FirmwareAgent<'m> = Agent<[Point], Members<'m>, CATEGORIES, 16>;

/// Working memory of the descriptors, allocated once and lent to each agent in turn: the
/// ESF occupancy grid and VFH's normals and neighbour grid.
struct Scratch {
    esf: [u32; esf::SCRATCH_LEN],
    normals: [Normal; MAX_POINTS],
    slots: [Slot; MAX_POINTS],
    cells: [Cell; MAX_CELLS],
}

/// The STORE sectors (memory.x): each member's instance features, then the saved agent.
struct Store {
    memories: Regions,
    saved: &'static mut [u8],
}

/// Each member's instances in STORE: scale and u8 codes, the records of a saved state.
struct Regions {
    esf: &'static mut [u8],
    good: &'static mut [u8],
    vfh: &'static mut [u8],
}

#[entry]
fn main() -> ! {
    // `#[entry]` turns this into a `&'static mut`, taken once: no unsafe needed.
    static mut SCRATCH: Scratch = Scratch {
        esf: [0; esf::SCRATCH_LEN],
        // Zero rather than `Normal::INVALID` (NaN): the scratch stays in .bss instead of
        // costing its initial image in flash; every normal is written before it is read.
        normals: [Normal {
            n: [0.0; 3],
            curvature: 0.0,
        }; MAX_POINTS],
        slots: [Slot::EMPTY; MAX_POINTS],
        cells: [Cell::EMPTY; MAX_CELLS],
    };
    stack::paint();
    if let Some(p) = cortex_m::Peripherals::take() {
        instructions::start(p.SYST);
    }
    let mut all = true;
    if let Err(e) = store().and_then(|store| run(SCRATCH, store, &mut all)) {
        hprintln!("FAIL: {}", e);
        all = false;
    }
    report_budget(&mut all);
    hprintln!(
        "{}",
        if all {
            "all checks passed"
        } else {
            "SOME CHECKS FAILED"
        }
    );
    debug::exit(if all {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi();
    }
}

// Linker symbols (cortex-m-rt's link.x and memory.x).
unsafe extern "C" {
    static __sidata: u8;
    static __sdata: u8;
    static __edata: u8;
    static _stack_end: u8;
    static _stack_start: u8;
    static _store_start: u8;
    static _store_end: u8;
}

fn addr(symbol: &u8) -> usize {
    symbol as *const u8 as usize
}

/// The STORE sectors, split per member; `None` after the first call.
fn store() -> Result<Store, Error> {
    static TAKEN: AtomicBool = AtomicBool::new(false);
    if TAKEN.swap(true, Ordering::SeqCst) {
        return Err(Error::InvalidParameter("the store is taken"));
    }
    // SAFETY: `_store_start.._store_end` is the STORE region of memory.x, which the linker
    // places nothing in; it is 4-aligned (a sector boundary), and TAKEN makes this the only
    // reference to it for the program's life. Under QEMU the addresses are SSRAM, readable
    // and writable like RAM.
    let bytes: &'static mut [u8] = unsafe {
        let start = &raw const _store_start as *mut u8;
        let len = addr(&_store_end) - addr(&_store_start);
        core::slice::from_raw_parts_mut(start, len)
    };
    let cut = |bytes: &'static mut [u8], dim| {
        bytes
            .split_at_mut_checked(Memory::words_needed(dim))
            .ok_or(Error::BufferTooSmall {
                needed: Memory::words_needed(dim),
                got: 0,
            })
    };
    let (esf, rest) = cut(bytes, esf::LEN)?;
    let (good, rest) = cut(rest, GOOD_DIM)?;
    let (vfh, saved) = cut(rest, vfh::LEN)?;
    Ok(Store {
        memories: Regions { esf, good, vfh },
        saved,
    })
}

/// Stack painting: every free word below the stack pointer gets [`stack::PAINT`] at start;
/// the lowest word no longer painted at the end is the stack's high-water mark.
mod stack {
    use super::{_stack_end, addr};

    pub const PAINT: u32 = 0xDEAD_BEEF;

    /// Paints from the end of the statics up to just below the current stack pointer.
    pub fn paint() {
        let mut p = addr(unsafe { &_stack_end });
        let top = cortex_m::register::msp::read() as usize - 64;
        while p < top {
            // SAFETY: `_stack_end..msp` is RAM above every static and below the live stack:
            // nothing uses it yet; the address is 4-aligned (cortex-m-rt aligns _stack_end).
            unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
            p += 4;
        }
    }

    /// Lowest address the stack reached (the first word, from the statics up, that is no
    /// longer painted).
    pub fn high_water() -> usize {
        let mut p = addr(unsafe { &_stack_end });
        let top = cortex_m::register::msp::read() as usize;
        // SAFETY: reads of RAM between the statics and the live stack, 4-aligned.
        while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
            p += 4;
        }
        p
    }
}

/// Instruction counts, deterministic under QEMU's `-icount shift=0` (the runner's flag):
/// virtual time then advances one nanosecond per executed instruction, and SysTick
/// (processor clock, 25 MHz on mps2-an386) ticks every 40 of them. A SysTick exception
/// counts wraps of its 24-bit counter. [`instructions::calibrate`] measures the ratio on a
/// loop of known length rather than assuming it. These are instructions, not cycles: a
/// real Cortex-M4F takes more cycles than instructions (loads, branches, divisions, flash
/// wait states).
mod instructions {
    use core::sync::atomic::{AtomicU32, Ordering};
    use cortex_m::peripheral::{SYST, syst::SystClkSource};
    use cortex_m_rt::exception;

    const RELOAD: u32 = 0x00FF_FFFF;
    static WRAPS: AtomicU32 = AtomicU32::new(0);
    /// Instructions per SysTick tick, times 1000 (set by [`calibrate`]).
    static MILLI_PER_TICK: AtomicU32 = AtomicU32::new(0);

    #[exception]
    fn SysTick() {
        WRAPS.fetch_add(1, Ordering::Relaxed);
    }

    /// Starts SysTick free-running on the processor clock.
    pub fn start(mut syst: SYST) {
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(RELOAD);
        syst.clear_current();
        syst.enable_interrupt();
        syst.enable_counter();
        calibrate();
    }

    /// SysTick ticks since [`start`].
    pub fn ticks() -> u64 {
        loop {
            let wraps = WRAPS.load(Ordering::Relaxed);
            let value = SYST::get_current();
            if WRAPS.load(Ordering::Relaxed) == wraps {
                return u64::from(wraps) * u64::from(RELOAD + 1) + u64::from(RELOAD - value);
            }
        }
    }

    /// Measures instructions per tick on `asm::delay(n)`, which executes n + 1 iterations
    /// of two instructions (`subs`, `bne`).
    fn calibrate() {
        const N: u32 = 4_000_000;
        // `clear_current` left the counter at 0: it reloads on its first tick, without
        // counting a wrap; reading before that would see a full period elapse.
        while SYST::get_current() == 0 {}
        let t0 = ticks();
        cortex_m::asm::delay(N);
        let t = ticks().saturating_sub(t0).max(1);
        let milli = 2 * (u64::from(N) + 1) * 1000 / t;
        MILLI_PER_TICK.store(u32::try_from(milli).unwrap_or(u32::MAX), Ordering::Relaxed);
    }

    /// Instructions per tick as calibrated, times 1000.
    pub fn milli_per_tick() -> u32 {
        MILLI_PER_TICK.load(Ordering::Relaxed)
    }

    /// Runs `f` and returns its result with the instructions it executed (to one tick).
    pub fn count<T>(f: impl FnOnce() -> T) -> (T, u64) {
        let t0 = ticks();
        let r = f();
        let t = ticks().saturating_sub(t0);
        (r, t * u64::from(milli_per_tick()) / 1000)
    }
}

/// Prints the instructions each member takes to describe held-out view `i` and to search
/// its memory.
fn profile(agent: &mut FirmwareAgent, i: usize) -> Result<(), Error> {
    let (_, points) = VIEWS.get(i).ok_or(Error::InvalidParameter("view index"))?;
    let members = agent.members_mut();
    for m in 0..members.count() {
        let member = members
            .get_mut(m)
            .ok_or(Error::InvalidParameter("member index"))?;
        let (described, describe) = instructions::count(|| member.describe(points));
        described?;
        let (answered, knn) = instructions::count(|| member.answer_described());
        answered?;
        hprintln!(
            "  instructions, view {} ({} points), {}: describe {}, k-NN over {} instances {}",
            i,
            points.len(),
            member.name(),
            describe,
            member.storage().len(),
            knn
        );
    }
    Ok(())
}

/// Prints the instructions normal estimation alone takes on view `i` (VFH's first stage).
fn profile_normals(scratch: &mut Scratch, i: usize) -> Result<(), Error> {
    let (_, points) = VIEWS.get(i).ok_or(Error::InvalidParameter("view index"))?;
    let n = points.len();
    let normals = scratch
        .normals
        .get_mut(..n)
        .ok_or(Error::CapacityExceeded {
            capacity: MAX_POINTS,
        })?;
    let slots = scratch.slots.get_mut(..n).ok_or(Error::CapacityExceeded {
        capacity: MAX_POINTS,
    })?;
    let cloud = lense_core::Cloud::new(points)?;
    let (estimated, count) = instructions::count(|| {
        lense_core::geometry::normals::estimate(
            &cloud,
            &NormalParams::default(),
            slots,
            &mut scratch.cells,
            normals,
        )
    });
    estimated?;
    hprintln!(
        "  instructions, view {} ({} points), normals (part of vfh's describe): {}",
        i,
        n,
        count
    );
    Ok(())
}

/// Prints flash, static RAM and peak stack, and checks the stack kept its margin.
fn report_budget(all: &mut bool) {
    // SAFETY: only the addresses of linker symbols are taken, never their contents.
    let (sidata, sdata, edata, stack_end, stack_start) = unsafe {
        (
            addr(&__sidata),
            addr(&__sdata),
            addr(&__edata),
            addr(&_stack_end),
            addr(&_stack_start),
        )
    };
    let flash = sidata + (edata - sdata);
    let statics = stack_end - 0x2000_0000;
    let low = stack::high_water();
    let peak = stack_start - low;
    hprintln!(
        "  budget: flash {} of {} B (program and views), static RAM {} B, peak stack {} B, RAM {} of {} B",
        flash,
        768 * 1024,
        statics,
        peak,
        statics + peak,
        128 * 1024
    );
    check(
        "the stack stayed clear of the statics",
        low - stack_end >= STACK_MARGIN,
        all,
    );
}

fn check(name: &str, passed: bool, all: &mut bool) {
    hprintln!("[{}] {}", if passed { "ok" } else { "FAIL" }, name);
    *all &= passed;
}

fn new_learners<'s, 'f>(
    s: &'s mut Scratch,
    store: &'f mut Regions,
) -> Result<(GoodLearner<'f>, EsfLearner<'s, 'f>, VfhLearner<'s, 'f>), Error> {
    let params = KnnParams {
        k: 3,
        distance: Distance::Motyka,
        unknown: UnknownThreshold::Auto,
    };
    let good = Learner::new(
        Good::new(GoodParams::default())?,
        FlashMemory::new(&mut *store.good, GOOD_DIM)?,
        params,
        [0.0; GOOD_DIM],
    )?;
    let esf = Learner::new(
        Esf::new(EsfParams::default(), &mut s.esf)?,
        FlashMemory::new(&mut *store.esf, esf::LEN)?,
        params,
        [0.0; esf::LEN],
    )?;
    let surface = SurfaceScratch::new(&mut s.normals, &mut s.slots, &mut s.cells)?;
    let vfh = Learner::new(
        Vfh::new(NormalParams::default(), surface)?,
        FlashMemory::new(&mut *store.vfh, vfh::LEN)?,
        params,
        [0.0; vfh::LEN],
    )?;
    Ok((good, esf, vfh))
}

fn held_out(i: usize) -> bool {
    i % PER_CATEGORY >= TAUGHT
}

fn run(scratch: &mut Scratch, mut store: Store, all: &mut bool) -> Result<(), Error> {
    let mut answers = [None; VIEWS.len()];
    let saved = teach_ask_and_save(scratch, &mut store, &mut answers, all)?;
    for i in PROFILED {
        profile_normals(scratch, i)?;
    }
    // The first agent is gone: its scratch and flash memories serve the fresh one.
    reload_and_compare(scratch, &mut store, saved, &answers, all)?;
    host_taught(scratch, &mut store.memories, all)?;
    full_memory(scratch, &mut store, all)
}

/// Fills every member's flash memory to [`CAPACITY`]: [`CATEGORIES`] categories, each taught
/// with one real view, whose instance is then stored again from its saved record until the
/// category has 10; saves that agent into STORE beside the memories, loads it into a fresh
/// agent and checks it answers three held-out views as the full one does.
fn full_memory(scratch: &mut Scratch, store: &mut Store, all: &mut bool) -> Result<(), Error> {
    const NAMES: [&str; CATEGORIES] = ["c0", "c1", "c2", "c3", "c4", "c5", "c6", "c7", "c8", "c9"];
    const ASKED: [usize; 3] = [4, 11, 18];
    let per_category = CAPACITY / CATEGORIES;
    let mut answers = [None; ASKED.len()];
    let saved = {
        let (mut g, mut e, mut v) = new_learners(scratch, &mut store.memories)?;
        let members: Members = [&mut e, &mut g, &mut v];
        let mut agent: FirmwareAgent = Agent::new(members, AgentConfig::default())?;
        for (c, name) in NAMES.iter().enumerate() {
            let (_, points) = VIEWS
                .get(2 * c)
                .ok_or(Error::InvalidParameter("view index"))?;
            agent.teach(name, &[points])?;
        }
        let members = agent.members_mut();
        for m in 0..members.count() {
            let member = members
                .get_mut(m)
                .ok_or(Error::InvalidParameter("member index"))?;
            for c in 0..CATEGORIES {
                for _ in 1..per_category {
                    copy_instance(member.storage_mut(), c)?;
                }
            }
            member.recalibrate(true);
        }
        let full = (0..members.count()).all(|m| {
            members
                .get(m)
                .is_some_and(|member| member.storage().len() == CAPACITY)
        });
        check(
            "every member holds 10 categories x 10 instances in flash",
            full,
            all,
        );
        for (slot, &i) in answers.iter_mut().zip(&ASKED) {
            let (_, points) = VIEWS.get(i).ok_or(Error::InvalidParameter("view index"))?;
            *slot = agent.ask(points)?.verdict.label;
        }
        // The cost of recognising against the full memory.
        profile(&mut agent, ASKED[0])?;
        agent.save(store.saved)?
    };
    let instances = Memory::words_needed(esf::LEN)
        + Memory::words_needed(GOOD_DIM)
        + Memory::words_needed(vfh::LEN);
    hprintln!(
        "  full memory: {} B of instances (ESF + GOOD + VFH), saved agent {} B, STORE {} of {} B",
        instances,
        saved,
        instances + saved,
        256 * 1024
    );
    let (mut g, mut e, mut v) = new_learners(scratch, &mut store.memories)?;
    let members: Members = [&mut e, &mut g, &mut v];
    let mut reloaded: FirmwareAgent = Agent::new(members, AgentConfig::default())?;
    reloaded.load(store.saved.get(..saved).unwrap_or_default())?;
    let mut same = reloaded.labels().len() == CATEGORIES;
    for (answer, &i) in answers.iter().zip(&ASKED) {
        let (_, points) = VIEWS.get(i).ok_or(Error::InvalidParameter("view index"))?;
        same &= reloaded.ask(points)?.verdict.label == *answer;
    }
    check(
        "the full memory saves into STORE and reloads with the same answers",
        same,
        all,
    );
    Ok(())
}

/// Stores the first instance of category index `c` of `storage` once more, from its record.
fn copy_instance(storage: &mut dyn lense_core::Storage, c: usize) -> Result<(), Error> {
    let mut record = [0u8; 8 + esf::LEN];
    let mut at = 0;
    let label = {
        let (label, features) = (0..storage.len())
            .filter_map(|j| storage.instance(j))
            .find(|(label, _)| usize::from(label.0) == c)
            .ok_or(Error::InvalidParameter("category without an instance"))?;
        features.write_le(|bytes| {
            let end = at + bytes.len();
            record
                .get_mut(at..end)
                .ok_or(Error::BufferTooSmall {
                    needed: end,
                    got: 8 + esf::LEN,
                })?
                .copy_from_slice(bytes);
            at = end;
            Ok(())
        })?;
        label
    };
    storage.push_le_bytes(label, record.get(..at).unwrap_or_default())
}

/// Loads the host-taught image and checks every held-out view gets the host's answer.
fn host_taught(scratch: &mut Scratch, regions: &mut Regions, all: &mut bool) -> Result<(), Error> {
    let (mut g, mut e, mut v) = new_learners(scratch, regions)?;
    let members: Members = [&mut e, &mut g, &mut v];
    let mut agent: FirmwareAgent = Agent::new(members, AgentConfig::default())?;
    agent.load(HOST_TAUGHT)?;
    hprintln!("  host-taught image: {} bytes", HOST_TAUGHT.len());
    let (mut same, mut compared) = (true, 0);
    for line in HOST_ANSWERS.lines() {
        let mut fields = line.split(' ');
        let index = fields.next().and_then(|i| i.parse::<usize>().ok());
        let (Some(index), Some(host)) = (index, fields.next()) else {
            return Err(Error::Malformed(
                "host answers: expected `<index> <category>`",
            ));
        };
        let (_, points) = VIEWS
            .get(index)
            .ok_or(Error::Malformed("host answers: no such view"))?;
        let r = agent.ask(points)?;
        let got = r
            .verdict
            .label
            .and_then(|id| agent.labels().name(id))
            .unwrap_or("unknown");
        hprintln!("  host-taught, view {}: {} (host: {})", index, got, host);
        same &= got == host;
        compared += 1;
    }
    check(
        "the host-taught memory answers every held-out view as the host does",
        same && compared == VIEWS.len() / PER_CATEGORY * (PER_CATEGORY - TAUGHT),
        all,
    );
    Ok(())
}

/// Teaches four views per category, recognises the held-out ones into `answers`, saves the
/// agent into flash; returns the saved length.
fn teach_ask_and_save(
    scratch: &mut Scratch,
    store: &mut Store,
    answers: &mut [Option<lense_core::CategoryId>; VIEWS.len()],
    all: &mut bool,
) -> Result<usize, Error> {
    let (mut g, mut e, mut v) = new_learners(scratch, &mut store.memories)?;
    let members: Members = [&mut e, &mut g, &mut v];
    let mut agent: FirmwareAgent = Agent::new(members, AgentConfig::default())?;
    for (i, (label, points)) in VIEWS.iter().enumerate() {
        if !held_out(i) {
            agent.teach(label, &[points])?;
        }
    }
    check(
        "taught 3 categories x 4 views with ESF, GOOD and VFH",
        agent.labels().len() == 3,
        all,
    );
    for (i, (label, points)) in VIEWS.iter().enumerate() {
        if !held_out(i) {
            continue;
        }
        let r = agent.ask(points)?;
        let got = r
            .verdict
            .label
            .and_then(|id| agent.labels().name(id))
            .unwrap_or("unknown");
        let expected = if cfg!(feature = "fail-check") && i == TAUGHT {
            "not-a-bowl"
        } else {
            *label
        };
        hprintln!(
            "  held-out view {} ({} points): {} (votes {})",
            i,
            points.len(),
            got,
            r.verdict.votes
        );
        check("held-out view recognised", got == expected, all);
        if let Some(slot) = answers.get_mut(i) {
            *slot = r.verdict.label;
        }
    }
    hprintln!(
        "  instructions per SysTick tick (calibrated): {}.{:03}",
        instructions::milli_per_tick() / 1000,
        instructions::milli_per_tick() % 1000
    );
    for i in PROFILED {
        profile(&mut agent, i)?;
    }
    let saved = agent.save(store.saved)?;
    hprintln!("  saved agent: {} bytes (in flash)", saved);
    // Same views, same order, same descriptors to the bit: the host's image is this one.
    check(
        "the agent saved here is byte for byte the image taught on the host",
        store.saved.get(..saved) == Some(HOST_TAUGHT),
        all,
    );
    Ok(saved)
}

/// Loads the saved agent into a fresh one, which must answer the same; then a corrupted
/// image must be refused.
fn reload_and_compare(
    scratch: &mut Scratch,
    store: &mut Store,
    saved: usize,
    answers: &[Option<lense_core::CategoryId>; VIEWS.len()],
    all: &mut bool,
) -> Result<(), Error> {
    let image = &mut *store.saved;
    let regions = &mut store.memories;
    reload_with(
        scratch,
        regions,
        image.get(..saved).unwrap_or_default(),
        answers,
        all,
    )?;
    let corrupted = match image.get_mut(40) {
        Some(b) => {
            *b ^= 1;
            let (mut g, mut e, mut v) = new_learners(scratch, regions)?;
            let members: Members = [&mut e, &mut g, &mut v];
            let mut agent: FirmwareAgent = Agent::new(members, AgentConfig::default())?;
            agent.load(image.get(..saved).unwrap_or_default())
        }
        None => Ok(()),
    };
    check(
        "corrupted flash refused",
        corrupted == Err(Error::ChecksumMismatch),
        all,
    );
    Ok(())
}

fn reload_with(
    scratch: &mut Scratch,
    regions: &mut Regions,
    image: &[u8],
    answers: &[Option<lense_core::CategoryId>; VIEWS.len()],
    all: &mut bool,
) -> Result<(), Error> {
    let (mut g, mut e, mut v) = new_learners(scratch, regions)?;
    let members: Members = [&mut e, &mut g, &mut v];
    let mut reloaded: FirmwareAgent = Agent::new(members, AgentConfig::default())?;
    reloaded.load(image)?;
    check(
        "reloaded agent has the 3 categories",
        reloaded.labels().len() == 3,
        all,
    );
    let mut same = true;
    for (i, (_, points)) in VIEWS.iter().enumerate() {
        if held_out(i) {
            same &= Some(&reloaded.ask(points)?.verdict.label) == answers.get(i);
        }
    }
    check("reloaded agent gives the same answers", same, all);
    Ok(())
}
