//! Firmware harness of wearcore on an emulated Cortex-M4F (QEMU mps2-an386), issue 6 §3.
//!
//! Restores `fixtures/onboard/onboard.state` on the embedded look-up table
//! `fixtures/onboard/onboard.lut` (`wearcore::onboard::estimator::Estimator::restore`) in the onboard
//! configuration of `expected.rs` (`Estimator<136>` + `EstimatorWork<136, 131, 160, 96>`: a
//! 1 mm wheel, the rail heads every 0.6 mm of arc, a 1 mm wear grid; static RAM + stack within
//! the 64 KiB budget of issue 6 §4), replays the
//! recorded run `fixtures/onboard/replay.csv` (embedded as text, parsed on the target by
//! `replay.rs`, shared with the host test `tests/tests/firmware.rs`) through
//! `Estimator::push`, compares the profile digest and the counters with `expected.rs` and exits
//! QEMU through semihosting `SYS_EXIT_EXTENDED`: 0 = digest equal, 2 = digest or counters differ,
//! 3 = workload error, 101 = panic. It also reports instructions per accumulate-only record
//! and per wear step (SysTick under `-icount shift=7,align=off`: instructions = ticks × 40 ns /
//! 128 ns) and the peak stack (stack painting). See docs/onboard.md.
#![no_std]
#![no_main]

mod expected;
mod replay;
mod sensor_replay;

use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::hprintln;

use wearcore::capacity::{OnboardEstimator, OnboardEstimatorWork};
use wearcore::onboard::estimator::{Estimator, EstimatorError, EstimatorWork, Event};
use wearcore::onboard::rawlog::RawLog;
use wearcore::onboard::sensors::FrontEnd;

use expected::{C, F, GRID, M, N, R};

/// Exit QEMU with `code` (semihosting SYS_EXIT_EXTENDED, 0x20; `debug::exit` only gives 0/1).
fn exit(code: u32) -> ! {
    let block = [0x20026u32 /* ADP_Stopped_ApplicationExit */, code];
    // SAFETY: a semihosting call with a valid parameter block; QEMU terminates.
    unsafe { cortex_m_semihosting::syscall(0x20, &block) };
    loop {
        cortex_m::asm::bkpt();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("panic: {}", info);
    exit(101)
}

// ---------------------------------------------------------------------------------------------
// Timer: SysTick counting down from 2^24 − 1 at the 25 MHz core clock; the exception counts
// wraps, so spans longer than 2^24 ticks are measured too.

static WRAPS: AtomicU32 = AtomicU32::new(0);
const RELOAD: u32 = 0x00FF_FFFF;

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

/// Ticks since the timer started (monotonic).
fn ticks() -> u64 {
    loop {
        let w0 = WRAPS.load(Ordering::Relaxed);
        let cur = SYST::get_current();
        let w1 = WRAPS.load(Ordering::Relaxed);
        if w0 == w1 {
            return u64::from(w0) * u64::from(RELOAD + 1) + u64::from(RELOAD - cur);
        }
    }
}

/// `x` in thousandths, rounded toward zero, for printing without the float formatter (which
/// would add ≈ 10 KB of code to the image): e.g. metres → mm.
fn milli(x: f64) -> i64 {
    (x * 1e3) as i64
}

/// The kind of an estimator error, for printing without the errors' `Display` (which formats
/// `f64` fields and would link the float formatter, ≈ 10 KB of code; the host test prints the
/// full message for the same inputs).
fn kind(e: &EstimatorError) -> &'static str {
    use EstimatorError as E;
    match e {
        E::Table(_) => "table",
        E::TooManyCurves { .. } => "too many curves",
        E::TooManyRails { .. } => "too many rails",
        E::RailPerSide { .. } => "a rail per side",
        E::TooManyWheels { .. } => "too many wheels",
        E::InvalidParams => "invalid parameters",
        E::InvalidProfile(_) => "invalid profile",
        E::Step(_) => "wear step",
        E::Contact(_) => "contact",
        E::Measures(_) => "measures",
        E::Conicity(_) => "conicity",
        E::State(_) => "state",
        E::TableMismatch => "table mismatch",
        E::BadState => "bad state",
        _ => "other",
    }
}

/// Ticks → guest instructions under `-icount shift=7` (40 ns per tick, 128 ns per instruction).
fn instructions(t: u64) -> u64 {
    t * 40 / 128
}

// ---------------------------------------------------------------------------------------------
// Stack painting: `main` (a small frame) paints the RAM between the end of the statics and its
// own SP with a pattern, then calls `harness` (never inlined, so its frame — including any
// temporaries of the workspace initialisation — lies in the painted region). The peak stack is
// the distance from the initial SP (`_stack_start`) to the lowest overwritten word.

const PAINT: u32 = 0xDEAD_BEEF;
/// How far below the entry SP the stack is painted at most (all of the RAM above the statics,
/// on mps2 and with `memory-budget.x`).
const PAINT_BYTES: usize = 4 * 1024 * 1024;

extern "C" {
    static mut __ebss: u32;
    static mut _stack_start: u32;
}

/// Paint `[max(__ebss, SP − PAINT_BYTES), SP − 256)`; returns the low end.
#[inline(never)]
fn paint_stack() -> usize {
    let sp = cortex_m::register::msp::read() as usize;
    // Only the addresses of the linker symbols are taken (no access).
    let ebss = core::ptr::addr_of_mut!(__ebss) as usize;
    let low = sp.saturating_sub(PAINT_BYTES).max(ebss);
    let low = (low + 3) & !3;
    let top = (sp - 256) & !3; // leave this function's frame and an exception frame alone
    let mut a = low;
    while a < top {
        // SAFETY: [low, top) is unused RAM between the statics and the live stack.
        unsafe { core::ptr::write_volatile(a as *mut u32, PAINT) };
        a += 4;
    }
    low
}

/// Bytes between the initial SP and the lowest word of `[low, …)` that no longer holds the paint.
fn stack_used(low: usize) -> usize {
    let top = core::ptr::addr_of_mut!(_stack_start) as usize;
    let mut a = low;
    // SAFETY: reads of the painted region (below the live stack).
    while a < top && unsafe { core::ptr::read_volatile(a as *const u32) } == PAINT {
        a += 4;
    }
    top - a
}

// ---------------------------------------------------------------------------------------------
// The estimator and its workspace live in static memory with `const` initialisers
// (`Estimator::empty`, `EstimatorWork::empty`), so the linker lays them out (no temporary on the
// stack), and they are initialised in place (`EstimatorWork::init`, `Estimator::restore_into`,
// which decodes the saved state straight into the workspace's buffers).

struct Static<T>(UnsafeCell<T>);
// SAFETY: single core, accessed from `harness` only.
unsafe impl<T> Sync for Static<T> {}

static ESTIMATOR: Static<OnboardEstimator<'static>> = Static(UnsafeCell::new(Estimator::empty()));
static WORK: Static<OnboardEstimatorWork> = Static(UnsafeCell::new(EstimatorWork::empty()));

#[entry]
fn main() -> ! {
    let low = paint_stack();
    harness(low)
}

/// Ticks and count of one kind of push.
#[derive(Default, Clone, Copy)]
struct Span {
    ticks: u64,
    max: u64,
    n: u32,
}

impl Span {
    fn add(&mut self, t: u64) {
        self.ticks += t;
        self.max = self.max.max(t);
        self.n += 1;
    }
    fn mean(&self) -> u64 {
        instructions(self.ticks) / u64::from(self.n.max(1))
    }
}

/// The sensor-log phase: every sample of `sensors.wcsl` through the front end, every record
/// into `est`; returns the sensor digest, the samples and the derived records.
#[inline(never)]
fn sensor_phase(
    est: &mut OnboardEstimator<'static>,
    work: &mut OnboardEstimatorWork,
) -> (u64, u32, u32) {
    let Ok(log) = RawLog::parse(sensor_replay::SENSOR_LOG) else {
        hprintln!("sensors.wcsl: not a raw sensor log");
        exit(3)
    };
    let Ok(mut fe) = FrontEnd::new(&sensor_replay::sensor_params(log.scales().sample_rate)) else {
        hprintln!("front end: bad parameters");
        exit(3)
    };
    let (mut decode, mut sample, mut push) = (Span::default(), Span::default(), Span::default());
    let mut h = sensor_replay::DIGEST_START;
    let mut derived = 0u32;
    let mut feed = |rec: &wearcore::onboard::estimator::UsageRecord,
                    est: &mut OnboardEstimator<'static>,
                    work: &mut OnboardEstimatorWork,
                    push: &mut Span| {
        h = sensor_replay::digest_records(h, rec);
        derived += 1;
        let t = ticks();
        let r = est.push(rec, work);
        push.add(ticks() - t);
        if let Err(e) = r {
            hprintln!("push of a derived record failed: {}", kind(&e));
            exit(3)
        }
    };
    let ts = ticks();
    for i in 0..log.len() {
        let t = ticks();
        let s = match log.sample(i) {
            Some(Ok(s)) => s,
            _ => {
                hprintln!("sensors.wcsl: sample {} unreadable", i);
                exit(3)
            }
        };
        let t1 = ticks();
        decode.add(t1 - t);
        let r = fe.push(&s);
        sample.add(ticks() - t1);
        match r {
            Ok(Some(rec)) => feed(&rec, est, work, &mut push),
            Ok(None) => {}
            Err(_) => {
                hprintln!("front end rejected sample {}", i);
                exit(3)
            }
        }
    }
    if let Some(rec) = fe.flush() {
        feed(&rec, est, work, &mut push);
    }
    let sensor_total = ticks() - ts;
    hprintln!(
        "sensor log: {} samples at {} Hz -> {} records ({} mm); instructions per sample: decode {}, front end {} (max {}); per derived record push {} (max {}); total {}",
        log.len(),
        log.scales().sample_rate as u32,
        derived,
        milli(fe.distance()),
        decode.mean(),
        sample.mean(),
        instructions(sample.max),
        push.mean(),
        instructions(push.max),
        instructions(sensor_total)
    );
    (sensor_replay::digest_estimator(h, est), log.len(), derived)
}

/// Timings of the record replay.
#[derive(Default, Clone, Copy)]
struct ReplayStats {
    parse: Span,
    accumulate: Span,
    step: Span,
    reject: Span,
    /// The first push also predicts the first step.
    first: Span,
    total: u64,
}

/// The record replay (`replay.csv`, every record pushed), in its own frame.
#[inline(never)]
fn replay_phase(
    est: &mut OnboardEstimator<'static>,
    work: &mut OnboardEstimatorWork,
) -> ReplayStats {
    let mut st = ReplayStats::default();
    let ReplayStats {
        parse,
        accumulate,
        step,
        reject,
        first,
        ..
    } = &mut st;
    let t0 = ticks();
    let mut last = t0;
    for r in replay::records(replay::REPLAY_CSV) {
        let rec = match r {
            Ok(rec) => rec,
            Err(e) => {
                let (what, line) = match e {
                    replay::ReplayError::Header => ("header", 1),
                    replay::ReplayError::Fields(n) => ("fields", n),
                    replay::ReplayError::Number(n) => ("number", n),
                };
                hprintln!("replay.csv: line {}: {}", line, what);
                exit(3)
            }
        };
        let now = ticks();
        parse.add(now - last);
        let ev = est.push(&rec, work);
        let after = ticks();
        let dt = after - now;
        last = after;
        match ev {
            Ok(Event::WearStep { report }) => {
                step.add(dt);
                hprintln!(
                    "wear step {}: after {} mm, max depth {} um, {} patches, samples tracked {} / untracked {}, {} instructions",
                    step.n,
                    milli(report.distance),
                    milli(report.max_depth * 1e3),
                    report.patches,
                    report.tracked,
                    report.untracked,
                    instructions(dt)
                );
            }
            Ok(Event::Rejected(_)) => reject.add(dt),
            Ok(_) if first.n == 0 && accumulate.n == 0 => first.add(dt),
            Ok(_) => accumulate.add(dt),
            Err(e) => {
                hprintln!("push failed after {} records: {}", est.records(), kind(&e));
                exit(3)
            }
        }
    }
    st.total = ticks() - t0;
    st
}

/// Prints the replay's instruction counts.
#[inline(never)]
fn report_replay(r: &ReplayStats, est: &OnboardEstimator<'static>) {
    hprintln!(
        "replay: records accepted {}, rejected {}, wear steps {}, distance {} mm, pending {} mm",
        est.records(),
        est.rejected(),
        est.steps(),
        milli(est.distance()),
        milli(est.distance_since_step())
    );
    hprintln!(
        "instructions per push: accumulate-only {} (mean of {}, max {}), first push (predicts) {}, wear step {} (mean of {}, max {}), rejected {} (mean of {}); CSV parse {} per line",
        r.accumulate.mean(),
        r.accumulate.n,
        instructions(r.accumulate.max),
        r.first.mean(),
        r.step.mean(),
        r.step.n,
        instructions(r.step.max),
        r.reject.mean(),
        r.reject.n,
        r.parse.mean()
    );
    hprintln!("instructions replay total: {}", instructions(r.total));
}

/// `EstimatorWork::init` in its own frame.
#[inline(never)]
fn init_work(work: &mut OnboardEstimatorWork) {
    if let Err(e) = work.init_grid(&GRID) {
        hprintln!("EstimatorWork::init failed: {}", kind(&e));
        exit(3)
    }
}

/// The onboard configuration's parameters ([`expected::params`]); with the feature
/// `cold-tracking` (measurement only) flange tracking without warm starts.
fn params() -> wearcore::onboard::estimator::EstimatorParams {
    let mut p = expected::params();
    if cfg!(feature = "cold-tracking") {
        if let Some(t) = p.step.tracking.as_mut() {
            t.warm_start = false;
        }
    }
    p
}

/// `Estimator::restore_into` of the embedded state, in its own frame.
#[inline(never)]
fn restore(est: &mut OnboardEstimator<'static>, work: &mut OnboardEstimatorWork) -> u32 {
    match est.restore_into(replay::TABLE, replay::INITIAL_STATE, &[], params(), work) {
        Ok(s) => s,
        Err(e) => {
            hprintln!("Estimator::restore_into failed: {}", kind(&e));
            exit(3)
        }
    }
}

#[inline(never)]
fn harness(low: usize) -> ! {
    let mut cp = cortex_m::Peripherals::take().unwrap_or_else(|| exit(3));
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(RELOAD);
    cp.SYST.clear_current();
    cp.SYST.enable_interrupt();
    cp.SYST.enable_counter();
    hprintln!(
        "wearcore firmware harness (mps2-an386, Cortex-M4F): replay through Estimator<{}>",
        N
    );

    // SAFETY: the statics are used from here only, and these are the only references.
    let (est, work): (
        &'static mut OnboardEstimator<'static>,
        &'static mut OnboardEstimatorWork,
    ) = unsafe { (&mut *ESTIMATOR.0.get(), &mut *WORK.0.get()) };
    let t = ticks();
    init_work(work);
    let work_ticks = ticks() - t;
    let stack_work = stack_used(low);
    let low = paint_stack();
    let t = ticks();
    let seq = restore(est, work);
    let restore_ticks = ticks() - t;
    let stack_restore = stack_used(low);

    let low = paint_stack();
    let r = replay_phase(est, work);
    let stack_run = stack_used(low);
    report_replay(&r, est);
    let digest = est.profile_digest();
    let counters = (est.records(), est.rejected()) == expected::EXPECTED_RECORDS
        && est.steps() == expected::EXPECTED_STEPS;

    // The sensor log through the front end into the same estimator (sensor_replay.rs), in
    // its own frame.
    let low = paint_stack();
    let (sensor_digest, samples, derived) = sensor_phase(est, work);
    let stack_sensors = stack_used(low);
    finish(
        &Figures {
            seq,
            work_ticks,
            restore_ticks,
            stack_work,
            stack_restore,
            stack_run,
            stack_sensors,
            digest,
            counters,
            sensor_digest,
            samples,
            derived,
        },
        est,
    )
}

/// What the harness measured and computed.
struct Figures {
    seq: u32,
    work_ticks: u64,
    restore_ticks: u64,
    stack_work: usize,
    stack_restore: usize,
    stack_run: usize,
    stack_sensors: usize,
    digest: u64,
    counters: bool,
    sensor_digest: u64,
    samples: u32,
    derived: u32,
}

/// Reports the figures and exits with the check's status.
#[inline(never)]
fn finish(f: &Figures, est: &OnboardEstimator<'static>) -> ! {
    let Figures {
        seq,
        work_ticks,
        restore_ticks,
        stack_work,
        stack_restore,
        stack_run,
        stack_sensors,
        digest,
        counters,
        sensor_digest,
        samples,
        derived,
    } = *f;
    hprintln!(
        "restored seq {}; after the sensor log: records accepted {}, rejected {}, wear steps {}, distance {} mm, pending {} mm",
        seq,
        est.records(),
        est.rejected(),
        est.steps(),
        milli(est.distance()),
        milli(est.distance_since_step())
    );
    hprintln!(
        "instructions: EstimatorWork::init {}, Estimator::restore_into {}",
        instructions(work_ticks),
        instructions(restore_ticks)
    );
    hprintln!(
        "stack peak from the initial SP: replay {} bytes; EstimatorWork::init {} bytes, Estimator::restore_into {} bytes, sensor log {} bytes",
        stack_run,
        stack_work,
        stack_restore,
        stack_sensors
    );
    // Statics + the deepest stack phase, against the RAM the linker gave the program.
    let ebss = core::ptr::addr_of_mut!(__ebss) as usize;
    let top = core::ptr::addr_of_mut!(_stack_start) as usize;
    let peak = stack_run
        .max(stack_work)
        .max(stack_restore)
        .max(stack_sensors);
    hprintln!(
        "RAM: statics {} bytes (0x20000000..__ebss) + peak stack {} bytes = {} bytes; RAM region {} bytes",
        ebss - 0x2000_0000,
        peak,
        ebss - 0x2000_0000 + peak,
        top - 0x2000_0000
    );
    if peak + 256 >= top - ebss {
        // The paint was overwritten down to the statics: the stack may have run into them.
        hprintln!("stack reached the statics: overflow");
        exit(3)
    }
    hprintln!(
        "size_of: Estimator<{}> {} bytes, EstimatorWork<{}, {}, {}, {}, {}> {} bytes",
        N,
        core::mem::size_of::<OnboardEstimator<'static>>(),
        N,
        M,
        C,
        F,
        R,
        core::mem::size_of::<OnboardEstimatorWork>()
    );
    let want = expected::EXPECTED_DIGEST;
    hprintln!("digest=0x{:016x} expected=0x{:016x}", digest, want);
    let want_s = sensor_replay::EXPECTED_SENSOR_DIGEST;
    hprintln!(
        "sensor digest=0x{:016x} expected=0x{:016x}",
        sensor_digest,
        want_s
    );
    let sensors_ok =
        sensor_digest == want_s && (samples, derived) == sensor_replay::EXPECTED_SENSOR_RECORDS;
    if digest == want && counters && sensors_ok {
        hprintln!("digest OK");
        exit(0)
    } else {
        hprintln!("digest or counters MISMATCH");
        exit(2)
    }
}
