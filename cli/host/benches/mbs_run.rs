//! Criterion benchmark of one MBS run of one type curve of the default simulation set
//! (`fixtures/simsets/thesis.toml`, docs/performance.md "MBS run"): `mbs::run_case` with the new
//! S1002 wheel, i.e. what the wear loop pays per type curve and profile — the contact-geometry
//! tables of the case's rail pair (rebuilt for every profile) and the time integration; the
//! creep-force table is built once per process (first call, outside the timing).
//!
//! Before the criterion run it prints this thread's CPU time and step count of one run of every
//! case of the set at the set's steps (2 ms, 0.5 ms near flange contact), at 0.5 ms throughout, at
//! 0.2 ms throughout (the reference) and at 2 ms throughout (too coarse for the flange wear,
//! docs/performance.md), so the whole set's CPU time (the sum; `run_all` spreads the cases over
//! the cores) is visible too.

use criterion::{criterion_group, criterion_main, Criterion};
use wearcore_host::mbs::{self, load_rails, load_wheel};
use wearcore_host::simset::{MbsSpec, SimSet};

fn fixture(rel: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures")).join(rel)
}

/// CPU time of the calling thread \[s\] (first field of `/proc/thread-self/schedstat`, ns).
fn thread_cpu() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// The set with one step for every curve (the curves' own `step_ms` and the flange step
/// removed).
fn with_step(set: &SimSet, step: f64) -> SimSet {
    let mut s = set.clone();
    if let MbsSpec::Builtin(b) = &mut s.mbs {
        b.step = step;
        b.flange_step = None;
    }
    for c in &mut s.curves {
        c.step = None;
    }
    s
}

fn bench(c: &mut Criterion) {
    let set = SimSet::read(&fixture("simsets/thesis.toml")).unwrap();
    let rails = load_rails(&set).unwrap();
    let wheel = load_wheel(&set).unwrap();
    let wheels = [&*wheel];
    let cases = set.cases();
    let step_of = |s: &SimSet| match &s.mbs {
        MbsSpec::Builtin(b) => b.step,
        MbsSpec::External(_) => panic!("the default set uses the built-in model"),
    };
    // First call: builds the process-wide creep-force table.
    mbs::run_case(&set, &cases[0], &wheels, &rails).unwrap();
    let variants = [
        ("set steps", set.clone()),
        ("0.5 ms", with_step(&set, 5e-4)),
        ("0.2 ms", with_step(&set, 2e-4)),
        ("2 ms", with_step(&set, 2e-3)),
    ];
    for (label, s) in variants {
        let mut total = 0.0;
        for case in &s.cases() {
            let mut steps = 0u64;
            let c0 = thread_cpu();
            let n = mbs::run_case_observed(&s, case, &wheels, &rails, &mut |_| steps += 1)
                .unwrap()
                .len();
            let cpu = c0.zip(thread_cpu()).map_or(f64::NAN, |(a, b)| b - a);
            total += cpu;
            eprintln!(
                "mbs_run ({label}): {:<22} {cpu:.3} s CPU, {steps} steps, {n} records",
                case.name
            );
        }
        let step = step_of(&s);
        eprintln!(
            "mbs_run ({label}): whole set {total:.3} s CPU (one thread; [mbs] step {step} s)"
        );
    }
    let mut g = c.benchmark_group("mbs_run");
    g.sample_size(10);
    for name in ["R338", "straight"] {
        let case = cases.iter().find(|c| c.name == name).unwrap();
        g.bench_function(format!("thesis_{name}"), |bch| {
            bch.iter(|| mbs::run_case(&set, case, &wheels, &rails).unwrap().len())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
