//! Tests of the coach model (`wearcore_host::sim::vehicle`, `wearcore_host::sim::oracle`,
//! docs/simulation.md "Vehicle model", "Quasi-static oracle").
//!
//! Oracles: symmetry (a centred coach on straight, perfect track stays centred with zero creep
//! forces), the independent quasi-static curving solution (Newton on the static equilibrium, no
//! time stepping), step halving (RK4 convergence), bit-identical repetition, and the qualitative
//! curving behaviour every vehicle-dynamics engineer expects (leading outer wheel in flange
//! contact with a large angle of attack, trailing wheelset nearer the centre).
//!
//! Debug builds use the coarse creep grid, a 0.2 mm contact grid and shorter runs; release
//! builds the default tables (figures in docs/simulation.md are from release runs).

use std::sync::OnceLock;

use wearcore_host::record::*;
use wearcore_host::sim::oracle::{curving_equilibrium, OracleOptions};
use wearcore_host::sim::track::{
    Irregularity, IrregularityLevel, TrackLayout, TypeCurve, WavelengthBand,
};
use wearcore_host::sim::vehicle::*;

const RELEASE: bool = !cfg!(debug_assertions);

fn fixture(rel: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures")).join(rel)
}

/// The coach model's tables on the standard pair (shared with the other model tests: one build
/// per test binary).
fn tables() -> SimTables<'static> {
    crate::standard_setup::sim_tables()
}

fn coach() -> VehicleParams {
    VehicleParams::read(&fixture("vehicles/coach.toml")).unwrap()
}

fn step() -> f64 {
    DEFAULT_STEP
}

/// Mean of `f(record)` over the records of `wheel`'s first contact with `s_c` in `[from, to]`.
fn mean_over(recs: &[SampleRecord], wheel: &str, start: f64, from: f64, to: f64) -> (f64, f64) {
    let sel: Vec<&SampleRecord> = recs
        .iter()
        .filter(|r| r.wheel == wheel && r.contact == 0)
        .filter(|r| (from..=to).contains(&(start + r.distance)))
        .collect();
    assert!(sel.len() > 3, "too few samples for {wheel}");
    let n = sel.len() as f64;
    (
        sel.iter().map(|r| r.eta).sum::<f64>() / n,
        sel.iter().map(|r| r.yaw).sum::<f64>() / n,
    )
}

#[test]
fn params_parse_and_validation_errors() {
    let p = coach();
    assert_eq!(p.mass.car_body, 32000.0);
    assert_eq!(p.geometry.semi_wheelbase, 1.28);
    let text = std::fs::read_to_string(fixture("vehicles/coach.toml")).unwrap();
    let bad = text.replace("ky = 3.9e6", "ky = -3.9e6");
    let e = format!(
        "{:#}",
        VehicleParams::from_toml_str(&bad, "x.toml").unwrap_err()
    );
    assert!(e.contains("primary.ky"), "{e}");
    let bad = text.replace("friction = 0.3", "friction = 0.3\nfricton = 0.2");
    let e = format!(
        "{:#}",
        VehicleParams::from_toml_str(&bad, "x.toml").unwrap_err()
    );
    assert!(e.contains("fricton"), "{e}");
    let bad = text.replace("semi_wheelbase = 1.28", "");
    let e = format!(
        "{:#}",
        VehicleParams::from_toml_str(&bad, "x.toml").unwrap_err()
    );
    assert!(e.contains("semi_wheelbase"), "{e}");
    // Files without the pitch inertias or a [track] section still parse (defaults: benchmark
    // pitch inertias, rigid track).
    let old = text
        .replace("car_body_pitch = 1.97e6", "")
        .replace("bogie_pitch = 1476.0", "");
    let o = VehicleParams::from_toml_str(&old, "old.toml").unwrap();
    assert_eq!(o.inertia.car_body_pitch, 1.97e6);
    assert_eq!(o.inertia.bogie_pitch, 1476.0);
    assert!(!o.track.lateral_flexible() && !o.track.vertical_flexible());
    assert!(o.track.flexibility().is_rigid());
    // Track section: errors name the key.
    let e = format!(
        "{:#}",
        VehicleParams::from_toml_str(&format!("{text}\n[track]\nkyrt = -1.0\n"), "x.toml")
            .unwrap_err()
    );
    assert!(e.contains("track.kyrt"), "{e}");
    let e = format!(
        "{:#}",
        VehicleParams::from_toml_str(&format!("{text}\n[track]\nkyrt = 43e6\n"), "x.toml")
            .unwrap_err()
    );
    assert!(e.contains("track.kytg"), "{e}");
    let e = format!(
        "{:#}",
        VehicleParams::from_toml_str(&format!("{text}\n[track]\nkyrtt = 1.0\n"), "x.toml")
            .unwrap_err()
    );
    assert!(e.contains("kyrtt"), "{e}");
}

#[test]
fn straight_track_stays_centred() {
    let tc = TypeCurve::parse("radius=straight,speed=65,length=40,entry=10,exit=10").unwrap();
    let layout = TrackLayout::new(&tc).unwrap();
    let opts = SimOptions {
        step: step(),
        ..SimOptions::default()
    };
    let t0 = std::time::Instant::now();
    let recs = simulate(&coach(), &layout, None, tables(), &opts).unwrap();
    eprintln!("straight 60 m: {:?}, {} records", t0.elapsed(), recs.len());
    let q0 = coach().total_mass() * 9.81 / 8.0;
    // S1002 on UIC60 1:40 has two-point contact in the centred position (y_wheel ≈ −7.4 and
    // +3.2 mm): the two contacts of a wheel roll on different radii and carry opposite
    // longitudinal and equal spin-induced lateral creep forces, so single contact forces are not
    // zero; the net wheel–rail force and yaw moment on every wheelset are.
    let (mut ymax, mut fmax, mut mmax, mut cmax) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    let mut vertical = std::collections::BTreeMap::new();
    let mut net = std::collections::BTreeMap::new();
    for r in &recs {
        ymax = ymax.max(r.eta.abs());
        let c = &r.result;
        cmax = cmax.max(c.force[0].abs()).max(c.force[1].abs());
        assert!(c.angle < 0.1, "{r:?}");
        *vertical
            .entry((r.distance.to_bits(), r.wheel))
            .or_insert(0.0) += c.normal * c.angle.cos();
        let sigma = if r.wheel.ends_with('L') { 1.0 } else { -1.0 };
        let (sg, cg) = (c.angle.sin(), c.angle.cos());
        let e = net
            .entry((r.distance.to_bits(), &r.wheel[..1]))
            .or_insert((0.0, 0.0));
        e.0 += sigma * (c.force[1] * cg - c.normal * sg);
        e.1 += sigma * (-(0.75 + c.y_wheel) * c.force[0] + c.force[2] * cg);
    }
    for v in vertical.values() {
        assert!((v - q0).abs() < 1e-6 * q0, "wheel load {v} vs {q0}");
    }
    for (fy, mz) in net.values() {
        fmax = fmax.max(fy.abs());
        mmax = mmax.max(mz.abs());
    }
    eprintln!(
        "straight: max |y| {ymax:.3e} m, largest single creep force {cmax:.0} N, \
         net wheelset force {fmax:.3e} N, yaw moment {mmax:.3e} N·m"
    );
    assert!(ymax < 1e-5, "max |y| = {ymax}");
    assert!(fmax < 1e-6 * q0, "net lateral force {fmax} N");
    assert!(mmax < 1e-6 * q0, "net yaw moment {mmax} N·m");
}

struct CurveRun {
    layout: TrackLayout,
    records: Vec<SampleRecord>,
    /// Car-body range over which all bodies are on the circle, after the settling length.
    window: (f64, f64),
}

fn curve_layout() -> TrackLayout {
    let len = if RELEASE { 120 } else { 70 };
    let tc = TypeCurve::parse(&format!(
        "radius=300,speed=65,cant=60,length={len},entry=10,exit=10"
    ))
    .unwrap();
    TrackLayout::new(&tc).unwrap()
}

fn run_curve(h: f64) -> (Vec<SampleRecord>, std::time::Duration) {
    run_curve_flange(h, None)
}

fn run_curve_flange(h: f64, flange: Option<f64>) -> (Vec<SampleRecord>, std::time::Duration) {
    let layout = curve_layout();
    let b = layout.boundaries();
    let opts = SimOptions {
        step: h,
        flange_step: flange,
        end: Some(b[2] - 12.0),
        ..SimOptions::default()
    };
    let t0 = std::time::Instant::now();
    let r = simulate(&coach(), &layout, None, tables(), &opts).unwrap();
    (r, t0.elapsed())
}

fn curve_run() -> &'static CurveRun {
    static R: OnceLock<CurveRun> = OnceLock::new();
    R.get_or_init(|| {
        let layout = curve_layout();
        let (records, dt) = run_curve(step());
        let b = layout.boundaries();
        let simulated = b[2] - 12.0;
        eprintln!(
            "curve run: {simulated:.1} m in {dt:?} ({:.2} s per km), {} records",
            dt.as_secs_f64() / simulated * 1000.0,
            records.len()
        );
        let window = (b[2] - 12.0 - if RELEASE { 50.0 } else { 25.0 }, b[2] - 12.0);
        CurveRun {
            layout,
            records,
            window,
        }
    })
}

#[test]
fn curve_leading_wheelset_flanges_and_matches_oracle() {
    let run = curve_run();
    assert!(run.layout.cant_deficiency(run.layout.speed()) > 0.0);
    let (from, to) = run.window;
    let t0 = std::time::Instant::now();
    let qs = curving_equilibrium(
        &coach(),
        &run.layout,
        tables(),
        10,
        &OracleOptions::default(),
    )
    .unwrap();
    eprintln!("oracle q {:?}", qs.q);
    eprintln!(
        "oracle: {} iterations, residual {:.2e}, {:?}",
        qs.iterations,
        qs.residual,
        t0.elapsed()
    );
    assert!(qs.residual < 1e-8, "oracle residual {}", qs.residual);
    // Global balance of the solution (internal suspension forces cancel): the wheel–rail lateral
    // forces carry m_tot a_u, and their yaw moments about the car-body centre sum to zero (the
    // pseudo-forces are symmetric about it on the circle).
    let p = coach();
    let au = run.layout.uncompensated_lateral_acceleration(qs.s_c);
    let x = [9.5 + 1.28, 9.5 - 1.28, -9.5 + 1.28, -9.5 - 1.28];
    let fy: f64 = qs.contacts.iter().map(|c| c.force_y).sum();
    let mz: f64 = qs
        .contacts
        .iter()
        .zip(x)
        .map(|(c, x)| c.moment_z + x * c.force_y)
        .sum();
    eprintln!(
        "oracle balance: Σ Fy = {fy:.2} N vs m a_u = {:.2} N, Σ Mz = {mz:.3e} N·m",
        p.total_mass() * au
    );
    assert!((fy - p.total_mass() * au).abs() < 1e-6 * p.total_mass() * au);
    assert!(mz.abs() < 1e-6 * p.total_mass() * au);
    // Free rolling: Σ r Fx = 0 per wheelset and sample (tolerance of the spin iteration 1e-6 Q0 r0).
    let q0 = p.total_mass() * 9.81 / 8.0;
    let mut pitch = std::collections::BTreeMap::new();
    for r in &run.records {
        *pitch
            .entry((r.distance.to_bits(), &r.wheel[..1]))
            .or_insert(0.0) += r.result.rolling_radius * r.result.force[0];
    }
    let worst = pitch.values().fold(0.0_f64, |m, v| m.max(v.abs()));
    eprintln!("free rolling: max |Σ r Fx| = {worst:.3e} N·m");
    assert!(worst <= 1e-6 * q0 * 0.46 * 1.0001);
    let mut means = Vec::new();
    for w in 0..4 {
        let name = WHEEL_NAMES[2 * w];
        let (y, psi) = mean_over(&run.records, name, 0.0, from, to);
        let (yo, po) = (qs.q[2 * w], qs.q[2 * w + 1]);
        eprintln!(
            "wheelset {}: y {:.4} mm (oracle {:.4}), yaw {:.4} mrad (oracle {:.4})",
            w + 1,
            y * 1e3,
            yo * 1e3,
            psi * 1e3,
            po * 1e3
        );
        means.push((y, psi, yo, po));
    }
    // Leading wheelset: outer (right, left curve) wheel in flange contact, large angle of attack
    // (wheelset yawed toward the outer rail: ψ < 0 in a left curve).
    let lead_outer: Vec<&SampleRecord> = run
        .records
        .iter()
        .filter(|r| r.wheel == "1R" && (from..=to).contains(&r.distance))
        .collect();
    let flange = lead_outer
        .iter()
        .filter(|r| r.result.angle > 0.5)
        .map(|r| r.result.normal)
        .fold(0.0_f64, f64::max);
    eprintln!("leading outer wheel: largest flange normal force {flange:.0} N");
    assert!(flange > 5e3, "no flange contact on 1R");
    let (y1, p1, _, _) = means[0];
    let (y4, _, _, _) = means[3];
    let (y2, _, _, _) = means[1];
    assert!(y1 < -5e-3, "leading wheelset y = {y1}");
    assert!(p1 < -1e-3 && p1 > -15e-3, "leading angle of attack {p1}");
    assert!(y4.abs() < y1.abs() && y2.abs() < y1.abs());
    // Against the oracle: lateral displacement within 2 % (+ 0.05 mm) and angle of attack within
    // 3 % (+ 0.05 mrad) for every wheelset.
    for (w, &(y, psi, yo, po)) in means.iter().enumerate() {
        assert!(
            (y - yo).abs() <= 0.02 * yo.abs() + 5e-5,
            "wheelset {}: y {y} vs oracle {yo}",
            w + 1
        );
        assert!(
            (psi - po).abs() <= 0.03 * po.abs() + 5e-5,
            "wheelset {}: yaw {psi} vs oracle {po}",
            w + 1
        );
    }
}

#[test]
fn halving_the_step_converges() {
    // Default step vs half of it on the same curve (2 vs 1 ms; samples on step boundaries).
    let h = 0.5 * step();
    let (fine, _) = run_curve(h);
    let coarse = &curve_run().records;
    assert_eq!(coarse.len(), fine.len());
    let (mut dy, mut dpsi, mut dn) = (0.0_f64, 0.0_f64, 0.0_f64);
    for (a, b) in coarse.iter().zip(fine) {
        assert_eq!(a.wheel, b.wheel);
        assert_eq!(a.contact, b.contact);
        dy = dy.max((a.eta - b.eta).abs());
        dpsi = dpsi.max((a.yaw - b.yaw).abs());
        dn = dn.max((a.result.normal - b.result.normal).abs());
    }
    eprintln!(
        "step {} vs {h}: max |Δy| {:.3e} mm, |Δψ| {:.3e} mrad, |ΔN| {:.1} N",
        step(),
        dy * 1e3,
        dpsi * 1e3,
        dn
    );
    assert!(dy < 0.05e-3, "Δy {dy}");
    assert!(dpsi < 0.05e-3, "Δψ {dpsi}");
}

/// Largest per-record |Δeta| [m], |Δyaw| [rad] and |ΔN| [N] of two runs with the same records.
fn record_diff(a: &[SampleRecord], b: &[SampleRecord]) -> (f64, f64, f64) {
    assert_eq!(a.len(), b.len());
    let (mut dy, mut dpsi, mut dn) = (0.0_f64, 0.0_f64, 0.0_f64);
    for (a, b) in a.iter().zip(b) {
        assert_eq!((a.wheel, a.contact), (b.wheel, b.contact));
        dy = dy.max((a.eta - b.eta).abs());
        dpsi = dpsi.max((a.yaw - b.yaw).abs());
        dn = dn.max((a.result.normal - b.result.normal).abs());
    }
    (dy, dpsi, dn)
}

#[test]
fn multirate_flange_step_matches_the_fine_step() {
    // The leading wheelset flanges on this curve: multirate 2 ms with 0.5 ms sub-steps of the
    // wheelsets near flange contact against plain RK4 at 0.5 ms everywhere (docs/simulation.md
    // "Time integration and output"), and against plain 2 ms (the multirate step must be used).
    let (multi, _) = run_curve_flange(step(), Some(0.25 * step()));
    let (fine, _) = run_curve(0.25 * step());
    let (dy, dpsi, dn) = record_diff(&multi, &fine);
    let (_, _, dn_coarse) = record_diff(&curve_run().records, &fine);
    eprintln!(
        "multirate vs 0.5 ms: max |Δy| {:.3e} mm, |Δψ| {:.3e} mrad, |ΔN| {dn:.1} N (plain 2 ms: \
         |ΔN| {dn_coarse:.1} N)",
        dy * 1e3,
        dpsi * 1e3
    );
    assert!(dy < 0.01e-3, "Δy {dy}");
    assert!(dpsi < 0.01e-3, "Δψ {dpsi}");
    assert!(
        dn > 0.0 && dn < dn_coarse,
        "ΔN {dn} vs plain 2 ms {dn_coarse}"
    );
}

#[test]
fn same_input_gives_bit_identical_output() {
    let tc = TypeCurve::parse("radius=straight,speed=80,length=20,entry=5,exit=5").unwrap();
    let layout = TrackLayout::new(&tc).unwrap();
    let irr = Irregularity::synthesize(
        IrregularityLevel::High,
        layout.total_length() + 40.0,
        0.25,
        7,
        WavelengthBand::default(),
    )
    .unwrap();
    let opts = SimOptions {
        step: step(),
        ..SimOptions::default()
    };
    let csv = || {
        let r = simulate(&coach(), &layout, Some(&irr), tables(), &opts).unwrap();
        let mut out = Vec::new();
        write_csv(&mut out, &r).unwrap();
        (r, String::from_utf8(out).unwrap())
    };
    let (r1, a) = csv();
    let (_, b) = csv();
    assert_eq!(a, b);
    assert!(a.starts_with(CSV_HEADER));
    let fields = CSV_HEADER.split(',').count();
    assert_eq!(fields, 19);
    assert!(a.lines().all(|l| l.split(',').count() == fields));
    assert_eq!(a.lines().count(), r1.len() + 1);
    // The irregularity excites the wheelsets.
    let ymax = r1.iter().map(|r| r.eta.abs()).fold(0.0, f64::max);
    eprintln!("irregular straight: max |y| {:.3} mm", ymax * 1e3);
    assert!(ymax > 1e-4);
}

/// The quasi-static solution of a right curve mirrors that of the left curve (`y, ψ → −y, −ψ`;
/// the contact table is mirror-symmetric to ~4e-8 m).
#[test]
fn right_curve_mirrors_left_curve() {
    let tc = TypeCurve::parse("radius=300,speed=65,cant=60,length=70,entry=10,exit=10").unwrap();
    let left = TrackLayout::new(&tc).unwrap();
    let right =
        TrackLayout::with_direction(&tc, wearcore_host::sim::track::CurveDirection::Right).unwrap();
    let o = OracleOptions::default();
    let a = curving_equilibrium(&coach(), &left, tables(), 10, &o).unwrap();
    let b = curving_equilibrium(&coach(), &right, tables(), 10, &o).unwrap();
    let d = (0..NDOF)
        .map(|i| (a.q[i] + b.q[i]).abs())
        .fold(0.0, f64::max);
    eprintln!("left/right mirror: max |q_left + q_right| = {d:.3e}");
    assert!(d < 1e-6, "{:?} vs {:?}", a.q, b.q);
}

/// Stability scan of the fixed step (run with `--ignored`; figures in docs/simulation.md).
#[test]
#[ignore]
fn step_scan() {
    // Low speed with the default step (capped at STEP_PER_SPEED · V): runs stably.
    for kmh in [20.0, 40.0] {
        let tc = TypeCurve::parse(&format!(
            "radius=300,speed={kmh},cant=0,length=60,entry=10,exit=10"
        ))
        .unwrap();
        let layout = TrackLayout::new(&tc).unwrap();
        let r = simulate(&coach(), &layout, None, tables(), &SimOptions::default()).unwrap();
        let ymax = r.iter().map(|r| r.eta.abs()).fold(0.0, f64::max);
        eprintln!(
            "{kmh} km/h, default step: {} records, max |y| {:.3} mm",
            r.len(),
            ymax * 1e3
        );
    }
    let (reference, _) = run_curve(1e-4);
    for h in [2e-4, 5e-4, 1e-3, 2e-3, 3e-3, 4e-3, 5e-3] {
        let layout = curve_layout();
        let b = layout.boundaries();
        let opts = SimOptions {
            step: h,
            end: Some(b[2] - 12.0),
            ..SimOptions::default()
        };
        match simulate(&coach(), &layout, None, tables(), &opts) {
            Ok(r) => {
                let dy = r
                    .iter()
                    .zip(&reference)
                    .map(|(a, b)| (a.eta - b.eta).abs())
                    .fold(0.0, f64::max);
                eprintln!("h = {h}: max |Δy| vs 0.1 ms = {:.3e} mm", dy * 1e3);
            }
            Err(e) => eprintln!("h = {h}: {e}"),
        }
    }
}

/// Coach with a flexible track: the default `TrackFlexibility` values in a `[track]` section.
fn flexible_coach() -> VehicleParams {
    let text = std::fs::read_to_string(fixture("vehicles/coach.toml")).unwrap();
    let text = format!(
        "{text}\n[track]\nkyrt = 43.0e6\ncyrt = 240.0e3\nkzrt = 1200.0e6\nczrt = 250.0e3\n\
         kytg = 37.7e6\ncytg = 120.0e3\n"
    );
    VehicleParams::from_toml_str(&text, "flexible coach").unwrap()
}

/// Lateral wheel–rail force on wheelset `w` (track frame) summed over its contact records of one
/// sample: `−σ N sin γ + σ Fy cos γ` (docs/simulation.md, "Forces on the wheelset").
fn wheelset_force(recs: &[&SampleRecord]) -> f64 {
    recs.iter()
        .map(|r| {
            let sigma = if r.wheel.ends_with('L') { 1.0 } else { -1.0 };
            let c = &r.result;
            -sigma * c.normal * c.angle.sin() + sigma * c.force[1] * c.angle.cos()
        })
        .sum()
}

/// Flexible track (docs/simulation.md, "Track flexibility"): in the steady curve the lateral rail
/// displacement under every wheelset equals the lateral force the wheelset puts on the rails times
/// the series compliance `1/(2 kyrt) + 1/kytg` (two rails in parallel on the track piece, track
/// piece on the ground) — closed form, compared on the means over the steady window (the inertia
/// and damper terms average out); the flanging leading wheelset pushes its outer rail out.
#[test]
fn flexible_track_deflects_by_force_over_series_stiffness() {
    let params = flexible_coach();
    assert!(params.track.lateral_flexible() && params.track.vertical_flexible());
    let compliance = 1.0 / (2.0 * 43.0e6) + 1.0 / 37.7e6;
    assert!((params.track.lateral_compliance() - compliance).abs() < 1e-20);
    let layout = curve_layout();
    let b = layout.boundaries();
    let opts = SimOptions {
        end: Some(b[2] - 12.0),
        ..SimOptions::default()
    };
    let recs = simulate(&params, &layout, None, tables(), &opts).unwrap();
    let (from, to) = curve_run().window;
    let rigid = &curve_run().records;
    let mut worst = 0.0_f64;
    for w in 1..=4 {
        let mut samples: Vec<(f64, f64, f64)> = Vec::new(); // (force on rails, rail y, eta)
        let mut dists: Vec<f64> = recs
            .iter()
            .filter(|r| (from..=to).contains(&r.distance))
            .map(|r| r.distance)
            .collect();
        dists.dedup();
        for d in dists {
            let sel: Vec<&SampleRecord> = recs
                .iter()
                .filter(|r| r.distance == d && r.wheel.starts_with(&w.to_string()))
                .collect();
            samples.push((-wheelset_force(&sel), sel[0].rail_y, sel[0].eta));
        }
        let n = samples.len() as f64;
        let f_mean = samples.iter().map(|s| s.0).sum::<f64>() / n;
        let y_mean = samples.iter().map(|s| s.1).sum::<f64>() / n;
        let eta_mean = samples.iter().map(|s| s.2).sum::<f64>() / n;
        let (rigid_eta, _) = mean_over(rigid, &format!("{w}L"), 0.0, from, to);
        let expect = f_mean * compliance;
        let rel = (y_mean - expect).abs() / expect.abs();
        worst = worst.max(rel);
        eprintln!(
            "flexible track, wheelset {w}: force on rails {f_mean:.0} N, rail y {:.4} mm \
             (F/k {:.4} mm, {:.2} %), eta {:.4} mm (rigid {:.4} mm)",
            y_mean * 1e3,
            expect * 1e3,
            rel * 100.0,
            eta_mean * 1e3,
            rigid_eta * 1e3
        );
        assert!(rel < 0.01, "wheelset {w}: {y_mean} vs {expect}");
        if w == 1 {
            // The outer rail gives way under the flanging leading wheelset: it runs further out.
            assert!(
                y_mean < -0.1e-3 && eta_mean < rigid_eta,
                "{y_mean} {eta_mean}"
            );
        }
    }
    eprintln!(
        "flexible track: largest deviation from F/k {:.3} %",
        worst * 100.0
    );
    // The rigid-track run has no rail displacement.
    assert!(rigid.iter().all(|r| r.rail_y == 0.0));
}

/// Complex number helpers for the frequency-domain oracle.
type C = (f64, f64);
fn cmul(a: C, b: C) -> C {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}
fn cdiv(a: C, b: C) -> C {
    let d = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
}
fn csub(a: C, b: C) -> C {
    (a.0 - b.0, a.1 - b.1)
}
fn cabs(a: C) -> f64 {
    a.0.hypot(a.1)
}

/// Steady harmonic response of the vertical model (independent frequency-domain solution, no time
/// stepping): bogie bounce/pitch (2 × 2) and car-body bounce/pitch on the primary and secondary
/// vertical spring–dampers, rigid track, wheelsets following the level `z = A sin(k s)` at speed
/// `V` (ω = kV). Returns the complex amplitude of the dynamic wheel load of every wheel (half the
/// wheelset's `m_w (−ω²) Z_w + P_w`).
#[allow(clippy::needless_range_loop)]
fn vertical_oracle(p: &VehicleParams, amp: f64, wavelength: f64, speed: f64) -> [C; 4] {
    let k = 2.0 * std::f64::consts::PI / wavelength;
    let om = k * speed;
    let (l, a) = (p.geometry.bogie_semi_distance, p.geometry.semi_wheelbase);
    let xw = [l + a, l - a, -l + a, -l - a];
    let xb = [l, -l];
    let zw: [C; 4] = std::array::from_fn(|w| (amp * (k * xw[w]).sin(), -amp * (k * xw[w]).cos()));
    // z(s_c + x) = A sin(ωt + kx) = Im(A e^{ikx} e^{iωt}); use the phasor A e^{ikx} with the
    // convention value = Re(Z e^{iωt}) of A sin(...) = Re(−i A e^{ikx} e^{iωt}).
    let kp: C = (2.0 * p.primary.kz, om * 2.0 * p.primary.cz);
    let ks: C = (2.0 * p.secondary.kz, om * 2.0 * p.secondary.cz);
    // Unknowns u = [zb1, th1, zb2, th2, zc, thc]; z(x) = z − θ x.
    let n = 6;
    let mut m = vec![vec![(0.0, 0.0); n + 1]; n];
    let add = |m: &mut Vec<Vec<C>>, i: usize, j: usize, v: C| {
        m[i][j] = (m[i][j].0 + v.0, m[i][j].1 + v.1);
    };
    let neg = |v: C| (-v.0, -v.1);
    let sc = |v: C, s: f64| (v.0 * s, v.1 * s);
    for b in 0..2 {
        let (iz, it) = (2 * b, 2 * b + 1);
        add(&mut m, iz, iz, (-om * om * p.mass.bogie, 0.0));
        add(&mut m, it, it, (-om * om * p.inertia.bogie_pitch, 0.0));
        for w in [2 * b, 2 * b + 1] {
            let xr = xw[w] - xb[b];
            // P_w = kp (Z_w − zb + θ xr): on the bogie +P (bounce), −xr P (pitch).
            // Row bounce: −ω² m zb − P = 0 ⇒ −ω² m zb + kp zb − kp xr θ = kp Z_w.
            add(&mut m, iz, iz, kp);
            add(&mut m, iz, it, sc(kp, -xr));
            let r = cmul(kp, zw[w]);
            m[iz][n] = (m[iz][n].0 + r.0, m[iz][n].1 + r.1);
            // Row pitch: −ω² I θ + xr P = 0.
            add(&mut m, it, iz, sc(kp, -xr));
            add(&mut m, it, it, sc(kp, xr * xr));
            let r = sc(cmul(kp, zw[w]), -xr);
            m[it][n] = (m[it][n].0 + r.0, m[it][n].1 + r.1);
        }
        // Secondary: P_s = ks (zb − zc + θc xb): bogie −P_s, car +P_s, car pitch −xb P_s.
        add(&mut m, iz, iz, ks);
        add(&mut m, iz, 4, neg(ks));
        add(&mut m, iz, 5, sc(ks, xb[b]));
        add(&mut m, 4, iz, neg(ks));
        add(&mut m, 4, 4, ks);
        add(&mut m, 4, 5, sc(ks, -xb[b]));
        add(&mut m, 5, iz, sc(ks, xb[b]));
        add(&mut m, 5, 4, sc(ks, -xb[b]));
        add(&mut m, 5, 5, sc(ks, xb[b] * xb[b]));
    }
    add(&mut m, 4, 4, (-om * om * p.mass.car_body, 0.0));
    add(&mut m, 5, 5, (-om * om * p.inertia.car_body_pitch, 0.0));
    // Gaussian elimination (complex, partial pivoting).
    for c in 0..n {
        let piv = (c..n)
            .max_by(|&i, &j| cabs(m[i][c]).total_cmp(&cabs(m[j][c])))
            .unwrap();
        m.swap(c, piv);
        for r in c + 1..n {
            let f = cdiv(m[r][c], m[c][c]);
            for j in c..=n {
                let t = cmul(f, m[c][j]);
                m[r][j] = csub(m[r][j], t);
            }
        }
    }
    let mut u = vec![(0.0, 0.0); n];
    for c in (0..n).rev() {
        let mut acc = m[c][n];
        for j in c + 1..n {
            acc = csub(acc, cmul(m[c][j], u[j]));
        }
        u[c] = cdiv(acc, m[c][c]);
    }
    std::array::from_fn(|w| {
        let b = w / 2;
        let xr = xw[w] - xb[b];
        let comp = csub(zw[w], csub(u[2 * b], sc(u[2 * b + 1], xr)));
        let pw = cmul(kp, comp);
        let inertia = sc(zw[w], -om * om * p.mass.wheelset);
        sc((inertia.0 + pw.0, inertia.1 + pw.1), 0.5)
    })
}

/// Vertical level irregularity (docs/simulation.md, "Vertical model"): a sinusoidal level of
/// amplitude 2 mm and wavelength 10 m at 108 km/h (3 Hz) on straight, otherwise perfect track
/// makes every wheel load oscillate with the amplitude and phase of the steady harmonic response
/// of the primary/secondary spring–damper system (frequency-domain oracle above). The simulated
/// loads are Fourier-analysed over 10 whole wavelengths after 100 m of settling.
#[test]
fn vertical_level_modulates_wheel_loads_like_the_spring_damper() {
    let params = coach();
    let (amp, lambda, speed_kmh) = (2e-3, 10.0, 108.0);
    let v = speed_kmh / 3.6;
    let tc = TypeCurve::parse(&format!(
        "radius=straight,speed={speed_kmh},length=200,entry=10,exit=10"
    ))
    .unwrap();
    let layout = TrackLayout::new(&tc).unwrap();
    let n = 5000;
    let ds = 0.05;
    let dist: Vec<f64> = (0..n).map(|i| -30.0 + i as f64 * ds).collect();
    let vert: Vec<f64> = dist
        .iter()
        .map(|&s| amp * (2.0 * std::f64::consts::PI * s / lambda).sin())
        .collect();
    let irr = Irregularity::from_samples(dist.clone(), vec![0.0; n], vert).unwrap();
    let (from, to) = (100.0, 200.0);
    let opts = SimOptions {
        end: Some(to),
        sample_spacing: Some(0.25),
        ..SimOptions::default()
    };
    let recs = simulate(&params, &layout, Some(&irr), tables(), &opts).unwrap();
    let oracle = vertical_oracle(&params, amp, lambda, v);
    let q0 = params.total_mass() * 9.81 / 8.0;
    let k = 2.0 * std::f64::consts::PI / lambda;
    let mut worst = 0.0_f64;
    for (w, o) in oracle.iter().enumerate() {
        for side in ["L", "R"] {
            let name = format!("{}{side}", w + 1);
            // Fourier coefficients over whole wavelengths of the car-body position (s_c = distance).
            let sel: Vec<&SampleRecord> = recs
                .iter()
                .filter(|r| r.wheel == name && r.contact == 0)
                .filter(|r| r.distance >= from && r.distance < to - 1e-9)
                .collect();
            let m = sel.len() as f64;
            let (mut re, mut im) = (0.0, 0.0);
            for r in &sel {
                let d = r.wheel_load - q0;
                re += d * (k * r.distance).cos();
                im += d * (k * r.distance).sin();
            }
            // value = a cos(k s) + b sin(k s) = Re(Z e^{iks}) with Z = a − i b.
            let sim: C = (2.0 * re / m, -2.0 * im / m);
            let err = cabs(csub(sim, *o)) / cabs(*o);
            worst = worst.max(err);
            eprintln!(
                "vertical level, wheel {name}: load amplitude {:.1} N (oracle {:.1} N), \
                 phase {:.4} rad (oracle {:.4}), complex error {:.2} %",
                cabs(sim),
                cabs(*o),
                sim.1.atan2(sim.0),
                o.1.atan2(o.0),
                err * 100.0
            );
            assert!(err < 0.02, "{name}: {sim:?} vs {o:?}");
        }
    }
    eprintln!(
        "vertical level: largest complex error {:.3} %",
        worst * 100.0
    );
    // Without the vertical level nothing moves vertically: the loads are static.
    let flat = simulate(
        &params,
        &layout,
        None,
        tables(),
        &SimOptions {
            end: Some(30.0),
            ..SimOptions::default()
        },
    )
    .unwrap();
    assert!(flat.iter().all(|r| (r.wheel_load - q0).abs() < 1e-6 * q0));
}

/// `eta` of the MBS output is the wheel–rail *relative* displacement: on straight track whose
/// alignment is shifted by a uniform 3 mm (a pure offset of both rails, no curvature), the coach
/// follows the rails, its wheelsets sit 3 mm to the left of the nominal centre line, and the
/// recorded eta — what the contact geometry sees and the wear step re-detects contact at — is
/// that of the coach on ideal track, with the contacts where it has them. (Before the fix eta
/// was the displacement from the nominal track, 3 mm here.)
#[test]
fn eta_is_relative_to_the_displaced_rails() {
    let tc = TypeCurve::parse("radius=straight,speed=65,length=40,entry=10,exit=10").unwrap();
    let layout = TrackLayout::new(&tc).unwrap();
    let n = 200;
    let dist: Vec<f64> = (0..n).map(|i| -50.0 + i as f64).collect();
    let irr = Irregularity::from_samples(dist, vec![3e-3; n], vec![0.0; n]).unwrap();
    let opts = SimOptions {
        step: step(),
        initial_lateral: [3e-3; 4],
        ..SimOptions::default()
    };
    let recs = simulate(&coach(), &layout, Some(&irr), tables(), &opts).unwrap();
    let ideal_opts = SimOptions {
        step: step(),
        ..SimOptions::default()
    };
    let ideal = simulate(&coach(), &layout, None, tables(), &ideal_opts).unwrap();
    assert!(!recs.is_empty());
    assert_eq!(recs.len(), ideal.len());
    for (r, c) in recs.iter().zip(&ideal) {
        assert_eq!(r.wheel, c.wheel);
        assert!(
            // the wheelsets start 3 mm out with bogies and car body centred: a transient of
            // ≈ 0.06 mm before they settle; the old, absolute eta would be off by 3 mm
            (r.eta - c.eta).abs() < 0.1e-3,
            "{}: eta {} mm vs {} mm on ideal track",
            r.wheel,
            r.eta * 1e3,
            c.eta * 1e3
        );
        assert!(
            (r.result.y_wheel - c.result.y_wheel).abs() < 1e-3,
            "{}: y_wheel {} mm vs {} mm on ideal track",
            r.wheel,
            r.result.y_wheel * 1e3,
            c.result.y_wheel * 1e3
        );
    }
}

/// Vehicle errors name the file, the line of the key and the key: a bad mass (through
/// `VehicleParams::read` of a file), a geometric inconsistency and a `[track]` stiffness.
#[test]
fn vehicle_errors_name_the_file_and_the_line() {
    let text = std::fs::read_to_string(fixture("vehicles/coach.toml")).unwrap();
    let line_of = |t: &str, start: &str| {
        let l: Vec<usize> = t
            .lines()
            .enumerate()
            .filter(|(_, l)| l.trim_start().starts_with(start))
            .map(|(i, _)| i + 1)
            .collect();
        assert_eq!(l.len(), 1, "{start}");
        l[0]
    };
    let dir = std::env::temp_dir().join(format!("wearcore-vehicle-lines-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("coach-bad.toml");
    let bad = text.replace("car_body = 32000.0", "car_body = -32000.0");
    assert_ne!(bad, text);
    std::fs::write(&path, &bad).unwrap();
    let e = format!("{:#}", VehicleParams::read(&path).unwrap_err());
    let want = format!(
        "{}: line {}: invalid vehicle: `mass.car_body` must be a finite number > 0, got -32000",
        path.display(),
        line_of(&bad, "car_body =")
    );
    assert_eq!(e, want);
    let _ = std::fs::remove_dir_all(&dir);
    // The key of a consistency check, and one of the [track] section.
    let bad = text.replace("semi_wheelbase = 1.28", "semi_wheelbase = 12.8");
    let e = format!(
        "{:#}",
        VehicleParams::from_toml_str(&bad, "x.toml").unwrap_err()
    );
    assert!(
        e.starts_with(&format!(
            "x.toml: line {}: invalid vehicle: `geometry.semi_wheelbase` must be smaller",
            line_of(&bad, "semi_wheelbase =")
        )),
        "{e}"
    );
    let bad = format!("{text}\n[track]\nkyrt = 43e6\nkytg = 40e6\nczrt = -1\n");
    let e = format!(
        "{:#}",
        VehicleParams::from_toml_str(&bad, "x.toml").unwrap_err()
    );
    assert!(
        e.starts_with(&format!(
            "x.toml: line {}: invalid vehicle: track.czrt",
            line_of(&bad, "czrt =")
        )),
        "{e}"
    );
    // A syntax error names the line too.
    let bad = text.replace("car_body = 32000.0", "car_body = \"heavy\"");
    let e = format!(
        "{:#}",
        VehicleParams::from_toml_str(&bad, "x.toml").unwrap_err()
    );
    assert!(
        e.starts_with(&format!("x.toml: line {}: ", line_of(&bad, "car_body ="))),
        "{e}"
    );
}
