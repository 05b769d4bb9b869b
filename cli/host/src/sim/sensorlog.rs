//! Synthetic sensor log of an onboard unit on a type curve (issue 17 §2, the part without
//! firmware; docs/onboard.md "Sensor front end", "Validation"): what a car-body-mounted unit
//! (speed sensor, yaw-rate gyro, lateral and longitudinal accelerometer) would record at a fixed
//! sample rate while the coach runs over a [`TrackLayout`] after a straight lead-in, with seeded
//! Gaussian noise, a constant bias and quantisation of every channel.
//!
//! **From the MBS** ([`body_sensor_log`], [`case_sensor_log`], `wearcore-cli sensors
//! simulate`): the built-in MBS hands out its car-body states at every integration step
//! ([`super::vehicle::simulate_observed`]); a unit at the body's centre of gravity reads the
//! yaw rate `V κ(s_c) + ψ̇_c`, the lateral specific force `a_u(s_c) + ÿ_c + g φ_c` (with the
//! body's own lateral acceleration and its roll on the suspension) and `−braking`, the speed
//! `V`; the same sensor errors as below. The lead-in before the MBS's run is the body at rest
//! on straight track. Left out there: the sensor's offset from the centre of gravity (roll
//! acceleration `h φ̈_c`, yaw acceleration × offset), the `cos φ` terms (< 0.3 %), the body's
//! vertical and pitch motion.
//!
//! **[`sensor_log`]: car-body motion synthetic, not the MBS's.** The built-in MBS
//! ([`super::vehicle::simulate`]) returns wheel–rail contact records only, not its car-body
//! states; the motion here is the quasi-static car body of a coach with bogie centres at
//! `s ± L` ([`SensorLogParams::bogie_semi_distance`]) on the layout:
//!
//! - yaw rate `ω = V (H(s + L) − H(s − L)) / (2L)` (the body's heading is the chord between its
//!   bogie centres; `H` the layout's heading; exactly `V/R` in the circle more than `L` from
//!   its ends);
//! - lateral specific force in the body frame `a_y = (1 + k) (a_u(s + L) + a_u(s − L)) / 2`
//!   (`a_u = V²κ − g sin φ`, the track-plane uncompensated acceleration at the bogies, raised
//!   by the body's outward roll `k a_u / g`, [`SensorLogParams::roll_coefficient`]);
//! - longitudinal specific force `a_x = −b` (the curve's braking deceleration `b`, no gradient);
//! - speed `V` constant (the type curve's).
//!
//! Left out: the body's lateral and yaw oscillation relative to the track (suspension
//! dynamics), track irregularities, the roll acceleration at the sensor height in the
//! transitions, ride vibration (partly covered by the accelerometer's noise σ).
//!
//! **Sensor errors (our choice, typical of an industrial MEMS IMU and a wheel-speed sensor; no
//! data sheet read)**, [`SensorErrors::default`]: gyro white noise σ = 1e-3 rad/s per sample,
//! bias 2e-3 rad/s (0.11 °/s), quantisation 1.33e-4 rad/s (±250 °/s over 16 bits); accelerometers
//! σ = 0.02 m/s², bias 0.02 m/s² (lateral) / −0.01 m/s² (longitudinal), quantisation
//! 5.99e-4 m/s² (±2 g over 16 bits); speed σ = 0.05 m/s, no bias, quantisation 0.01 m/s. Each
//! value is `q(x + bias + σ n)` with `n` standard normal (Box–Muller on [`SplitMix64`]) and
//! `q(x) = round(x/lsb)·lsb`; the channels draw from one generator in the fixed order speed, yaw
//! rate, lateral, longitudinal, so a seed gives one log on every platform.

use std::fmt::Write as _;

use anyhow::{bail, Context, Result};
use wearcore::math;
use wearcore::onboard::estimator::UsageRecord;
use wearcore::onboard::rawlog::{self, RawLog, RawSample, RawScales};
use wearcore::onboard::sensors::SensorSample;

use super::track::{SplitMix64, TrackLayout, GRAVITY};
use super::vehicle::{BodyState, VehicleParams};

/// Header of a sensor log CSV ([`to_csv`], [`parse_csv`]).
pub const SENSOR_LOG_HEADER: &str =
    "t_s,speed_mps,yaw_rate_radps,lateral_acceleration_mps2,longitudinal_acceleration_mps2,lubricated";

/// Error model of one channel: `q(x + bias + σ n)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelError {
    /// Standard deviation of the white noise per sample (channel unit).
    pub sigma: f64,
    /// Constant bias (channel unit).
    pub bias: f64,
    /// Quantisation step (channel unit; 0 = none).
    pub lsb: f64,
}

impl ChannelError {
    /// No error.
    pub const NONE: ChannelError = ChannelError {
        sigma: 0.0,
        bias: 0.0,
        lsb: 0.0,
    };

    fn apply(&self, x: f64, rng: &mut SplitMix64) -> f64 {
        let y = x + self.bias + self.sigma * normal(rng);
        if self.lsb > 0.0 {
            math::round(y / self.lsb) * self.lsb
        } else {
            y
        }
    }
}

/// Errors of the four channels (module docs for the defaults and their basis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorErrors {
    /// Speed \[m/s\].
    pub speed: ChannelError,
    /// Yaw rate \[rad/s\].
    pub yaw_rate: ChannelError,
    /// Lateral acceleration \[m/s²\].
    pub lateral: ChannelError,
    /// Longitudinal acceleration \[m/s²\].
    pub longitudinal: ChannelError,
}

impl Default for SensorErrors {
    fn default() -> Self {
        Self {
            speed: ChannelError {
                sigma: 0.05,
                bias: 0.0,
                lsb: 0.01,
            },
            yaw_rate: ChannelError {
                sigma: 1e-3,
                bias: 2e-3,
                lsb: 500.0 / 65536.0 * math::PI / 180.0,
            },
            lateral: ChannelError {
                sigma: 0.02,
                bias: 0.02,
                lsb: 4.0 * 9.81 / 65536.0,
            },
            longitudinal: ChannelError {
                sigma: 0.02,
                bias: -0.01,
                lsb: 4.0 * 9.81 / 65536.0,
            },
        }
    }
}

impl SensorErrors {
    /// No error on any channel.
    pub const NONE: SensorErrors = SensorErrors {
        speed: ChannelError::NONE,
        yaw_rate: ChannelError::NONE,
        lateral: ChannelError::NONE,
        longitudinal: ChannelError::NONE,
    };
}

/// Parameters of [`sensor_log`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorLogParams {
    /// Sample rate \[Hz\] (default 100).
    pub sample_rate: f64,
    /// Straight lead-in before the layout starts \[m\] (default 3000: the front end's gyro
    /// bias estimate settles on it).
    pub lead_in: f64,
    /// Bogie semi-distance `L` of the car body \[m\] (default 9.5, fixtures/vehicles/coach.toml).
    pub bogie_semi_distance: f64,
    /// Car-body roll coefficient `k` (default 0.15, our choice within the 0.1…0.4 of coaches).
    pub roll_coefficient: f64,
    /// Braking deceleration \[m/s²\] (default 0).
    pub braking: f64,
    /// Lubrication flag of every sample (default 0).
    pub lubricated: u8,
    /// Sensor errors.
    pub errors: SensorErrors,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for SensorLogParams {
    fn default() -> Self {
        Self {
            sample_rate: 100.0,
            lead_in: 3000.0,
            bogie_semi_distance: 9.5,
            roll_coefficient: 0.15,
            braking: 0.0,
            lubricated: 0,
            errors: SensorErrors::default(),
            seed: 1,
        }
    }
}

/// One sample of the log with the truth at the car-body centre (for validation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoggedSample {
    /// What the unit records.
    pub sample: SensorSample,
    /// Time \[s\] from the start of the lead-in.
    pub t: f64,
    /// Track coordinate of the car-body centre \[m\] (negative on the lead-in).
    pub s: f64,
    /// True speed \[m/s\].
    pub true_speed: f64,
    /// True track curvature at the car-body centre \[1/m\].
    pub true_curvature: f64,
    /// True cant at the car-body centre \[m\] (signed like the curvature).
    pub true_cant: f64,
    /// True braking deceleration \[m/s²\].
    pub true_braking: f64,
}

/// Standard normal deviate (Box–Muller, cosine branch; `u1` in `(0, 1]`).
fn normal(rng: &mut SplitMix64) -> f64 {
    let u1 = 1.0 - rng.next_f64();
    let u2 = rng.next_f64();
    math::sqrt(-2.0 * math::ln(u1)) * math::cos(2.0 * math::PI * u2)
}

/// The sensor log of a run from `−lead_in` to the layout's end (module docs).
pub fn sensor_log(layout: &TrackLayout, p: &SensorLogParams) -> Result<Vec<LoggedSample>> {
    if !(p.sample_rate.is_finite() && p.sample_rate > 0.0) {
        bail!("sensor log: sample rate must be > 0");
    }
    if !(p.lead_in.is_finite() && p.lead_in >= 0.0) {
        bail!("sensor log: lead-in must be ≥ 0");
    }
    if !(p.bogie_semi_distance.is_finite() && p.bogie_semi_distance > 0.0) {
        bail!("sensor log: bogie semi-distance must be > 0");
    }
    let v = layout.speed();
    let dt = 1.0 / p.sample_rate;
    let length = p.lead_in + layout.total_length();
    let n = math::ceil(length / (v * dt)) as usize;
    let l = p.bogie_semi_distance;
    let mut rng = SplitMix64::new(p.seed);
    let mut out = Vec::with_capacity(n + 1);
    for i in 0..=n {
        let t = i as f64 * dt;
        let s = -p.lead_in + v * t;
        let yaw = v * (layout.heading(s + l) - layout.heading(s - l)) / (2.0 * l);
        let au = 0.5
            * (layout.uncompensated_lateral_acceleration(s + l)
                + layout.uncompensated_lateral_acceleration(s - l));
        let ay = (1.0 + p.roll_coefficient) * au;
        out.push(
            Truth {
                t,
                s,
                speed: v,
                yaw_rate: yaw,
                lateral: ay,
                braking: p.braking,
                lubricated: p.lubricated,
            }
            .logged(layout, &p.errors, &mut rng),
        );
    }
    Ok(out)
}

/// What a unit's sensors would read without errors at one sample (both generators).
struct Truth {
    t: f64,
    s: f64,
    speed: f64,
    yaw_rate: f64,
    lateral: f64,
    braking: f64,
    lubricated: u8,
}

impl Truth {
    /// The sample through `errors` (the generator's draws in the order speed, yaw rate,
    /// lateral, longitudinal), with the layout's true curvature and cant at `s`.
    fn logged(self, layout: &TrackLayout, e: &SensorErrors, rng: &mut SplitMix64) -> LoggedSample {
        let sample = SensorSample {
            speed: e.speed.apply(self.speed, rng).max(0.0),
            pulses: 0,
            yaw_rate: e.yaw_rate.apply(self.yaw_rate, rng),
            lateral_acceleration: e.lateral.apply(self.lateral, rng),
            longitudinal_acceleration: e.longitudinal.apply(-self.braking, rng),
            lubricated: self.lubricated,
        };
        LoggedSample {
            sample,
            t: self.t,
            s: self.s,
            true_speed: self.speed,
            true_curvature: layout.curvature(self.s),
            true_cant: layout.cant(self.s),
            true_braking: self.braking,
        }
    }
}

/// Quasi-static car-body roll coefficient `k` of the built-in coach model
/// ([`crate::sim::vehicle`]): in a steady curve the secondary suspension carries `m a_u` at
/// the height `h = car_body_cog_height − secondary_height` above its plane, against the roll
/// stiffness `K_φ = 4 k_z b_s²` less the overturning `m g h`, so the body rolls outward by
/// `φ = m h a_u / (K_φ − m g h)` and `k = g φ / a_u = m g h / (K_φ − m g h)` (0.197 for
/// fixtures/vehicles/coach.toml). The front end's `roll_coefficient` for a unit on this body.
pub fn roll_coefficient(params: &VehicleParams) -> f64 {
    let g = &params.geometry;
    let h = g.car_body_cog_height - g.secondary_height;
    let k_phi =
        4.0 * params.secondary.kz * params.secondary.semi_spacing * params.secondary.semi_spacing;
    let mgh = params.mass.car_body * GRAVITY * h;
    mgh / (k_phi - mgh)
}

/// Parameters of [`body_sensor_log`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyLogParams {
    /// Sample rate \[Hz\] (default 100).
    pub sample_rate: f64,
    /// Straight lead-in before the layout \[m\] (default 3000): the body at rest on straight
    /// track (what the MBS gives there, started centred, without irregularity).
    pub lead_in: f64,
    /// Braking deceleration \[m/s²\] (the case's, default 0).
    pub braking: f64,
    /// Lubrication flag of every sample (default 0).
    pub lubricated: u8,
    /// Sensor errors.
    pub errors: SensorErrors,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for BodyLogParams {
    fn default() -> Self {
        Self {
            sample_rate: 100.0,
            lead_in: 3000.0,
            braking: 0.0,
            lubricated: 0,
            errors: SensorErrors::default(),
            seed: 1,
        }
    }
}

/// The sensor log of a unit at the car body's centre of gravity from the built-in MBS's
/// car-body states `body` (every integration step of the run over `layout`,
/// [`crate::sim::vehicle::simulate_observed`]), after a straight lead-in (module docs,
/// "From the MBS"). Samples at `k / f_s`; the body state at a sample time is interpolated
/// linearly between the two integration steps around it; the log ends at the last step.
///
/// - yaw rate `ω = V κ(s_c) + ψ̇_c` (the body's heading is `H(s_c) + ψ_c`);
/// - lateral specific force `a_y = a_u(s_c) + ÿ_c + g φ_c` (the track-plane specific force at
///   the centre of gravity, `a_u = V²κ − g sin φ_cant` as the model's pseudo-force, plus the
///   body's own lateral acceleration, read by an accelerometer tilted by the body roll `φ_c`;
///   linear in `φ_c`);
/// - longitudinal `−braking`, speed `V` (the model runs at the layout's constant speed).
pub fn body_sensor_log(
    layout: &TrackLayout,
    body: &[BodyState],
    p: &BodyLogParams,
) -> Result<Vec<LoggedSample>> {
    if !(p.sample_rate.is_finite() && p.sample_rate > 0.0) {
        bail!("sensor log: sample rate must be > 0");
    }
    if !(p.lead_in.is_finite() && p.lead_in >= 0.0) {
        bail!("sensor log: lead-in must be ≥ 0");
    }
    let (Some(first), Some(last)) = (body.first(), body.last()) else {
        bail!("sensor log: no car-body state");
    };
    if first.t != 0.0
        || body
            .windows(2)
            .any(|w| w[1].t.partial_cmp(&w[0].t) != Some(std::cmp::Ordering::Greater))
    {
        bail!("sensor log: car-body states must start at t = 0 and increase in time");
    }
    let v = layout.speed();
    let dt = 1.0 / p.sample_rate;
    let t_lead = p.lead_in / v;
    let mut rng = SplitMix64::new(p.seed);
    let mut out = Vec::new();
    let mut j = 0usize;
    for i in 0u64.. {
        let t = i as f64 * dt;
        let tau = t - t_lead;
        if tau > last.t {
            break;
        }
        let (s, yaw, ay) = if tau < 0.0 {
            (-p.lead_in + v * t, 0.0, 0.0)
        } else {
            while j + 1 < body.len() && body[j + 1].t <= tau {
                j += 1;
            }
            let a = &body[j];
            let b = body.get(j + 1).unwrap_or(a);
            let w = if b.t > a.t {
                (tau - a.t) / (b.t - a.t)
            } else {
                0.0
            };
            let lerp = |x: f64, y: f64| x + w * (y - x);
            let s = lerp(a.s, b.s);
            let yaw = v * layout.curvature(s) + lerp(a.yaw_velocity, b.yaw_velocity);
            let ay = layout.uncompensated_lateral_acceleration(s)
                + lerp(a.lateral_acceleration, b.lateral_acceleration)
                + GRAVITY * lerp(a.roll, b.roll);
            (s, yaw, ay)
        };
        out.push(
            Truth {
                t,
                s,
                speed: v,
                yaw_rate: yaw,
                lateral: ay,
                braking: p.braking,
                lubricated: p.lubricated,
            }
            .logged(layout, &p.errors, &mut rng),
        );
    }
    Ok(out)
}

/// Appends `next` to `log`, its times shifted to continue one sample period after the last
/// (one log of several runs).
pub fn append(log: &mut Vec<LoggedSample>, next: &[LoggedSample], sample_rate: f64) {
    let t0 = log.last().map_or(0.0, |l| l.t + 1.0 / sample_rate);
    log.extend(next.iter().map(|l| LoggedSample { t: t0 + l.t, ..*l }));
}

/// The records a unit that knew the track would write for the same run: every
/// `record_length` of true distance (`ds = V dt`, the same rule as the front end: a record
/// when the accumulated distance reaches `record_length`, the last partial one flushed), the
/// distance-weighted means of the true speed, curvature and cant at the car-body centre and of
/// the braking, lubricated if the flag was set over at least half the distance.
pub fn true_records(
    log: &[LoggedSample],
    sample_rate: f64,
    record_length: f64,
) -> Vec<UsageRecord> {
    let dt = 1.0 / sample_rate;
    let mut out = Vec::new();
    let (mut d, mut sv, mut sk, mut sc, mut sb, mut sl) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut emit =
        |d: &mut f64, sv: &mut f64, sk: &mut f64, sc: &mut f64, sb: &mut f64, sl: &mut f64| {
            if *d > 0.0 {
                out.push(UsageRecord {
                    distance: *d,
                    speed: *sv / *d,
                    curvature: *sk / *d,
                    cant: *sc / *d,
                    lubricated: u8::from(*sl >= 0.5 * *d),
                    braking: *sb / *d,
                });
            }
            (*d, *sv, *sk, *sc, *sb, *sl) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        };
    for l in log {
        let ds = l.true_speed * dt;
        d += ds;
        sv += l.true_speed * ds;
        sk += l.true_curvature * ds;
        sc += l.true_cant * ds;
        sb += l.true_braking * ds;
        sl += f64::from(l.sample.lubricated) * ds;
        if d >= record_length {
            emit(&mut d, &mut sv, &mut sk, &mut sc, &mut sb, &mut sl);
        }
    }
    emit(&mut d, &mut sv, &mut sk, &mut sc, &mut sb, &mut sl);
    out
}

/// The log as a raw count log (`wearcore::onboard::rawlog`): every channel must be quantised
/// (`lsb > 0`, as the default errors) and within its 16-bit range; each value is checked to be
/// exactly `count · lsb`, so the raw log decodes to the same samples bit for bit.
pub fn to_raw(log: &[LoggedSample], errors: &SensorErrors, sample_rate: f64) -> Result<Vec<u8>> {
    let scales = RawScales {
        sample_rate,
        speed: errors.speed.lsb,
        yaw_rate: errors.yaw_rate.lsb,
        lateral: errors.lateral.lsb,
        longitudinal: errors.longitudinal.lsb,
    };
    let count = u32::try_from(log.len()).context("raw sensor log: too many samples")?;
    let mut out = vec![0u8; rawlog::HEADER_LEN + rawlog::SAMPLE_LEN * log.len()];
    rawlog::encode_header(&scales, count, &mut out).map_err(|e| anyhow::anyhow!("{e}"))?;
    let counts = |x: f64, lsb: f64, what: &str, k: usize| -> Result<f64> {
        if lsb.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            bail!("raw sensor log: the {what} channel is not quantised (lsb 0)");
        }
        let m = math::round(x / lsb);
        if m * lsb != x {
            bail!("raw sensor log: sample {k}: {what} {x} is not a multiple of its lsb {lsb}");
        }
        Ok(m)
    };
    for (k, l) in log.iter().enumerate() {
        let s = &l.sample;
        let range = |m: f64, lo: f64, hi: f64, what: &str| -> Result<f64> {
            if !(lo..=hi).contains(&m) {
                bail!("raw sensor log: sample {k}: {what} saturates its 16-bit range");
            }
            Ok(m)
        };
        let i16r = |x: f64, lsb: f64, what: &str| -> Result<i16> {
            Ok(range(counts(x, lsb, what, k)?, -32768.0, 32767.0, what)? as i16)
        };
        let raw = RawSample {
            speed: range(
                counts(s.speed, scales.speed, "speed", k)?,
                0.0,
                65535.0,
                "speed",
            )? as u16,
            yaw_rate: i16r(s.yaw_rate, scales.yaw_rate, "yaw rate")?,
            lateral: i16r(
                s.lateral_acceleration,
                scales.lateral,
                "lateral acceleration",
            )?,
            longitudinal: i16r(
                s.longitudinal_acceleration,
                scales.longitudinal,
                "longitudinal acceleration",
            )?,
            lubricated: s.lubricated,
        };
        let at = rawlog::HEADER_LEN + rawlog::SAMPLE_LEN * k;
        rawlog::encode_sample(&raw, &mut out[at..]).map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    Ok(out)
}

/// Reads a raw count log: its scales and samples.
pub fn parse_raw(bytes: &[u8]) -> Result<(RawScales, Vec<SensorSample>)> {
    let log = RawLog::parse(bytes).map_err(|e| anyhow::anyhow!("{e}"))?;
    let samples = log
        .samples()
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok((*log.scales(), samples))
}

/// The log as CSV ([`SENSOR_LOG_HEADER`]; shortest round-trip numbers, so [`parse_csv`] gives the
/// samples back bit for bit).
pub fn to_csv(log: &[LoggedSample]) -> String {
    let mut out = String::with_capacity(64 * (log.len() + 1));
    out.push_str(SENSOR_LOG_HEADER);
    out.push('\n');
    for l in log {
        let s = &l.sample;
        let _ = writeln!(
            out,
            "{:e},{:e},{:e},{:e},{:e},{}",
            l.t,
            s.speed,
            s.yaw_rate,
            s.lateral_acceleration,
            s.longitudinal_acceleration,
            s.lubricated
        );
    }
    out
}

/// Parses a sensor log written by [`to_csv`] (the time column is checked to increase and
/// otherwise not used: the front end assumes the fixed rate).
pub fn parse_csv(text: &str) -> Result<Vec<SensorSample>> {
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default().trim();
    if header != SENSOR_LOG_HEADER {
        bail!("sensor log: line 1: expected the header {SENSOR_LOG_HEADER}, got {header:?}");
    }
    let mut out = Vec::new();
    let mut last_t = f64::NEG_INFINITY;
    for (k, line) in lines.enumerate() {
        let no = k + 2;
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 6 {
            bail!("sensor log: line {no}: expected 6 fields, got {}", f.len());
        }
        let num = |i: usize| -> Result<f64> {
            f[i].trim()
                .parse::<f64>()
                .with_context(|| format!("sensor log: line {no}: field {}", i + 1))
        };
        let t = num(0)?;
        if t.is_nan() || t <= last_t {
            bail!("sensor log: line {no}: time does not increase");
        }
        last_t = t;
        let lubricated = f[5]
            .trim()
            .parse::<u8>()
            .with_context(|| format!("sensor log: line {no}: field 6"))?;
        out.push(SensorSample {
            speed: num(1)?,
            pulses: 0,
            yaw_rate: num(2)?,
            lateral_acceleration: num(3)?,
            longitudinal_acceleration: num(4)?,
            lubricated,
        });
    }
    Ok(out)
}

/// The sensor log of one case of a simulation set from the built-in MBS (module docs, "From
/// the MBS"): the case runs as the MBS runs it (a left curve, its friction, braking and
/// irregularity; [`crate::mbs::run_case_observed`]) with the wheel `wheel` on the set's
/// `rails`, and its car-body states become the log of [`body_sensor_log`] (`p.braking` is
/// replaced by the case's). Returns the log and the layout.
pub fn case_sensor_log(
    set: &crate::simset::SimSet,
    case: &crate::simset::Case,
    wheel: &crate::setup::CliProfile,
    rails: &[crate::mbs::Rail],
    p: &BodyLogParams,
) -> Result<(Vec<LoggedSample>, TrackLayout)> {
    let mut body = Vec::new();
    crate::mbs::run_case_observed(set, case, &[wheel], rails, &mut |b| body.push(*b))?;
    let layout = TrackLayout::new(&case.curve)
        .map_err(|e| anyhow::anyhow!("{}", wearcore::error::chain(&e)))?;
    let p = BodyLogParams {
        braking: case.braking(),
        ..*p
    };
    let log = body_sensor_log(&layout, &body, &p)
        .with_context(|| format!("type curve '{}'", case.name))?;
    Ok((log, layout))
}

/// Usage records as the CSV `wearcore-cli run --usage` reads
/// ([`crate::wearloop::usage::USAGE_HEADER_BRAKING`]; shortest round-trip numbers, an unknown
/// cant or braking as an empty field).
pub fn usage_csv(records: &[UsageRecord]) -> String {
    let mut out = String::with_capacity(64 * (records.len() + 1));
    out.push_str(crate::wearloop::usage::USAGE_HEADER_BRAKING);
    out.push('\n');
    let opt = |x: f64| {
        if x.is_nan() {
            String::new()
        } else {
            format!("{x:e}")
        }
    };
    for r in records {
        let _ = writeln!(
            out,
            "{:e},{:e},{:e},{},{},{}",
            r.distance,
            r.speed,
            r.curvature,
            opt(r.cant),
            r.lubricated,
            opt(r.braking)
        );
    }
    out
}
