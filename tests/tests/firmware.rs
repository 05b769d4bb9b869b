//! Host side of the firmware harness (docs/onboard.md, issue 6 §3): runs the firmware's
//! provisional workload (`core/firmware/src/workload.rs`, included verbatim) on the build
//! host and checks its digest against `core/firmware/src/expected.rs`, the constant the
//! firmware compares with on the Cortex-M4F under QEMU (`.ci/run`, section "firmware"). Host and
//! target each compute the digest independently; equality of both with the constant is the
//! bit-identity check (libm and plain IEEE arithmetic give the same bits on both).

#[allow(dead_code)]
#[path = "../../core/firmware/src/expected.rs"]
mod expected;
#[allow(dead_code)]
#[path = "../../core/firmware/src/workload.rs"]
mod workload;

use wearcore::contact::ContactWork;
use wearcore::fastsim::Fastsim;
use wearcore::wear::StripWear;
use workload::{Part, Scratch, PARTS};

fn scratch() -> Box<Scratch> {
    Box::new(Scratch {
        contact: ContactWork::new(),
        fastsim: Fastsim::new().unwrap(),
        strips: StripWear::new(),
        slots: [[0xFF; workload::SLOT]; 2],
    })
}

#[test]
fn host_digest_equals_the_firmware_constant() {
    let mut s = scratch();
    let mut calls = [0u32; PARTS];
    let out = workload::run(&mut s, workload::LOADS, &mut |p: Part| {
        calls[p as usize] += 1
    })
    .unwrap();
    println!(
        "host digest = 0x{:016x} ({} patches, {} values, state record {} bytes)",
        out.digest, out.patches, out.values, out.state_len
    );
    // Every position yields at least one patch per wheel; each patch runs Hertz, FASTSIM, wear.
    assert!(
        out.patches as usize >= 2 * workload::POSITIONS.len(),
        "{out:?}"
    );
    assert_eq!(
        calls[Part::Contact as usize] as usize,
        workload::POSITIONS.len()
    );
    for p in [Part::Hertz, Part::Fastsim, Part::Wear] {
        assert_eq!(calls[p as usize], out.patches);
    }
    assert_eq!(
        out.digest,
        expected::EXPECTED_DIGEST,
        "host digest 0x{:016x} differs from core/firmware/src/expected.rs: if the change of \
         the workload or of the core's numerics is intended, update the constant and run the \
         firmware under QEMU (.ci/run)",
        out.digest
    );
}

/// The digest reacts to the inputs (a changed load gives another digest) and is repeatable.
#[test]
fn digest_depends_on_the_inputs() {
    let mut s = scratch();
    let a = workload::run(&mut s, workload::LOADS, &mut |_| {}).unwrap();
    let b = workload::run(&mut s, workload::LOADS, &mut |_| {}).unwrap();
    assert_eq!(a, b);
    let l = workload::LOADS;
    let c = workload::run(&mut s, [l[0] * (1.0 + 1e-12), l[1]], &mut |_| {}).unwrap();
    assert_ne!(a.digest, c.digest);
}
