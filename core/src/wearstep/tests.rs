//! Tests of the wear step (shared fixtures: an S1002 wheel on UIC60, records from detection).

extern crate std;
use super::tracking::{detected_flange_share, stored_flange_share};
use super::*;
use crate::contact::{ContactPoint, DetectionParams, WheelContacts, WheelsetContact};
use crate::profile::standard::{self, Inclination};
use crate::profile::ProfileKind;
use crate::table::records::{
    ContactRecord, CurveInfo, SliceSamples, TypeCurveKey, MAX_RECORD_CONTACTS,
};
use crate::wear::WearMap;
use std::boxed::Box;
use std::vec;
use std::vec::Vec;

const N: usize = crate::capacity::HOST_POINTS;
const M: usize = crate::capacity::HOST_WEAR_BINS;
type P = Profile<N>;
type Work = WearWork<N, M>;

/// Run `f` on a thread with a large stack (4096-point profiles are ~110 KB each).
pub(super) fn big<F: FnOnce() + Send + 'static>(f: F) {
    std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(f)
        .unwrap()
        .join()
        .unwrap();
}

struct Setup {
    wheel: Box<P>,
    rails: Vec<MountedRail<N>>,
    rig_track: TrackGeometry,
}

/// The new S1002 wheel (resampled at 0.05 mm) and the UIC60 rail mounted on the default track
/// (shared with the rail-wear tests).
pub(super) fn s1002_on_uic60() -> (Box<P>, MountedRail<N>, TrackGeometry) {
    let mut buf = vec![(0.0, 0.0); 8192];
    let n = standard::s1002_blended_points(0.05e-3, &mut buf).unwrap();
    let raw = P::from_points(ProfileKind::Wheel, &buf[..n]).unwrap();
    let wheel = Box::new(raw.resampled(0.05e-3).unwrap());
    let n = standard::uic60_points(Inclination::None, 0.1e-3, &mut buf).unwrap();
    let rail = Box::new(P::from_points(ProfileKind::Rail, &buf[..n]).unwrap());
    let track = TrackGeometry::default();
    let mr = MountedRail::new(&rail, track.rail_inclination, track.gauge_depth).unwrap();
    (wheel, mr, track)
}

fn setup() -> Setup {
    let (wheel, mr, track) = s1002_on_uic60();
    Setup {
        wheel,
        rails: vec![mr],
        rig_track: track,
    }
}

impl Setup {
    fn rig(&self) -> Rig<'_, N> {
        Rig {
            rails: &self.rails,
            wheelset: WheelsetGeometry::default(),
            track: self.rig_track,
        }
    }
    /// Winkler contact of the wheelset at `eta` with loads `[left, right]` on profile `p`.
    fn detect(&self, p: &P, eta: f64, loads: [f64; 2]) -> [WheelContacts; 2] {
        let geo = ContactGeometry::new(
            [p, p],
            [&self.rails[0], &self.rails[0]],
            WheelsetGeometry::default(),
            &self.rig_track,
            DetectionParams::default(),
        )
        .unwrap();
        let mut cw = Box::new(ContactWork::<1024, 1024>::new());
        geo.solve(eta, loads, 0.0, &mut cw).unwrap().wheels
    }
}

/// Stored record: one contact per detected patch with its Winkler load and `creep(patch)`.
fn record(wc: &WheelContacts, eta: f64, creep: &dyn Fn(&ContactPoint) -> [f64; 3]) -> WheelRecord {
    let mut r = WheelRecord {
        eta,
        ..WheelRecord::default()
    };
    for (slot, p) in r.contacts.iter_mut().zip(wc.flexible.iter()) {
        *slot = ContactRecord {
            normal_force: p.load,
            creepage: creep(p),
            y_wheel: p.y_wheel,
            angle: p.angle,
        };
        r.n += 1;
    }
    assert!(r.n as usize <= MAX_RECORD_CONTACTS);
    r
}

fn info(weight: f64, lub: Lubrication) -> CurveInfo {
    CurveInfo {
        key: TypeCurveKey {
            curvature: 0.0,
            speed: 20.0,
            cant: 0.0,
            rail: [0, 0],
            friction: 0.3,
            lubrication: [lub; 2],
            braking: 0.0,
        },
        weight,
        sample_spacing: 2.89,
    }
}

/// Records for one wheelset (2 wheels) over the given etas.
fn records(
    s: &Setup,
    etas: &[f64],
    loads: [f64; 2],
    creep: &dyn Fn(&ContactPoint) -> [f64; 3],
) -> Vec<WheelRecord> {
    let mut v = Vec::new();
    for &eta in etas {
        let wc = s.detect(&s.wheel, eta, loads);
        v.push(record(&wc[0], eta, creep));
        v.push(record(&wc[1], eta, creep));
    }
    v
}

fn work() -> Box<Work> {
    Box::new(Work::new(-0.070, 0.1e-3).unwrap())
}

fn rate_of(w: &Work, p: usize) -> Box<[f64; M]> {
    let mut r = Box::new([0.0; M]);
    w.rate(p, &mut r).unwrap();
    r
}

/// Full sliding with pure longitudinal creepage: every element slides `|ξ|` per metre, so
/// the worn volume per metre is `k N |ξ| / H` (Σ p ΔA = N), with `k = k4` (dry, `V|ξ| = 1
/// m/s > 0.7`, `p < 0.8 H`).
#[test]
fn archard_oracle_full_sliding() {
    big(|| {
        let s = setup();
        let load = 50e3;
        let xi = 0.05;
        let recs = records(&s, &[0.0, 0.0, 0.0], [load, load], &|_| [xi, 0.0, 0.0]);
        let curve = SliceSamples {
            info: info(1.0, Lubrication::Dry),
            wheels: 2,
            records: &recs,
        };
        let params = WearStepParams::default();
        let mut w = work();
        let profiles = [(*s.wheel).clone()];
        accumulate_curve(
            &profiles,
            &[0, 0],
            0,
            &curve,
            1.0,
            &s.rig(),
            &params,
            &mut w,
        )
        .unwrap();
        let k4 = WearMap::DRY.k[3];
        let oracle = k4 * load * xi / params.hardness;
        let got = w.volume_rate(0).unwrap();
        assert!((got / oracle - 1.0).abs() < 0.01, "{got} {oracle}");
        std::println!("oracle: volume rate {got:e} vs k N |xi| / H = {oracle:e} m3/m");
        assert_eq!(w.patches, 6);
        // The wear sits at the detected tread contact.
        let wc = s.detect(&s.wheel, 0.0, [load, load]);
        let yc = wc[0].flexible[0].y_wheel;
        let r = rate_of(&w, 0);
        let (mut m0, mut m1) = (0.0, 0.0);
        for (k, v) in r.iter().enumerate() {
            m0 += v;
            m1 += v * w.bin_centre(k);
        }
        let centroid = m1 / m0;
        assert!((centroid - yc).abs() < 0.5e-3, "{centroid} {yc}");
        std::println!("oracle: wear centroid {centroid:e} m, detected patch {yc:e} m");
        let kmax = (0..M).max_by(|&a, &b| r[a].total_cmp(&r[b])).unwrap();
        assert!((w.bin_centre(kmax) - yc).abs() < 3e-3);
        // volume from the depth: Σ depth · 2π r dy / cos γ
        let p = wc[0].flexible[0];
        let vol: f64 =
            r.iter().sum::<f64>() * 2.0 * math::PI * p.rolling_radius * 0.1e-3 / math::cos(p.angle);
        assert!((vol / got - 1.0).abs() < 1e-3, "{vol} {got}");
    });
}

fn tread_curve_records(s: &Setup) -> Vec<WheelRecord> {
    let etas = [-2e-3, -1e-3, 0.0, 1e-3, 2e-3, 3e-3];
    records(s, &etas, [55e3, 50e3], &|_| [2e-3, 1e-3, 0.5])
}

#[test]
fn scaling_depth_and_distance_limits() {
    big(|| {
        let s = setup();
        let recs = tread_curve_records(&s);
        let curves = [SliceSamples {
            info: info(1.0, Lubrication::Dry),
            wheels: 2,
            records: &recs,
        }];
        let params = WearStepParams::default();
        let mut w = work();
        let mut profiles = [(*s.wheel).clone()];
        let rep = wear_step(&mut profiles, &[0, 0], &curves, &s.rig(), &params, &mut w).unwrap();
        assert!(!rep.limited_by_distance, "{rep:?}");
        assert!((rep.max_depth / params.depth_limit - 1.0).abs() < 1e-12);
        let d = w.distribution(0).unwrap();
        let dmax = d.iter().fold(0.0f64, |a, b| a.max(*b));
        assert!((dmax / params.depth_limit - 1.0).abs() < 1e-12);
        // distance ≈ depth_limit / max(raw rate): smoothing lowers the peak a little
        let r = rate_of(&w, 0);
        let rmax = r.iter().fold(0.0f64, |a, b| a.max(*b));
        let est = params.depth_limit / rmax;
        assert!(
            rep.distance >= est * 0.999 && rep.distance < est * 1.1,
            "{} {est}",
            rep.distance
        );
        assert!(rep.distance < params.distance_limit);
        assert_eq!((rep.lifted, rep.undetected), (0, 0));
        assert!(rep.outside_fraction < 1e-12);
        // Capped regime: the same wear over a 1 km cap.
        let capped = WearStepParams {
            distance_limit: 1000.0,
            ..params
        };
        let mut profiles2 = [(*s.wheel).clone()];
        let mut w2 = work();
        let rep2 = wear_step(&mut profiles2, &[0, 0], &curves, &s.rig(), &capped, &mut w2).unwrap();
        assert!(rep2.limited_by_distance);
        assert_eq!(rep2.distance, 1000.0);
        let expect = 1000.0 * params.depth_limit / rep.distance;
        assert!(
            (rep2.max_depth / expect - 1.0).abs() < 1e-12,
            "{} {expect}",
            rep2.max_depth
        );
        for (a, b) in w
            .distribution(0)
            .unwrap()
            .iter()
            .zip(w2.distribution(0).unwrap())
        {
            assert!((b - a * 1000.0 / rep.distance).abs() <= 1e-12 * params.depth_limit);
        }
    });
}

#[test]
fn weights_per_unit_network_distance() {
    big(|| {
        let s = setup();
        let ra = tread_curve_records(&s);
        let rb = records(&s, &[4e-3, 5e-3], [60e3, 45e3], &|_| [-1e-3, 3e-3, -0.3]);
        // Curve A repeated twice as long: same wear per metre.
        let mut ra2 = ra.clone();
        ra2.extend_from_slice(&ra);
        let ca = SliceSamples {
            info: info(1.0, Lubrication::Natural),
            wheels: 2,
            records: &ra,
        };
        let ca2 = SliceSamples {
            info: info(1.0, Lubrication::Natural),
            wheels: 2,
            records: &ra2,
        };
        let cb = SliceSamples {
            info: info(1.0, Lubrication::Dry),
            wheels: 2,
            records: &rb,
        };
        let params = WearStepParams::default();
        let profiles = [(*s.wheel).clone()];
        let rig = s.rig();
        let one = |c: &SliceSamples<'_>, wgt: f64| {
            let mut w = work();
            accumulate_curve(&profiles, &[0, 0], 0, c, wgt, &rig, &params, &mut w).unwrap();
            rate_of(&w, 0)
        };
        let a = one(&ca, 1.0);
        let a2 = one(&ca2, 3.0);
        let b = one(&cb, 1.0);
        let amax = a.iter().fold(0.0f64, |x, y| x.max(*y));
        // (not bit-identical: the repeated samples start from a different roll guess)
        let dev = a
            .iter()
            .zip(a2.iter())
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(dev <= 1e-6 * amax, "{dev} {amax}");
        for (wa, wb) in [(1.0, 1.0), (2.0, 0.5), (0.3, 0.7)] {
            let mut w = work();
            accumulate_curve(&profiles, &[0, 0], 0, &ca, wa, &rig, &params, &mut w).unwrap();
            accumulate_curve(&profiles, &[0, 0], 1, &cb, wb, &rig, &params, &mut w).unwrap();
            let r = rate_of(&w, 0);
            for ((x, y), z) in a.iter().zip(b.iter()).zip(r.iter()) {
                let e = (wa * x + wb * y) / (wa + wb);
                assert!((z - e).abs() <= 1e-12 * amax, "{wa} {wb}: {z} {e}");
            }
        }
        // wear_step_weighted with the info weights reproduces wear_step bit for bit.
        let curves = [ca, cb];
        let mut p1 = [(*s.wheel).clone()];
        let mut p2 = [(*s.wheel).clone()];
        let r1 = wear_step(&mut p1, &[0, 0], &curves, &rig, &params, &mut work()).unwrap();
        let r2 = wear_step_weighted(
            &mut p2,
            &[0, 0],
            &curves,
            &[1.0, 1.0],
            &rig,
            &params,
            &mut work(),
        )
        .unwrap();
        assert_eq!(r1, r2);
        assert!(p1[0]
            .z()
            .iter()
            .zip(p2[0].z())
            .all(|(x, y)| x.to_bits() == y.to_bits()));
    });
}

/// Flange samples wear the flange, tread samples the tread (left wheel → profile 0,
/// right wheel → profile 1).
#[test]
fn flange_and_tread_samples() {
    big(|| {
        let s = setup();
        let creep = |p: &ContactPoint| {
            if p.angle > 0.5 {
                [1e-3, 2e-2, 1.0]
            } else {
                [1e-3, 1e-3, 0.1]
            }
        };
        let flange = records(&s, &[7.5e-3, 8e-3, 8.5e-3], [60e3, 40e3], &creep);
        assert!(flange
            .iter()
            .step_by(2)
            .any(|r| r.contacts().iter().any(|c| c.angle > 0.8)));
        let tread = records(&s, &[0.0, 0.5e-3], [50e3, 50e3], &creep);
        let params = WearStepParams::default();
        let profiles = [(*s.wheel).clone(), (*s.wheel).clone()];
        let rig = s.rig();
        let fraction_below = |recs: &[WheelRecord], p: usize, y_lim: f64| {
            let c = SliceSamples {
                info: info(1.0, Lubrication::Dry),
                wheels: 2,
                records: recs,
            };
            let mut w = work();
            accumulate_curve(&profiles, &[0, 1], 0, &c, 1.0, &rig, &params, &mut w).unwrap();
            let r = rate_of(&w, p);
            let tot: f64 = r.iter().sum();
            let below: f64 = (0..M)
                .filter(|&k| w.bin_centre(k) < y_lim)
                .map(|k| r[k])
                .sum();
            below / tot
        };
        // left wheel in flange contact: most of its wear on the flange (y < −30 mm; the
        // flange root of S1002 is near −30 mm, the flange contact near −42 mm)
        let f = fraction_below(&flange, 0, -0.030);
        assert!(f > 0.5, "flange fraction {f}");
        // the right wheel (toward its field side) wears its tread only
        assert!(fraction_below(&flange, 1, -0.03) < 1e-9);
        // tread samples: no flange wear on either wheel
        // (the near-conformal tread patches of S1002 on UIC60 1:40 are ~20 mm wide)
        let (t0, t1) = (
            fraction_below(&tread, 0, -0.03),
            fraction_below(&tread, 1, -0.03),
        );
        assert!(t0 < 1e-9 && t1 < 1e-9, "{t0} {t1}");
    });
}

#[test]
fn profile_update_removes_material_consistently() {
    big(|| {
        let s = setup();
        let recs = tread_curve_records(&s);
        let curves = [SliceSamples {
            info: info(1.0, Lubrication::Natural),
            wheels: 2,
            records: &recs,
        }];
        let params = WearStepParams::default();
        let mut w = work();
        let old = (*s.wheel).clone();
        // Reference: the old profile through the same resampling and smoothing, no wear.
        let zero = Box::new([0.0; M]);
        let reference = w.update_profile(0, &old, &zero, &params).unwrap();
        // no wear: the profile comes back unchanged (resampled on its own grid, no smoothing)
        let shift = old
            .z()
            .iter()
            .zip(reference.z())
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(shift < 1e-15, "{shift}");
        let mut profiles = [old.clone()];
        let rep = wear_step(&mut profiles, &[0, 0], &curves, &s.rig(), &params, &mut w).unwrap();
        let new = &profiles[0];
        // valid, uniform, same grid
        assert_eq!(new.len(), reference.len());
        assert!(new
            .y()
            .windows(2)
            .all(|p| ((p[1] - p[0]) - 0.05e-3).abs() < 1e-9));
        // material removed: the surface moved up (r = r0 − z decreased) everywhere
        let mut area = 0.0;
        let mut dmax = 0.0f64;
        let mut dmin = 0.0f64;
        let ys = new.y();
        for i in 0..ys.len() {
            let dz = new.z()[i] - reference.z()[i];
            // tolerance: at the edges of the worn zone, where the wear falls to zero with a kink, the
            // profile smoother rings outward by up to 0.13 µm (1.3e-3 of the depth)
            dmin = dmin.min(dz);
            assert!(dz >= -2e-3 * params.depth_limit, "y = {} dz = {dz}", ys[i]);
            dmax = dmax.max(dz);
            if i > 0 {
                let dz0 = new.z()[i - 1] - reference.z()[i - 1];
                area += 0.5 * (dz + dz0) * (ys[i] - ys[i - 1]);
            }
        }
        std::println!(
            "profile update: dz in [{dmin:e}, {dmax:e}] m; area {area:e} m2, report {:e} m2",
            rep.worn_area[0]
        );
        // the deepest vertical change is the deepest normal wear over cos Γ (tread: Γ < 0.1)
        assert!(
            dmax >= rep.max_depth && dmax < 1.01 * rep.max_depth,
            "{dmax} {}",
            rep.max_depth
        );
        assert!(
            (area / rep.worn_area[0] - 1.0).abs() < 0.02,
            "{area} {}",
            rep.worn_area[0]
        );
        // the distribution's volume (2π r · area) matches the accumulated volume over the step
        let vol = w.volume_rate(0).unwrap() * rep.distance;
        let r0 = 0.46;
        assert!((2.0 * math::PI * r0 * rep.worn_area[0] / vol - 1.0).abs() < 0.02);
        // the untouched flange keeps its knots (smoothing is local to the worn zone)
        let y = -0.045;
        let i = ys.iter().position(|v| (*v - y).abs() < 1e-6).unwrap();
        assert!((new.z()[i] - old.z()[i]).abs() < 1e-12);
    });
}

#[test]
fn a_barely_worn_profile_of_a_step_is_not_smoothed() {
    // Per-wheel steps: a trailing wheel that wore 1e-5 of the leading one everywhere is moved
    // along its normals only. The profile smoothing acts on the depth field, not on z(y), so
    // this holds whatever the step's deepest bin `top` is (with the former smoothing of z(y)
    // and `top` = its own depth, one update rounded its flange by 76 µm: the per-wheel
    // thesis run's trailing wheels gained 0.4 mm of qR in 67 steps without flange wear).
    big(|| {
        let s = setup();
        let params = WearStepParams::default();
        let mut w = work();
        let old = (*s.wheel).clone();
        let wear = 1e-9;
        let depth = Box::new([wear; M]);
        let grid = w.grid;
        let deviation = |w: &mut Box<Work>, top: f64| {
            let g = w.grid;
            let u = w.phase.update(&g).unwrap();
            let mut sc = u.scratch();
            updated_profile(0, &old, &depth, &grid, &params, top, &mut sc).unwrap();
            let new = &u.prof;
            let mut worst = 0.0f64;
            for (&y, &z) in new.y().iter().zip(new.z()) {
                let (Some(zo), Some(v)) = (old.height(y), old.eval(y)) else {
                    continue;
                };
                if v.slope.abs() < 5.7 {
                    // the normal offset moves a knot vertically by w / cos Γ
                    let excess = (z - zo).abs() - wear * math::sqrt(1.0 + v.slope * v.slope);
                    worst = worst.max(excess);
                }
            }
            worst
        };
        let kept = deviation(&mut w, 1e-4);
        let own = deviation(&mut w, wear);
        std::println!(
            "beyond the normal offset: {kept:e} m (step top 0.1 mm), {own:e} m (own top)"
        );
        assert!(kept < 1e-3 * wear, "{kept:e}");
        assert!(own < 1e-3 * wear, "{own:e}");
    });
}

#[test]
fn a_hair_of_wear_at_the_flange_back_keeps_the_profile_valid() {
    // Regression (a thesis run failed at step 23): wear of 1e-14 m on the near-vertical
    // flange back moves the first knot toward the field side by ≈ 1e-14 m, so the first grid
    // point of the old profile lies just outside the moved one. The resampling must start
    // at the next grid point instead of failing with "position outside the profile".
    big(|| {
        let s = setup();
        let params = WearStepParams::default();
        let mut w = work();
        let old = (*s.wheel).clone();
        let mut depth = Box::new([0.0; M]);
        depth[0] = 1e-14;
        depth[1] = 1e-14;
        let new = w.update_profile(0, &old, &depth, &params).unwrap();
        assert!(new.y_min() >= old.y_min() && new.y_min() <= old.y_min() + 0.051e-3);
        assert!(new.len() + 1 >= old.len());
    });
}

#[test]
fn fold_is_an_error_and_leaves_the_profile() {
    big(|| {
        let s = setup();
        let params = WearStepParams::default();
        let mut w = work();
        let old = (*s.wheel).clone();
        // a 5 mm spike on the flange face (slope ≈ 1 or more)
        let yf = -0.040;
        assert!(old.slope(yf).unwrap().abs() > 0.5);
        let k = ((yf + 0.070) / 0.1e-3) as usize;
        let mut spike = Box::new([0.0; M]);
        spike[k] = 5e-3;
        match w.update_profile(0, &old, &spike, &params) {
            Err(WearStepError::Fold { profile: 0, y }) => assert!((y - yf).abs() < 1e-3),
            other => panic!("{other:?}"),
        }
        // through apply_step: accumulated spike scaled to a 5 mm step
        w.clear();
        w.rate[0][k] = 1e-9;
        w.weight_sum = 1.0;
        let p = WearStepParams {
            depth_limit: 5e-3,
            wear_smoothing: 0.0,
            ..params
        };
        let mut profiles = [old.clone()];
        let e = apply_step(&mut profiles, &p, &mut w).unwrap_err();
        assert!(matches!(e, WearStepError::Fold { .. }), "{e}");
        assert!(w.distribution(0).is_none());
        let same = profiles[0]
            .y()
            .iter()
            .zip(old.y())
            .all(|(a, b)| a.to_bits() == b.to_bits())
            && profiles[0]
                .z()
                .iter()
                .zip(old.z())
                .all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same && profiles[0].len() == old.len());
    });
}

/// Repeated steps on the worn profile: detection keeps working on the updated (uniform)
/// profile, the wear accumulates and the profile stays valid.
#[test]
fn repeated_steps_accumulate() {
    big(|| {
        let s = setup();
        let recs = tread_curve_records(&s);
        let curves = [SliceSamples {
            info: info(1.0, Lubrication::Dry),
            wheels: 2,
            records: &recs,
        }];
        let params = WearStepParams::default();
        let mut w = work();
        let old = (*s.wheel).clone();
        let mut profiles = [old.clone()];
        let mut total = 0.0;
        let mut prev_max = 0.0;
        let mut area_sum = 0.0;
        for step in 0..4 {
            let rep =
                wear_step(&mut profiles, &[0, 0], &curves, &s.rig(), &params, &mut w).unwrap();
            total += rep.distance;
            let p = &profiles[0];
            assert_eq!(p.len(), old.len());
            let dmax = p
                .z()
                .iter()
                .zip(old.z())
                .fold(0.0f64, |m, (a, b)| m.max(a - b));
            // the contact moves as the profile wears, so depths do not simply add up, but
            // the removed area does: ∫ (z − z_old) dy = Σ worn_area (2 %)
            assert!(dmax > prev_max && dmax <= (step + 1) as f64 * params.depth_limit * 1.01);
            prev_max = dmax;
            area_sum += rep.worn_area[0];
            let ys = p.y();
            let mut area = 0.0;
            for i in 1..ys.len() {
                let d0 = p.z()[i - 1] - old.z()[i - 1];
                let d1 = p.z()[i] - old.z()[i];
                area += 0.5 * (d0 + d1) * (ys[i] - ys[i - 1]);
            }
            assert!((area / area_sum - 1.0).abs() < 0.02, "{area} {area_sum}");
            std::println!(
                "step {step}: L = {:.1} km, total {:.1} km, max dz {:.4} mm, area {area:e} vs {area_sum:e}",
                rep.distance / 1e3,
                total / 1e3,
                dmax * 1e3,
            );
        }
    });
}

#[test]
fn matching_shares_by_winkler_load_and_conserves_force() {
    let pt = |y: f64, load: f64| ContactPoint {
        y_wheel: y,
        y_rail: 0.0,
        angle: 0.03,
        rolling_radius: 0.46,
        curv_wheel: 0.0,
        curv_rail: -3.0,
        penetration: 1e-4,
        load,
        width: 0.01,
    };
    let st = |y: f64, n: f64, c: [f64; 3]| ContactRecord {
        normal_force: n,
        creepage: c,
        y_wheel: y,
        angle: 0.03,
    };
    let (mut f, mut c) = ([0.0; MAX_CONTACTS], [[0.0; 3]; MAX_CONTACTS]);
    // one stored contact, two detected patches: split 3 : 1 by the Winkler loads
    match_contacts(
        &[st(0.0, 10e3, [1.0, 2.0, 3.0])],
        &[pt(-0.004, 3000.0), pt(0.002, 1000.0)],
        &mut f,
        &mut c,
    );
    assert_eq!(&f[..2], &[7500.0, 2500.0]);
    assert_eq!((c[0], c[1]), ([1.0, 2.0, 3.0], [1.0, 2.0, 3.0]));
    // stored tread + flange, only a tread patch detected: both go to it, weighted creepage
    let stored = [
        st(0.0, 8e3, [1.0, 0.0, 0.0]),
        st(-0.040, 4e3, [4.0, 3.0, 0.0]),
    ];
    match_contacts(&stored, &[pt(0.001, 5e3)], &mut f, &mut c);
    assert_eq!(f[0], 12e3);
    assert!((c[0][0] - 2.0).abs() < 1e-15 && (c[0][1] - 1.0).abs() < 1e-15);
    // tread + flange stored and detected: creepages one to one, forces by the Winkler loads
    match_contacts(&stored, &[pt(-0.041, 3e3), pt(0.002, 9e3)], &mut f, &mut c);
    assert_eq!(&f[..2], &[3e3, 9e3]);
    assert_eq!((c[0], c[1]), ([4.0, 3.0, 0.0], [1.0, 0.0, 0.0]));
    // regression (thesis set, step 12, R895, wheel 3R): the stored flange-root force (61 kN,
    // simulated on the new profile) owns only a 0.4 N flange-root sliver on the worn profile,
    // the tread patch carries the wheel in the Winkler solution. The sliver must not get the
    // 61 kN (it did: p0 = 9.2 GPa); it gets its Winkler share, the tread patch the rest.
    let stored = [
        st(-0.0295, 61_000.0, [1.0, 0.0, 9.0]),
        st(-0.0201, 2_672.0, [2.0, 1.0, 0.0]),
    ];
    match_contacts(
        &stored,
        &[pt(-0.0287, 0.4), pt(-0.0058, 63_671.6)],
        &mut f,
        &mut c,
    );
    assert!(
        (f[0] - 0.4).abs() < 1e-9 && (f[1] - 63_671.6).abs() < 1e-9,
        "{f:?}"
    );
    assert_eq!((c[0], c[1]), ([1.0, 0.0, 9.0], [2.0, 1.0, 0.0]));
    // rigid points (no Winkler load): the stored forces by ownership (both stored contacts are
    // nearest to the first point)
    match_contacts(
        &stored,
        &[pt(-0.0287, 0.0), pt(-0.0058, 0.0)],
        &mut f,
        &mut c,
    );
    assert_eq!(&f[..2], &[63_672.0, 0.0]);
    // an unloaded stored contact is ignored
    match_contacts(
        &[st(-0.041, 0.0, [9.0; 3]), st(0.0, 1e3, [1.0; 3])],
        &[pt(-0.040, 1.0), pt(0.0, 1.0)],
        &mut f,
        &mut c,
    );
    assert_eq!(&f[..2], &[500.0, 500.0]);
    assert_eq!(c[0], [1.0; 3]);
}

/// Symmetric network: each wheel's rate becomes the mean of its wheelset's two wheels.
#[test]
fn symmetric_averages_the_wheelset() {
    big(|| {
        let s = setup();
        let recs = records(&s, &[3e-3, 4e-3], [60e3, 45e3], &|_| [1e-3, 2e-3, 0.3]);
        let c = SliceSamples {
            info: info(1.0, Lubrication::Dry),
            wheels: 2,
            records: &recs,
        };
        let profiles = [(*s.wheel).clone(), (*s.wheel).clone()];
        let rig = s.rig();
        let run = |symmetric| {
            let params = WearStepParams {
                symmetric,
                ..WearStepParams::default()
            };
            let mut w = work();
            accumulate_curve(&profiles, &[0, 1], 0, &c, 1.0, &rig, &params, &mut w).unwrap();
            (rate_of(&w, 0), rate_of(&w, 1))
        };
        let (l, r) = run(false);
        let (sl, sr) = run(true);
        let top = l.iter().chain(r.iter()).fold(0.0f64, |a, b| a.max(*b));
        // the two wheels wear differently (left toward its flange, right toward its field)
        let diff = l
            .iter()
            .zip(r.iter())
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(diff > 0.1 * top);
        for k in 0..M {
            let mean = 0.5 * (l[k] + r[k]);
            assert!((sl[k] - mean).abs() <= 1e-12 * top && (sr[k] - mean).abs() <= 1e-12 * top);
        }
    });
}

#[test]
fn deterministic_and_counts() {
    big(|| {
        let s = setup();
        let mut recs = tread_curve_records(&s);
        // a lifted right wheel in the first sample (its load stays 0 in detection)
        recs[1].n = 0;
        let curves = [SliceSamples {
            info: info(1.0, Lubrication::Natural),
            wheels: 2,
            records: &recs,
        }];
        let params = WearStepParams {
            symmetric: true,
            ..WearStepParams::default()
        };
        let run = || {
            let mut p = [(*s.wheel).clone()];
            let mut w = work();
            let r = wear_step(&mut p, &[0, 0], &curves, &s.rig(), &params, &mut w).unwrap();
            (r, p)
        };
        let (r1, p1) = run();
        let (r2, p2) = run();
        assert_eq!(r1.lifted, 1);
        assert_eq!(r1.distance.to_bits(), r2.distance.to_bits());
        assert_eq!(r1, r2);
        assert!(p1[0]
            .z()
            .iter()
            .zip(p2[0].z())
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        // errors name the curve/wheel/sample
        let mut broken = recs.clone();
        broken[3].contacts[0].normal_force = f64::NAN;
        let bad = [SliceSamples {
            info: info(1.0, Lubrication::Natural),
            wheels: 2,
            records: &broken,
        }];
        let mut p = [(*s.wheel).clone()];
        let e = wear_step(&mut p, &[0, 0], &bad, &s.rig(), &params, &mut work()).unwrap_err();
        assert_eq!(
            e,
            WearStepError::Record {
                at: Location {
                    curve: 0,
                    wheel: 1,
                    sample: 1
                }
            }
        );
        let e = wear_step(&mut p, &[0], &curves, &s.rig(), &params, &mut work()).unwrap_err();
        assert_eq!(e, WearStepError::WheelMap { wheel: 1 });
        assert!(std::format!("{e}").contains("wheel 1"));
    });
}

/// The wheel profile of `s` translated laterally by `dy` (+ toward the field side).
fn translated(dy: f64) -> Box<P> {
    let mut buf = vec![(0.0, 0.0); 8192];
    let n = standard::s1002_blended_points(0.05e-3, &mut buf).unwrap();
    for q in buf[..n].iter_mut() {
        q.0 += dy;
    }
    let raw = P::from_points(ProfileKind::Wheel, &buf[..n]).unwrap();
    Box::new(raw.resampled(0.05e-3).unwrap())
}

/// Flange tracking on a left wheel translated laterally by `dy` (the right wheel unchanged)
/// of the stored sample at `eta` on the untranslated profile: the stored left record, the
/// tracked contact, the outcome and the stored left flange share.
fn track_translated(
    s: &Setup,
    eta: f64,
    dy: f64,
    loads: [f64; 2],
) -> (WheelRecord, WheelsetContact, Tracked, f64) {
    track_translated_from(s, eta, dy, loads, None)
}

/// [`track_translated`] with the search started at `hint` (warm start).
fn track_translated_from(
    s: &Setup,
    eta: f64,
    dy: f64,
    loads: [f64; 2],
    hint: Option<f64>,
) -> (WheelRecord, WheelsetContact, Tracked, f64) {
    let stored = s.detect(&s.wheel, eta, loads);
    let rec = [
        record(&stored[0], eta, &|_| [0.0; 3]),
        record(&stored[1], eta, &|_| [0.0; 3]),
    ];
    let q = translated(dy);
    let geo = ContactGeometry::new(
        [&*q, &*s.wheel],
        [&s.rails[0], &s.rails[0]],
        WheelsetGeometry::default(),
        &s.rig_track,
        DetectionParams::default(),
    )
    .unwrap();
    let mut cw = Box::new(ContactWork::<1024, 1024>::new());
    let t = FlangeTracking::default();
    let mut c = geo.solve(eta, loads, 0.0, &mut cw).unwrap();
    let outcome = track(
        &geo,
        eta,
        loads,
        0.0,
        [&rec[0], &rec[1]],
        &t,
        &mut c,
        &mut cw,
        hint,
    )
    .unwrap()
    .0;
    (
        rec[0],
        c,
        outcome,
        stored_flange_share(&rec[0], t.flange_angle),
    )
}

/// A lateral translation of the wheel profile by `dy` is undone by a wheelset shift of
/// `−dy` (exactly, for the left wheel alone; the right wheel's tread contact moves with the
/// shift and changes the roll a little): tracking finds that shift and the stored flange
/// share. Translating the left flange 0.4 mm toward the gauge side opens it: at the stored
/// `eta` the flange carries nothing.
#[test]
fn tracking_undoes_a_translated_flange() {
    big(|| {
        let s = setup();
        let loads = [50e3, 50e3];
        let angle = FlangeTracking::default().flange_angle;
        // the first eta (0.01 mm steps) at which the left flange carries load (on the new
        // S1002 the share jumps from 0 to 1 there: the flange takes the whole load)
        let eta = (0..1000)
            .map(|i| i as f64 * 0.01e-3)
            .find(|&e| detected_flange_share(&s.detect(&s.wheel, e, loads)[0], angle) > 0.0)
            .expect("flange contact of the left wheel");
        let dy = -0.4e-3;
        let c_at = {
            let q = translated(dy);
            let geo = ContactGeometry::new(
                [&*q, &*s.wheel],
                [&s.rails[0], &s.rails[0]],
                WheelsetGeometry::default(),
                &s.rig_track,
                DetectionParams::default(),
            )
            .unwrap();
            let mut cw = Box::new(ContactWork::<1024, 1024>::new());
            geo.solve(eta, loads, 0.0, &mut cw).unwrap()
        };
        assert_eq!(detected_flange_share(&c_at.wheels[0], angle), 0.0);
        let (_, c, outcome, target) = track_translated(&s, eta, dy, loads);
        assert_eq!(outcome, Tracked::Shifted);
        let shift = c.y - eta;
        // the onset is resolved to the 0.01 mm of the scan above
        assert!(
            (shift + dy).abs() <= 0.011e-3,
            "shift {shift:e} for a translation {dy:e}"
        );
        let share = detected_flange_share(&c.wheels[0], angle);
        assert!(
            share >= target && share < target + 0.05,
            "{share} vs {target}"
        );
    });
}

/// Warm starts (`FlangeTracking::warm_start`): started at a hint below, at or above the cold
/// search's shift, or at a hint pointing the wrong way (ignored), tracking finds the same
/// crossing to within the bisection tolerance (1 µm) on the translated flange above.
#[test]
fn tracking_warm_start_finds_the_same_shift() {
    big(|| {
        let s = setup();
        let loads = [50e3, 50e3];
        let angle = FlangeTracking::default().flange_angle;
        let eta = (0..1000)
            .map(|i| i as f64 * 0.01e-3)
            .find(|&e| detected_flange_share(&s.detect(&s.wheel, e, loads)[0], angle) > 0.0)
            .expect("flange contact of the left wheel");
        let dy = -0.4e-3;
        let (_, cold, outcome, _) = track_translated(&s, eta, dy, loads);
        assert_eq!(outcome, Tracked::Shifted);
        let shift = cold.y - eta;
        for hint in [0.5 * shift, shift, 1.7 * shift, 6.0 * shift, -shift] {
            let (_, c, outcome, _) = track_translated_from(&s, eta, dy, loads, Some(hint));
            assert_eq!(outcome, Tracked::Shifted, "hint {hint:e}");
            assert!(
                ((c.y - eta) - shift).abs() <= 1e-6,
                "hint {hint:e}: shift {:e} vs {shift:e}",
                c.y - eta
            );
        }
    });
}

/// The other way: a flange translated toward the rail touches at the stored `eta` of a
/// tread-only sample; tracking moves the wheelset away until it no longer does, by no more
/// than the translation.
#[test]
fn tracking_lifts_a_flange_the_sample_did_not_have() {
    big(|| {
        let s = setup();
        let loads = [50e3, 50e3];
        let angle = FlangeTracking::default().flange_angle;
        // the last eta before the left flange carries load
        let eta = (0..200)
            .map(|i| i as f64 * 0.05e-3)
            .take_while(|&e| detected_flange_share(&s.detect(&s.wheel, e, loads)[0], angle) == 0.0)
            .last()
            .unwrap();
        let dy = 0.3e-3;
        let (rec, c, outcome, target) = track_translated(&s, eta, dy, loads);
        assert_eq!(target, 0.0);
        assert!(!rec.contacts().is_empty());
        assert_eq!(outcome, Tracked::Shifted);
        assert_eq!(detected_flange_share(&c.wheels[0], angle), 0.0);
        let shift = c.y - eta;
        assert!(shift < 0.0 && -shift <= dy + 1e-6, "shift {shift:e}");
    });
}

/// On the profile the samples were made on, detection already agrees: tracking keeps the
/// stored eta and returns exactly the untracked contact.
#[test]
fn tracking_keeps_samples_of_the_same_profile() {
    big(|| {
        let s = setup();
        let loads = [50e3, 45e3];
        for i in 0..40 {
            let eta = -8e-3 + i as f64 * 0.4e-3;
            let (_, c, outcome, _) = track_translated(&s, eta, 0.0, loads);
            assert_eq!(outcome, Tracked::Kept, "eta {eta}");
            let plain = s.detect(&s.wheel, eta, loads);
            assert_eq!(c.wheels, plain);
        }
    });
}

/// A seeded xorshift64* generator (deterministic property tests without a dev-dependency).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// A random smooth wheel profile: the S1002 plus up to three smooth bumps (±0.3 mm, 4–15 mm
/// wide) on the same uniform 0.05 mm grid.
fn random_profile(rng: &mut Rng, base: &P) -> Box<P> {
    let k = (rng.next() * 4.0) as usize;
    let bumps: Vec<(f64, f64, f64)> = (0..k)
        .map(|_| {
            (
                rng.range(-0.06, 0.05),
                rng.range(4e-3, 15e-3),
                rng.range(-0.3e-3, 0.3e-3),
            )
        })
        .collect();
    let z: Vec<f64> = base
        .y()
        .iter()
        .zip(base.z())
        .map(|(&y, &z)| {
            z + bumps
                .iter()
                .map(|(c, w, a)| a * math::exp(-((y - c) / w) * ((y - c) / w)))
                .sum::<f64>()
        })
        .collect();
    Box::new(P::from_slices(ProfileKind::Wheel, base.y(), &z).unwrap())
}

/// A random smooth step wear distribution: 1–4 Gaussian bumps (1–12 mm wide) anywhere on the
/// grid (tread, flange, both ends), scaled to a deepest bin of 0.02–0.1 mm.
fn random_wear(rng: &mut Rng, w: &Work) -> Box<[f64; M]> {
    let mut d = Box::new([0.0; M]);
    let k = 1 + (rng.next() * 4.0) as usize;
    for _ in 0..k {
        let (c, s, a) = (
            rng.range(-0.072, 0.062),
            rng.range(1e-3, 12e-3),
            rng.range(0.1, 1.0),
        );
        for (i, v) in d.iter_mut().enumerate() {
            let y = w.bin_centre(i);
            *v += a * math::exp(-0.5 * ((y - c) / s) * ((y - c) / s));
        }
    }
    let top = d.iter().fold(0.0f64, |a, b| a.max(*b));
    let depth = rng.range(0.02e-3, 0.1e-3);
    for v in d.iter_mut() {
        *v *= depth / top;
    }
    d
}

/// `worn_area` as `apply_step` computes it: Σ w_k dy √(1 + z'(y_k)²).
fn bin_area(w: &Work, old: &P, d: &[f64; M]) -> f64 {
    let mut a = 0.0;
    for (k, v) in d.iter().enumerate() {
        if let Some(s) = old.slope(w.bin_centre(k)) {
            a += v * w.grid().1 * math::sqrt(1.0 + s * s);
        }
    }
    a
}

/// Property (seeded, 40 cases of random profiles and wear): the update never adds material —
/// along every old knot's normal the new profile lies no more than 1 µm outside the old one,
/// and between knots the new heights are not below the old ones — it conserves the removed
/// area (the trapezoidal area between the profiles equals `worn_area` within 1 %) and keeps
/// the lateral extent and the grid.
#[test]
fn update_only_removes_material_and_conserves_area() {
    big(|| {
        let s = setup();
        let params = WearStepParams::default();
        let mut w = work();
        let mut rng = Rng(0x5eed_1234_abcd_0001);
        let (mut done, mut folds, mut worst_out, mut worst_area) = (0, 0, 0.0f64, 0.0f64);
        for case in 0..40 {
            let old = random_profile(&mut rng, &s.wheel);
            let d = random_wear(&mut rng, &w);
            let new = match w.update_profile(0, &old, &d, &params) {
                Ok(p) => p,
                Err(WearStepError::Fold { .. }) => {
                    folds += 1;
                    continue;
                }
                Err(e) => panic!("case {case}: {e}"),
            };
            done += 1;
            assert_eq!(new.len(), old.len(), "case {case}");
            assert_eq!(new.y_min().to_bits(), old.y_min().to_bits(), "case {case}");
            assert_eq!(new.y_max().to_bits(), old.y_max().to_bits(), "case {case}");
            // along the old normals: the point 1 µm outside the old profile is outside the
            // new one too (the new profile does not reach beyond it)
            for (&y, &z) in old.y().iter().zip(old.z()) {
                let sl = old.slope(y).unwrap();
                let q = math::sqrt(1.0 + sl * sl);
                let (ny, nz) = (-sl / q, 1.0 / q);
                let (qy, qz) = (y - 1e-6 * ny, z - 1e-6 * nz);
                if let Some(zn) = new.height(qy) {
                    // how far the new profile lies below the probe (outside), vertically
                    worst_out = worst_out.max((qz - zn) * (1.0 / q));
                    assert!(zn >= qz, "case {case}: y = {y} outside by > 1 µm");
                }
            }
            let mut area = 0.0;
            for (i, win) in new.y().windows(2).enumerate() {
                let (ya, yb) = (win[0], win[1]);
                let (za, zb) = (new.z()[i] - old.z()[i], new.z()[i + 1] - old.z()[i + 1]);
                area += 0.5 * (za + zb) * (yb - ya);
                // between knots (the splines' midpoints)
                let ym = 0.5 * (ya + yb);
                let gap = new.height(ym).unwrap() - old.height(ym).unwrap();
                assert!(gap > -1e-9, "case {case}: y = {ym}: {gap:e}");
            }
            let target = bin_area(&w, &old, &d);
            let err = area / target - 1.0;
            worst_area = worst_area.max(err.abs());
            assert!(err.abs() < 0.01, "case {case}: area {area:e} vs {target:e}");
        }
        std::println!(
            "{done} updates, {folds} folds; worst outside {worst_out:e} m, area error {worst_area:e}"
        );
        assert!(done >= 30);
    });
}

/// The lateral extent is kept over repeated steps, also when the wear reaches both ends (a
/// worn end moves inward along its normal; the grid point at the old end takes its height).
#[test]
fn repeated_updates_keep_the_extent() {
    big(|| {
        let s = setup();
        let params = WearStepParams::default();
        let mut w = work();
        let mut d = Box::new([0.0; M]);
        for (i, v) in d.iter_mut().enumerate() {
            let y = w.bin_centre(i);
            // flange back end (slope −33) and field-side end both worn, tread too
            *v = 0.02e-3 * math::exp(-((y + 0.070) / 3e-3) * ((y + 0.070) / 3e-3))
                + 0.02e-3 * math::exp(-((y - 0.060) / 3e-3) * ((y - 0.060) / 3e-3))
                + 0.1e-3 * math::exp(-(y / 8e-3) * (y / 8e-3));
        }
        let old = (*s.wheel).clone();
        let mut p = old.clone();
        for _ in 0..10 {
            p = w.update_profile(0, &p, &d, &params).unwrap();
        }
        assert_eq!(p.len(), old.len());
        assert_eq!(p.y_min().to_bits(), old.y_min().to_bits());
        assert_eq!(p.y_max().to_bits(), old.y_max().to_bits());
        // the ends are worn: inside the old ends
        assert!(p.z()[0] > old.z()[0] && *p.z().last().unwrap() > *old.z().last().unwrap());
    });
}

/// Sd does not rise under flange-face wear (synthetic distribution on the front flank and the
/// flange root, nothing at the tread datum y = 0), step after step.
#[test]
fn flange_wear_never_raises_sd() {
    use crate::gauge::measures::wheel_measures;
    big(|| {
        let s = setup();
        let params = WearStepParams::default();
        let mut w = work();
        let mut d = Box::new([0.0; M]);
        for (i, v) in d.iter_mut().enumerate() {
            let y = w.bin_centre(i);
            *v = 0.1e-3 * math::exp(-((y + 0.036) / 4e-3) * ((y + 0.036) / 4e-3))
                + 0.03e-3 * math::exp(-((y + 0.028) / 3e-3) * ((y + 0.028) / 3e-3));
        }
        let mut p = (*s.wheel).clone();
        let sd = |p: &P| {
            wheel_measures(|y| p.height(y).unwrap_or(f64::NAN), p.y_min(), p.y_max())
                .unwrap()
                .sd
        };
        let mut last = sd(&p);
        for k in 0..8 {
            p = w.update_profile(0, &p, &d, &params).unwrap();
            let now = sd(&p);
            assert!(now <= last + 1e-9, "step {k}: Sd {last} -> {now}");
            last = now;
        }
        assert!(last < sd(&s.wheel) - 0.3e-3, "the flange thinned: {last}");
    });
}

/// Collects what [`accumulate_curve_observed`] reports (diagnostics, observe.rs).
#[derive(Default)]
struct Collect {
    /// Per patch: side, map, hardness, Σ element volume rates per region, the kernel's volume.
    patches: Vec<(Side, WearMap, f64, [f64; 4], f64)>,
    current: Option<(Side, WearMap, f64, [f64; 4])>,
    /// The elements' `k` recovered from their volume: `(region, k)`.
    ks: Vec<(Side, crate::wear::WearRegion, f64, f64)>,
    samples: usize,
    wheelsets: usize,
}

impl crate::wear::ElementSink for Collect {
    fn element(&mut self, e: &crate::wear::ElementWear) {
        let Some((side, map, h, acc)) = self.current.as_mut() else {
            panic!("element outside a patch");
        };
        acc[e.region.index()] += e.volume_rate;
        // volume_rate = k p |w| ΔA / H with |w| = v_s / V (V = 20 m/s in `info`)
        let k = e.volume_rate * *h / (e.pressure * (e.slip_velocity / 20.0) * e.area);
        assert_eq!(e.region, map.region(e.pressure, e.slip_velocity, *h));
        self.ks.push((*side, e.region, k, map.k[e.region.index()]));
    }
}

impl PatchSink for Collect {
    fn sample(&mut self, _: Location, _: [&WheelRecord; 2], distance: f64) {
        assert_eq!(distance, 2.89);
        self.samples += 1;
    }
    fn begin_patch(&mut self, p: &PatchStart) {
        assert!(self.current.is_none());
        self.current = Some((p.side, p.map, p.hardness, [0.0; 4]));
    }
    fn end_patch(&mut self, d: &PatchDone) {
        let (side, map, h, acc) = self.current.take().unwrap();
        self.patches.push((side, map, h, acc, d.volume_rate));
    }
    fn wheelset<const M2: usize>(
        &mut self,
        _: usize,
        _: usize,
        _: &[WearDistribution<M2>; 2],
        _: f64,
    ) {
        self.wheelsets += 1;
    }
}

/// The observed step is the step, bit for bit; the wear split by map region reproduces every
/// patch's wear (1e-12) and its shares sum to 1; the man-made-lubricated side's elements wear
/// with the lubricated map's `k`, the dry side's with the dry map's.
#[test]
fn observed_step_splits_the_wear_by_region_without_changing_it() {
    big(|| {
        let s = setup();
        let creep = |p: &ContactPoint| {
            if p.angle > 0.5 {
                [1e-3, 2e-2, 1.0]
            } else {
                [1e-3, 1e-3, 0.1]
            }
        };
        let recs = records(&s, &[7.5e-3, 8e-3, 8.5e-3, 0.0], [60e3, 40e3], &creep);
        let mut inf = info(1.0, Lubrication::Dry);
        inf.key.lubrication = [Lubrication::ManMade, Lubrication::Dry];
        let c = SliceSamples {
            info: inf,
            wheels: 2,
            records: &recs,
        };
        let params = WearStepParams::default();
        let profiles = [(*s.wheel).clone(), (*s.wheel).clone()];
        let rig = s.rig();
        let mut plain = work();
        accumulate_curve(&profiles, &[0, 1], 0, &c, 1.0, &rig, &params, &mut plain).unwrap();
        let mut observed = work();
        let mut sink = Collect::default();
        accumulate_curve_observed(
            &profiles,
            &[0, 1],
            0,
            &c,
            1.0,
            &rig,
            &params,
            &mut observed,
            &mut sink,
        )
        .unwrap();
        for p in 0..2 {
            let (a, b) = (rate_of(&plain, p), rate_of(&observed, p));
            assert!(a
                .iter()
                .zip(b.iter())
                .all(|(x, y)| x.to_bits() == y.to_bits()));
            assert_eq!(
                plain.volume_rate(p).unwrap().to_bits(),
                observed.volume_rate(p).unwrap().to_bits()
            );
        }
        assert_eq!(sink.samples, 4);
        assert_eq!(sink.wheelsets, 1);
        assert_eq!(sink.patches.len() as u32, observed.patches);
        let mut seizure_or_severe = 0;
        for (side, map, _, acc, total) in &sink.patches {
            let split: f64 = acc.iter().sum();
            assert!(
                (split - total).abs() <= 1e-12 * total.abs(),
                "{split} vs {total}"
            );
            if *total > 0.0 {
                let shares: f64 = acc.iter().map(|v| v / split).sum();
                assert!((shares - 1.0).abs() < 1e-12);
            }
            let want = match side {
                Side::Left => WearMap::jendel(Lubrication::ManMade),
                Side::Right => WearMap::jendel(Lubrication::Dry),
            };
            assert_eq!(*map, want);
            seizure_or_severe += usize::from(acc[0] > 0.0 || acc[2] > 0.0);
        }
        assert!(seizure_or_severe > 0);
        let lubricated = WearMap::jendel(Lubrication::ManMade);
        let (mut left, mut right) = (0, 0);
        for (side, region, k, k_map) in &sink.ks {
            assert!(
                (k / k_map - 1.0).abs() < 1e-9,
                "{side:?} {region:?} {k} {k_map}"
            );
            match side {
                Side::Left => {
                    left += 1;
                    assert_eq!(*k_map, lubricated.k[region.index()]);
                }
                Side::Right => {
                    right += 1;
                    assert_eq!(*k_map, WearMap::DRY.k[region.index()]);
                }
            }
        }
        assert!(left > 0 && right > 0);
    });
}
