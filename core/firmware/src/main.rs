//! Firmware harness of wearcore on an emulated Cortex-M4F (QEMU mps2-an386), issue 6 §3.
//!
//! Runs the provisional workload (`workload.rs`, shared with the host test
//! `tests/tests/firmware.rs`), compares its digest with `expected.rs` and exits QEMU through
//! semihosting `SYS_EXIT_EXTENDED`: 0 = digest equal, 2 = digest mismatch, 3 = workload error,
//! 101 = panic. It also reports instructions per workload part (SysTick under
//! `-icount shift=7,align=off`: instructions = ticks × 40 ns / 128 ns) and the peak stack
//! (stack painting). See docs/onboard.md.
#![no_std]
#![no_main]

mod expected;
mod workload;

use core::cell::UnsafeCell;
use core::hint::black_box;
use core::mem::MaybeUninit;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::hprintln;

use workload::{Part, Scratch, PARTS};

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
/// How far below the entry SP the stack is painted (the RAM budget is 64 KiB in total).
const PAINT_BYTES: usize = 256 * 1024;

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
// The workspace lives in static memory (.bss): FASTSIM's 50 × 50 grid alone is 69,856 bytes.

struct Static<T>(UnsafeCell<MaybeUninit<T>>);
// SAFETY: single core, accessed once from `main` only.
unsafe impl<T> Sync for Static<T> {}

static SCRATCH: Static<Scratch> = Static(UnsafeCell::new(MaybeUninit::uninit()));

/// Initialise the small and `const`-constructible parts of the static workspace in place.
#[inline(never)]
fn init_rest(p: *mut Scratch) {
    // SAFETY: `p` points to the static workspace, not yet referenced; the fields are written
    // through raw pointers.
    unsafe {
        core::ptr::addr_of_mut!((*p).contact).write(wearcore::contact::ContactWork::new());
        core::ptr::addr_of_mut!((*p).strips).write(wearcore::wear::StripWear::new());
        core::ptr::addr_of_mut!((*p).slots).write([[0xFF; workload::SLOT]; 2]);
    }
}

/// Initialise the FASTSIM grid: `Fastsim::new()` returns by value, so its temporaries live on
/// the stack of this (never inlined) function; the painted stack shows their cost.
#[inline(never)]
fn init_fastsim(p: *mut Scratch) -> Result<(), wearcore::fastsim::FastsimError> {
    let f = wearcore::fastsim::Fastsim::new()?;
    // SAFETY: as in `init_rest`.
    unsafe { core::ptr::addr_of_mut!((*p).fastsim).write(f) };
    Ok(())
}

#[entry]
fn main() -> ! {
    let low = paint_stack();
    harness(low)
}

#[inline(never)]
fn harness(low: usize) -> ! {
    let mut cp = cortex_m::Peripherals::take().unwrap_or_else(|| exit(3));
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(RELOAD);
    cp.SYST.clear_current();
    cp.SYST.enable_interrupt();
    cp.SYST.enable_counter();

    let p = SCRATCH.0.get() as *mut Scratch;
    let t_init = ticks();
    init_rest(p);
    let stack_rest = stack_used(low);
    let low = paint_stack();
    if let Err(e) = init_fastsim(p) {
        hprintln!("workspace init failed: {:?}", e);
        exit(3)
    }
    let stack_fastsim = stack_used(low);
    let init_ticks = ticks() - t_init;
    // SAFETY: every field was written above; this is the only reference.
    let s: &'static mut Scratch = unsafe { &mut *p };

    let low = paint_stack();
    let mut per_part = [0u64; PARTS];
    let mut calls = [0u32; PARTS];
    let t0 = ticks();
    let mut last = t0;
    let loads = black_box(workload::LOADS); // a run-time input: no folding on the build host
    let r = workload::run(s, loads, &mut |part: Part| {
        let now = ticks();
        let k = part as usize;
        if let (Some(t), Some(c)) = (per_part.get_mut(k), calls.get_mut(k)) {
            *t += now - last;
            *c += 1;
        }
        last = now;
    });
    let total = ticks() - t0;
    let r = black_box(r);
    let stack_run = stack_used(low);

    let out = match r {
        Ok(o) => o,
        Err(e) => {
            hprintln!("workload error: {:?}", e);
            exit(3)
        }
    };
    hprintln!("wearcore firmware harness (mps2-an386, Cortex-M4F)");
    hprintln!(
        "patches={} values={} state_record_bytes={}",
        out.patches,
        out.values,
        out.state_len
    );
    let names = [
        "profiles", "contact", "hertz", "fastsim", "wear", "state", "digest",
    ];
    for k in 0..PARTS {
        hprintln!(
            "instructions {}: {} in {} call(s)",
            names[k],
            instructions(per_part[k]),
            calls[k]
        );
    }
    hprintln!(
        "instructions workspace init: {}; workload total: {}",
        instructions(init_ticks),
        instructions(total)
    );
    hprintln!(
        "stack peak from the initial SP: workload {} bytes; workspace init: FASTSIM {} bytes, rest {} bytes",
        stack_run,
        stack_fastsim,
        stack_rest
    );
    hprintln!(
        "size_of: Scratch {} bytes, Fastsim {} bytes",
        core::mem::size_of::<Scratch>(),
        core::mem::size_of::<wearcore::fastsim::Fastsim<{ workload::GRID }, { workload::GRID }>>()
    );
    let want = expected::EXPECTED_DIGEST;
    hprintln!("digest=0x{:016x} expected=0x{:016x}", out.digest, want);
    if out.digest == want {
        hprintln!("digest OK");
        exit(0)
    } else {
        hprintln!("digest MISMATCH");
        exit(2)
    }
}
