//! `wearcore-cli sensors` (issue 17 §2, docs/cli.md): the documented command that wrote
//! fixtures/onboard/sensors.wcsl (the firmware's sensor log) reproduces it byte for byte, and
//! `sensors derive` of it gives the front end's records exactly (CSV round trip).

use crate::support::{fixture_path, run, scratch};
use wearcore::onboard::sensors::{FrontEnd, SensorParams};
use wearcore_host::sim::sensorlog::{parse_raw, roll_coefficient};
use wearcore_host::sim::vehicle::VehicleParams;
use wearcore_host::wearloop::usage::read_usage;

fn s(p: &std::path::Path) -> String {
    p.display().to_string()
}

#[test]
fn sensors_simulate_reproduces_the_firmware_log_and_derive_its_records() {
    let set = fixture_path("simsets/short.toml");
    let log = scratch("sensors_cli", "short.wcsl");
    let truth = scratch("sensors_cli", "truth.csv");
    let o = run(&[
        "sensors",
        "simulate",
        &s(&set),
        "--format",
        "raw",
        "--rate",
        "50",
        "--lead-in",
        "200",
        "--seed",
        "17",
        "--out",
        &s(&log),
        "--truth",
        &s(&truth),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fixture = fixture_path("onboard/sensors.wcsl");
    assert!(
        std::fs::read(&log).unwrap() == std::fs::read(&fixture).unwrap(),
        "fixtures/onboard/sensors.wcsl differs from the command's output (fixtures/onboard/README.md)"
    );
    let truth = read_usage(&truth).unwrap();
    let vehicle = fixture_path("vehicles/coach.toml");
    let derived = scratch("sensors_cli", "derived.csv");
    let o = run(&[
        "sensors",
        "derive",
        &s(&fixture),
        "--vehicle",
        &s(&vehicle),
        "--out",
        &s(&derived),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let got = read_usage(&derived).unwrap();
    // The same records straight from the front end.
    let (scales, samples) = parse_raw(&std::fs::read(&fixture).unwrap()).unwrap();
    let p = SensorParams {
        sample_rate: scales.sample_rate,
        record_length: 10.0,
        roll_coefficient: roll_coefficient(&VehicleParams::read(&vehicle).unwrap()),
        ..SensorParams::default()
    };
    let mut fe = FrontEnd::new(&p).unwrap();
    let mut want: Vec<_> = samples.iter().filter_map(|x| fe.push(x).unwrap()).collect();
    want.extend(fe.flush());
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(format!("{g:?}"), format!("{w:?}"));
    }
    // `--passes 140`: the same records, each distance × 140, = fixtures/onboard/long.csv (the
    // long-run replay of the accuracy measurement, fixtures/onboard/README.md).
    let long = scratch("sensors_cli", "long.csv");
    let o = run(&[
        "sensors",
        "derive",
        &s(&fixture),
        "--vehicle",
        &s(&vehicle),
        "--passes",
        "140",
        "--out",
        &s(&long),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        std::fs::read(&long).unwrap() == std::fs::read(fixture_path("onboard/long.csv")).unwrap(),
        "fixtures/onboard/long.csv differs from the command's output (fixtures/onboard/README.md)"
    );
    let passes = read_usage(&long).unwrap();
    assert_eq!(passes.len(), want.len());
    for (g, w) in passes.iter().zip(&want) {
        assert_eq!(g.distance.to_bits(), (w.distance * 140.0).to_bits());
        assert_eq!(g.curvature.to_bits(), w.curvature.to_bits());
    }
    // Same run length as the truth (the speed noise averages out: 1e-3).
    let d = |r: &[wearcore::onboard::estimator::UsageRecord]| -> f64 {
        r.iter().map(|x| x.distance).sum()
    };
    assert!(
        (d(&got) - d(&truth)).abs() < 1e-3 * d(&truth),
        "{} vs {}",
        d(&got),
        d(&truth)
    );
}
