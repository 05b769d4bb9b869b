//! The fuzz harnesses (issue 14 §2): one `pub fn NAME(data: &[u8])` per decoder, called by the
//! cargo-fuzz targets of `tests/fuzz` (nightly, libFuzzer) and by the stable corpus replay
//! `cargo test -p wearcore-tests --test suite fuzz_corpus::` (docs/ci.md, "Fuzzing").
//!
//! A harness feeds the bytes to one decoder and **panics if an invariant fails**: an error is
//! always fine (its `Display` is formatted, so a panicking message is caught too), but a value
//! that decodes must be usable — a parsed table's every record is readable and finite, a
//! restored estimator state re-saves to the same bytes and `restore` agrees with `restore_into`,
//! a built profile has a finite spline, a loaded simulation set has cases whose keys a table
//! can store, and so on. A panic inside a decoder is a finding as well.
//!
//! The binary formats carry CRCs that a random mutation almost never keeps right, so the
//! table and state harnesses decode the input as given (CRC errors) **and** a copy whose
//! CRCs (and the table's payload length) are repaired ([`repair_lut`], [`repair_state`]), so
//! that mutations reach the payload checks.

use std::path::Path;

use wearcore::capacity::{HostProfile, OnboardEstimator, OnboardEstimatorWork, ONBOARD_WEAR_GRID};
use wearcore::onboard::estimator::{
    validate_record, Estimator, EstimatorError, EstimatorParams, EstimatorWork, Event,
};
use wearcore::onboard::state;
use wearcore::profile::{Profile, ProfileKind};
use wearcore::table::format::{self, crc32, limits, Table, PREAMBLE_LEN};
use wearcore::table::records::{CurveSamples, TypeCurveKey, WheelRecord, MAX_RECORD_CONTACTS};
use wearcore_host::formats::{self, ProfileKind as FileKind};
use wearcore_host::record::mapping::ColumnMapping;
use wearcore_host::record::{SampleRecord, WHEEL_NAMES};
use wearcore_host::setup::{self, LoadOptions};
use wearcore_host::sim::vehicle::VehicleParams;
use wearcore_host::simset::SimSet;
use wearcore_host::wearloop::usage;

#[allow(dead_code)]
#[path = "../../core/firmware/src/expected.rs"]
mod fw_expected;
#[allow(dead_code)]
#[path = "../../core/firmware/src/replay.rs"]
mod fw_replay;

/// A harness: feeds `data` to one decoder, panics if an invariant fails.
pub type Harness = fn(&[u8]);

/// Every fuzz target: its name (= `tests/fuzz/fuzz_targets/NAME.rs` and the corpus folders
/// `tests/fuzz/corpus/NAME/`, `tests/fuzz/regressions/NAME/`) and its harness.
pub const TARGETS: &[(&str, Harness)] = &[
    ("lut", lut),
    ("state", state),
    ("records", records),
    ("profile_points", profile_points),
    ("profile_simpack", profile_simpack),
    ("profile_miniprof", profile_miniprof),
    ("profile_plain", profile_plain),
    ("simset", simset),
    ("vehicle", vehicle),
    ("mbs_csv", mbs_csv),
    ("mapping", mapping),
    ("usage", usage),
];

/// The harness named `name`.
pub fn harness(name: &str) -> Option<Harness> {
    TARGETS.iter().find(|(n, _)| *n == name).map(|(_, h)| *h)
}

/// The onboard table the state and records harnesses restore on (`fixtures/onboard/onboard.lut`).
pub const ONBOARD_LUT: &[u8] = fw_replay::TABLE;
/// The onboard state slot (`fixtures/onboard/onboard.state`).
pub const ONBOARD_STATE: &[u8] = fw_replay::INITIAL_STATE;

/// The onboard configuration's parameters (`core/firmware/src/expected.rs`).
pub fn onboard_params() -> EstimatorParams {
    fw_expected::params()
}

fn text(data: &[u8]) -> String {
    String::from_utf8_lossy(data).into_owned()
}

fn finite(what: &str, v: f64) {
    assert!(v.is_finite(), "{what} is not finite: {v}");
}

// ---------------------------------------------------------------------------------------------
// Look-up table

/// `Table::parse` of the bytes as given and of a copy with repaired CRCs and payload length.
pub fn lut(data: &[u8]) {
    check_lut(data);
    if let Some(fixed) = repair_lut(data) {
        if fixed != data {
            check_lut(&fixed);
        }
    }
}

fn check_lut(bytes: &[u8]) {
    let t = match Table::parse(bytes) {
        Ok(t) => t,
        Err(e) => {
            let _ = e.to_string();
            return;
        }
    };
    check_table(&t, bytes.len());
}

/// The invariants of a parsed table: every curve, record and rail point is readable and
/// finite, every key is found at its own index, every rail builds a profile or says why not.
pub fn check_table(t: &Table<'_>, len: usize) {
    assert_eq!(t.len(), len, "table length");
    assert!(t.curves() >= 1 && t.curves() <= limits::MAX_CURVES);
    assert!(t.wheels() >= 1 && t.wheels() <= limits::MAX_WHEELS);
    assert!(t.rails() >= 1 && t.rails() <= limits::MAX_RAILS);
    assert!(t.wheelset().is_valid() && t.track().is_valid());
    for i in 0..t.rails() {
        let pts = t.rail_points(i).expect("rail points of a parsed table");
        let mut n = 0usize;
        for (y, z) in pts {
            assert!(y.is_finite() && z.is_finite(), "rail {i}: point ({y}, {z})");
            n += 1;
        }
        assert!(n >= 1, "rail {i} has no points");
        match t.rail::<{ wearcore::capacity::HOST_POINTS }>(i) {
            Ok(p) => check_profile(&p),
            Err(e) => {
                let _ = e.to_string();
            }
        }
    }
    assert!(t.curve_info(t.curves()).is_none() && t.curve(t.curves()).is_none());
    for i in 0..t.curves() {
        let info = t.curve_info(i).expect("curve info of a parsed table");
        check_key(&info.key, t.rails());
        finite("curve weight", info.weight);
        finite("sample spacing", info.sample_spacing);
        assert!(info.sample_spacing > 0.0);
        assert_eq!(
            t.find(&info.key),
            Some(i),
            "curve {i} is not found by its key"
        );
        let view = t.curve(i).expect("curve view of a parsed table");
        assert_eq!(view.info(), info);
        assert_eq!(view.wheels(), t.wheels());
        assert!(view.samples() >= 1);
        for s in 0..view.samples() {
            for w in 0..view.wheels() {
                let r = view
                    .record(w, s)
                    .unwrap_or_else(|| panic!("curve {i}: record {s}/{w} unreadable"));
                check_record(&r);
            }
        }
        assert!(view.record(view.wheels(), 0).is_none());
        assert!(view.record(0, view.samples()).is_none());
    }
}

fn check_key(k: &TypeCurveKey, rails: usize) {
    for (what, v) in [
        ("curvature", k.curvature),
        ("speed", k.speed),
        ("cant", k.cant),
        ("friction", k.friction),
        ("braking", k.braking),
    ] {
        finite(what, v);
    }
    assert!(
        k.curvature.abs() <= limits::CURVATURE,
        "curvature {}",
        k.curvature
    );
    assert!(
        k.speed > 0.0 && k.speed <= limits::SPEED,
        "speed {}",
        k.speed
    );
    assert!(k.cant.abs() <= limits::CANT, "cant {}", k.cant);
    assert!(k.friction > 0.0 && k.friction <= limits::FRICTION);
    assert!(k.braking >= 0.0 && k.braking <= limits::BRAKING);
    assert!(
        k.rail.iter().all(|&r| usize::from(r) < rails),
        "rail indices {:?} of {rails}",
        k.rail
    );
}

fn check_record(r: &WheelRecord) {
    finite("eta", r.eta);
    finite("yaw", r.yaw);
    assert!(r.n as usize <= MAX_RECORD_CONTACTS, "contact count {}", r.n);
    assert_eq!(r.contacts().len(), r.n as usize);
    for c in r.contacts() {
        for v in [c.normal_force, c.y_wheel, c.angle]
            .into_iter()
            .chain(c.creepage)
        {
            finite("contact value", v);
        }
    }
}

/// A copy of a table with its CRCs repaired: if the postcard header decodes, its payload length
/// becomes the number of bytes after it and its payload CRC theirs (the header is re-encoded,
/// its length field follows); then the header CRC is recomputed over the header the length
/// field names. `None` if the input is shorter than the preamble or its header.
pub fn repair_lut(data: &[u8]) -> Option<Vec<u8>> {
    let hl = u16::from_le_bytes([*data.get(10)?, *data.get(11)?]) as usize;
    let hend = PREAMBLE_LEN + hl;
    let header = data.get(PREAMBLE_LEN..hend)?;
    let mut out = match LutHeader::decode(header) {
        Some(mut h) => {
            let payload = data.get(hend..)?;
            h.payload_len = payload.len() as u32;
            h.payload_crc = crc32(payload);
            let enc = h.encode();
            let mut out = data.get(..PREAMBLE_LEN)?.to_vec();
            out[10..12].copy_from_slice(&(enc.len() as u16).to_le_bytes());
            out.extend_from_slice(&enc);
            out.extend_from_slice(payload);
            out
        }
        None => data.to_vec(),
    };
    let hl = u16::from_le_bytes([out[10], out[11]]) as usize;
    let c = crc32(out.get(PREAMBLE_LEN..PREAMBLE_LEN + hl)?);
    out[12..16].copy_from_slice(&c.to_le_bytes());
    Some(out)
}

/// The postcard header of a table (the private `HeaderBody` of `wearcore::table::format`:
/// varint enums and integers, one raw byte, the payload CRC as four raw bytes), decoded and
/// encoded here so that the fuzz harness can repair it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LutHeader {
    units: u32,
    quantisation: u32,
    contacts: u8,
    wheels: u32,
    rails: u32,
    curves: u32,
    record_size: u32,
    payload_len: u32,
    payload_crc: u32,
}

impl LutHeader {
    fn decode(b: &[u8]) -> Option<Self> {
        fn varint(b: &[u8], at: &mut usize, max: usize) -> Option<u32> {
            let mut v: u64 = 0;
            for k in 0..max {
                let byte = *b.get(*at)?;
                *at += 1;
                v |= u64::from(byte & 0x7f) << (7 * k);
                if byte & 0x80 == 0 {
                    return u32::try_from(v).ok();
                }
            }
            None
        }
        let mut at = 0usize;
        let mut var = |max: usize| varint(b, &mut at, max);
        let units = var(5)?;
        let quantisation = var(5)?;
        let contacts = *b.get(at)?;
        at += 1;
        let mut var = |max: usize| varint(b, &mut at, max);
        let wheels = var(3)?;
        let rails = var(3)?;
        let curves = var(5)?;
        let record_size = var(5)?;
        let payload_len = var(5)?;
        let crc_at = at;
        let crc = b.get(crc_at..crc_at + 4)?;
        if crc_at + 4 != b.len() {
            return None;
        }
        Some(Self {
            units,
            quantisation,
            contacts,
            wheels,
            rails,
            curves,
            record_size,
            payload_len,
            payload_crc: u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]),
        })
    }

    fn encode(&self) -> Vec<u8> {
        fn var(out: &mut Vec<u8>, mut v: u32) {
            loop {
                let byte = (v & 0x7f) as u8;
                v >>= 7;
                if v == 0 {
                    out.push(byte);
                    return;
                }
                out.push(byte | 0x80);
            }
        }
        let mut out = Vec::new();
        var(&mut out, self.units);
        var(&mut out, self.quantisation);
        out.push(self.contacts);
        for v in [
            self.wheels,
            self.rails,
            self.curves,
            self.record_size,
            self.payload_len,
        ] {
            var(&mut out, v);
        }
        out.extend_from_slice(&self.payload_crc.to_le_bytes());
        out
    }
}

// ---------------------------------------------------------------------------------------------
// Saved estimator state

/// A copy of a state slot with its CRC repaired: a payload length beyond the slot becomes the
/// bytes available, then the CRC over the header fields and the payload is recomputed. Inputs
/// shorter than a slot header are returned unchanged.
pub fn repair_state(data: &[u8]) -> Vec<u8> {
    let mut out = data.to_vec();
    if out.len() < state::HEADER_LEN {
        return out;
    }
    let avail = out.len() - state::HEADER_LEN;
    let declared = u32::from_le_bytes([out[12], out[13], out[14], out[15]]) as usize;
    let n = declared.min(avail);
    out[12..16].copy_from_slice(&(n as u32).to_le_bytes());
    let mut covered = out[..16].to_vec();
    covered.extend_from_slice(&out[state::HEADER_LEN..state::HEADER_LEN + n]);
    let c = crc32(&covered);
    out[16..20].copy_from_slice(&c.to_le_bytes());
    out
}

/// The saved estimator state: the bytes as slot A (B blank) restored on the onboard table,
/// as given and with the CRC repaired.
pub fn state(data: &[u8]) {
    check_state(data);
    let fixed = repair_state(data);
    if fixed != data {
        check_state(&fixed);
    }
}

fn onboard_work() -> Box<OnboardEstimatorWork> {
    Box::new(EstimatorWork::empty())
}

/// `Estimator::restore` and `Estimator::restore_into` of `slot` must agree (documented: same
/// slot choice, errors and estimator, bit for bit), and a restored state must re-save to the
/// record it was restored from.
fn check_state(slot: &[u8]) {
    let params = onboard_params();
    let r1 = OnboardEstimator::restore(ONBOARD_LUT, slot, &[], params);
    let mut est: Box<OnboardEstimator<'static>> = Box::new(Estimator::empty());
    let mut work = onboard_work();
    let r2 = est.restore_into(ONBOARD_LUT, slot, &[], params, &mut work);
    match (r1, r2) {
        (Ok((e1, s1)), Ok(s2)) => {
            assert_eq!(s1, s2, "restore and restore_into: sequence numbers");
            let a = saved(&e1, s1);
            let b = saved(&est, s2);
            assert!(a == b, "restore and restore_into: different states");
            let (h, _) = state::inspect(slot).expect("a restored slot inspects");
            let record = &slot[..state::HEADER_LEN + h.len];
            assert!(
                a == record,
                "a restored state does not re-save to its record ({} vs {} bytes)",
                a.len(),
                record.len()
            );
            check_estimator(&e1);
        }
        (Err(a), Err(b)) => {
            assert_eq!(a, b, "restore and restore_into: different errors");
            let _ = a.to_string();
        }
        (a, b) => panic!(
            "restore and restore_into disagree: {:?} vs {:?}",
            a.map(|(_, s)| s),
            b
        ),
    }
}

fn saved(e: &OnboardEstimator<'_>, seq: u32) -> Vec<u8> {
    let mut buf = vec![0u8; 16 * 1024];
    let n = e.save(seq, &mut buf).expect("a restored state saves");
    buf.truncate(n);
    buf
}

fn check_estimator(e: &OnboardEstimator<'_>) {
    check_profile(e.profile());
    finite("distance", e.distance());
    finite("distance since the last step", e.distance_since_step());
    finite("max wear", e.max_wear());
    assert!(e.distance() >= 0.0 && e.max_wear() >= 0.0);
    if let Some(l) = e.predicted_step() {
        finite("predicted step", l);
    }
    for i in 0..e.table().curves() {
        let (p, c) = (e.pending_distance(i), e.curve_distance(i));
        let (p, c) = (p.expect("pending distance"), c.expect("curve distance"));
        assert!(p.is_finite() && p >= 0.0 && c.is_finite() && c >= 0.0);
    }
}

// ---------------------------------------------------------------------------------------------
// Estimator records

/// Records the estimator harness pushes at most.
pub const MAX_PUSHED: usize = 24;
/// Wear steps after which the records harness stops pushing (a step of the onboard
/// configuration costs tens of milliseconds in a fuzzing build).
pub const MAX_STEPS: usize = 1;

/// The onboard estimator restored from `onboard.state` and primed (its predicted step length
/// computed by one accepted record), saved: the records harness starts from it so that every
/// run does not pay the first prediction.
fn primed_state() -> &'static [u8] {
    static PRIMED: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    PRIMED.get_or_init(|| {
        let (mut e, seq) =
            OnboardEstimator::restore(ONBOARD_LUT, ONBOARD_STATE, &[], onboard_params())
                .expect("fixtures/onboard/onboard.state restores");
        let mut work = onboard_work();
        work.init_grid(&ONBOARD_WEAR_GRID).expect("wear grid");
        let line = "100.0,33.3,0.0025,0.1,1";
        let rec = fw_replay::parse_line(line, 2).expect("a good record");
        e.push(&rec, &mut work).expect("the priming record");
        saved(&e, seq)
    })
}

/// Usage records as the firmware parses them (`core/firmware/src/replay.rs`, header line
/// required), the first [`MAX_PUSHED`] (up to the [`MAX_STEPS`]th wear step) pushed into the onboard estimator; each push must do
/// exactly what its event says (and nothing on error), the estimator must stay finite and
/// re-save.
pub fn records(data: &[u8]) {
    let csv = text(data);
    let mut e: Box<OnboardEstimator<'static>> = Box::new(Estimator::empty());
    let mut work = onboard_work();
    work.init_grid(&ONBOARD_WEAR_GRID).expect("wear grid");
    e.restore_into(
        ONBOARD_LUT,
        primed_state(),
        &[],
        onboard_params(),
        &mut work,
    )
    .expect("the primed state restores");
    let (mut pushed, mut steps) = (0usize, 0usize);
    for r in fw_replay::records(&csv) {
        let Ok(rec) = r else { continue };
        if pushed == MAX_PUSHED || steps == MAX_STEPS {
            break;
        }
        pushed += 1;
        let _ = validate_record(&rec);
        let before = (e.records(), e.rejected(), e.steps(), e.distance());
        let digest = e.profile_digest();
        match e.push(&rec, &mut work) {
            Ok(Event::Rejected(why)) => {
                let _ = why.to_string();
                assert_eq!(e.rejected(), before.1 + 1);
                assert_eq!((e.records(), e.steps()), (before.0, before.2));
            }
            Ok(Event::Accumulated { curve }) => {
                assert!(curve < e.table().curves());
                assert_eq!((e.records(), e.steps()), (before.0 + 1, before.2));
            }
            Ok(Event::WearStep { report }) => {
                assert_eq!((e.records(), e.steps()), (before.0 + 1, before.2 + 1));
                finite("step distance", report.distance);
                finite("step depth", report.max_depth);
                steps += 1;
            }
            Err(err) => {
                let _ = err.to_string();
                assert_eq!(
                    (e.records(), e.rejected(), e.steps(), e.distance()),
                    before,
                    "a failed push changed the estimator ({err:?})"
                );
                assert_eq!(e.profile_digest(), digest);
            }
        }
        check_estimator(&e);
    }
    let a = saved(&e, 1);
    let mut e2: Box<OnboardEstimator<'static>> = Box::new(Estimator::empty());
    e2.restore_into(ONBOARD_LUT, &a, &[], onboard_params(), &mut work)
        .unwrap_or_else(|err: EstimatorError| panic!("a saved state does not restore: {err:?}"));
    assert!(saved(&e2, 1) == a, "save → restore → save differs");
}

// ---------------------------------------------------------------------------------------------
// Profiles

/// The invariants of a built profile: at least 2 points, strictly increasing finite knots,
/// finite second derivatives, and finite values, slopes and curvatures at every knot and in the
/// middle of every interval.
pub fn check_profile<const N: usize>(p: &Profile<N>) {
    let (y, z, m) = (p.y(), p.z(), p.second_derivatives());
    assert!(y.len() >= 2 && y.len() == z.len() && y.len() == m.len());
    for i in 0..y.len() {
        assert!(y[i].is_finite() && z[i].is_finite(), "knot {i}");
        assert!(m[i].is_finite(), "second derivative {i} = {}", m[i]);
        if i > 0 {
            assert!(y[i] > y[i - 1], "knots not increasing at {i}");
        }
    }
    assert!(p.y_min() == y[0] && p.y_max() == y[y.len() - 1]);
    let mid = y.windows(2).map(|w| w[0] + 0.5 * (w[1] - w[0]));
    for q in y.iter().copied().chain(mid) {
        let v = p
            .eval(q)
            .unwrap_or_else(|| panic!("no value at y = {q} inside the profile"));
        assert!(
            v.value.is_finite() && v.slope.is_finite() && v.second.is_finite(),
            "spline at y = {q}: {v:?}"
        );
    }
}

/// `Profile::from_points` of the bytes read as `(y, z)` pairs of little-endian f64 (16 bytes a
/// point, after one byte whose lowest bit selects wheel or rail); a built profile must satisfy
/// [`check_profile`] and equal the one of `Profile::from_slices`.
pub fn profile_points(data: &[u8]) {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let kind = if sel & 1 == 0 {
        ProfileKind::Wheel
    } else {
        ProfileKind::Rail
    };
    let f = |b: &[u8]| f64::from_le_bytes(b.try_into().unwrap_or([0; 8]));
    let pts: Vec<(f64, f64)> = rest
        .chunks_exact(16)
        .map(|c| (f(&c[..8]), f(&c[8..])))
        .collect();
    let r = HostProfile::from_points(kind, &pts);
    let (y, z): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
    let r2 = HostProfile::from_slices(kind, &y, &z);
    match (&r, &r2) {
        (Ok(p), Ok(q)) => {
            check_profile(p);
            let bits = |s: &[f64]| s.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert!(
                bits(p.y()) == bits(q.y())
                    && bits(p.z()) == bits(q.z())
                    && bits(p.second_derivatives()) == bits(q.second_derivatives()),
                "from_points and from_slices differ"
            );
        }
        (Err(a), Err(b)) => {
            assert_eq!(a, b, "from_points and from_slices: different errors");
            let _ = a.to_string();
        }
        _ => panic!("from_points and from_slices disagree: {r:?} vs {r2:?}"),
    }
}

/// One profile file through the CLI's whole loading path: the reader chosen by `name`'s
/// extension, the functional section, the core profile, the default smoothing and (wheels,
/// unless `keep_knots`) the resampling.
fn load_file(name: &str, data: &[u8], keep_knots: bool) {
    let path = Path::new(name);
    let d = match formats::parse_profile_bytes(path, data, None) {
        Ok(d) => d,
        Err(e) => {
            let _ = e.to_string();
            return;
        }
    };
    assert!(d.points_mm.len() >= formats::MIN_POINTS);
    for p in &d.points_mm {
        assert!(p[0].is_finite() && p[1].is_finite(), "point {p:?}");
    }
    let ext_kind = match path.extension().and_then(|e| e.to_str()) {
        Some("prw" | "whl") => Some(FileKind::Wheel),
        Some("prr" | "ban") => Some(FileKind::Rail),
        _ => None,
    };
    if let Some(k) = ext_kind {
        assert_eq!(d.kind, k, "{name}: the kind contradicts the extension");
    }
    let kind = d.kind;
    let opts = LoadOptions {
        smooth_mm: None,
        keep_knots,
    };
    match setup::load_data(d, name, &opts) {
        Ok(l) => {
            assert!(l.section_mm.len() >= formats::MIN_POINTS);
            assert!(l.section_mm.windows(2).all(|w| w[1][0] > w[0][0]));
            assert_eq!(l.profile.kind(), setup::core_kind(kind));
            check_profile(&*l.profile);
        }
        Err(e) => {
            let _ = format!("{e:#}");
        }
    }
}

/// The SIMPACK reader (`.prw` wheel and `.prr` rail) and the loading path.
pub fn profile_simpack(data: &[u8]) {
    load_file("fuzz.prw", data, false);
    load_file("fuzz.prw", data, true);
    load_file("fuzz.prr", data, false);
}

/// The MiniProf reader (`.whl` wheel and `.ban` rail, DOS and Windows) and the loading path.
pub fn profile_miniprof(data: &[u8]) {
    load_file("fuzz.whl", data, false);
    load_file("fuzz.whl", data, true);
    load_file("fuzz.ban", data, false);
}

/// A `.txt` profile: content sniffing (SIMPACK, MiniProf or plain two-column) and the loading
/// path, wheels with and without `--keep-knots`.
pub fn profile_plain(data: &[u8]) {
    load_file("fuzz.txt", data, false);
    load_file("fuzz.txt", data, true);
}

// ---------------------------------------------------------------------------------------------
// Simulation set, vehicle

/// `SimSet::from_toml_str`: a set that loads has cases whose weights are positive and sum to 1
/// and whose keys a look-up table can store (`wearcore::table::format::limits`), all distinct.
pub fn simset(data: &[u8]) {
    let set = match SimSet::from_toml_str(&text(data), "fuzz.toml") {
        Ok(s) => s,
        Err(e) => {
            let _ = format!("{e:#}");
            return;
        }
    };
    finite("target distance", set.target_distance);
    assert!(set.target_distance > 0.0);
    if let Some(l) = set.sample_length {
        assert!(l.is_finite() && l > 0.0, "sample length {l}");
    }
    let cases = set.cases();
    assert!(!cases.is_empty(), "a loaded set without cases");
    let sum: f64 = cases.iter().map(|c| c.weight).sum();
    assert!((sum - 1.0).abs() <= 1e-9, "case weights sum to {sum}");
    for (i, c) in cases.iter().enumerate() {
        assert!(
            c.weight.is_finite() && c.weight >= 0.0,
            "weight {}",
            c.weight
        );
        check_key(&c.key, set.rails.len());
        for d in &cases[..i] {
            assert!(
                format::key_order(&d.key, &c.key) != std::cmp::Ordering::Equal,
                "cases '{}' and '{}' have the same key",
                d.name,
                c.name
            );
        }
    }
}

/// `VehicleParams::from_toml_str`: a vehicle that loads validates again and has a finite,
/// positive mass.
pub fn vehicle(data: &[u8]) {
    match VehicleParams::from_toml_str(&text(data), "fuzz.toml") {
        Ok(v) => {
            v.validate().expect("a loaded vehicle validates");
            let m = v.total_mass();
            assert!(m.is_finite() && m > 0.0, "total mass {m}");
        }
        Err(e) => {
            let _ = format!("{e:#}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// MBS CSV, column mapping, usage log

fn check_samples(recs: &[SampleRecord]) {
    for r in recs {
        assert!(WHEEL_NAMES.contains(&r.wheel), "wheel {}", r.wheel);
        for (what, v) in [
            ("distance", r.distance),
            ("eta", r.eta),
            ("normal force", r.result.normal),
            ("y_wheel", r.result.y_wheel),
            ("angle", r.result.angle),
        ] {
            finite(what, v);
        }
        for v in r.result.creep {
            finite("creepage", v);
        }
    }
}

/// The MBS output CSV in wearcore's own schema (identity column mapping).
pub fn mbs_csv(data: &[u8]) {
    match ColumnMapping::identity().read_str(&text(data), "fuzz.csv", "fuzz", 10.0, 2.9) {
        Ok(recs) => check_samples(&recs),
        Err(e) => {
            let _ = format!("{e:#}");
        }
    }
}

/// A column mapping (TOML, up to the first NUL byte) and, if it validates, an MBS CSV read
/// with it (the bytes after the NUL).
pub fn mapping(data: &[u8]) {
    let (toml, csv) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    let m = match ColumnMapping::from_toml_str(&text(toml), "fuzz-mapping.toml") {
        Ok(m) => m,
        Err(e) => {
            let _ = format!("{e:#}");
            return;
        }
    };
    match m.read_str(&text(csv), "fuzz.csv", "fuzz", 10.0, 2.9) {
        Ok(recs) => check_samples(&recs),
        Err(e) => {
            let _ = format!("{e:#}");
        }
    }
}

/// The usage log of `run --usage` (`wearloop::usage::parse_usage`): at most one record per line
/// after the header; every record is validated by the estimator's record check.
pub fn usage(data: &[u8]) {
    let t = text(data);
    match usage::parse_usage(&t, Path::new("fuzz-usage.csv")) {
        Ok(recs) => {
            assert!(recs.len() <= t.lines().count().saturating_sub(1));
            for r in &recs {
                if validate_record(r).is_ok() {
                    assert!(r.distance.is_finite() && r.speed.is_finite());
                    finite("braking (or 0)", r.braking_or_zero());
                }
            }
        }
        Err(e) => {
            let _ = format!("{e:#}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lut_header_round_trip_and_repair() {
        let t = Table::parse(ONBOARD_LUT).unwrap();
        let hl = t.header_len();
        let h = LutHeader::decode(&ONBOARD_LUT[PREAMBLE_LEN..PREAMBLE_LEN + hl]).unwrap();
        assert_eq!(h.payload_crc, t.payload_crc());
        assert_eq!(h.payload_len as usize, t.payload_len());
        assert_eq!(h.encode(), ONBOARD_LUT[PREAMBLE_LEN..PREAMBLE_LEN + hl]);
        assert_eq!(repair_lut(ONBOARD_LUT).unwrap(), ONBOARD_LUT);
        // A payload byte changed: the CRC error becomes a value error or a parse.
        let mut b = ONBOARD_LUT.to_vec();
        let k = b.len() - 3;
        b[k] ^= 0x40;
        assert!(matches!(
            Table::parse(&b),
            Err(format::LutError::PayloadCrc { .. })
        ));
        let fixed = repair_lut(&b).unwrap();
        assert!(!matches!(
            Table::parse(&fixed),
            Err(format::LutError::PayloadCrc { .. } | format::LutError::HeaderCrc { .. })
        ));
        // Bytes cut off the end: the payload length follows.
        let cut = repair_lut(&ONBOARD_LUT[..ONBOARD_LUT.len() - 84]).unwrap();
        let e = Table::parse(&cut).unwrap_err();
        assert!(
            !matches!(
                e,
                format::LutError::PayloadCrc { .. }
                    | format::LutError::HeaderCrc { .. }
                    | format::LutError::Truncated { .. }
            ),
            "{e:?}"
        );
    }

    #[test]
    fn state_repair_fixes_the_crc_only() {
        assert_eq!(repair_state(ONBOARD_STATE), ONBOARD_STATE);
        let mut b = ONBOARD_STATE.to_vec();
        b[40] ^= 1;
        assert_eq!(state::inspect(&b).unwrap_err(), state::SlotFault::BadCrc);
        assert!(state::inspect(&repair_state(&b)).is_ok());
    }
}
