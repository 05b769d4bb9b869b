//! Quasi-static re-equilibration of the stored MBS samples on the current wheel profile
//! (issue 15, item 2; strategy `qs`, docs/results.md and docs/wearstep.md, "Re-equilibration").
//!
//! A simplified step of the modified method re-detects the contact of every stored sample on
//! the worn profile at the **stored** wheelset position and with the **stored** creepages. Once
//! the profile has changed, the vehicle would run elsewhere: a flange root worn conformal to the
//! gauge corner gives a larger rolling-radius difference, the bogie steers better, the angle of
//! attack, the lateral creepage and the flange force fall (classic on the thesis set: flange
//! force share on R338 0.30 → 0.00). Neither re-detection at the stored `eta` (the flange
//! contact is lost at once) nor flange-contact tracking (the stored flange share is kept, so the
//! run-in never ends) follows that.
//!
//! The re-equilibration moves each stored sample by the change of the vehicle's steady curving
//! state and recomputes its contacts with the MBS's own force laws:
//!
//! 1. **Steady state** per type-curve case: the quasi-static curving equilibrium of the whole
//!    coach (the 15 lateral DOFs, [`crate::sim::oracle`]) on the circular curve, once with the
//!    profile the table was made with (`q_table`, at the MBS run) and once with the current
//!    profile (`q_now`, Newton started from `q_table`; continuation from straight track if that
//!    fails — always from the table's state, so a resumed run gives the same numbers). Both use the built-in model's contact-geometry tables of the
//!    respective profile on the case's rails and the same creep-force table.
//! 2. **Shift** of every sample of wheelset `w`: `eta' = eta + (y_w,now − y_w,table)`,
//!    `ψ' = ψ + (ψ_w,now − ψ_w,table)` — the dynamic scatter of the samples around the steady
//!    state (track irregularities) is kept, its mean follows the profile.
//! 3. **Velocities** of the sample from its stored creepages (the creepage definitions of
//!    [`crate::sim::vehicle`]: `η = σ(ẏ − Vψ)/(V cos γ)`, `φ = −sin γ/r_s + σ(ψ̇/V + κ) cos γ`):
//!    `ẏ/V − ψ` = the normal-force-weighted mean of `σ η cos γ` over the wheelset's contacts,
//!    `ψ̇/V + κ` = the weighted mean of `σ(φ + sin γ/r0)/cos γ` over its tread contacts
//!    (`|γ| <` [`TREAD_ANGLE`]; `r_s ≈ r0` there, ≤ 1e-4 1/m of error), else `κ`.
//! 4. **Contacts** at `(eta', ψ', ẏ, ψ̇)` on the current profile by the MBS's wheelset
//!    contact ([`Vehicle::wheelset_contact`]: contact table, load split among the contact
//!    points, creepages with the free-rolling spin, creep forces): positions, angles,
//!    creepages, and normal forces scaled to the stored total of each wheel (the dynamic wheel
//!    load of the sample is kept). A stored lifted wheel stays lifted; a loaded wheel for which
//!    the contact table has no point keeps its stored contacts.
//!
//! **Cost** (docs/performance.md "Re-equilibration"). The steady state on the current profile
//! is a modified Newton ([`solve_from`]) from the table's state: at rest on rigid track the
//! wheel–rail forces of a wheelset depend on its own `(y, ψ)` only and the rest of the
//! residual is linear, so the Jacobian is the table's for the 7 bogie and car-body columns and
//! the 8 wheelset columns come from 4 grouped central differences (wheelsets of different
//! bogies share a group: 8 residual evaluations instead of 30, [`Jacobian`]); it is refreshed
//! only when a step contracts the residual by less than [`CONTRACTION`] or needs the line
//! search. Same fixed point and step tolerance [`TOLERANCE`] as the oracle's Newton; a Newton
//! that stalls at a kink of the contact forces (flange onset) goes to the continuation at
//! once instead of creeping to the iteration limit.
//!
//! The corrected samples go through the ordinary wear step (re-detection at `eta'`, matching,
//! Hertz, FASTSIM, wear map) without flange-contact tracking: the shift is the mechanics'.
//! On the table's own profile the shifts are zero and the contacts are the stored ones (tests
//! in `cli/host/tests/requil.rs`).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use anyhow::{anyhow, bail, Context, Result};
use wearcore::math;
use wearcore::table::format::Table;
use wearcore::table::records::MAX_RECORD_CONTACTS;
use wearcore::table::records::{ContactRecord, CurveInfo, CurveSamples, WheelRecord};

use crate::mbs::{self, builtin, Rail};
use crate::setup::CliProfile;
use crate::sim::oracle::{curving_equilibrium, quasi_static_from, OracleOptions};
use crate::sim::tables::ContactTable;
use crate::sim::track::TrackLayout;
use crate::sim::vehicle::{SimTables, Vehicle, VehicleParams, WheelsetResult, NDOF};
use crate::simset::{BuiltinMbs, Case, MbsSpec, SimSet};

/// Contacts with `|γ|` below this angle \[rad\] are tread contacts for the yaw-rate recovery.
pub const TREAD_ANGLE: f64 = 0.2;
/// Continuation steps of the cold start ([`curving_equilibrium`]; docs/simulation.md).
const CONTINUATION: usize = 10;

/// Steady curving state per case of the profile a look-up table was made with.
#[derive(Debug, Clone)]
pub struct Requilibration {
    /// Per case; `Err(reason)` if the table's profile has no steady state for it (its samples
    /// then keep their stored positions until the next MBS run).
    base: Vec<Result<([f64; NDOF], Jacobian), String>>,
}

/// Per case: the shifts `[Δy, Δψ]` of the four wheelsets and the corrected records.
#[derive(Debug, Clone)]
pub struct Corrected {
    /// `shift[case][wheelset] = [Δy (m), Δψ (rad)]`.
    pub shift: Vec<[[f64; 2]; 4]>,
    /// Per case (case order): the curve's description and its records, sample-major.
    pub curves: Vec<(CurveInfo, Vec<WheelRecord>)>,
    /// Wheelset samples kept as stored because the shifted state lies outside the model's
    /// contact table (a dynamic excursion near the flange top plus the shift).
    pub kept: usize,
    /// Cases whose steady state was not found (the reason): their
    /// samples keep the stored position (zero shift), contacts recomputed on the current
    /// profile. Seen on the thesis set once a worn flange no longer guides the leading
    /// wheelset of a sharp curve quasi-statically (Newton runs it to the contact table's edge),
    /// on the current profile or already on the table's.
    pub failed: Vec<(String, String)>,
    /// Newton statistics of the steady states on the current profile (case order; default
    /// for a failed case or one solved by continuation).
    pub newton: Vec<NewtonStats>,
}

fn builtin_of(set: &SimSet) -> Result<&BuiltinMbs> {
    match &set.mbs {
        MbsSpec::Builtin(b) => Ok(b),
        MbsSpec::External(_) => {
            bail!("the quasi-static re-equilibration (strategy qs) needs the built-in MBS")
        }
    }
}

/// Runs `f(i)` for `i` in `0..n` on up to `available_parallelism` threads; results in index
/// order (independent of the scheduling).
fn par_map<T: Send>(n: usize, f: impl Fn(usize) -> Result<T> + Sync) -> Result<Vec<T>> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .clamp(1, n.max(1));
    let next = AtomicUsize::new(0);
    let out: Vec<Mutex<Option<Result<T>>>> = (0..n).map(|_| Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                if i >= n {
                    break;
                }
                let r = f(i);
                if let Ok(mut slot) = out[i].lock() {
                    *slot = Some(r);
                }
            });
        }
    });
    out.into_iter()
        .map(|m| {
            m.into_inner()
                .map_err(|_| anyhow!("re-equilibration worker panicked"))?
                .unwrap_or_else(|| Err(anyhow!("re-equilibration: task not run")))
        })
        .collect()
}

/// Contact tables of the wheels on the rail pairs of the cases: `tables[k]` for the distinct
/// `(left rail, right rail, wheel pair)` combinations, `index[case][wheelset]` into them.
struct CaseTables {
    tables: Vec<ContactTable>,
    index: Vec<[usize; 4]>,
}

fn case_tables(
    set: &SimSet,
    cases: &[Case],
    wheels: &[&CliProfile],
    rails: &[Rail],
) -> Result<CaseTables> {
    let b = builtin_of(set)?;
    let (pairs, pair_of) = mbs::wheelset_pairs(wheels)?;
    let mut keys: Vec<(usize, usize, usize)> = Vec::new();
    let mut index = Vec::with_capacity(cases.len());
    for case in cases {
        let [il, ir] = case.rails();
        let mut ix = [0usize; 4];
        for (w, slot) in ix.iter_mut().enumerate() {
            let key = (il, ir, pair_of[w]);
            *slot = match keys.iter().position(|k| *k == key) {
                Some(i) => i,
                None => {
                    keys.push(key);
                    keys.len() - 1
                }
            };
        }
        index.push(ix);
    }
    let get = |i: usize| {
        rails
            .get(i)
            .ok_or_else(|| anyhow!("rail {i} does not exist ({} loaded)", rails.len()))
    };
    let tables = par_map(keys.len(), |k| {
        let (il, ir, p) = keys[k];
        builtin::contact_table(set, b, pairs[p], [get(il)?, get(ir)?])
    })?;
    Ok(CaseTables { tables, index })
}

/// The vehicle of `case` (friction, braking) on the layout with the tables.
fn vehicle<'a>(
    params: &VehicleParams,
    case: &Case,
    layout: &'a TrackLayout,
    tables: SimTables<'a>,
) -> Result<Vehicle<'a>> {
    let mut p = params.clone();
    p.friction = case.key.friction;
    let veh = Vehicle::new(&p, layout, None, tables)?;
    if case.braking() != 0.0 {
        veh.with_braking(case.braking())
    } else {
        Ok(veh)
    }
}

/// Track coordinate of the car-body centre in the middle of the circular curve.
fn circle_middle(layout: &TrackLayout) -> f64 {
    let b = layout.boundaries();
    0.5 * (b[1] + b[2])
}

/// Convergence of the re-equilibration's Newton: largest position update \[m or rad\] of a full
/// step (as [`OracleOptions`]' default).
pub const TOLERANCE: f64 = 1e-11;
/// Finite-difference step of the Jacobian \[m or rad\] (as [`OracleOptions`]' default).
const FD_STEP: f64 = 1e-6;
/// Largest number of Newton iterations of [`solve_from`].
const MAX_ITERATIONS: usize = 100;
/// A Newton step whose residual norm falls by less than this factor refreshes the Jacobian.
const CONTRACTION: f64 = 0.5;

/// Residual of the static equilibrium as the oracle's: generalised forces at rest relative to
/// the static wheel load.
fn residual(veh: &Vehicle<'_>, s_c: f64, q: &[f64; NDOF]) -> Result<[f64; NDOF]> {
    let f = veh.generalized_forces(s_c, q, &[0.0; NDOF], None)?;
    let w = veh.static_wheel_load();
    Ok(core::array::from_fn(|i| f[i] / w))
}

fn norm2(r: &[f64; NDOF]) -> f64 {
    r.iter().map(|x| x * x).sum()
}

/// A Jacobian of the steady-state residual.
pub type Matrix = nalgebra::SMatrix<f64, NDOF, NDOF>;

/// The steady-state Jacobian's structure (module docs, "Cost"): at rest on rigid track the
/// wheel–rail forces of wheelset `w` depend on its own `(y, ψ)` only and every other term of
/// the residual (suspension, pseudo-forces) is linear, so `J(q) = K + C(q)` with `C`
/// block-diagonal over the wheelsets. The columns of the bogie and car-body DOFs are constant;
/// the wheelset columns are found by central differences of column groups (`colours`) whose
/// rows do not overlap, from the full Jacobian's zero pattern at the table's state.
#[derive(Debug, Clone)]
pub struct Jacobian {
    /// The full central-difference Jacobian at the table's state (table profile).
    full: Matrix,
    /// Groups of wheelset columns (`0..8`) with disjoint nonzero rows.
    colours: Vec<Vec<usize>>,
}

/// The central-difference Jacobian, column by column (30 residual evaluations).
pub fn full_jacobian(veh: &Vehicle<'_>, s_c: f64, q: &[f64; NDOF]) -> Result<Matrix> {
    let mut jac = Matrix::zeros();
    for j in 0..NDOF {
        let (mut qp, mut qm) = (*q, *q);
        qp[j] += FD_STEP;
        qm[j] -= FD_STEP;
        let (rp, rm) = (residual(veh, s_c, &qp)?, residual(veh, s_c, &qm)?);
        for i in 0..NDOF {
            jac[(i, j)] = (rp[i] - rm[i]) / (2.0 * FD_STEP);
        }
    }
    Ok(jac)
}

impl Jacobian {
    /// The full Jacobian at `q` and the column groups from its zero pattern (greedy, in column
    /// order).
    pub fn at(veh: &Vehicle<'_>, s_c: f64, q: &[f64; NDOF]) -> Result<Self> {
        let full = full_jacobian(veh, s_c, q)?;
        let rows =
            |j: usize| -> Vec<usize> { (0..NDOF).filter(|&i| full[(i, j)] != 0.0).collect() };
        let mut colours: Vec<(Vec<usize>, Vec<usize>)> = Vec::new();
        for j in 0..8 {
            let rj = rows(j);
            match colours
                .iter_mut()
                .find(|(_, used)| rj.iter().all(|i| !used.contains(i)))
            {
                Some((cols, used)) => {
                    cols.push(j);
                    used.extend_from_slice(&rj);
                }
                None => colours.push((vec![j], rj)),
            }
        }
        Ok(Jacobian {
            full,
            colours: colours.into_iter().map(|(c, _)| c).collect(),
        })
    }

    /// The Jacobian at `q` for the vehicle `veh` (any profile): the constant columns of
    /// [`Self::full`], the wheelset columns by grouped central differences
    /// (`2 × colours` residual evaluations, 8 on the coach instead of 30).
    pub fn refresh(&self, veh: &Vehicle<'_>, s_c: f64, q: &[f64; NDOF]) -> Result<Matrix> {
        let mut jac = self.full;
        for cols in &self.colours {
            let (mut qp, mut qm) = (*q, *q);
            for &j in cols {
                qp[j] += FD_STEP;
                qm[j] -= FD_STEP;
            }
            let (rp, rm) = (residual(veh, s_c, &qp)?, residual(veh, s_c, &qm)?);
            for &j in cols {
                for i in 0..NDOF {
                    jac[(i, j)] = 0.0;
                }
            }
            for i in 0..NDOF {
                let d = (rp[i] - rm[i]) / (2.0 * FD_STEP);
                // the row belongs to the one column of the group that has it at the table's
                // state (disjoint by construction); a row none has stays zero
                if let Some(&j) = cols.iter().find(|&&j| self.full[(i, j)] != 0.0) {
                    jac[(i, j)] = d;
                }
            }
        }
        Ok(jac)
    }

    /// The number of column groups (2 residual evaluations each per refresh).
    pub fn colours(&self) -> usize {
        self.colours.len()
    }
}

/// Newton statistics of one steady state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NewtonStats {
    /// Iterations.
    pub iterations: usize,
    /// Jacobian refreshes (grouped differences).
    pub refreshes: usize,
    /// Residual evaluations in all.
    pub evaluations: usize,
}

/// The steady state from `q0` (the table's state) on the vehicle `veh`: Newton with the
/// table's Jacobian `jac` refreshed by grouped differences only when a step contracts the
/// residual norm by less than [`CONTRACTION`] or the line search fails (a modified Newton: the
/// same fixed point, the same [`TOLERANCE`] on the last full step as the oracle's Newton, the
/// same backtracking and 2 mm / 2 mrad step limit).
pub fn solve_from(
    veh: &Vehicle<'_>,
    s_c: f64,
    q0: [f64; NDOF],
    jac: &Jacobian,
) -> Result<([f64; NDOF], f64, NewtonStats)> {
    let grid = veh.contact_grid();
    let inside = |q: &[f64; NDOF]| (0..4).all(|w| q[2 * w] > grid.0 && q[2 * w] < grid.1);
    let mut st = NewtonStats::default();
    let mut q = q0;
    let mut r = residual(veh, s_c, &q)?;
    st.evaluations += 1;
    let mut lu = jac.refresh(veh, s_c, &q)?.lu();
    st.refreshes += 1;
    st.evaluations += 2 * jac.colours();
    let mut fresh = true;
    while st.iterations < MAX_ITERATIONS {
        st.iterations += 1;
        let b = nalgebra::SVector::<f64, NDOF>::from_fn(|i, _| -r[i]);
        let dx = lu
            .solve(&b)
            .filter(|x| x.iter().all(|v| v.is_finite()))
            .ok_or_else(|| anyhow!("re-equilibration: singular Jacobian"))?;
        let big = dx.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
        if big < TOLERANCE {
            // converged: the update is below the tolerance (at the residual's round-off the
            // line search could not decrease the norm any more)
            break;
        }
        let mut lambda = if big > 2e-3 { 2e-3 / big } else { 1.0 };
        let n0 = norm2(&r);
        let mut accepted = None;
        for _ in 0..30 {
            let qt: [f64; NDOF] = core::array::from_fn(|i| q[i] + lambda * dx[i]);
            // a trial state outside the contact table is an error of the model: rejected
            let rt = residual(veh, s_c, &qt);
            st.evaluations += 1;
            if let Ok(rt) = rt {
                if inside(&qt) && (norm2(&rt) < n0 || lambda < 1e-6) {
                    accepted = Some((qt, rt));
                    break;
                }
            }
            lambda *= 0.5;
        }
        let Some((qt, rt)) = accepted else {
            if fresh {
                bail!(
                    "re-equilibration: line search failed at iteration {}",
                    st.iterations
                );
            }
            // the stale Jacobian's direction: refresh at q and retry
            lu = jac.refresh(veh, s_c, &q)?.lu();
            st.refreshes += 1;
            st.evaluations += 2 * jac.colours();
            fresh = true;
            continue;
        };
        let step = lambda * big;
        if fresh && lambda < 1e-6 {
            // no descent along the exact Newton direction: stuck at a kink of the contact
            // forces (the onset of a flange contact); the oracle's Newton would creep on by
            // ≈ 1e-10 per iteration to its iteration limit. The caller falls back to
            // continuation.
            bail!(
                "re-equilibration: Newton stalled at iteration {} (|r|² {n0:.2e})",
                st.iterations
            );
        }
        let contracted = norm2(&rt) <= CONTRACTION * CONTRACTION * n0;
        q = qt;
        r = rt;
        if step < TOLERANCE && lambda == 1.0 {
            break;
        }
        fresh = false;
        if !contracted || lambda < 1.0 {
            lu = jac.refresh(veh, s_c, &q)?.lu();
            st.refreshes += 1;
            st.evaluations += 2 * jac.colours();
            fresh = true;
        }
    }
    let res = r.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    Ok((q, res, st))
}

/// Steady state of `case` on the table's profile (continuation from straight track,
/// [`curving_equilibrium`]) and its Jacobian.
fn steady_base(
    params: &VehicleParams,
    case: &Case,
    layout: &TrackLayout,
    tables: SimTables<'_>,
) -> Result<([f64; NDOF], Jacobian)> {
    let opts = OracleOptions::default();
    let mut p = params.clone();
    p.friction = case.key.friction;
    let mut q = curving_equilibrium(&p, layout, tables, CONTINUATION, &opts)?.q;
    let veh = vehicle(params, case, layout, tables)?;
    if case.braking() != 0.0 {
        // the oracle's continuation builds its own vehicles unbraked: finish braked
        q = quasi_static_from(&veh, circle_middle(layout), q, &opts)?.q;
    }
    let jac = Jacobian::at(&veh, circle_middle(layout), &q)?;
    Ok((q, jac))
}

/// Steady state of `case` on the current profile from the table's state (module docs):
/// [`solve_from`]; continuation from straight track if that fails.
fn steady_now(
    params: &VehicleParams,
    case: &Case,
    layout: &TrackLayout,
    tables: SimTables<'_>,
    base: &([f64; NDOF], Jacobian),
) -> Result<([f64; NDOF], NewtonStats)> {
    let veh = vehicle(params, case, layout, tables)?;
    let r = solve_from(&veh, circle_middle(layout), base.0, &base.1);
    if let Ok((q, res, st)) = r {
        if res < 1e-6 {
            return Ok((q, st));
        }
    }
    if std::env::var_os("WEARCORE_REQUIL_TRACE").is_some() {
        let why = match &r {
            Ok((_, res, st)) => format!("residual {res:.1e} after {st:?}"),
            Err(e) => format!("{e:#}"),
        };
        eprintln!("requil {}: continuation ({why})", case.name);
    }
    let (q, _) = steady_base(params, case, layout, tables)?;
    Ok((q, NewtonStats::default()))
}

fn sim_tables<'a>(ct: &'a CaseTables, i: usize, set: &SimSet) -> Result<SimTables<'a>> {
    let b = builtin_of(set)?;
    let ix = ct.index[i];
    Ok(SimTables {
        contact: ix.map(|k| &ct.tables[k]),
        creep: builtin::creep_table(b.creep_grid)?,
        material: set.material.material(),
    })
}

impl Requilibration {
    /// The steady state of every case's vehicle on the table's profiles (`[case][DOF]`, the
    /// state order of [`Vehicle`]).
    pub fn base(&self) -> Vec<Result<[f64; NDOF], String>> {
        self.base
            .iter()
            .map(|b| b.as_ref().map(|(q, _)| *q).map_err(Clone::clone))
            .collect()
    }

    /// The steady states of every case with the wheel profiles `wheels` a table was made with
    /// (one for all wheels or one per wheel, as [`mbs::run_all`]).
    pub fn new(
        set: &SimSet,
        cases: &[Case],
        wheels: &[&CliProfile],
        rails: &[Rail],
    ) -> Result<Self> {
        let params = VehicleParams::read(&set.vehicle)?;
        let ct = case_tables(set, cases, wheels, rails)?;
        let base = par_map(cases.len(), |i| {
            let case = &cases[i];
            let layout = TrackLayout::new(&case.curve)
                .map_err(|e| anyhow!("{}", wearcore::error::chain(&e)))?;
            Ok(
                steady_base(&params, case, &layout, sim_tables(&ct, i, set)?)
                    .map_err(|e| format!("on the table's profile: {e:#}")),
            )
        })?;
        Ok(Requilibration { base })
    }

    /// The table's samples re-equilibrated on the current profiles `wheels` (module docs).
    /// `table` must hold every case's curve (its key).
    pub fn correct(
        &self,
        set: &SimSet,
        cases: &[Case],
        wheels: &[&CliProfile],
        rails: &[Rail],
        table: &Table<'_>,
    ) -> Result<Corrected> {
        if self.base.len() != cases.len() {
            bail!(
                "re-equilibration: {} states for {} cases",
                self.base.len(),
                cases.len()
            );
        }
        let params = VehicleParams::read(&set.vehicle)?;
        let ct = case_tables(set, cases, wheels, rails)?;
        let base = &self.base;
        let done = par_map(cases.len(), |i| {
            let case = &cases[i];
            let cx = || format!("type curve '{}': re-equilibration", case.name);
            let layout = TrackLayout::new(&case.curve)
                .map_err(|e| anyhow!("{}", wearcore::error::chain(&e)))?;
            let tables = sim_tables(&ct, i, set)?;
            let now = base[i].as_ref().map_err(Clone::clone).and_then(|b| {
                steady_now(&params, case, &layout, tables, b)
                    .map(|(q, st)| (b.0, q, st))
                    .map_err(|e| format!("{e:#}"))
            });
            let (shift, failed, stats) = match now {
                Ok((b, q, st)) => (
                    core::array::from_fn(|w| [q[2 * w] - b[2 * w], q[2 * w + 1] - b[2 * w + 1]]),
                    None,
                    st,
                ),
                Err(e) => ([[0.0; 2]; 4], Some(e), NewtonStats::default()),
            };
            let k = table
                .find(&case.key)
                .ok_or_else(|| anyhow!("the look-up table has no curve with this key"))
                .with_context(cx)?;
            let view = table
                .curve(k)
                .ok_or_else(|| anyhow!("curve {k}"))
                .with_context(cx)?;
            let veh = vehicle(&params, case, &layout, tables)?;
            let (recs, kept) =
                correct_curve(&veh, &view, circle_middle(&layout), &shift).with_context(cx)?;
            Ok((shift, (view.info(), recs), kept, failed, stats))
        })?;
        let mut out = Corrected {
            shift: Vec::with_capacity(cases.len()),
            curves: Vec::with_capacity(cases.len()),
            kept: 0,
            failed: Vec::new(),
            newton: Vec::with_capacity(cases.len()),
        };
        if std::env::var_os("WEARCORE_REQUIL_TRACE").is_some() {
            for ((case, (sh, _, _, _, st)), q) in cases.iter().zip(&done).zip(base) {
                let Ok((q, _)) = q else { continue };
                eprintln!(
                    "requil {}: base y1 {:.2} mm ψ1 {:.2} mrad; shift y [{:.3} {:.3} {:.3} {:.3}] mm, \
                     ψ [{:.3} {:.3} {:.3} {:.3}] mrad; newton {} it, {} refreshes, {} evaluations",
                    case.name,
                    q[0] * 1e3,
                    q[1] * 1e3,
                    sh[0][0] * 1e3,
                    sh[1][0] * 1e3,
                    sh[2][0] * 1e3,
                    sh[3][0] * 1e3,
                    sh[0][1] * 1e3,
                    sh[1][1] * 1e3,
                    sh[2][1] * 1e3,
                    sh[3][1] * 1e3,
                    st.iterations,
                    st.refreshes,
                    st.evaluations
                );
            }
        }
        for ((shift, curve, kept, failed, stats), case) in done.into_iter().zip(cases) {
            out.kept += kept;
            out.newton.push(stats);
            if let Some(why) = failed {
                out.failed.push((case.name.clone(), why));
            }
            out.shift.push(shift);
            out.curves.push(curve);
        }
        Ok(out)
    }
}

/// Corrects every sample of a curve (wheels in the `1L, 1R, …` order: wheelset `w` has the
/// wheels `2w`, `2w + 1`); also returns the number of wheelset samples kept as stored because
/// the shifted state lies outside the model's contact table.
pub fn correct_curve(
    veh: &Vehicle<'_>,
    view: &impl CurveSamples,
    s_c: f64,
    shift: &[[f64; 2]; 4],
) -> Result<(Vec<WheelRecord>, usize)> {
    let wheels = view.wheels();
    if wheels != 8 {
        bail!("re-equilibration: {wheels} wheels per sample, the built-in coach has 8");
    }
    let offsets = veh.offsets();
    let grid = veh.contact_grid();
    let mut kept = 0;
    let mut out = Vec::with_capacity(view.samples() * wheels);
    for smp in 0..view.samples() {
        for (w, sh) in shift.iter().enumerate() {
            let rec = |k: usize| {
                view.record(2 * w + k, smp)
                    .ok_or_else(|| anyhow!("sample {smp}: record of wheel {} missing", 2 * w + k))
            };
            let pair = [rec(0)?, rec(1)?];
            let y1 = pair[0].eta + sh[0];
            if !(y1 > grid.0 && y1 < grid.1) {
                kept += 1;
                out.extend_from_slice(&pair);
                continue;
            }
            let c = correct_wheelset(veh, w, s_c + offsets[w], pair, *sh)
                .with_context(|| format!("sample {smp}, wheelset {}", w + 1))?;
            out.extend_from_slice(&c);
        }
    }
    Ok((out, kept))
}

fn loaded(r: &WheelRecord) -> bool {
    r.contacts().iter().any(|c| c.normal_force > 0.0)
}

/// The velocity terms `(ẏ, ψ̇)` of a stored wheelset sample from its creepages (module docs,
/// step 3); `v` speed, `kappa` curvature, `r0` nominal radius.
pub fn sample_rates(recs: &[WheelRecord; 2], v: f64, kappa: f64, r0: f64) -> (f64, f64) {
    let (mut se, mut we, mut sg, mut wg) = (0.0, 0.0, 0.0, 0.0);
    for (k, r) in recs.iter().enumerate() {
        let sigma = if k == 0 { 1.0 } else { -1.0 };
        for c in r.contacts().iter().filter(|c| c.normal_force > 0.0) {
            let (s, co) = (math::sin(c.angle), math::cos(c.angle));
            se += c.normal_force * sigma * c.creepage[1] * co;
            we += c.normal_force;
            if math::abs(c.angle) < TREAD_ANGLE {
                sg += c.normal_force * sigma * (c.creepage[2] + s / r0) / co;
                wg += c.normal_force;
            }
        }
    }
    let psi = if loaded(&recs[0]) {
        recs[0].yaw
    } else {
        recs[1].yaw
    };
    let e = if we > 0.0 { se / we } else { -psi };
    let g = if wg > 0.0 { sg / wg } else { kappa };
    (v * (e + psi), v * (g - kappa))
}

/// One wheelset sample moved by `[Δy, Δψ]` with its contacts recomputed (module docs).
pub fn correct_wheelset(
    veh: &Vehicle<'_>,
    w: usize,
    s: f64,
    recs: [WheelRecord; 2],
    shift: [f64; 2],
) -> Result<[WheelRecord; 2]> {
    if !loaded(&recs[0]) && !loaded(&recs[1]) {
        return Ok(recs);
    }
    let src = if loaded(&recs[0]) { &recs[0] } else { &recs[1] };
    let (eta, psi) = (src.eta, src.yaw);
    let v = veh.layout().speed();
    let kappa = veh.layout().curvature(s);
    let r0 = veh.params().geometry.nominal_radius;
    let (dy, dpsi) = sample_rates(&recs, v, kappa, r0);
    let (y1, psi1) = (eta + shift[0], psi + shift[1]);
    let res: WheelsetResult = veh.wheelset_contact(w, s, y1, psi1, dy, dpsi)?;
    let mut out = recs;
    for (k, o) in out.iter_mut().enumerate() {
        o.eta = y1;
        o.yaw = psi1;
        let total: f64 = recs[k]
            .contacts()
            .iter()
            .map(|c| c.normal_force.max(0.0))
            .sum();
        if total <= 0.0 {
            continue;
        }
        let mut list: Vec<_> = res.wheels[k]
            .contacts()
            .iter()
            .filter(|c| c.normal > 0.0)
            .copied()
            .collect();
        list.sort_by(|a, b| b.normal.total_cmp(&a.normal));
        list.truncate(MAX_RECORD_CONTACTS);
        list.sort_by(|a, b| a.y_wheel.total_cmp(&b.y_wheel));
        let sum: f64 = list.iter().map(|c| c.normal).sum();
        if list.is_empty() || !(sum > 0.0 && sum.is_finite()) {
            continue;
        }
        let mut rec = WheelRecord {
            eta: y1,
            yaw: psi1,
            ..WheelRecord::default()
        };
        for (slot, c) in rec.contacts.iter_mut().zip(&list) {
            *slot = ContactRecord {
                normal_force: c.normal * total / sum,
                creepage: c.creep,
                y_wheel: c.y_wheel,
                angle: c.angle,
            };
        }
        rec.n = list.len() as u8;
        *o = rec;
    }
    Ok(out)
}

/// The samples of a simplified step of strategy `qs` ([`Requilibration::correct`] on the
/// current `profiles`); `state` is made from the table's profiles on first use after an MBS run
/// (or a resume, or a `--table`).
pub(super) fn step_samples(
    state: &mut Option<Requilibration>,
    ctx: &super::run::Prepared<'_>,
    table_profiles: &[super::checkpoint::Knots],
    profiles: &[CliProfile],
    table: &Table<'_>,
) -> Result<Corrected> {
    let r = match state {
        Some(r) => r,
        None => {
            let tp: Vec<CliProfile> = table_profiles
                .iter()
                .map(|k| super::run::from_knots(k, "table profile"))
                .collect::<Result<_>>()?;
            let refs: Vec<&CliProfile> = tp.iter().collect();
            state.insert(Requilibration::new(ctx.set, &ctx.cases, &refs, &ctx.rails)?)
        }
    };
    let refs: Vec<&CliProfile> = profiles.iter().collect();
    r.correct(ctx.set, &ctx.cases, &refs, &ctx.rails, table)
}
