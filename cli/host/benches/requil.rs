//! Criterion benchmark of the quasi-static re-equilibration of one look-up table (strategy `qs`,
//! `wearloop::requil`, docs/performance.md "Re-equilibration"): `Requilibration::correct` for
//! every case of the default set (`fixtures/simsets/thesis.toml`) — the contact-geometry tables
//! of the current profile on the set's rail pairs, the steady curving state per case (Newton
//! from the table's state) and the contacts of every stored sample — what a simplified step of
//! `qs` pays on top of the wear step. The table is made once by an MBS run with the new S1002
//! wheel; the benchmark re-equilibrates it on the same profile (the Newton start is then the
//! solution: one grouped Jacobian, 9 residual evaluations per case; on a worn profile the
//! modified Newton needs 10–45 evaluations per case, docs/performance.md).
//!
//! Before the criterion run it prints the process CPU time of one call (all threads).

use criterion::{criterion_group, criterion_main, Criterion};
use wearcore::table::format::Table;
use wearcore_host::mbs::{load_rails, load_wheel};
use wearcore_host::simset::SimSet;
use wearcore_host::wearloop::requil::Requilibration;
use wearcore_host::wearloop::run::Prepared;

fn fixture(rel: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures")).join(rel)
}

/// CPU time of the process, all threads \[s\] (`utime + stime` of `/proc/self/stat`, clock
/// ticks of 10 ms).
fn process_cpu() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = s.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let (u, k): (f64, f64) = (f.get(11)?.parse().ok()?, f.get(12)?.parse().ok()?);
    Some((u + k) * 0.01)
}

fn bench(c: &mut Criterion) {
    let set = SimSet::read(&fixture("simsets/thesis.toml")).unwrap();
    let prep = Prepared::new(&set).unwrap();
    let rails = load_rails(&set).unwrap();
    let wheel = load_wheel(&set).unwrap();
    let wheels = [&*wheel];
    let bytes = prep.mbs_table(&wheels, false).unwrap();
    let table = Table::parse(&bytes).unwrap();
    let c0 = process_cpu();
    let r = Requilibration::new(&set, &prep.cases, &wheels, &rails).unwrap();
    let c1 = process_cpu();
    let out = r
        .correct(&set, &prep.cases, &wheels, &rails, &table)
        .unwrap();
    let c2 = process_cpu();
    let samples: usize = out.curves.iter().map(|(_, r)| r.len() / 8).sum();
    let cpu = |a: Option<f64>, b: Option<f64>| a.zip(b).map_or(f64::NAN, |(a, b)| b - a);
    eprintln!(
        "requil: steady states of the table's profile {:.2} s CPU; one correct() {:.2} s CPU \
         ({} cases, {samples} samples)",
        cpu(c0, c1),
        cpu(c1, c2),
        prep.cases.len()
    );
    let mut g = c.benchmark_group("requil");
    g.sample_size(10);
    g.bench_function("thesis_correct", |b| {
        b.iter(|| {
            r.correct(&set, &prep.cases, &wheels, &rails, &table)
                .unwrap()
                .curves
                .len()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
