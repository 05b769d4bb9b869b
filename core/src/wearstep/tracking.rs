//! Flange-contact tracking of a wheelset sample (module docs of [`crate::wearstep`] and
//! docs/wearstep.md, "Flange-contact tracking"): the stored and the detected flange share, and
//! the lateral shift that makes them agree ([`track`]).

use super::FlangeTracking;
use crate::contact::{ContactError, ContactGeometry, ContactWork, WheelContacts, WheelsetContact};
use crate::math;
use crate::table::records::WheelRecord;

/// Share of the stored normal force of a wheel carried by flange contacts (`|γ| > angle`);
/// 0 for a lifted wheel.
pub(crate) fn stored_flange_share(r: &WheelRecord, angle: f64) -> f64 {
    let (mut flange, mut total) = (0.0, 0.0);
    for c in r.contacts().iter().filter(|c| c.normal_force > 0.0) {
        total += c.normal_force;
        if math::abs(c.angle) > angle {
            flange += c.normal_force;
        }
    }
    if total > 0.0 {
        flange / total
    } else {
        0.0
    }
}

/// Share of the Winkler load of a wheel carried by its flange patches (`|γ| > angle`); 0 when
/// nothing is detected.
pub(crate) fn detected_flange_share(w: &WheelContacts, angle: f64) -> f64 {
    let (mut flange, mut total) = (0.0, 0.0);
    for p in w.flexible.iter().filter(|p| p.load > 0.0) {
        total += p.load;
        if math::abs(p.angle) > angle {
            flange += p.load;
        }
    }
    if total > 0.0 {
        flange / total
    } else {
        0.0
    }
}

/// Outcome of [`track`] for one wheelset sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Tracked {
    /// Detection at the stored `eta` already agreed with the stored flange share.
    Kept,
    /// Re-detected at a shifted `eta`.
    Shifted,
    /// No shift within `max_shift` reaches the stored share: stored `eta` kept.
    Failed,
}

/// Flange-contact tracking of one wheelset sample (module docs): `at` is the contact at the
/// stored `eta`; if needed it is replaced by the contact at a lateral shift at which the flange
/// patches of the controlling wheel carry the share of its Winkler load that its flange
/// contacts carried in the stored sample. `records = [left, right]`.
///
/// `hint`: the shift the previous sample of this wheelset was tracked to (`FlangeTracking::
/// warm_start`, docs/wearstep.md): if it points the way this sample must move, the search
/// starts there — trial steps `first_shift·2^k` up or down from it bracket the crossing next to
/// it — instead of doubling up from 0; `None` is the search from 0. Returns the outcome and the
/// signed shift used (0 unless `Shifted`).
// Not inlined: its candidate contact would otherwise enlarge the frame of every wear step,
// tracked or not (the onboard stack budget, docs/onboard.md §3). The crossing contact goes
// straight into `at` (one candidate on the stack).
#[inline(never)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn track<const N: usize, const R: usize, const C: usize, const F: usize>(
    geo: &ContactGeometry<'_, N, R>,
    eta: f64,
    loads: [f64; 2],
    roll: f64,
    records: [&WheelRecord; 2],
    t: &FlangeTracking,
    at: &mut WheelsetContact,
    work: &mut ContactWork<C, F>,
    hint: Option<f64>,
) -> Result<(Tracked, f64), ContactError> {
    let angle = t.flange_angle;
    let stored = records.map(|r| stored_flange_share(r, angle));
    let found = at
        .wheels
        .each_ref()
        .map(|w| detected_flange_share(w, angle));
    // The controlling wheel: the one with the larger stored flange share, else (no stored
    // flange contact) the one with a detected flange patch, whose share must go to 0.
    let k = if stored[0] > 0.0 || stored[1] > 0.0 {
        usize::from(stored[1] > stored[0])
    } else {
        usize::from(found[1] > found[0])
    };
    let (Some(&target), Some(&f0)) = (stored.get(k), found.get(k)) else {
        return Ok((Tracked::Kept, 0.0));
    };
    let miss = f0 - target;
    if math::abs(miss) <= t.share_tolerance || (target == 0.0 && f0 == 0.0) {
        return Ok((Tracked::Kept, 0.0));
    }
    // A left flange closes as the wheelset moves left (+y), a right flange as it moves right;
    // move toward the flange if it carries too little.
    let toward = if k == 0 { 1.0 } else { -1.0 };
    let dir = if miss < 0.0 { toward } else { -toward };
    let crossing = Crossing {
        wheel: k,
        angle,
        target,
        rising: miss < 0.0,
    };
    let mut trial = |shift: f64, at: &mut WheelsetContact| {
        crossing.trial(geo, eta + dir * shift, loads, roll, work, at)
    };
    // Trials bracket a crossing (shift 0 is not crossed: the miss exceeds the tolerance),
    // bisection narrows it to `tolerance`; the contact of the crossed end goes into `at`.
    // A bracketing trial the contact iteration cannot solve (a worn flange on a worn gauge
    // corner far off the stored eta) ends the search: no crossing within reach, the stored eta
    // is kept. In the bisection an unsolvable trial counts as not crossed (the crossing lies
    // beyond it).
    let start = hint
        .map(|h| dir * h)
        .filter(|&h| h.is_finite() && h > 0.0)
        .map(|h| h.clamp(t.first_shift, t.max_shift));
    let (mut lo, mut hi);
    match start {
        None => {
            // Doubling up from 0.
            lo = 0.0;
            let mut shift = t.first_shift;
            loop {
                match trial(shift, at)? {
                    Trial::Crossed => break,
                    Trial::Unsolved => return Ok((Tracked::Failed, 0.0)),
                    Trial::NotCrossed => {}
                }
                if shift >= t.max_shift {
                    return Ok((Tracked::Failed, 0.0));
                }
                lo = shift;
                shift = (2.0 * shift).min(t.max_shift);
            }
            hi = shift;
        }
        Some(s0) => {
            let mut d = t.first_shift;
            match trial(s0, at)? {
                Trial::Unsolved => return Ok((Tracked::Failed, 0.0)),
                Trial::Crossed => {
                    // Steps down from the hint until not crossed (0 is not).
                    hi = s0;
                    loop {
                        let s = hi - d;
                        if s <= 0.0 {
                            lo = 0.0;
                            break;
                        }
                        if trial(s, at)? == Trial::Crossed {
                            hi = s;
                            d *= 2.0;
                        } else {
                            lo = s;
                            break;
                        }
                    }
                }
                Trial::NotCrossed => {
                    // Steps up from the hint until crossed.
                    lo = s0;
                    loop {
                        if lo >= t.max_shift {
                            return Ok((Tracked::Failed, 0.0));
                        }
                        let s = (lo + d).min(t.max_shift);
                        match trial(s, at)? {
                            Trial::Crossed => {
                                hi = s;
                                break;
                            }
                            Trial::Unsolved => return Ok((Tracked::Failed, 0.0)),
                            Trial::NotCrossed => {}
                        }
                        lo = s;
                        d *= 2.0;
                    }
                }
            }
        }
    }
    while hi - lo > t.tolerance {
        let mid = 0.5 * (lo + hi);
        if trial(mid, at)? == Trial::Crossed {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok((Tracked::Shifted, dir * hi))
}

/// Outcome of one tracking trial.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Trial {
    /// The controlling wheel's detected share has reached the stored one.
    Crossed,
    /// Solved, not yet crossed.
    NotCrossed,
    /// The contact iteration did not converge at this shift.
    Unsolved,
}

/// The crossing of the controlling wheel's detected flange share through the stored one.
struct Crossing {
    wheel: usize,
    angle: f64,
    target: f64,
    /// The share must rise to the target (the flange carries too little at the stored `eta`).
    rising: bool,
}

impl Crossing {
    /// Contact at `y`; if it has crossed, it goes into `at`. Not inlined: the one candidate
    /// contact lives in this frame only while a trial runs (the onboard stack budget).
    #[inline(never)]
    fn trial<const N: usize, const R: usize, const C: usize, const F: usize>(
        &self,
        geo: &ContactGeometry<'_, N, R>,
        y: f64,
        loads: [f64; 2],
        roll: f64,
        work: &mut ContactWork<C, F>,
        at: &mut WheelsetContact,
    ) -> Result<Trial, ContactError> {
        // Read in place in the result (no second copy of the contact on the stack).
        let r = geo.solve(y, loads, roll, work);
        let f = match &r {
            Ok(c) => c
                .wheels
                .get(self.wheel)
                .map_or(0.0, |w| detected_flange_share(w, self.angle)),
            Err(ContactError::NoConvergence) => return Ok(Trial::Unsolved),
            Err(e) => return Err(*e),
        };
        let hit = if self.rising {
            f >= self.target
        } else {
            f <= self.target
        };
        if let (true, Ok(c)) = (hit, r) {
            *at = c;
        }
        Ok(if hit {
            Trial::Crossed
        } else {
            Trial::NotCrossed
        })
    }
}
