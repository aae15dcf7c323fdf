//! lense-core on a Cortex-M4F, under QEMU (mps2-an386) with semihosting.
//!
//! Real object views (Restaurant dataset, 1300–2600 points each, embedded in flash) are
//! described on the device with ESF, GOOD and VFH (the paper's handcrafted-only ensemble,
//! normals estimated on the device too), three categories are taught with four views each, the held-out views are recognised, the agent is saved into a static buffer (as it
//! would be into flash) and loaded into a fresh agent, which must answer the same. Every
//! check is printed; the exit code is 0 only if all passed (a panic exits 1, a hang is
//! killed by the runner's timeout).
#![no_std]
#![no_main]

use core::cell::RefCell;
use cortex_m::interrupt::{self, Mutex};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use lense_core::{
    Agent, AgentConfig, Distance, Error, Esf, EsfParams, FixedMemory, Good, GoodParams, KnnParams,
    Learner, Member, NormalParams, Point, SurfaceScratch, UnknownThreshold, Vfh,
    descriptor::{esf, good, vfh},
    geometry::{
        normals::Normal,
        spatial::{Cell, Slot},
    },
};
use panic_semihosting as _;

/// The embedded views: x, y, z as f32 LE, then r, g, b (see tools/extract_views.py).
const VIEWS: [(&str, &[u8]); 21] = [
    ("bowl", include_bytes!("../data/bowl_0.bin")),
    ("bowl", include_bytes!("../data/bowl_1.bin")),
    ("bowl", include_bytes!("../data/bowl_2.bin")),
    ("bowl", include_bytes!("../data/bowl_3.bin")),
    ("bowl", include_bytes!("../data/bowl_4.bin")),
    ("bowl", include_bytes!("../data/bowl_5.bin")),
    ("bowl", include_bytes!("../data/bowl_6.bin")),
    ("milk", include_bytes!("../data/milk_0.bin")),
    ("milk", include_bytes!("../data/milk_1.bin")),
    ("milk", include_bytes!("../data/milk_2.bin")),
    ("milk", include_bytes!("../data/milk_3.bin")),
    ("milk", include_bytes!("../data/milk_4.bin")),
    ("milk", include_bytes!("../data/milk_5.bin")),
    ("milk", include_bytes!("../data/milk_6.bin")),
    ("mug", include_bytes!("../data/mug_0.bin")),
    ("mug", include_bytes!("../data/mug_1.bin")),
    ("mug", include_bytes!("../data/mug_2.bin")),
    ("mug", include_bytes!("../data/mug_3.bin")),
    ("mug", include_bytes!("../data/mug_4.bin")),
    ("mug", include_bytes!("../data/mug_5.bin")),
    ("mug", include_bytes!("../data/mug_6.bin")),
];
const PER_CATEGORY: usize = 7;
const TAUGHT: usize = 4;
const MAX_POINTS: usize = 2600;
const GOOD_DIM: usize = good::len(9);
const CAPACITY: usize = 16;

/// Where the agent is saved, as it would be in a flash sector.
static FLASH: Mutex<RefCell<[u8; 64 * 1024]>> = Mutex::new(RefCell::new([0; 64 * 1024]));

type GoodLearner = Learner<Good, FixedMemory<CAPACITY, GOOD_DIM>, [f32; GOOD_DIM]>;
type EsfLearner<'s> = Learner<Esf<'s>, FixedMemory<CAPACITY, { esf::LEN }>, [f32; esf::LEN]>;
type VfhLearner<'s> = Learner<Vfh<'s>, FixedMemory<CAPACITY, { vfh::LEN }>, [f32; vfh::LEN]>;
/// The members of this firmware's agent: ESF, GOOD and VFH.
type Members<'m> = [&'m mut dyn Member<[Point], Error = Error>; 3];
/// The agent of this firmware: its members, up to 8 categories of 16-byte names.
type FirmwareAgent<'m> = Agent<[Point], Members<'m>, 8, 16>;

/// Working memory of the descriptors, allocated once and lent to each agent in turn: the
/// ESF occupancy grid and VFH's normals and neighbour grid for views of up to
/// [`MAX_POINTS`] points.
struct Scratch {
    esf: [u32; esf::SCRATCH_LEN],
    normals: [Normal; MAX_POINTS],
    slots: [Slot; MAX_POINTS],
    cells: [Cell; MAX_POINTS],
}

#[entry]
fn main() -> ! {
    let ok = run().unwrap_or_else(|e| {
        hprintln!("FAIL: {}", e);
        false
    });
    hprintln!(
        "{}",
        if ok {
            "all checks passed"
        } else {
            "SOME CHECKS FAILED"
        }
    );
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi();
    }
}

/// Decodes embedded view `i` into `buf` and returns its points.
fn view(i: usize, buf: &mut [Point; MAX_POINTS]) -> Result<&[Point], Error> {
    let (_, bytes) = VIEWS.get(i).ok_or(Error::InvalidParameter("view index"))?;
    let n = bytes.len() / 15;
    let slots = buf.get_mut(..n).ok_or(Error::BufferTooSmall {
        needed: n,
        got: MAX_POINTS,
    })?;
    for (p, rec) in slots.iter_mut().zip(bytes.chunks_exact(15)) {
        let f = |k: usize| {
            rec.get(k..k + 4)
                .and_then(|b| b.try_into().ok())
                .map_or(f32::NAN, f32::from_le_bytes)
        };
        let c = |k: usize| rec.get(k).copied().unwrap_or(0);
        *p = Point::xyz_rgb(f(0), f(4), f(8), c(12), c(13), c(14));
    }
    Ok(slots)
}

fn check(name: &str, passed: bool, all: &mut bool) {
    hprintln!("[{}] {}", if passed { "ok" } else { "FAIL" }, name);
    *all &= passed;
}

fn new_learners(s: &mut Scratch) -> Result<(GoodLearner, EsfLearner<'_>, VfhLearner<'_>), Error> {
    let params = KnnParams {
        k: 3,
        distance: Distance::Motyka,
        unknown: UnknownThreshold::Off,
    };
    let good = Learner::new(
        Good::new(GoodParams::default())?,
        FixedMemory::new(),
        params,
        [0.0; GOOD_DIM],
    )?;
    let esf = Learner::new(
        Esf::new(EsfParams::default(), &mut s.esf)?,
        FixedMemory::new(),
        params,
        [0.0; esf::LEN],
    )?;
    let surface = SurfaceScratch::new(&mut s.normals, &mut s.slots, &mut s.cells)?;
    let vfh = Learner::new(
        Vfh::new(NormalParams::default(), surface)?,
        FixedMemory::new(),
        params,
        [0.0; vfh::LEN],
    )?;
    Ok((good, esf, vfh))
}

fn run() -> Result<bool, Error> {
    let mut all = true;
    let mut points = [Point::default(); MAX_POINTS];
    let mut scratch = Scratch {
        esf: [0; esf::SCRATCH_LEN],
        normals: [Normal::INVALID; MAX_POINTS],
        slots: [Slot::default(); MAX_POINTS],
        cells: [Cell::default(); MAX_POINTS],
    };
    let (mut g, mut e, mut v) = new_learners(&mut scratch)?;
    let members: Members = [&mut e, &mut g, &mut v];
    let mut agent: FirmwareAgent = Agent::new(members, AgentConfig::default())?;

    for (i, (label, _)) in VIEWS.iter().enumerate() {
        if i % PER_CATEGORY < TAUGHT {
            agent.teach(label, &[view(i, &mut points)?])?;
        }
    }
    check(
        "taught 3 categories x 4 views with ESF, GOOD and VFH",
        agent.labels().len() == 3,
        &mut all,
    );

    let mut answers = [None; VIEWS.len()];
    for (i, (label, _)) in VIEWS.iter().enumerate() {
        if i % PER_CATEGORY < TAUGHT {
            continue;
        }
        let pts = view(i, &mut points)?;
        let n = pts.len();
        let r = agent.ask(pts)?;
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
            n,
            got,
            r.verdict.votes
        );
        check("held-out view recognised", got == expected, &mut all);
        answers[i] = r.verdict.label;
    }

    let saved = interrupt::free(|cs| {
        let mut flash = FLASH.borrow(cs).borrow_mut();
        agent.save(&mut flash[..])
    })?;
    hprintln!("  saved agent: {} bytes", saved);
    drop(agent);

    // The first agent is gone: its scratch serves the fresh one.
    let (mut g2, mut e2, mut v2) = new_learners(&mut scratch)?;
    let members: Members = [&mut e2, &mut g2, &mut v2];
    let mut reloaded: FirmwareAgent = Agent::new(members, AgentConfig::default())?;
    interrupt::free(|cs| reloaded.load(&FLASH.borrow(cs).borrow()[..saved]))?;
    check(
        "reloaded agent has the 3 categories",
        reloaded.labels().len() == 3,
        &mut all,
    );
    let mut same = true;
    for (i, expected) in answers.iter().enumerate() {
        if i % PER_CATEGORY < TAUGHT {
            continue;
        }
        let pts = view(i, &mut points)?;
        same &= reloaded.ask(pts)?.verdict.label == *expected;
    }
    check("reloaded agent gives the same answers", same, &mut all);

    let corrupted = interrupt::free(|cs| {
        let mut flash = FLASH.borrow(cs).borrow_mut();
        if let Some(b) = flash.get_mut(40) {
            *b ^= 1;
        }
        reloaded.load(&flash[..saved])
    });
    check(
        "corrupted flash refused",
        corrupted == Err(Error::ChecksumMismatch),
        &mut all,
    );
    Ok(all)
}
