//! Simulation sets (`wearcore_host::simset`), the MBS runners (`wearcore_host::mbs`), the
//! column mapping and `simulate --simset` (docs/simsets.md, docs/formats.md "MBS output").
//!
//! Oracles: hand-computed expectations of the parsing (weights, rail-mix expansion, keys in SI),
//! the exact values a fake external MBS (a POSIX `sh` script in a temporary directory) writes,
//! and the round trip built-in records → `write_csv` → identity mapping. The only built-in
//! simulation is a 10 m straight run with the coarse tables (debug-build friendly).

use std::path::{Path, PathBuf};

use wearcore::wear::Lubrication;
use wearcore_host::mbs::{self, to_wheel_records};
use wearcore_host::record::mapping::ColumnMapping;
use wearcore_host::record::{write_csv, ContactResult, SampleRecord, CSV_HEADER};
use wearcore_host::simset::{IrregularitySpec, MbsSpec, SimSet, WheelSpec};

fn fixture(rel: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures")).join(rel)
}

fn fx(rel: &str) -> String {
    fixture(rel).display().to_string()
}

/// A fresh temporary directory for one test.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wearcore-simset-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The common head of a test set with absolute fixture paths.
fn head() -> String {
    format!(
        "vehicle = \"{}\"\nprofile = \"{}\"\ntarget_distance_km = 100\n\n[[rail]]\nfile = \"{}\"\n\n",
        fx("vehicles/coach.toml"),
        fx("profiles/s1002.prw"),
        fx("profiles/uic60.prr")
    )
}

fn err(text: &str) -> String {
    format!(
        "{:#}",
        SimSet::from_toml_str(text, "test.toml").unwrap_err()
    )
}

#[test]
fn thesis_fixture_parses_with_documented_values() {
    let s = SimSet::read(&fixture("simsets/thesis.toml")).unwrap();
    assert_eq!(s.name, "thesis");
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let radii: Vec<Option<f64>> = s.curves.iter().map(|c| c.curve.radius).collect();
    let expect = [338.0, 432.0, 574.0, 676.0, 895.0, 1204.0, 2035.0];
    for (r, e) in radii.iter().zip(expect) {
        assert_eq!(*r, Some(e));
    }
    assert_eq!(radii[7], None);
    let speeds: Vec<f64> = s.curves.iter().map(|c| c.curve.speed * 3.6).collect();
    for (v, e) in speeds
        .iter()
        .zip([60.0, 74.0, 92.0, 98.0, 113.0, 120.0, 120.0, 120.0])
    {
        assert!((v - e).abs() < 1e-9, "{v} vs {e}");
    }
    let sum: f64 = s.curves.iter().map(|c| c.weight).sum();
    assert!((sum - 1.0).abs() < 1e-12);
    assert!(s.curves.iter().all(|c| c.friction == 0.3));
    // Cant rule of the README: 2/3 of 11.8 V²/R, rounded to 5 mm.
    for c in &s.curves {
        if let Some(r) = c.curve.radius {
            let v = c.curve.speed * 3.6;
            let rule = (2.0 / 3.0 * 11.8 * v * v / r / 5.0).round() * 5.0;
            assert!((c.curve.cant * 1e3 - rule).abs() < 1e-9, "{}: cant", c.name);
        }
    }
    // Man-made lubrication on the high (right) rail of curves below 500 m.
    for c in &s.curves {
        let sharp = c.curve.radius.is_some_and(|r| r < 500.0);
        let high = if sharp {
            Lubrication::ManMade
        } else {
            Lubrication::Natural
        };
        assert_eq!(c.lubrication, [Lubrication::Natural, high], "{}", c.name);
    }
    assert_eq!(s.step.max_depth, 0.1e-3);
    assert_eq!(s.step.max_distance, 1500e3);
    assert_eq!(s.target_distance, 2e8);
    assert!(s.symmetric);
    assert!(matches!(s.mbs, MbsSpec::Builtin(_)));
    let cases = s.cases();
    assert_eq!(cases.len(), 9);
    // measured worn high rail (rail 1, right side of a left curve) on R338, R432 and half of R574
    let rails: Vec<(&str, [u16; 2])> = cases
        .iter()
        .map(|c| (c.name.as_str(), c.key.rail))
        .collect();
    assert_eq!(
        &rails[..4],
        &[
            ("R338", [0, 1]),
            ("R432", [0, 1]),
            ("R574-uic60-worn_high", [0, 1]),
            ("R574-uic60", [0, 0])
        ]
    );
    assert!(rails[4..].iter().all(|r| r.1 == [0, 0]), "{rails:?}");
    assert_eq!(s.track.measure_rail, 0);
    assert!((cases[0].key.curvature - 1.0 / 338.0).abs() < 1e-15);
    assert!((cases[0].key.speed - 60.0 / 3.6).abs() < 1e-12);
    assert!((cases[0].key.cant - 0.085).abs() < 1e-15);
    let spacing = mbs::sample_spacing(&s).unwrap();
    assert!((spacing - 2.0 * std::f64::consts::PI * 0.46).abs() < 1e-12);
    let info = mbs::curve_info(&cases[0], spacing);
    assert_eq!((info.key, info.weight), (cases[0].key, 0.02));
    assert_eq!(cases[8].key.curvature, 0.0);
    let g = s.material.material();
    assert!((g.shear_modulus - 82e9).abs() < 1.0, "{}", g.shear_modulus);
}

#[test]
fn short_fixture_expands_the_rail_mix() {
    let s = SimSet::read(&fixture("simsets/short.toml")).unwrap();
    let cases = s.cases();
    let names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["R400-uic60", "R400-uic60c", "R1200", "straight"]);
    let w: Vec<f64> = cases.iter().map(|c| c.weight).collect();
    for (a, b) in w.iter().zip([0.15, 0.15, 0.3, 0.4]) {
        assert!((a - b).abs() < 1e-12, "{w:?}");
    }
    assert_eq!((cases[0].key.rail, cases[1].key.rail), ([0, 0], [1, 1]));
    assert_eq!(s.rails[1].inclination, 0.0);
    assert!(s.rails[1].canted);
    assert!((s.rails[0].inclination - (1.0f64 / 40.0).atan()).abs() < 1e-15);
    assert_eq!(cases[3].irregularity, IrregularitySpec::Low);
    assert_eq!(cases[3].seed, 3);
    assert_eq!(cases[2].seed, 1);
}

/// A rail per side: `{ high, low }` on a curve (left curve: low = left), `{ left, right }`,
/// mixes of both with one-rail entries; bad choices are errors naming what is wrong.
#[test]
fn rail_per_side_and_its_errors() {
    let set = |rail: &str, radius: &str| {
        format!(
            "{}[[rail]]\nname = \"worn\"\nfile = \"{}\"\ncanted = true\n\n\
             [[curve]]\nname = \"a\"\nradius = {radius}\nspeed_kmh = 80\nlength = 100\nweight = 1\n\
             rail = {rail}\n",
            head(),
            fx("profiles/uic60_1in40.prr")
        )
    };
    let s = SimSet::from_toml_str(&set("{ high = 1, low = 0 }", "500"), "s.toml").unwrap();
    assert_eq!(s.cases()[0].key.rail, [0, 1]);
    assert_eq!(s.cases()[0].rails(), [0, 1]);
    let s =
        SimSet::from_toml_str(&set("{ left = 1, right = 0 }", "\"straight\""), "s.toml").unwrap();
    assert_eq!(s.cases()[0].key.rail, [1, 0]);
    let s = SimSet::from_toml_str(
        &set(
            "[{ high = 1, low = 0, p = 0.7 }, { rail = 0, p = 0.3 }]",
            "500",
        ),
        "s.toml",
    )
    .unwrap();
    let c = s.cases();
    assert_eq!(
        (c[0].name.as_str(), c[0].key.rail),
        ("a-uic60-worn", [0, 1])
    );
    assert_eq!((c[1].name.as_str(), c[1].key.rail), ("a-uic60", [0, 0]));
    assert!((c[0].weight - 0.7).abs() < 1e-15);
    for (rail, radius, want) in [
        (
            "{ high = 1, low = 0 }",
            "\"straight\"",
            "straight track has no high/low rail",
        ),
        ("{ high = 1 }", "500", "`low` is missing"),
        ("{ high = 1, low = 0, left = 1 }", "500", "not several"),
        ("{ high = 2, low = 0 }", "500", "rail 2 does not exist"),
        ("{}", "500", "expected `rail = INDEX`"),
        (
            "[{ high = 1, low = 0, p = 0.5 }, { left = 0, right = 1, p = 0.5 }]",
            "500",
            "appear twice",
        ),
    ] {
        let e = SimSet::from_toml_str(&set(rail, radius), "s.toml").unwrap_err();
        assert!(format!("{e:#}").contains(want), "{rail}: {e:#}");
    }
}

#[test]
fn rail_mix_probabilities_multiply_the_weight() {
    let text = format!(
        "{}[[rail]]\nname = \"worn\"\nfile = \"{}\"\ncanted = true\n\n\
         [[curve]]\nname = \"a\"\nradius = 500\nspeed_kmh = 80\nlength = 100\nweight = 0.4\n\
         rail = [{{ rail = 1, p = 0.25 }}, {{ rail = 0, p = 0.75 }}]\n\n\
         [[curve]]\nname = \"b\"\nradius = \"straight\"\nspeed_kmh = 100\nlength = 100\nweight = 0.6\n",
        head(),
        fx("profiles/uic60_1in40.prr")
    );
    let s = SimSet::from_toml_str(&text, "mix.toml").unwrap();
    let c = s.cases();
    assert_eq!(c.len(), 3);
    assert_eq!(c[0].name, "a-worn");
    assert_eq!(c[1].name, "a-uic60");
    assert!((c[0].weight - 0.1).abs() < 1e-15 && (c[1].weight - 0.3).abs() < 1e-15);
    assert_eq!(
        (c[0].key.rail, c[1].key.rail, c[2].key.rail),
        ([1, 1], [0, 0], [0, 0])
    );
    let sum: f64 = c.iter().map(|c| c.weight).sum();
    assert!((sum - 1.0).abs() < 1e-15);
}

#[test]
fn weights_are_normalised_with_a_warning() {
    let text = format!(
        "{}[[curve]]\nname = \"a\"\nradius = 500\nspeed_kmh = 80\nlength = 100\nweight = 1\n\n\
         [[curve]]\nname = \"b\"\nradius = 800\nspeed_kmh = 80\nlength = 100\nweight = 3\n",
        head()
    );
    let s = SimSet::from_toml_str(&text, "w.toml").unwrap();
    assert_eq!(s.curves[0].weight, 0.25);
    assert_eq!(s.curves[1].weight, 0.75);
    assert_eq!(s.warnings.len(), 1);
    assert!(s.warnings[0].contains("sum to 4") && s.warnings[0].contains("normalised"));
}

#[test]
fn unknown_keys_name_the_key_and_the_line() {
    let h = head();
    let hl = h.lines().count();
    let text = format!(
        "{h}[[curve]]\nname = \"a\"\nradius = 500\nspeeed_kmh = 80\nlength = 100\nweight = 1\n"
    );
    let e = err(&text);
    assert!(e.contains("speeed_kmh"), "{e}");
    assert!(e.contains(&format!("line {}", hl + 4)), "{e}");
    let e = err(&format!("{h}[mbs]\nkind = \"builtin\"\nstep = 1\n"));
    assert!(
        e.contains("`step`") && e.contains(&format!("line {}", hl + 3)),
        "{e}"
    );
    let e = err(&format!("colour = 1\n{h}"));
    assert!(e.contains("colour") && e.contains("line 1"), "{e}");
    // Inside a rail mix and a lubrication table.
    let e = err(&format!(
        "{h}[[curve]]\nname = \"a\"\nradius = 500\nspeed_kmh = 80\nlength = 100\nweight = 1\nrail = [{{ rail = 0, q = 1 }}]\n"
    ));
    assert!(
        e.contains("`q`") && e.contains(&format!("line {}", hl + 7)),
        "{e}"
    );
    let e = err(&format!(
        "{h}[[curve]]\nname = \"a\"\nradius = 500\nspeed_kmh = 80\nlength = 100\nweight = 1\nlubrication = {{ outer = \"dry\" }}\n"
    ));
    assert!(e.contains("outer"), "{e}");
}

#[test]
fn invalid_values_are_errors_naming_the_curve() {
    let h = head();
    let curve = |body: &str| format!("{h}[[curve]]\nname = \"bad\"\n{body}\n");
    let cases = [
        ("radius = -5\nspeed_kmh = 80\nlength = 100\nweight = 1", "radius"),
        ("radius = 500\nspeed_kmh = 0\nlength = 100\nweight = 1", "speed_kmh"),
        ("radius = 500\nspeed_kmh = 80\nlength = 0\nweight = 1", "length"),
        ("radius = 500\nspeed_kmh = 80\nlength = 100\nweight = -1", "weight"),
        ("radius = 500\nspeed_kmh = 80\nlength = 100\nweight = 1\nrail = 3", "rail 3 does not exist"),
        ("radius = \"curved\"\nspeed_kmh = 80\nlength = 100\nweight = 1", "straight"),
        ("radius = 500\nspeed_kmh = 80\nlength = 100\nweight = 1\nlubrication = \"greasy\"", "greasy"),
        ("radius = \"straight\"\nspeed_kmh = 80\ncant_mm = 50\nlength = 100\nweight = 1", "cant"),
        ("radius = \"straight\"\nspeed_kmh = 80\nlength = 100\nweight = 1\nlubrication = { high = \"dry\", low = \"dry\" }", "high/low"),
        ("radius = 500\nspeed_kmh = 80\nlength = 100\nweight = 1\nfriction = 0", "friction"),
    ];
    for (body, needle) in cases {
        let e = err(&curve(body));
        assert!(e.contains(needle), "{body}: {e}");
        assert!(e.contains("bad") || e.contains("line"), "{body}: {e}");
    }
    // Per-wheel profiles: 8 paths, or `per_wheel = true` with one; an external command must
    // then pass the per-wheel files, not {wheel}.
    let p = fx("profiles/s1002.prw");
    let eight = vec![format!("\"{p}\""); 8].join(", ");
    let text = h.replace(
        &format!("profile = \"{p}\""),
        &format!("profiles = [{eight}]"),
    );
    let body = "[[curve]]\nname = \"a\"\nradius = 500\nspeed_kmh = 80\nlength = 100\nweight = 1\n";
    let s = SimSet::from_toml_str(&format!("{text}{body}"), "pw.toml").unwrap();
    assert!(matches!(&s.wheel, WheelSpec::PerWheel(v) if v.len() == 8));
    let one = h.replace(
        &format!("profile = \"{p}\""),
        &format!("profile = \"{p}\"\nper_wheel = true"),
    );
    let s = SimSet::from_toml_str(&format!("{one}{body}"), "pw1.toml").unwrap();
    assert!(
        matches!(&s.wheel, WheelSpec::PerWheel(v) if v.len() == 8 && v.iter().all(|q| q.ends_with("s1002.prw")))
    );
    let ext = format!("{text}[mbs]\nkind = \"external\"\ncommand = \"true {{wheel_1L}} {{wheel_4R}} {{out}}\"\n{body}");
    let s = SimSet::from_toml_str(&ext, "ext.toml").unwrap();
    assert!(matches!(&s.wheel, WheelSpec::PerWheel(v) if v.len() == 8));
    let e = err(&format!(
        "{text}[mbs]\nkind = \"external\"\ncommand = \"true {{wheel}} {{out}}\"\n{body}"
    ));
    assert!(e.contains("{wheel_1L}") && e.contains("per-wheel"), "{e}");
    let seven = vec![format!("\"{p}\""); 7].join(", ");
    let e = err(&format!(
        "{}{body}",
        h.replace(
            &format!("profile = \"{p}\""),
            &format!("profiles = [{seven}]")
        )
    ));
    assert!(e.contains("8 wheel profiles"), "{e}");
    // Unknown placeholder in an external command.
    let e = err(&format!(
        "{h}[mbs]\nkind = \"external\"\ncommand = \"run {{whee}}\"\n{body}"
    ));
    assert!(e.contains("{whee}"), "{e}");
    // Option of the other MBS kind.
    let e = err(&format!(
        "{h}[mbs]\nkind = \"builtin\"\ntimeout_s = 3\n{body}"
    ));
    assert!(e.contains("timeout_s"), "{e}");
}

fn rec(distance: f64, wheel: &'static str, eta: f64, n: f64, y: f64) -> SampleRecord {
    SampleRecord {
        distance,
        s: distance,
        time: distance / 10.0,
        wheel,
        eta,
        yaw: -eta,
        contact: 0,
        result: ContactResult {
            normal: n,
            creep: [1e-3, 2e-3, 0.1],
            force: [0.0; 3],
            y_wheel: y,
            angle: 0.03,
            rolling_radius: 0.46,
            a: 5e-3,
            b: 4e-3,
        },
        wheel_load: n,
        rail_y: 0.0,
    }
}

#[test]
fn to_wheel_records_groups_sample_major() {
    // Two samples of a two-wheelset vehicle (4 wheels): sample 0 with two contacts on 1L, one
    // on 1R, 2L lifted, 2R loaded; sample 1 with four contacts on 1R (the three largest kept).
    let r = vec![
        rec(0.0, "1L", 1e-3, 40e3, 3e-3),
        rec(0.0, "1L", 1e-3, 20e3, -7e-3),
        rec(0.0, "1R", 1e-3, 50e3, 1e-3),
        rec(0.0, "2R", -2e-3, 45e3, 0.0),
        rec(2.9, "1L", 4e-3, 30e3, 0.0),
        rec(2.9, "1R", 4e-3, 5e3, 5e-3),
        rec(2.9, "1R", 4e-3, 9e3, -30e-3),
        rec(2.9, "1R", 4e-3, 1e3, 9e-3),
        rec(2.9, "1R", 4e-3, 7e3, 2e-3),
        rec(2.9, "2L", 0.5e-3, 40e3, 0.0),
        rec(2.9, "2R", 0.5e-3, 40e3, 0.0),
    ];
    let w = to_wheel_records(&r, 4).unwrap();
    assert_eq!(w.len(), 8);
    // 1L, sample 0: ordered by y_wheel.
    assert_eq!(w[0].n, 2);
    assert_eq!(w[0].contacts()[0].normal_force, 20e3);
    assert_eq!(w[0].contacts()[1].y_wheel, 3e-3);
    assert_eq!(w[0].eta, 1e-3);
    assert_eq!(w[0].yaw, -1e-3);
    assert_eq!(w[1].n, 1);
    // 2L lifted: eta from 2R.
    assert_eq!(w[2].n, 0);
    assert_eq!(w[2].eta, -2e-3);
    assert_eq!(w[3].n, 1);
    // Sample 1, wheel 1R: the three largest forces (9, 7, 5 kN) by y_wheel.
    let c = w[5].contacts();
    assert_eq!(c.len(), 3);
    let ns: Vec<f64> = c.iter().map(|c| c.normal_force).collect();
    assert_eq!(ns, [9e3, 7e3, 5e3]);
    assert_eq!(c[0].creepage, [1e-3, 2e-3, 0.1]);
    // A wheel beyond the count is an error.
    assert!(to_wheel_records(&r, 2).is_err());
    assert!(to_wheel_records(&r, 3).is_err());
}

/// A test set with an external command `cmd` and an inline mapping `mapping`.
fn external_set(cmd: &str, mapping: &str, extra: &str) -> SimSet {
    let text = format!(
        "{}[mbs]\nkind = \"external\"\ncommand = '{cmd}'\n{extra}\n{mapping}\n\
         [[curve]]\nname = \"R500\"\nradius = 500\nspeed_kmh = 80\ncant_mm = 90\nlength = 120\nweight = 1\nfriction = 0.35\n",
        head().replacen(
            "target_distance_km = 100\n",
            "target_distance_km = 100\nsample_length = 3.0\n",
            1
        )
    );
    SimSet::from_toml_str(&text, "external.toml").unwrap()
}

/// Wide-format CSV of the fake MBS: 3 rows at x = 0, 1.5, 3 m; per axle `dy` [m], per wheel
/// one contact with N [kN], creepages, contact position [m] and angle; wheel 2R unloaded in
/// the first row.
fn wide_csv() -> String {
    let mut h = vec!["t".to_string(), "x".into()];
    for a in 1..=4 {
        h.push(format!("dy{a}"));
    }
    for a in 1..=4 {
        for s in ["l", "r"] {
            for f in ["N", "cx", "cy", "sp", "pos", "gam"] {
                h.push(format!("{f}{a}{s}"));
            }
        }
    }
    h.push("ignored".into());
    let mut out = h.join(",") + "\n";
    for (i, x) in [0.0, 1.5, 3.0].iter().enumerate() {
        let mut row = vec![format!("{}", x / 20.0), format!("{x}")];
        for a in 1..=4 {
            row.push(format!("{}", 0.001 * a as f64 + 0.0001 * i as f64));
        }
        for a in 1..=4 {
            for (si, _) in ["l", "r"].iter().enumerate() {
                let wheel = 2 * (a - 1) + si;
                if i == 0 && wheel == 3 {
                    row.extend(std::iter::repeat_n(String::new(), 6));
                    continue;
                }
                row.push(format!("{}", 40.0 + wheel as f64)); // kN
                row.push(format!("{}", 1e-4 * wheel as f64));
                row.push(format!("{}", -2e-4 * wheel as f64));
                row.push(format!("{}", 0.01 * wheel as f64));
                row.push(format!("{}", 0.002 * wheel as f64 - 0.005)); // m
                row.push(format!("{}", 0.03 + 0.1 * i as f64));
            }
        }
        row.push("x".into());
        out += &(row.join(",") + "\n");
    }
    out
}

const WIDE_MAPPING: &str = "[mbs.mapping]\nlayout = \"wide\"\nsides = [\"l\", \"r\"]\n\
[mbs.mapping.columns]\ntime_s = \"t\"\ndistance_m = \"x\"\n\
eta_mm = { column = \"dy{axle}\", scale = 1000 }\n\
normal_force_n = { column = \"N{axle}{side}\", scale = 1000 }\n\
xi = \"cx{axle}{side}\"\neta_creep = \"cy{axle}{side}\"\nphi_per_m = \"sp{axle}{side}\"\n\
y_wheel_mm = { column = \"pos{axle}{side}\", scale = 1000 }\nangle_rad = \"gam{axle}{side}\"\n";

fn fake_mbs(dir: &Path, body: &str) -> String {
    let script = dir.join("fake_mbs.sh");
    std::fs::write(&script, format!("#!/bin/sh\n{body}\n")).unwrap();
    script.display().to_string()
}

fn run_external(set: &SimSet) -> anyhow::Result<Vec<SampleRecord>> {
    let rails = mbs::load_rails(set)?;
    let wheel = mbs::load_wheel(set)?;
    let case = &set.cases()[0];
    mbs::run_case(set, case, &[&*wheel], &rails)
}

#[test]
fn external_mbs_end_to_end_with_a_wide_mapping() {
    let d = tmp("ext-ok");
    std::fs::write(d.join("data.csv"), wide_csv()).unwrap();
    let args = d.join("args.txt");
    let script = fake_mbs(
        &d,
        &format!(
            "test -s \"$7\" || exit 9\ncp {} \"$1\"\necho \"$2 $3 $4 $5 $6\" > {}",
            d.join("data.csv").display(),
            args.display()
        ),
    );
    let set = external_set(
        &format!(
            "sh {script} {{out}} {{speed}} {{radius}} {{curve}} {{cant}} {{friction}} {{wheel}}"
        ),
        WIDE_MAPPING,
        "profile_format = \"two-column\"\ntimeout_s = 20",
    );
    let r = run_external(&set).unwrap();
    assert_eq!(
        std::fs::read_to_string(&args).unwrap().trim(),
        "80 500 R500 90 0.35"
    );
    // Rows at 0 and 3 m are kept (sample length 3 m), 1.5 m dropped; 7 + 8 loaded wheels.
    assert_eq!(r.len(), 15);
    assert!(r.iter().all(|x| x.distance == 0.0 || x.distance == 3.0));
    assert!(!r.iter().any(|x| x.distance == 0.0 && x.wheel == "2R"));
    let w = r
        .iter()
        .find(|x| x.distance == 3.0 && x.wheel == "3R")
        .unwrap();
    // Wheel index 5 (3R), axle 3, row 2.
    assert!((w.eta - (0.003 + 0.0002)).abs() < 1e-15);
    assert!((w.result.normal - 45e3).abs() < 1e-9);
    assert!((w.result.creep[0] - 5e-4).abs() < 1e-15);
    assert!((w.result.creep[1] + 1e-3).abs() < 1e-15);
    assert!((w.result.creep[2] - 0.05).abs() < 1e-15);
    assert!((w.result.y_wheel - 0.005).abs() < 1e-15);
    assert!((w.result.angle - 0.23).abs() < 1e-15);
    assert_eq!(w.time, 0.15);
    assert!(w.result.a.is_nan(), "unmapped optional fields are NaN");
    let wr = to_wheel_records(&r, 8).unwrap();
    assert_eq!(wr.len(), 16);
    assert_eq!(wr[3].n, 0);
    assert!((wr[3].eta - 0.002).abs() < 1e-15);
    // The same with a right-curve export: sides swapped, eta negated.
    let set = external_set(
        &format!(
            "sh {script} {{out}} {{speed}} {{radius}} {{curve}} {{cant}} {{friction}} {{wheel}}"
        ),
        &WIDE_MAPPING.replace(
            "layout = \"wide\"",
            "layout = \"wide\"\ndirection = \"right\"",
        ),
        "",
    );
    let m = run_external(&set).unwrap();
    let w2 = m
        .iter()
        .find(|x| x.distance == 3.0 && x.wheel == "3L")
        .unwrap();
    assert_eq!(w2.result.normal, w.result.normal);
    assert_eq!(w2.eta, -w.eta);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn external_mbs_failures_are_clear_errors() {
    let d = tmp("ext-fail");
    std::fs::write(d.join("data.csv"), wide_csv()).unwrap();
    let run = |body: &str, mapping: &str, extra: &str| {
        let script = fake_mbs(&d, body);
        let set = external_set(&format!("sh {script} {{out}}"), mapping, extra);
        format!("{:#}", run_external(&set).unwrap_err())
    };
    let e = run("echo 'boom: solver diverged' >&2\nexit 3", WIDE_MAPPING, "");
    assert!(
        e.contains("R500") && e.contains("boom: solver diverged") && e.contains("exit status: 3"),
        "{e}"
    );
    let t0 = std::time::Instant::now();
    let e = run("exec sleep 30", WIDE_MAPPING, "timeout_s = 0.3");
    assert!(e.contains("R500") && e.contains("timed out"), "{e}");
    assert!(t0.elapsed().as_secs_f64() < 10.0);
    let e = run(": > \"$1\"", WIDE_MAPPING, "");
    assert!(e.contains("R500") && e.contains("empty"), "{e}");
    let e = run("exit 0", WIDE_MAPPING, "");
    assert!(e.contains("R500") && e.contains("no output file"), "{e}");
    let bad = WIDE_MAPPING.replace("\"gam{axle}{side}\"", "\"gamma{axle}{side}\"");
    let e = run(
        &format!("cp {} \"$1\"", d.join("data.csv").display()),
        &bad,
        "",
    );
    assert!(
        e.contains("R500")
            && e.contains("'gamma1l'")
            && e.contains("angle_rad")
            && e.contains("out.csv"),
        "{e}"
    );
    let e = run("printf 't,x\\n' > \"$1\"", WIDE_MAPPING, "");
    assert!(e.contains("R500") && e.contains("dy1"), "{e}");
    let e = run("printf 't,x\\n' > \"$1\"", "", "");
    assert!(
        e.contains("R500") && e.contains("column 'distance_m'"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn mapping_errors_name_the_field() {
    let e = format!(
        "{:#}",
        ColumnMapping::from_toml_str(
            "[columns]\ndistance_m = \"x\"\nnormal_n = \"N\"\n",
            "m.toml"
        )
        .unwrap_err()
    );
    assert!(e.contains("normal_n") && e.contains("line 3"), "{e}");
    let e = format!(
        "{:#}",
        ColumnMapping::from_toml_str(
            "layout = \"long\"\n[columns]\ndistance_m = \"x\"\n",
            "m.toml"
        )
        .unwrap_err()
    );
    assert!(e.contains("eta_mm") && e.contains("missing"), "{e}");
    for f in [
        "mapping-gensys.toml",
        "mapping-simpack.toml",
        "mapping-vampire.toml",
    ] {
        ColumnMapping::read(&fixture(&format!("simsets/{f}"))).unwrap();
    }
}

#[test]
fn identity_mapping_reads_write_csv_back() {
    let mut r = vec![
        rec(0.0, "1L", 1.234567e-3, 40e3, 3e-3),
        rec(0.0, "1L", 1.234567e-3, 20e3, 7e-3),
        rec(0.0, "2R", -2e-3, 45e3, 0.1e-3),
        rec(2.9, "1L", 4e-3, 30e3, 0.0),
    ];
    r[1].contact = 1;
    let mut buf = Vec::new();
    write_csv(&mut buf, &r).unwrap();
    let text = String::from_utf8(buf).unwrap();
    assert!(text.starts_with(CSV_HEADER));
    let back = ColumnMapping::identity()
        .read_str(&text, "mem.csv", "c", 10.0, 2.9)
        .unwrap();
    assert_eq!(back.len(), r.len());
    for (a, b) in r.iter().zip(&back) {
        assert_eq!(
            (a.distance, a.wheel, a.contact),
            (b.distance, b.wheel, b.contact)
        );
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-15 * x.abs().max(1e-300);
        assert!(close(a.eta, b.eta) && close(a.result.y_wheel, b.result.y_wheel));
        assert_eq!(a.result.normal, b.result.normal);
        assert_eq!(a.result.creep, b.result.creep);
    }
}

#[test]
fn run_all_keeps_case_order_and_names_the_failing_case() {
    let d = tmp("run-all");
    let script = fake_mbs(
        &d,
        "[ \"$3\" = fail ] && { echo \"cannot run $3\" >&2; exit 2; }\n\
         printf 'x,w,y,n,cx,cy,sp,pos,g,f\\n0,1L,0,1,0,0,0,0,0.03,%s\\n3,1R,0,2,0,0,0,0,0.03,%s\\n' \"$2\" \"$2\" > \"$1\"",
    );
    let mapping = "[mbs.mapping]\nlayout = \"long\"\n[mbs.mapping.columns]\ndistance_m = \"x\"\nwheel = \"w\"\n\
                   eta_mm = \"y\"\nnormal_force_n = { column = \"n\", scale = 1000 }\nxi = \"cx\"\neta_creep = \"cy\"\n\
                   phi_per_m = \"sp\"\ny_wheel_mm = \"pos\"\nangle_rad = \"g\"\nfx_n = \"f\"\n";
    let curves = |names: &[&str]| {
        names
            .iter()
            .enumerate()
            .map(|(i, n)| {
                format!(
                    "[[curve]]\nname = \"{n}\"\nradius = {}\nspeed_kmh = {}\nlength = 50\nweight = 1\n",
                    300 + 100 * i,
                    50 + 10 * i
                )
            })
            .collect::<String>()
    };
    let set = |names: &[&str]| {
        let text = format!(
            "{}[mbs]\nkind = \"external\"\ncommand = 'sh {script} {{out}} {{speed}} {{curve}}'\n{mapping}\n{}",
            head(),
            curves(names)
        );
        SimSet::from_toml_str(&text, "all.toml").unwrap()
    };
    let s = set(&["a", "b", "c", "d", "e"]);
    let rails = mbs::load_rails(&s).unwrap();
    let wheel = mbs::load_wheel(&s).unwrap();
    let cases = s.cases();
    let out = mbs::run_all(&s, &cases, &[&*wheel], &rails, false).unwrap();
    assert_eq!(out.len(), 5);
    for (i, r) in out.iter().enumerate() {
        // Sample length 2π·0.46 = 2.89 m: rows at 0 and 3 m are two samples.
        assert_eq!(r.len(), 2);
        assert_eq!(r[0].result.force[0], 50.0 + 10.0 * i as f64, "case {i}");
        assert_eq!(r[1].result.normal, 2000.0);
    }
    let s = set(&["a", "fail", "c"]);
    let e = format!(
        "{:#}",
        mbs::run_all(&s, &s.cases(), &[&*wheel], &rails, false).unwrap_err()
    );
    assert!(
        e.contains("type curve 'fail'") && e.contains("cannot run fail"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn builtin_case_matches_a_direct_simulation() {
    // Oracle: the same run assembled by hand from the `simulate` command's building blocks
    // (profiles loaded from files, `Setup::geometry`, the tables, `simulate`). Checks the
    // wiring of the set: in-memory wheel, rail mounting, friction override, irregularity and
    // seed, step, creep grid and contact step.
    use wearcore_host::setup::Setup;
    use wearcore_host::setup::TrackOptions;
    use wearcore_host::sim::tables::{ContactTable, ContactTableParams, CreepGrid, CreepTable};
    use wearcore_host::sim::track::{
        Irregularity, IrregularityLevel, TrackLayout, TypeCurve, WavelengthBand,
        DEFAULT_SAMPLE_SPACING,
    };
    use wearcore_host::sim::vehicle::{simulate, SimOptions, SimTables, VehicleParams};
    let text = format!(
        "{}[mbs]\nstep_ms = 1.0\ncreep_grid = \"coarse\"\ncontact_step_mm = 0.2\n\n\
         [[curve]]\nname = \"s\"\nradius = \"straight\"\nspeed_kmh = 50\nlength = 8\nentry = 5\nexit = 5\n\
         friction = 0.25\nirregularity = \"low\"\nseed = 5\nweight = 1\n",
        head()
    );
    let set = SimSet::from_toml_str(&text, "direct.toml").unwrap();
    let rails = mbs::load_rails(&set).unwrap();
    let wheel = mbs::load_wheel(&set).unwrap();
    let got = mbs::run_case(&set, &set.cases()[0], &[&*wheel], &rails).unwrap();

    let t = TrackOptions {
        rail_canted: false,
        inclination: None,
        gauge: 1435.0,
        flange_back: 1360.0,
        radius: 460.0,
        smooth: None,
    };
    let setup = Setup::load(
        &fixture("profiles/s1002.prw"),
        &fixture("profiles/uic60.prr"),
        None,
        None,
        &t,
    )
    .unwrap();
    let geo = setup.geometry().unwrap();
    let d = ContactTableParams::default();
    let tp = ContactTableParams {
        grid: wearcore::contact::sweep::LateralGrid {
            step: 0.2e-3,
            ..d.grid
        },
        ..d
    };
    let contact = ContactTable::build(&geo, &tp).unwrap();
    let creep = CreepTable::build::<30, 30>(&CreepGrid::coarse()).unwrap();
    let mut params = VehicleParams::read(&fixture("vehicles/coach.toml")).unwrap();
    params.friction = 0.25;
    let curve = TypeCurve::parse("radius=straight,speed=50,length=8,entry=5,exit=5").unwrap();
    let layout = TrackLayout::new(&curve).unwrap();
    let irr = Irregularity::synthesize(
        IrregularityLevel::Low,
        layout.total_length(),
        DEFAULT_SAMPLE_SPACING,
        5,
        WavelengthBand::default(),
    )
    .unwrap();
    let tables = SimTables {
        contact: [&contact; 4],
        creep: &creep,
        material: wearcore::normal::hertz::Material::default(),
    };
    let opts = SimOptions {
        step: 1e-3,
        ..SimOptions::default()
    };
    let want = simulate(&params, &layout, Some(&irr), tables, &opts).unwrap();
    assert_eq!(got.len(), want.len());
    assert!(!got.is_empty());
    let mut max_rel = 0.0f64;
    for (a, b) in got.iter().zip(&want) {
        assert_eq!(
            (a.wheel, a.contact, a.distance),
            (b.wheel, b.contact, b.distance)
        );
        for (x, y) in [
            (a.eta, b.eta),
            (a.result.normal, b.result.normal),
            (a.result.creep[0], b.result.creep[0]),
            (a.result.creep[1], b.result.creep[1]),
            (a.result.creep[2], b.result.creep[2]),
            (a.result.y_wheel, b.result.y_wheel),
        ] {
            let rel = (x - y).abs() / y.abs().max(1e-12);
            max_rel = max_rel.max(rel);
        }
    }
    // The set's material is E = 209.92 GPa, ν = 0.28, i.e. G = 82 GPa up to rounding.
    assert!(max_rel < 1e-9, "largest relative difference {max_rel}");
    eprintln!(
        "builtin vs direct: {} records, max rel diff {max_rel:e}",
        got.len()
    );
}

/// Per-wheel profiles in the built-in MBS: every wheelset runs on the contact table of its own
/// wheel pair (left, right). A set whose wheelset 1 has another left wheel gives the records
/// of the model run directly with the tables `[B|A, A|A, A|A, A|A]`, bit for bit; eight equal
/// profiles give the records of the one-profile set (one contact table is built and shared).
#[test]
fn per_wheel_profiles_give_every_wheelset_its_own_contact_table() {
    use wearcore_host::formats;
    use wearcore_host::mbs::builtin;
    let dir = tmp("per-wheel-mbs");
    // B: the S1002 with 0.02 more tread slope (another rolling-radius difference)
    let a = formats::read_profile(&fixture("profiles/s1002.prw"), None).unwrap();
    let b_pts: Vec<[f64; 2]> = a
        .points_mm
        .iter()
        .map(|p| [p[0], p[1] + 0.02 * p[0]])
        .collect();
    let b_path = dir.join("b.txt");
    formats::write_plain(&b_path, &b_pts, "S1002 + 0.02 y").unwrap();
    let curve = "[mbs]\nstep_ms = 1.0\ncreep_grid = \"coarse\"\ncontact_step_mm = 0.2\n\n\
         [[curve]]\nname = \"s\"\nradius = \"straight\"\nspeed_kmh = 50\nlength = 8\nentry = 5\nexit = 5\n\
         irregularity = \"low\"\nseed = 5\nweight = 1\n";
    let a_path = fx("profiles/s1002.prw");
    let list = |first: &str| {
        let mut v = vec![format!("\"{a_path}\""); 8];
        v[0] = format!("\"{first}\"");
        v.join(", ")
    };
    let per_wheel = |first: &str| {
        head().replace(
            &format!("profile = \"{a_path}\""),
            &format!("profiles = [{}]", list(first)),
        ) + curve
    };
    let run_set = |text: &str| {
        let set = SimSet::from_toml_str(text, "pw.toml").unwrap();
        let rails = mbs::load_rails(&set).unwrap();
        let wheels = mbs::load_wheels(&set).unwrap();
        let refs: Vec<_> = wheels.iter().map(|w| &**w).collect();
        let recs = mbs::run_case(&set, &set.cases()[0], &refs, &rails).unwrap();
        (set, rails, wheels, recs)
    };
    let key = |r: &SampleRecord| {
        (
            r.wheel,
            r.contact,
            r.distance.to_bits(),
            r.eta.to_bits(),
            r.result.normal.to_bits(),
            r.result.creep.map(f64::to_bits),
            r.result.y_wheel.to_bits(),
        )
    };
    let (set, rails, wheels, got) = run_set(&per_wheel(&b_path.display().to_string()));
    let MbsSpec::Builtin(opts) = &set.mbs else {
        panic!("built-in MBS expected")
    };
    let (pairs, of) =
        mbs::wheelset_pairs(&wheels.iter().map(|w| &**w).collect::<Vec<_>>()).unwrap();
    assert_eq!((pairs.len(), of), (2, [0, 1, 1, 1]));
    let t_ba = builtin::contact_table(&set, opts, [&wheels[0], &wheels[1]], [&rails[0], &rails[0]])
        .unwrap();
    let t_aa = builtin::contact_table(&set, opts, [&wheels[2], &wheels[3]], [&rails[0], &rails[0]])
        .unwrap();
    let want = builtin::run(&set, opts, &set.cases()[0], [&t_ba, &t_aa, &t_aa, &t_aa]).unwrap();
    assert!(!got.is_empty());
    assert_eq!(
        got.iter().map(key).collect::<Vec<_>>(),
        want.iter().map(key).collect::<Vec<_>>()
    );
    // B on wheel 1L changes what the MBS gives for wheelset 1
    let one = head() + curve;
    let (_, _, _, base) = run_set(&one);
    let differs = got
        .iter()
        .zip(&base)
        .any(|(x, y)| x.wheel == "1L" && key(x) != key(y));
    assert!(
        differs,
        "wheel 1L on profile B gave the records of profile A"
    );
    // eight equal profiles = the one-profile set
    let (_, _, _, same) = run_set(&per_wheel(&a_path));
    assert_eq!(
        same.iter().map(key).collect::<Vec<_>>(),
        base.iter().map(key).collect::<Vec<_>>()
    );
}

/// Values that pass a plain `> 0` check but overflow or underflow once converted to SI are
/// refused with the field, its bounds and the file.
#[test]
fn unit_conversions_are_checked_after_the_conversion() {
    let curve = "[[curve]]\nname = \"c\"\nradius = 500\nspeed_kmh = 80\nlength = 100\nweight = 1\n";
    let h = head();
    let far = h.replace("target_distance_km = 100", "target_distance_km = 1e308");
    let e = err(&format!("{far}{curve}"));
    assert!(e.contains("target_distance_km must lie in"), "{e}");
    assert!(e.contains("(0, 10000000] km, got 1e308"), "{e}");
    let e = err(&format!("{h}[step]\nmax_distance_km = 1e307\n\n{curve}"));
    assert!(e.contains("step.max_distance_km must lie in"), "{e}");
    for (mbs, field, bounds) in [
        ("step_ms = 5e-324", "mbs.step_ms", "[0.01, 5] ms"),
        ("step_ms = 6", "mbs.step_ms", "[0.01, 5] ms"),
        (
            "contact_step_mm = 1e-300",
            "mbs.contact_step_mm",
            "[0.001, 1] mm",
        ),
        (
            "contact_step_mm = 2",
            "mbs.contact_step_mm",
            "[0.001, 1] mm",
        ),
    ] {
        let e = err(&format!("{h}[mbs]\n{mbs}\n\n{curve}"));
        assert!(e.contains(field) && e.contains(bounds), "{mbs}: {e}");
        assert!(e.contains("test"), "{mbs}: {e}");
    }
    // The bounds themselves are valid.
    let ok = format!("{h}[mbs]\nstep_ms = 0.01\ncontact_step_mm = 0.001\n\n{curve}");
    SimSet::from_toml_str(&ok, "test.toml").unwrap();
}

/// A plain wheel file with one finite but huge height (1e308 mm): its spline is not finite, so
/// loading fails with the core's `NonFiniteSpline` also when the knots are kept.
#[test]
fn a_profile_file_with_a_non_finite_spline_is_refused() {
    use wearcore_host::formats::ProfileKind;
    use wearcore_host::setup::{load_profile, LoadOptions};
    let d = tmp("non-finite-spline");
    let path = d.join("wheel.txt");
    let mut text = String::from("# y_mm z_mm\n");
    for i in 0..=40 {
        let y = -60.0 + 3.0 * i as f64;
        let z = if i == 20 { 1e308 } else { 0.001 * y * y };
        text.push_str(&format!("{y} {z}\n"));
    }
    std::fs::write(&path, text).unwrap();
    for keep_knots in [true, false] {
        let opts = LoadOptions {
            smooth_mm: Some(0.0),
            keep_knots,
        };
        let e = format!(
            "{:#}",
            load_profile(&path, Some(ProfileKind::Wheel), &opts).unwrap_err()
        );
        assert!(e.contains("not finite"), "keep_knots {keep_knots}: {e}");
    }
}

/// 1-based number of the only line of `text` that starts with `start` (the test's oracle of
/// the line an error must name).
fn line_starting(text: &str, start: &str) -> usize {
    let lines: Vec<usize> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| l.trim_start().starts_with(start))
        .map(|(i, _)| i + 1)
        .collect();
    assert_eq!(lines.len(), 1, "{start:?} in\n{text}");
    lines[0]
}

/// Every field error of a set names the file (as read), the line of the key and the key, and
/// says what was expected and what was found — one case per section kind.
#[test]
fn field_errors_name_the_file_the_line_and_the_key() {
    let dir = tmp("field-lines");
    let path = dir.join("bad set.toml");
    let curve = "[[curve]]\nname = \"c\"\nradius = 500\nspeed_kmh = 80\nlength = 100\nweight = 1\n";
    let second_rail = format!(
        "[[rail]]\nname = \"r2\"\nfile = \"{}\"\n\n",
        fx("profiles/uic60.prr")
    );
    let h = head();
    let cases: Vec<(String, &str, &str)> = vec![
        // top level
        (
            format!(
                "{}{second_rail}{curve}",
                h.replace("target_distance_km = 100", "target_distance_km = -5")
            ),
            "target_distance_km = -5",
            "target_distance_km must lie in (0, 10000000] km, got -5e0",
        ),
        (
            format!("sample_length = 0\n{h}{curve}"),
            "sample_length",
            "sample_length must be a finite value > 0, got 0",
        ),
        // [mbs]
        (
            format!("{h}{second_rail}[mbs]\nseed = 3\nstep_ms = 0\n\n{curve}"),
            "step_ms",
            "mbs.step_ms must lie in [0.01, 5] ms, got 0e0",
        ),
        (
            format!("{h}[mbs]\ncreep_grid = \"fine\"\n\n{curve}"),
            "creep_grid",
            "mbs.creep_grid: expected \"default\" or \"coarse\", found 'fine'",
        ),
        // [[rail]]: the second entry
        (
            format!("{h}{}{curve}", second_rail.replace("\"r2\"", "\"r 2\"")),
            "name = \"r 2\"",
            "rail 1: name 'r 2' may only contain",
        ),
        // [step], [limits], [material], [smoothing], [track], [wear]
        (
            format!("{h}[step]\nmax_depth_mm = -0.1\n\n{curve}"),
            "max_depth_mm",
            "step.max_depth_mm must be a finite value > 0, got -0.1",
        ),
        (
            format!("{h}[limits]\nstop = true\nqr_min_mm = nan\n\n{curve}"),
            "qr_min_mm",
            "limits.qr_min_mm must be a finite value > 0, got NaN",
        ),
        (
            format!("{h}[material]\npoisson = 0.7\n\n{curve}"),
            "poisson",
            "material.poisson must lie in [0, 0.5), got 0.7",
        ),
        (
            format!("{h}[smoothing]\nwear_mm = 1\nprofile_mm = -2\n\n{curve}"),
            "profile_mm",
            "smoothing.profile_mm must be a finite value >= 0, got -2",
        ),
        (
            format!("{h}[track]\ngauge_mm = inf\n\n{curve}"),
            "gauge_mm",
            "track.gauge_mm must be a finite value > 0, got inf",
        ),
        (
            format!("{h}[track]\nmeasure_rail = 4\n\n{curve}"),
            "measure_rail",
            "track.measure_rail: rail 4 does not exist",
        ),
        (
            format!("{h}[wear]\nk_natural = [1, 2, 3, 4]\n\n{curve}"),
            "k_natural",
            "wear.k_natural: `map = \"jendel\"` takes no k values",
        ),
    ];
    for (text, key_line, expect) in cases {
        std::fs::write(&path, &text).unwrap();
        let e = format!("{:#}", SimSet::read(&path).unwrap_err());
        let want = format!(
            "{}: line {}: {expect}",
            path.display(),
            line_starting(&text, key_line)
        );
        assert!(e.contains(&want), "want {want:?}\ngot  {e:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A curve's speed is bounded when the set is read (the look-up table stores at most 150 m/s =
/// 540 km/h), with the file, the line of `speed_kmh` and the bound; so are its radius (the
/// table's largest curvature, R >= 10 m) and cant (< 200 mm).
#[test]
fn curve_speed_radius_and_cant_are_bounded_by_the_set_loader() {
    let h = head();
    let curve = |radius: &str, speed: &str, cant: &str| {
        format!(
            "{h}[[curve]]\nname = \"fast\"\nradius = {radius}\nspeed_kmh = {speed}\ncant_mm = {cant}\nlength = 100\nweight = 1\n"
        )
    };
    for (text, key, expect) in [
        (
            curve("500", "7000", "0"),
            "speed_kmh",
            "curve 'fast': speed_kmh must lie in (0, 540] km/h",
        ),
        (
            curve("500", "540.1", "0"),
            "speed_kmh",
            "curve 'fast': speed_kmh must lie in (0, 540] km/h",
        ),
        (
            curve("9.5", "80", "0"),
            "radius",
            "curve 'fast': radius (m) must be a finite value >= 10 m",
        ),
        (
            curve("500", "80", "200"),
            "cant_mm",
            "curve 'fast': cant_mm must be < 200 mm, got 200",
        ),
    ] {
        let e = err(&text);
        let want = format!("test.toml: line {}: {expect}", line_starting(&text, key));
        assert!(e.contains(&want), "want {want:?}\ngot  {e:?}");
        // ... and the value found.
        let found = text
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{key} = ")))
            .unwrap();
        let got = found.parse::<f64>().unwrap();
        assert!(
            e.ends_with(&format!("got {got}")) || e.ends_with(&format!("got {got:e}")),
            "{e}"
        );
    }
    // The bounds themselves are accepted, and the speed bound is the table's.
    let s = SimSet::from_toml_str(&curve("10", "540", "199"), "test.toml").unwrap();
    assert!(s.curves[0].curve.speed <= wearcore::table::format::limits::SPEED);
    assert_eq!(
        wearcore_host::bounds::MAX_CURVE_SPEED_KMH / 3.6,
        wearcore::table::format::limits::SPEED
    );
}

/// A curve's `step_ms` overrides `[mbs] step_ms` for that curve only: the records equal those
/// of a set whose `[mbs] step_ms` is the curve's value, bit for bit, and differ from the set
/// step's; out-of-range values and the key with an external MBS are errors naming it.
#[test]
fn curve_step_overrides_the_set_step() {
    let set = |mbs_step: &str, curve_step: &str| {
        let text = format!(
            "{}[mbs]\nstep_ms = {mbs_step}\ncreep_grid = \"coarse\"\ncontact_step_mm = 0.2\n\n\
             [[curve]]\nname = \"s\"\nradius = 400\nspeed_kmh = 60\ncant_mm = 60\nlength = 6\n\
             entry = 4\nexit = 4\nirregularity = \"low\"\nseed = 3\nweight = 0.5\n{curve_step}\n\
             [[curve]]\nname = \"t\"\nradius = \"straight\"\nspeed_kmh = 60\nlength = 6\nentry = 4\n\
             exit = 4\nweight = 0.5\n",
            head()
        );
        SimSet::from_toml_str(&text, "step.toml").unwrap()
    };
    let over = set("1.0", "step_ms = 0.5");
    let fine = set("0.5", "");
    let coarse = set("1.0", "");
    let cases = over.cases();
    assert_eq!(cases[0].step, Some(0.5e-3));
    assert_eq!(cases[1].step, None);
    let rails = mbs::load_rails(&over).unwrap();
    let wheel = mbs::load_wheel(&over).unwrap();
    let run = |s: &SimSet, i: usize| mbs::run_case(s, &s.cases()[i], &[&*wheel], &rails).unwrap();
    let (a, b, c) = (run(&over, 0), run(&fine, 0), run(&coarse, 0));
    assert_eq!(a, b, "curve step_ms = 0.5 must run as [mbs] step_ms = 0.5");
    assert_ne!(a, c, "the step must change the records");
    // The other curve keeps the set's step.
    assert_eq!(run(&over, 1), run(&coarse, 1));

    let h = head();
    let curve =
        "[[curve]]\nname = \"bad\"\nradius = 500\nspeed_kmh = 80\nlength = 100\nweight = 1\n";
    for v in ["0", "-1", "6", "nan"] {
        let e = err(&format!("{h}{curve}step_ms = {v}\n"));
        assert!(e.contains("step_ms") && e.contains("bad"), "{v}: {e}");
    }
    let e = err(&format!(
        "{h}[mbs]\nkind = \"external\"\ncommand = \"x {{out}}\"\n\n{curve}step_ms = 0.5\n"
    ));
    assert!(e.contains("step_ms") && e.contains("external"), "{e}");
}

/// `[mbs] flange_step_ms` refines the step only near flange contact: on straight track (no
/// flange contact) the records are bit-identical to those without it; on a sharp curve whose
/// leading wheelset runs on its flange they come close to the run at the flange step
/// throughout and differ from the run at the set step; out-of-range values and the key with an
/// external MBS are errors naming it.
#[test]
fn flange_step_refines_only_near_flange_contact() {
    use wearcore_host::simset::MbsSpec;
    let set = |mbs: &str, radius: &str| {
        let text = format!(
            "{}[mbs]\n{mbs}\ncreep_grid = \"coarse\"\ncontact_step_mm = 0.2\n\n\
             [[curve]]\nname = \"c\"\nradius = {radius}\nspeed_kmh = 60\nlength = 8\n\
             entry = 4\nexit = 2\nirregularity = \"low\"\nseed = 3\nweight = 1\n",
            head()
        );
        SimSet::from_toml_str(&text, "flange.toml").unwrap()
    };
    let mixed = "step_ms = 2\nflange_step_ms = 0.5";
    match &set(mixed, "250").mbs {
        MbsSpec::Builtin(b) => assert_eq!((b.step, b.flange_step), (2e-3, Some(0.5e-3))),
        MbsSpec::External(_) => panic!("built-in expected"),
    }
    let rails = mbs::load_rails(&set(mixed, "250")).unwrap();
    let wheel = mbs::load_wheel(&set(mixed, "250")).unwrap();
    let run = |s: &SimSet| mbs::run_case(s, &s.cases()[0], &[&*wheel], &rails).unwrap();
    assert_eq!(
        run(&set(mixed, "\"straight\"")),
        run(&set("step_ms = 2", "\"straight\"")),
        "no flange contact: the flange step must not change the records"
    );
    let (m, fine, coarse) = (
        run(&set(mixed, "250")),
        run(&set("step_ms = 0.5", "250")),
        run(&set("step_ms = 2", "250")),
    );
    // Sum of the flange normal forces (γ > 0.5 rad) per sample and wheel.
    let flange = |r: &[wearcore_host::record::SampleRecord]| {
        let mut v: Vec<((u64, &str), f64)> = Vec::new();
        for x in r {
            let key = (x.distance.to_bits(), x.wheel);
            let n = if x.result.angle > 0.5 {
                x.result.normal
            } else {
                0.0
            };
            match v.last_mut() {
                Some((k, s)) if *k == key => *s += n,
                _ => v.push((key, n)),
            }
        }
        v.into_iter().map(|(_, n)| n).collect::<Vec<f64>>()
    };
    let (fm, ff, fc) = (flange(&m), flange(&fine), flange(&coarse));
    assert!(ff.iter().any(|&n| n > 5e3), "the curve must load a flange");
    let worst = |a: &[f64], b: &[f64]| {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let (dm, dc) = (worst(&fm, &ff), worst(&fc, &ff));
    eprintln!("flange force vs 0.5 ms: flange step {dm:.1} N, 2 ms {dc:.1} N");
    assert!(dm < 0.25 * dc, "flange step {dm} N, 2 ms {dc} N");

    let h = head();
    let curve =
        "[[curve]]\nname = \"bad\"\nradius = 500\nspeed_kmh = 80\nlength = 100\nweight = 1\n";
    for v in ["0", "-1", "6", "nan"] {
        let e = err(&format!("{h}[mbs]\nflange_step_ms = {v}\n\n{curve}"));
        assert!(e.contains("mbs.flange_step_ms"), "{v}: {e}");
    }
    let e = err(&format!(
        "{h}[mbs]\nkind = \"external\"\ncommand = \"x {{out}}\"\nflange_step_ms = 0.5\n\n{curve}"
    ));
    assert!(
        e.contains("flange_step_ms") && e.contains("external"),
        "{e}"
    );
}
