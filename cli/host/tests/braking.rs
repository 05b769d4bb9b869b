//! Braking as a type-curve parameter (method.md §1.1, §1.3; docs/simulation.md "Braking",
//! docs/simsets.md `braking_ms2`): the simulation-set key, the brake torque of the built-in
//! MBS, the `{braking}` placeholder of the external MBS and the look-up-table key.
//!
//! Oracles:
//! - force balance: in steady braking on ideal straight track the longitudinal creep forces of
//!   all wheels sum to `−m_tot a` (0.5 %), of every wheelset to `−m_tot a / 4`;
//! - linear theory (Kalker, reference.md §2): at a small braking level, on a rail inclination
//!   with one tread contact per wheel far from saturation (`|Fx| < 2 % μN`), every contact's
//!   longitudinal creepage is `ξ = −Fx/(G a b C11)` with `C11` of `wearcore::tangential::kalker` (3 %);
//! - braking 0: the records of a curve with irregularity are bit-identical to those of the code
//!   before braking existed (FNV-1a digest of the record CSV, recorded on the parent commit);
//! - hand-computed expectations of the parsing and of the substituted placeholder.
//!
//! The built-in runs use the coarse creep table and a 0.2 mm contact grid (debug friendly).

use std::path::PathBuf;

use wearcore::table::records::TypeCurveKey;
use wearcore_host::mbs::{self, builtin};
use wearcore_host::record::{write_csv, SampleRecord, WHEEL_NAMES};
use wearcore_host::sim::track::{TrackLayout, TypeCurve};
use wearcore_host::sim::vehicle::{SimTables, Vehicle, VehicleParams};
use wearcore_host::simset::{CreepGridChoice, MbsSpec, SimSet};

fn fixture(rel: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures")).join(rel)
}

fn fx(rel: &str) -> String {
    fixture(rel).display().to_string()
}

/// A fresh temporary directory for one test.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wearcore-braking-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Head of a test set: the coach, S1002, UIC60 mounted at `inclination`, the short set's
/// coarse built-in MBS.
fn head(inclination: &str) -> String {
    format!(
        "vehicle = \"{}\"\nprofile = \"{}\"\ntarget_distance_km = 100\n\n\
         [[rail]]\nfile = \"{}\"\ninclination = \"{inclination}\"\n\n\
         [mbs]\nstep_ms = 1.0\ncreep_grid = \"coarse\"\ncontact_step_mm = 0.2\n\n",
        fx("vehicles/coach.toml"),
        fx("profiles/s1002.prw"),
        fx("profiles/uic60.prr")
    )
}

/// A straight curve `name` at 80 km/h (5 m entry, `length` m, 5 m exit) with `extra` keys.
fn straight(name: &str, length: f64, extra: &str) -> String {
    format!(
        "[[curve]]\nname = \"{name}\"\nradius = \"straight\"\nspeed_kmh = 80\nlength = {length}\n\
         entry = 5\nexit = 5\nweight = 1\n{extra}\n"
    )
}

fn err(text: &str) -> String {
    format!(
        "{:#}",
        SimSet::from_toml_str(text, "test.toml").unwrap_err()
    )
}

/// Total mass of the fixture coach \[kg\].
fn total_mass() -> f64 {
    VehicleParams::read(&fixture("vehicles/coach.toml"))
        .unwrap()
        .total_mass()
}

/// The records of the set's first case from the built-in MBS.
fn run_first(set: &SimSet) -> Vec<SampleRecord> {
    let rails = mbs::load_rails(set).unwrap();
    let wheel = mbs::load_wheel(set).unwrap();
    mbs::run_case(set, &set.cases()[0], &[&*wheel], &rails).unwrap()
}

#[test]
fn braking_key_parses_defaults_and_validates() {
    let text = format!(
        "{}{}{}",
        head("1:40"),
        straight("free", 10.0, ""),
        straight("braked", 10.0, "braking_ms2 = 0.5")
    );
    let set = SimSet::from_toml_str(&text, "t.toml").unwrap();
    assert_eq!(set.curves[0].braking, 0.0);
    assert_eq!(set.curves[1].braking, 0.5);
    let cases = set.cases();
    assert_eq!(cases[0].braking(), 0.0);
    assert_eq!(cases[1].key.braking, 0.5);
    // The two curves differ only in braking (and name): distinct keys.
    assert_ne!(cases[0].key, cases[1].key);
    assert_eq!(
        TypeCurveKey {
            braking: 0.0,
            ..cases[1].key
        },
        cases[0].key
    );
    // Errors name the curve and the line of the key (line 22, the `[[curve]]` header is on 14).
    for (v, what) in [
        ("-0.1", ">= 0"),
        ("3.5", "<= 3"),
        ("nan", ">= 0"),
        ("inf", ">= 0"),
    ] {
        let e = err(&format!(
            "{}{}",
            head("1:40"),
            straight("bad", 10.0, &format!("braking_ms2 = {v}"))
        ));
        assert!(
            e.contains("test.toml: line 22: curve 'bad': braking_ms2"),
            "{e}"
        );
        assert!(e.contains(what), "{v}: {e}");
    }
    let e = err(&format!(
        "{}{}",
        head("1:40"),
        straight("bad", 10.0, "braking_ms2 = \"fast\"")
    ));
    assert!(e.contains("line 22") && e.contains("expected f64"), "{e}");
    // The maximum is accepted.
    let ok = format!(
        "{}{}",
        head("1:40"),
        straight("max", 10.0, "braking_ms2 = 3")
    );
    assert_eq!(
        SimSet::from_toml_str(&ok, "t.toml").unwrap().curves[0].braking,
        3.0
    );
}

/// Force balance: the creep forces of every wheelset sum to `−m_tot a / 4` and those of the
/// coach to `−m_tot a` in every sample of a braked straight run (S1002/UIC60 1:40, two-point
/// contact: the two contacts of a wheel carry opposite forces even when free rolling).
#[test]
fn steady_braking_creep_forces_sum_to_the_brake_force() {
    let a = 0.5;
    let text = format!(
        "{}{}",
        head("1:40"),
        straight("braked", 10.0, &format!("braking_ms2 = {a}"))
    );
    let set = SimSet::from_toml_str(&text, "t.toml").unwrap();
    let recs = run_first(&set);
    let want = -total_mass() * a;
    let mut samples = std::collections::BTreeMap::<u64, (f64, [f64; 4])>::new();
    for r in &recs {
        let e = samples.entry(r.distance.to_bits()).or_default();
        let ws = WHEEL_NAMES.iter().position(|w| *w == r.wheel).unwrap() / 2;
        e.0 += r.result.force[0];
        e.1[ws] += r.result.force[0];
        // Braking: every wheel rotates slower than free rolling; with the free-rolling
        // creepages of two-point contact (±7e-4) the braked tread contacts have ξ > 0.
        if r.result.y_wheel > 0.0 {
            assert!(r.result.creep[0] > 0.0, "{r:?}");
        }
    }
    assert!(samples.len() >= 5, "{} samples", samples.len());
    let mut worst = 0.0f64;
    for (total, per) in samples.values() {
        worst = worst.max(((total - want) / want).abs());
        for f in per {
            worst = worst.max(((f - want / 4.0) / (want / 4.0)).abs());
        }
    }
    eprintln!(
        "braking {a} m/s²: Σ Fx = {want:.1} N expected, worst relative deviation {worst:.2e}"
    );
    assert!(worst < 5e-3, "worst relative deviation {worst}");
}

/// Linear Kalker theory: at 0.05 m/s² on UIC60 mounted 1:30 (one tread contact per wheel,
/// `|Fx| ≈ 1.7 % μN`) `ξ = −Fx / (G a b C11)` within 3 % for every contact of every sample.
#[test]
fn small_braking_creepage_follows_linear_kalker() {
    let a = 0.05;
    let text = format!(
        "{}{}",
        head("1:30"),
        straight("gentle", 6.0, &format!("braking_ms2 = {a}"))
    );
    let set = SimSet::from_toml_str(&text, "t.toml").unwrap();
    let g = set.material.material().shear_modulus;
    let nu = set.material.material().poisson;
    let recs = run_first(&set);
    let mu = 0.3;
    let mut worst = 0.0f64;
    for r in &recs {
        let c = &r.result;
        assert!(
            c.force[0].abs() < 0.02 * mu * c.normal,
            "not far from saturation: {r:?}"
        );
        let k = wearcore::tangential::kalker::coefficients(c.a, c.b, nu).unwrap();
        let linear = -c.force[0] / (g * c.a * c.b * k.c11);
        worst = worst.max(((c.creep[0] - linear) / linear).abs());
        assert!(c.creep[0] > 0.0 && c.force[0] < 0.0, "{r:?}");
    }
    // One contact per wheel and sample.
    let samples = recs.iter().filter(|r| r.wheel == "1L").count();
    assert_eq!(recs.len(), 8 * samples);
    eprintln!("linear Kalker: worst relative deviation of ξ {worst:.2e} ({samples} samples)");
    assert!(worst < 0.03, "worst relative deviation {worst}");
}

/// The brake torque and the spin of a braked wheelset (direct evaluation, centred wheelset):
/// `T = −Σ r Fx` and `Σ Fx = −m_tot a / 4`; a braked wheelset turns slower (larger spin radius
/// `V/Ω`); braking beyond the adhesion is an error.
#[test]
fn brake_torque_and_adhesion_limit() {
    let text = format!("{}{}", head("1:40"), straight("s", 5.0, ""));
    let set = SimSet::from_toml_str(&text, "t.toml").unwrap();
    let MbsSpec::Builtin(opts) = &set.mbs else {
        panic!("built-in expected")
    };
    let rails = mbs::load_rails(&set).unwrap();
    let wheel = mbs::load_wheel(&set).unwrap();
    let ct =
        builtin::contact_table(&set, opts, [&*wheel, &*wheel], [&rails[0], &rails[0]]).unwrap();
    let tables = SimTables {
        contact: [&ct; 4],
        creep: builtin::creep_table(CreepGridChoice::Coarse).unwrap(),
        material: set.material.material(),
    };
    let params = VehicleParams::read(&set.vehicle).unwrap();
    let layout =
        TrackLayout::new(&TypeCurve::parse("radius=straight,speed=80,length=5").unwrap()).unwrap();
    let eval = |a: f64| {
        Vehicle::new(&params, &layout, None, tables)
            .unwrap()
            .with_braking(a)
            .unwrap()
            .wheelset_contact(0, 3.0, 0.0, 0.0, 0.0, 0.0)
            .unwrap()
    };
    let (free, braked) = (eval(0.0), eval(1.0));
    let fb = params.total_mass() / 4.0;
    assert!(
        (braked.force_x + fb).abs() < 1e-4 * fb,
        "{}",
        braked.force_x
    );
    let torque: f64 = braked
        .wheels
        .iter()
        .flat_map(|w| w.contacts())
        .map(|c| -c.rolling_radius * c.force[0])
        .sum();
    assert!((braked.brake_torque - torque).abs() < 1e-9 * torque);
    // T ≈ F_b r0 (the contacts roll on radii within a few mm of r0 = 0.46 m).
    assert!((braked.brake_torque / (fb * 0.46) - 1.0).abs() < 0.02);
    // Free rolling: the pitch equilibrium within the solver tolerance 1e-6 Q r0 (0.025 N·m).
    assert!(free.brake_torque.abs() < 0.05, "{}", free.brake_torque);
    assert!(braked.spin_radius > free.spin_radius);
    let v = Vehicle::new(&params, &layout, None, tables).unwrap();
    assert!(v.clone().with_braking(-0.1).is_err());
    assert!(v.clone().with_braking(f64::NAN).is_err());
    // μ = 0.3: a ≥ μ g = 2.94 m/s² cannot be steady.
    let e = format!("{:#}", v.with_braking(2.95).unwrap_err());
    assert!(e.contains("adhesion"), "{e}");
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Digest of the record CSV of [`zero_braking_set`]'s case, computed with the code before
/// braking existed (commit 21ce1f6); re-pinned when the RK4 steps began to end on the kinks of
/// the right-hand side (docs/simulation.md "Time integration and output"), which changes every
/// record slightly (the braking code itself did not change).
const ZERO_BRAKING_DIGEST: u64 = 0x5028_42bc_0b88_abd1;

/// A curve with cant, irregularity and flange-near contacts, without `braking_ms2`.
fn zero_braking_set(extra: &str) -> SimSet {
    let text = format!(
        "{}[[curve]]\nname = \"R600\"\nradius = 600\nspeed_kmh = 90\ncant_mm = 80\nlength = 6\n\
         entry = 8\nexit = 4\nirregularity = \"low\"\nseed = 7\nweight = 1\n{extra}\n",
        head("1:40")
    );
    SimSet::from_toml_str(&text, "zero.toml").unwrap()
}

#[test]
fn braking_zero_records_are_bit_identical_to_before() {
    let csv = |set: &SimSet| {
        let mut buf = Vec::new();
        write_csv(&mut buf, &run_first(set)).unwrap();
        buf
    };
    let implicit = csv(&zero_braking_set(""));
    let explicit = csv(&zero_braking_set("braking_ms2 = 0"));
    assert_eq!(implicit, explicit);
    let d = fnv1a(&implicit);
    eprintln!("{} bytes of records, digest {d:#018x}", implicit.len());
    assert_eq!(d, ZERO_BRAKING_DIGEST, "braking 0 changed the records");
    // And braking does change them.
    let braked = csv(&zero_braking_set("braking_ms2 = 0.3"));
    assert_ne!(fnv1a(&braked), d);
}

/// `{braking}` is substituted with the case's deceleration (m/s²).
#[test]
fn external_mbs_gets_the_braking_placeholder() {
    let d = tmp("ext");
    let args = d.join("args.txt");
    let script = d.join("fake_mbs.sh");
    std::fs::write(
        &script,
        format!("#!/bin/sh\necho \"$2 $3\" > {}\nexit 4\n", args.display()),
    )
    .unwrap();
    let text = format!(
        "vehicle = \"{}\"\nprofile = \"{}\"\ntarget_distance_km = 100\n\n[[rail]]\nfile = \"{}\"\n\n\
         [mbs]\nkind = \"external\"\ncommand = 'sh {} {{out}} {{braking}} {{curve}}'\n\n{}{}",
        fx("vehicles/coach.toml"),
        fx("profiles/s1002.prw"),
        fx("profiles/uic60.prr"),
        script.display(),
        straight("b", 10.0, "braking_ms2 = 0.75"),
        straight("f", 10.0, "")
    );
    let set = SimSet::from_toml_str(&text, "ext.toml").unwrap();
    let rails = mbs::load_rails(&set).unwrap();
    let wheel = mbs::load_wheel(&set).unwrap();
    for (case, want) in set.cases().iter().zip(["0.75 b", "0 f"]) {
        let e = mbs::run_case(&set, case, &[&*wheel], &rails).unwrap_err();
        assert!(format!("{e:#}").contains("exit"), "{e:#}");
        assert_eq!(std::fs::read_to_string(&args).unwrap().trim(), want);
    }
    assert!(wearcore_host::simset::check_placeholders(&["{braking}".to_string()]).is_ok());
    let _ = std::fs::remove_dir_all(&d);
}

/// The usage log's optional `braking_ms2` column (empty = unknown = NaN); logs without it
/// still parse.
#[test]
fn usage_log_reads_the_optional_braking_column() {
    let d = tmp("usage");
    let with = d.join("with.csv");
    std::fs::write(
        &with,
        "distance_m,speed_mps,curvature_per_m,cant_m,lubricated,braking_ms2\n\
         100,30,0.001,0.05,0,0.4\n200,30,0,,1,\n",
    )
    .unwrap();
    let r = wearcore_host::wearloop::usage::read_usage(&with).unwrap();
    assert_eq!(r.len(), 2);
    assert_eq!(r[0].braking, 0.4);
    assert!(r[1].braking.is_nan() && r[1].cant.is_nan());
    let without = d.join("without.csv");
    std::fs::write(
        &without,
        "distance_m,speed_mps,curvature_per_m,cant_m,lubricated\n100,30,0.001,0.05,0\n",
    )
    .unwrap();
    let r = wearcore_host::wearloop::usage::read_usage(&without).unwrap();
    assert!(r[0].braking.is_nan());
    assert_eq!(r[0].braking_or_zero(), 0.0);
    // A braking column needs the header; a bad value names the line.
    std::fs::write(
        &with,
        "distance_m,speed_mps,curvature_per_m,cant_m,lubricated,braking_ms2\n100,30,0,0,0,x\n",
    )
    .unwrap();
    let e = format!(
        "{:#}",
        wearcore_host::wearloop::usage::read_usage(&with).unwrap_err()
    );
    assert!(e.contains("line 2") && e.contains("braking_ms2"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}
