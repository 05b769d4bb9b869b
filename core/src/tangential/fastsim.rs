//! FASTSIM — Kalker's (1982) fast algorithm of the simplified theory of rolling contact, on a
//! Hertz ellipse (reference.md §3).
//!
//! # Patch frame and signs
//! `x` rolling (travel) direction, `y` lateral in the contact plane, `z` normal into the wheel
//! (right-handed: `y = z × x`; for a left wheel on a level rail `+y` points to the left, i.e.
//! toward the wheel's field side; for a right wheel toward the track centre). The ellipse is
//! `x²/a² + y²/b² ≤ 1`. Material enters at the leading edge `x = +a h(y)` and leaves at the
//! trailing edge (the patch moves in `+x`, material flows through it in `−x`).
//! Creepages: longitudinal `ξ`, lateral `η` (dimensionless), spin `φ` [1/m]. The rigid slip
//! of a material point at `(x, y)` relative to the rail, per unit rolled distance, is
//! `w = (ξ − φ y, η + φ x)`. **Forces and the moment are those on the wheel**, CONTACT/Kalker
//! sign: positive `ξ` gives negative `Fx`, positive `η` negative `Fy`; `Mz = ∫(x τy − y τx) dA`
//! about the patch centre, about `+z`.
//!
//! # Algorithm
//! Flexibilities (reference.md §3, CONTACT `simpflex`, classic Kalker, *no* CONTACT blending):
//! `L1 = 8a/(3 C11 G)`, `L2 = 8a/(3 C22 G)`, `L3 = π a √(a/b)/(4 G C23)` with `C_ij` from
//! [`crate::tangential::kalker`]. For every lateral strip (equal widths `Δy = 2b/NY`, centres
//! `Y_j = −1 + (j+½)·2/NY`) the strip `|x| ≤ a h_j`, `h_j = √(1 − Y_j²)`, is cut into NX
//! cells of equal length `Δx_j = 2 a h_j / NX` (Kalker's discretisation: every strip has the same
//! number of cells, so no cell lies outside the ellipse). Marching from the leading edge with
//! `τ = 0` there:
//! 1. trial `τ* = τ_prev − r Δs`, `r = (ξ/L1 − φ y/L3, η/L2 + φ x_mid/L3)`, `x_mid` the middle
//!    of the step `Δs` (exact for the linear `r` in adhesion);
//! 2. traction bound `g = μ p(x, y)`; if `|τ*| > g`, radial return `τ = g τ*/|τ*|` (slip),
//!    otherwise `τ = τ*` (adhesion).
//!
//! τ is evaluated at cell centres (first step half a cell) and integrated with the midpoint
//! rule; the discrete pressure field is scaled so that `Σ p ΔA = N` exactly (the scale differs
//! from the continuous `p0` by ~1e-3 at 50 × 50) — hence `|F| ≤ μN` holds exactly for every
//! input. (Kalker's own code evaluates τ at the downstream cell ends and refines strips near
//! the spin pole; that variant is not implemented, see docs/mechanics.md for the comparison.)
//! The normalised shape of the pressure field is precomputed once per grid
//! ([`Fastsim::new`]); it is separable: `1 − X² − Y² = h_j² (1 − s_i²)`, `X = h_j s_i`.
//!
//! # Traction bound ([`Bound`])
//! `Elliptic`: the Hertz pressure `p = p0 √(1 − X² − Y²)`; `Parabolic`: Kalker's FASTSIM
//! pressure `p = (2N/(πab))(1 − X² − Y²)`. The elliptic bound is the default because it is the
//! one used for wear: the CONTACT user guide (reference.md §3) notes that "the parabolical
//! traction bound permits 33 % higher tractions and consequent changes in the distribution of
//! wear or damage indicators … the elliptical traction bound is advised".
//!
//! # Slip for wear
//! As in the KTH method (method.md §1.3) the **elastic part of the slip is neglected**: a
//! slipping element has slip velocity `v_s = V |w|` (rigid slip at the element centre) and a
//! material point crossing it slides `s = |w| Δx_j` (per passage); adhesion elements have
//! `v_s = s = 0`. CONTACT's alternative (`m_solvpt.f90`, `modif_fastsim`) includes the elastic
//! displacement difference, `S = U − U' + W` with `U = L τ`; not implemented here.
//!
//! # Cost
//! The marching runs strip-interleaved (outer loop over the cell index, inner over strips):
//! the NY strips are independent recurrences, which keeps the FPU pipelines full. No heap; the
//! workspace (three `NX × NY` arrays plus `O(NX + NY)` scratch) lives in [`Fastsim`] and is
//! owned by the caller. For wear alone, [`FastsimStrips`] marches the same way without storing
//! the field (`O(NX + NY)` memory; each element's wear is summed per strip as it is marched).

use crate::math;
use crate::normal::hertz::Material;
use crate::tangential::kalker::{self, Coefficients, KalkerError};

/// Pressure distribution that bounds the tangential traction, `|τ| ≤ μ p`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Bound {
    /// Hertz (semi-ellipsoidal) pressure — default, advised for wear (module docs).
    #[default]
    Elliptic,
    /// Kalker's parabolic FASTSIM pressure (peak 4/3 of the Hertz `p0`).
    Parabolic,
}

/// Input of one tangential contact problem (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FastsimInput {
    /// Semi-axis in the rolling direction \[m\].
    pub a: f64,
    /// Lateral semi-axis \[m\].
    pub b: f64,
    /// Normal force \[N\].
    pub normal_force: f64,
    /// Longitudinal creepage ξ [-].
    pub xi: f64,
    /// Lateral creepage η [-].
    pub eta: f64,
    /// Spin creepage φ [1/m].
    pub phi: f64,
    /// Coefficient of friction μ [-].
    pub mu: f64,
    /// Rolling speed V [m/s] (only scales the slip velocities).
    pub speed: f64,
    /// Traction bound.
    pub bound: Bound,
}

impl FastsimInput {
    /// Input on the patch of a Hertz solution (`a`, `b`, `N = 2π a b p0 / 3`), elliptic bound.
    pub fn from_hertz(
        patch: &crate::normal::hertz::HertzPatch,
        xi: f64,
        eta: f64,
        phi: f64,
        mu: f64,
        speed: f64,
    ) -> Self {
        FastsimInput {
            a: patch.a,
            b: patch.b,
            normal_force: patch.normal_force(),
            xi,
            eta,
            phi,
            mu,
            speed,
            bound: Bound::Elliptic,
        }
    }
}

/// Totals of one FASTSIM solution. Forces on the wheel (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FastsimResult {
    /// Longitudinal force on the wheel \[N\].
    pub fx: f64,
    /// Lateral force on the wheel \[N\].
    pub fy: f64,
    /// Spin moment on the wheel about `+z` through the patch centre [N·m].
    pub mz: f64,
    /// Area fraction of slipping elements [-].
    pub slip_fraction: f64,
    /// Flexibilities `[L1, L2, L3]` [m/Pa].
    pub flexibility: [f64; 3],
    /// Kalker coefficients used.
    pub coefficients: Coefficients,
}

impl FastsimResult {
    const ZERO: FastsimResult = FastsimResult {
        fx: 0.0,
        fy: 0.0,
        mz: 0.0,
        slip_fraction: 0.0,
        flexibility: [0.0; 3],
        coefficients: Coefficients {
            c11: 0.0,
            c22: 0.0,
            c23: 0.0,
        },
    };
}

/// One element of the last solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Element {
    /// Centre (or node) `x` in the patch frame \[m\].
    pub x: f64,
    /// Strip centre `y` \[m\].
    pub y: f64,
    /// Element length `Δx_j` \[m\].
    pub dx: f64,
    /// Element width `Δy` \[m\].
    pub dy: f64,
    /// Hertz (elliptic) pressure at the element, discrete-scaled as in the solve \[Pa\].
    pub pressure: f64,
    /// Traction on the wheel `(τx, τy)` \[Pa\].
    pub traction: [f64; 2],
    /// `true` if the element slips.
    pub slip: bool,
    /// Rigid slip velocity `V |w|` [m/s] (0 in adhesion).
    pub slip_velocity: f64,
    /// Sliding distance of a material point crossing the element, `|w| Δx` \[m\] (0 in adhesion).
    pub sliding_distance: f64,
}

/// Invalid FASTSIM input.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum FastsimError {
    /// `NX == 0` or `NY == 0`.
    EmptyGrid,
    /// An input is NaN or infinite.
    NonFinite,
    /// A semi-axis is not positive while `N > 0` (or negative).
    NonPositiveAxis,
    /// Negative normal force.
    NegativeForce,
    /// Negative friction coefficient.
    NegativeFriction,
    /// Negative rolling speed.
    NegativeSpeed,
    /// Invalid material constants.
    InvalidMaterial,
    /// The Kalker coefficients could not be evaluated.
    Kalker(KalkerError),
}

impl core::fmt::Display for FastsimError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            FastsimError::EmptyGrid => f.write_str("FASTSIM: empty grid"),
            FastsimError::NonFinite => f.write_str("FASTSIM: non-finite input"),
            FastsimError::NonPositiveAxis => f.write_str("FASTSIM: semi-axis not positive"),
            FastsimError::NegativeForce => f.write_str("FASTSIM: negative normal force"),
            FastsimError::NegativeFriction => f.write_str("FASTSIM: negative friction coefficient"),
            FastsimError::NegativeSpeed => f.write_str("FASTSIM: negative rolling speed"),
            FastsimError::InvalidMaterial => f.write_str("FASTSIM: invalid material"),
            FastsimError::Kalker(_) => f.write_str("FASTSIM"),
        }
    }
}

/// The wrapped error of a variant that wraps another core error is its
/// [`source`](core::error::Error::source), and the variant's `Display` names only the context:
/// print the whole chain with [`crate::error::chain`] (or anyhow's `{:#}`).
impl core::error::Error for FastsimError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            FastsimError::Kalker(e) => Some(e),
            _ => None,
        }
    }
}

impl From<KalkerError> for FastsimError {
    fn from(e: KalkerError) -> Self {
        FastsimError::Kalker(e)
    }
}

/// Flexibilities `[L1, L2, L3]` [m/Pa] and the Kalker coefficients (reference.md §3).
pub fn flexibilities(
    a: f64,
    b: f64,
    material: &Material,
) -> Result<([f64; 3], Coefficients), FastsimError> {
    if !material.is_valid() {
        return Err(FastsimError::InvalidMaterial);
    }
    let c = kalker::coefficients(a, b, material.poisson)?;
    let g = material.shear_modulus;
    let l1 = 8.0 * a / (3.0 * c.c11 * g);
    let l2 = 8.0 * a / (3.0 * c.c22 * g);
    let l3 = math::PI * a * math::sqrt(a / b) / (4.0 * g * c.c23);
    Ok(([l1, l2, l3], c))
}

/// Per-strip constants of the current solve (scratch).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Strip {
    /// Strip centre y \[m\].
    pub(crate) y: f64,
    /// Half length a h_j \[m\].
    half: f64,
    /// Cell length Δx_j \[m\].
    pub(crate) dx: f64,
    /// ξ/L1 − φ y/L3 times Δx_j.
    rx_dx: f64,
    /// ξ − φ y (rigid slip, x component).
    wx: f64,
    /// μ × (pressure scale) for this strip: bound = gfac · q_i.
    gfac: f64,
}

/// Structure-of-arrays scratch of [`Fastsim::solve`].
#[derive(Debug, Clone)]
struct Scratch<const NY: usize> {
    rx: [f64; NY],
    gf: [f64; NY],
    half: [f64; NY],
    dx: [f64; NY],
    wx: [f64; NY],
    cx: [f64; NY],
    cy: [f64; NY],
    a0: [f64; NY],
    a1: [f64; NY],
    a2: [f64; NY],
    a3: [f64; NY],
}

impl<const NY: usize> Scratch<NY> {
    const fn new() -> Self {
        Scratch {
            rx: [0.0; NY],
            gf: [0.0; NY],
            half: [0.0; NY],
            dx: [0.0; NY],
            wx: [0.0; NY],
            cx: [0.0; NY],
            cy: [0.0; NY],
            a0: [0.0; NY],
            a1: [0.0; NY],
            a2: [0.0; NY],
            a3: [0.0; NY],
        }
    }
}

/// The normalised grid of [`Fastsim::new`] and [`FastsimStrips::init`]: strip centres `Y_j`,
/// `h_j`, cell positions `s_i`, step midpoints and lengths, `√(1 − s_i²)`, `1 − s_i²`; returns
/// the discrete integrals of the elliptic and parabolic fields (one function, so both types use
/// bit-identical tables).
#[allow(clippy::too_many_arguments)]
fn grid_tables<const NX: usize, const NY: usize>(
    ys: &mut [f64; NY],
    hs: &mut [f64; NY],
    ss: &mut [f64; NX],
    smid: &mut [f64; NX],
    steps: &mut [f64; NX],
    q_ell: &mut [f64; NX],
    q_par: &mut [f64; NX],
) -> (f64, f64) {
    let dyn_ = 2.0 / NY as f64;
    for (j, (y, h)) in ys.iter_mut().zip(hs.iter_mut()).enumerate() {
        *y = -1.0 + (j as f64 + 0.5) * dyn_;
        *h = math::sqrt(1.0 - *y * *y);
    }
    let cell = 2.0 / NX as f64;
    for (i, (((s, sm), st), (qe, qp))) in ss
        .iter_mut()
        .zip(smid.iter_mut())
        .zip(steps.iter_mut())
        .zip(q_ell.iter_mut().zip(q_par.iter_mut()))
        .enumerate()
    {
        let si = 1.0 - (i as f64 + 0.5) * cell;
        // 1 on every row but the first: `FastsimStrips` relies on it (`march_strip`).
        let stp = if i == 0 { 0.5 } else { 1.0 };
        *s = si;
        *st = stp;
        *sm = si + 0.5 * stp * cell;
        let u = (1.0 - si * si).max(0.0);
        *qp = u;
        *qe = math::sqrt(u);
    }
    let sq_e: f64 = q_ell.iter().sum::<f64>() * cell;
    let sq_p: f64 = q_par.iter().sum::<f64>() * cell;
    let mut ie = 0.0;
    let mut ip = 0.0;
    for h in hs.iter() {
        ie += h * h * sq_e * dyn_;
        ip += h * h * h * sq_p * dyn_;
    }
    (ie, ip)
}

/// Check the input of a solve (shared by [`Fastsim::solve`] and [`FastsimStrips::solve`]).
fn check_input(input: &FastsimInput, material: &Material) -> Result<(), FastsimError> {
    let FastsimInput {
        a,
        b,
        normal_force: n,
        xi,
        eta,
        phi,
        mu,
        speed,
        ..
    } = *input;
    let all = [a, b, n, xi, eta, phi, mu, speed];
    if all.iter().any(|v| !v.is_finite()) {
        return Err(FastsimError::NonFinite);
    }
    if n < 0.0 {
        return Err(FastsimError::NegativeForce);
    }
    if mu < 0.0 {
        return Err(FastsimError::NegativeFriction);
    }
    if speed < 0.0 {
        return Err(FastsimError::NegativeSpeed);
    }
    if a < 0.0 || b < 0.0 || (n > 0.0 && (a == 0.0 || b == 0.0)) {
        return Err(FastsimError::NonPositiveAxis);
    }
    if !material.is_valid() {
        return Err(FastsimError::InvalidMaterial);
    }
    Ok(())
}

/// FASTSIM grid and workspace: `NX` cells per strip, `NY` strips. See the module docs.
///
/// About `3·NX·NY·8` bytes; create once (e.g. in a `static` or a `Box` in std code) and reuse.
#[derive(Debug, Clone)]
pub struct Fastsim<const NX: usize, const NY: usize> {
    /// Normalised strip centres Y_j and h_j = √(1−Y_j²).
    ys: [f64; NY],
    hs: [f64; NY],
    /// Normalised positions s_i of the evaluation points (leading edge first).
    ss: [f64; NX],
    /// Midpoints of the steps leading to s_i, and step lengths in cells.
    smid: [f64; NX],
    step: [f64; NX],
    /// √(1 − s_i²) (elliptic) and 1 − s_i² (parabolic).
    q_ell: [f64; NX],
    q_par: [f64; NX],
    /// Discrete integrals Σ_j Σ_i h_j^k q_i (2/NX)(2/NY) of the two normalised fields.
    int_ell: f64,
    int_par: f64,
    strips: [Strip; NY],
    scratch: Scratch<NY>,
    tx: [[f64; NY]; NX],
    ty: [[f64; NY]; NX],
    /// |w|² of slipping elements; −1 marks adhesion.
    w2: [[f64; NY]; NX],
    /// Number of slipping elements per row `i` (lets the wear kernel skip adhesion rows).
    row_slips: [u32; NX],
    // last solution
    a: f64,
    b: f64,
    p_scale: f64,
    speed: f64,
    solved: bool,
}

/// The KTH/Jendel grid, 50 × 50 elements.
pub type Fastsim50 = Fastsim<50, 50>;

impl<const NX: usize, const NY: usize> Fastsim<NX, NY> {
    /// New grid; precomputes the normalised pressure field. Fails for an empty grid.
    pub fn new() -> Result<Self, FastsimError> {
        if NX == 0 || NY == 0 {
            return Err(FastsimError::EmptyGrid);
        }
        let mut f = Fastsim {
            ys: [0.0; NY],
            hs: [0.0; NY],
            ss: [0.0; NX],
            smid: [0.0; NX],
            step: [0.0; NX],
            q_ell: [0.0; NX],
            q_par: [0.0; NX],
            int_ell: 0.0,
            int_par: 0.0,
            strips: [Strip::default(); NY],
            scratch: Scratch::new(),
            tx: [[0.0; NY]; NX],
            ty: [[0.0; NY]; NX],
            w2: [[0.0; NY]; NX],
            row_slips: [0; NX],
            a: 0.0,
            b: 0.0,
            p_scale: 0.0,
            speed: 0.0,
            solved: false,
        };
        let (ie, ip) = grid_tables(
            &mut f.ys,
            &mut f.hs,
            &mut f.ss,
            &mut f.smid,
            &mut f.step,
            &mut f.q_ell,
            &mut f.q_par,
        );
        f.int_ell = ie;
        f.int_par = ip;
        Ok(f)
    }

    /// Solve one tangential problem; the element fields are kept for [`Self::element`] and
    /// the wear module.
    ///
    /// `N = 0` (with `a, b ≥ 0`) returns zero forces and an all-zero, non-slipping field.
    pub fn solve(
        &mut self,
        input: &FastsimInput,
        material: &Material,
    ) -> Result<FastsimResult, FastsimError> {
        let FastsimInput {
            a,
            b,
            normal_force: n,
            xi,
            eta,
            phi,
            mu,
            speed,
            bound,
        } = *input;
        self.solved = false;
        check_input(input, material)?;
        if n == 0.0 {
            self.clear_field(a, b, speed);
            return Ok(FastsimResult::ZERO);
        }
        let (flex, coef) = flexibilities(a, b, material)?;
        let [l1, l2, l3] = flex;

        // Pressure scale: p = p_scale · h_j q_i (elliptic) resp. p_scale · h_j² q_i (parabolic).
        // Discrete-exact scales: Σ p ΔA = N for the bound's pressure shape.
        let bound_scale = match bound {
            Bound::Elliptic => n / (a * b * self.int_ell),
            Bound::Parabolic => n / (a * b * self.int_par),
        };
        // Elliptic (Hertz) pressure used for wear / reported per element.
        self.p_scale = n / (a * b * self.int_ell);
        self.a = a;
        self.b = b;
        self.speed = speed;

        let cell = 2.0 / NX as f64;
        for ((st, &yn), &h) in self
            .strips
            .iter_mut()
            .zip(self.ys.iter())
            .zip(self.hs.iter())
        {
            let y = b * yn;
            let dx = a * h * cell;
            st.y = y;
            st.half = a * h;
            st.dx = dx;
            st.rx_dx = (xi / l1 - phi * y / l3) * dx;
            st.wx = xi - phi * y;
            st.gfac = mu
                * bound_scale
                * match bound {
                    Bound::Elliptic => h,
                    Bound::Parabolic => h * h,
                };
        }
        let q = match bound {
            Bound::Elliptic => &self.q_ell,
            Bound::Parabolic => &self.q_par,
        };
        // Structure-of-arrays scratch so that the inner (strip) loop vectorises.
        let sc = &mut self.scratch;
        for (j, st) in self.strips.iter().enumerate() {
            if let (Some(rx), Some(gf), Some(hf), Some(dx), Some(wx)) = (
                sc.rx.get_mut(j),
                sc.gf.get_mut(j),
                sc.half.get_mut(j),
                sc.dx.get_mut(j),
                sc.wx.get_mut(j),
            ) {
                *rx = st.rx_dx;
                *gf = st.gfac;
                *hf = st.half;
                *dx = st.dx;
                *wx = st.wx;
            }
        }
        sc.cx = [0.0; NY];
        sc.cy = [0.0; NY];
        sc.a0 = [0.0; NY];
        sc.a1 = [0.0; NY];
        sc.a2 = [0.0; NY];
        sc.a3 = [0.0; NY];
        let eta_l2 = eta / l2;
        let phi_l3 = phi / l3;
        for (i, (((row_x, row_y), row_w), nslip)) in self
            .tx
            .iter_mut()
            .zip(self.ty.iter_mut())
            .zip(self.w2.iter_mut())
            .zip(self.row_slips.iter_mut())
            .enumerate()
        {
            let (Some(&si), Some(&smid), Some(&stp), Some(&qi)) =
                (self.ss.get(i), self.smid.get(i), self.step.get(i), q.get(i))
            else {
                break;
            };
            let mut count = 0u32;
            // `j < NY` on `[_; NY]` arrays: bounds proven by the loop range.
            for j in 0..NY {
                let half = sc.half[j];
                let ds = stp * sc.dx[j];
                let txn = sc.cx[j] - sc.rx[j] * stp;
                let tyn = sc.cy[j] - (eta_l2 + phi_l3 * half * smid) * ds;
                let g = sc.gf[j] * qi;
                let r2 = txn * txn + tyn * tyn;
                let (tx, ty) = if r2 > g * g {
                    // slip: radial return onto the bound
                    let f = g / math::sqrt(r2);
                    let wx = sc.wx[j];
                    let wy = eta + phi * half * si;
                    row_w[j] = wx * wx + wy * wy;
                    count += 1;
                    sc.a3[j] += 1.0;
                    (txn * f, tyn * f)
                } else {
                    row_w[j] = -1.0;
                    (txn, tyn)
                };
                sc.cx[j] = tx;
                sc.cy[j] = ty;
                row_x[j] = tx;
                row_y[j] = ty;
                sc.a0[j] += tx;
                sc.a1[j] += ty;
                sc.a2[j] += si * ty;
            }
            *nslip = count;
        }
        // Totals: element area Δx_j Δy.
        let dy = 2.0 * b / NY as f64;
        let (mut fx, mut fy, mut mz, mut slip_area, mut area) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (j, st) in self.strips.iter().enumerate() {
            let (Some(a0), Some(a1), Some(a2), Some(a3)) =
                (sc.a0.get(j), sc.a1.get(j), sc.a2.get(j), sc.a3.get(j))
            else {
                break;
            };
            let da = st.dx * dy;
            fx += a0 * da;
            fy += a1 * da;
            mz += (st.half * a2 - st.y * a0) * da;
            slip_area += a3 * da;
            area += NX as f64 * da;
        }
        self.solved = true;
        Ok(FastsimResult {
            fx,
            fy,
            mz,
            slip_fraction: if area > 0.0 { slip_area / area } else { 0.0 },
            flexibility: flex,
            coefficients: coef,
        })
    }

    fn clear_field(&mut self, a: f64, b: f64, speed: f64) {
        for row in self
            .tx
            .iter_mut()
            .chain(self.ty.iter_mut())
            .chain(self.w2.iter_mut())
        {
            *row = [0.0; NY];
        }
        for row in self.w2.iter_mut() {
            *row = [-1.0; NY];
        }
        self.row_slips = [0; NX];
        let cell = 2.0 / NX as f64;
        for (st, (&yn, &h)) in self
            .strips
            .iter_mut()
            .zip(self.ys.iter().zip(self.hs.iter()))
        {
            *st = Strip {
                y: b * yn,
                half: a * h,
                dx: a * h * cell,
                ..Strip::default()
            };
        }
        self.a = a;
        self.b = b;
        self.p_scale = 0.0;
        self.speed = speed;
        self.solved = true;
    }

    /// `true` after a successful [`Self::solve`].
    pub fn is_solved(&self) -> bool {
        self.solved
    }

    /// Element `i` (0 = leading edge … NX−1 = trailing edge) of strip `j` (0 = most negative
    /// `y`) of the last solution; `None` if out of range or nothing solved yet.
    pub fn element(&self, i: usize, j: usize) -> Option<Element> {
        if !self.solved {
            return None;
        }
        let st = self.strips.get(j)?;
        let h = *self.hs.get(j)?;
        let s = *self.ss.get(i)?;
        let q = *self.q_ell.get(i)?;
        let w2 = *self.w2.get(i)?.get(j)?;
        let w = if w2 > 0.0 { math::sqrt(w2) } else { 0.0 };
        Some(Element {
            x: st.half * s,
            y: st.y,
            dx: st.dx,
            dy: 2.0 * self.b / NY as f64,
            pressure: self.p_scale * h * q,
            traction: [*self.tx.get(i)?.get(j)?, *self.ty.get(i)?.get(j)?],
            slip: w2 >= 0.0,
            slip_velocity: self.speed * w,
            sliding_distance: w * st.dx,
        })
    }

    /// Borrowed view of the last solution for the wear kernel; `None` if not solved.
    pub(crate) fn wear_view(&self) -> Option<WearView<'_, NX, NY>> {
        if !self.solved {
            return None;
        }
        Some(WearView {
            strips: &self.strips,
            hs: &self.hs,
            q_ell: &self.q_ell,
            w2: &self.w2,
            row_slips: &self.row_slips,
            p_scale: self.p_scale,
            speed: self.speed,
            dy: 2.0 * self.b / NY as f64,
        })
    }

    /// Lateral element width `2b/NY` of the last solution \[m\].
    pub fn strip_width(&self) -> f64 {
        2.0 * self.b / NY as f64
    }
}

/// Read-only view of a solved field (used by `wear`).
pub(crate) struct WearView<'a, const NX: usize, const NY: usize> {
    pub(crate) strips: &'a [Strip; NY],
    pub(crate) hs: &'a [f64; NY],
    pub(crate) q_ell: &'a [f64; NX],
    pub(crate) w2: &'a [[f64; NY]; NX],
    pub(crate) row_slips: &'a [u32; NX],
    pub(crate) p_scale: f64,
    pub(crate) speed: f64,
    pub(crate) dy: f64,
}

/// A slipping element as [`FastsimStrips::solve_elements`] hands it to the wear kernel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipElement {
    /// Strip index `j` (`0..NY`, lateral).
    pub strip: usize,
    /// Cell length `Δx_j` of the strip \[m\] (the wear kernel's `s = |w| Δx`).
    pub dx: f64,
    /// Elliptic (Hertz) element pressure `p` \[Pa\].
    pub pressure: f64,
    /// Rigid slip `|w|` \[-\] (`> 0`).
    pub slip: f64,
    /// Slip velocity `V|w|` \[m/s\].
    pub slip_velocity: f64,
}

/// Constants of one solve of [`FastsimStrips::solve_elements`] used by every row.
struct Row {
    l1: f64,
    l3: f64,
    eta: f64,
    phi: f64,
    eta_l2: f64,
    phi_l3: f64,
    p_scale: f64,
    speed: f64,
}

/// Constants of one strip of [`FastsimStrips::solve_elements`]: its bit in the row masks,
/// `Δx_j`, `(ξ/L1 − φ y_j/L3) Δx_j`, the bound factor and `φ/L3 · a h_j`.
struct StripAt {
    bit: u64,
    dx: f64,
    rx: f64,
    gf: f64,
    c3: f64,
}

/// March the tangential stresses of one strip from the leading edge (the stress recurrence of
/// [`FastsimStrips::solve_elements`], the state in registers), marking its slipping elements
/// in `slips[i]`. The step is half a cell on the first row only (`grid_tables`); elsewhere it
/// is 1 and `stp · x` is `x` exactly, so the other rows skip those two products.
#[inline(always)]
fn march_strip<const NX: usize>(
    c: &Row,
    st: StripAt,
    (smid, step, q): (&[f64; NX], &[f64; NX], &[f64; NX]),
    slips: &mut [u64; NX],
) {
    let stress = |cx: f64, cy: f64, ds: f64, rxs: f64, smid: f64, qi: f64| {
        let txn = cx - rxs;
        let tyn = cy - (c.eta_l2 + st.c3 * smid) * ds;
        let g = st.gf * qi;
        let r2 = txn * txn + tyn * tyn;
        if r2 > g * g {
            let f = g / math::sqrt(r2);
            (txn * f, tyn * f, true)
        } else {
            (txn, tyn, false)
        }
    };
    let rows = smid
        .iter()
        .zip(step.iter())
        .zip(q.iter().zip(slips.iter_mut()));
    let (mut cx, mut cy) = (0.0f64, 0.0f64);
    for (i, ((&sm, &stp), (&qi, m))) in rows.enumerate() {
        // Row 0: the half step (`stp · Δx_j`, `rx · stp`); rows ≥ 1 have `stp = 1`.
        let (tx, ty, slip) = if i == 0 {
            stress(cx, cy, stp * st.dx, st.rx * stp, sm, qi)
        } else {
            stress(cx, cy, st.dx, st.rx, sm, qi)
        };
        if slip {
            *m |= st.bit;
        }
        cx = tx;
        cy = ty;
    }
}

/// [`march_strip`] on two strips at once: each lane the same operations in the same order
/// (IEEE packed and scalar arithmetic agree bit for bit), so the same stresses and marks.
#[inline(always)]
fn march_pair<const NX: usize>(
    c: &Row,
    [sa, sb]: [StripAt; 2],
    (smid, step, q): (&[f64; NX], &[f64; NX], &[f64; NX]),
    slips: &mut [u64; NX],
) {
    let rows = smid
        .iter()
        .zip(step.iter())
        .zip(q.iter().zip(slips.iter_mut()));
    let (mut cx, mut cy) = ([0.0f64; 2], [0.0f64; 2]);
    for (i, ((&sm, &stp), (&qi, m))) in rows.enumerate() {
        // Row 0: the half step (`stp · Δx_j`, `rx · stp`); rows ≥ 1 have `stp = 1`.
        let (ds, rxs) = if i == 0 {
            ([stp * sa.dx, stp * sb.dx], [sa.rx * stp, sb.rx * stp])
        } else {
            ([sa.dx, sb.dx], [sa.rx, sb.rx])
        };
        let txn = [cx[0] - rxs[0], cx[1] - rxs[1]];
        let tyn = [
            cy[0] - (c.eta_l2 + sa.c3 * sm) * ds[0],
            cy[1] - (c.eta_l2 + sb.c3 * sm) * ds[1],
        ];
        let g = [sa.gf * qi, sb.gf * qi];
        let r2 = [
            txn[0] * txn[0] + tyn[0] * tyn[0],
            txn[1] * txn[1] + tyn[1] * tyn[1],
        ];
        let slip = [r2[0] > g[0] * g[0], r2[1] > g[1] * g[1]];
        cx = txn;
        cy = tyn;
        if slip[0] | slip[1] {
            if slip[0] {
                let f = g[0] / math::sqrt(r2[0]);
                cx[0] = txn[0] * f;
                cy[0] = tyn[0] * f;
                *m |= sa.bit;
            }
            if slip[1] {
                let f = g[1] / math::sqrt(r2[1]);
                cx[1] = txn[1] * f;
                cy[1] = tyn[1] * f;
                *m |= sb.bit;
            }
        }
    }
}

/// Streaming FASTSIM for wear: the same marching as [`Fastsim::solve`] (bit for bit: the same
/// operations in the same order), but no `NX × NY` field is stored. Every slipping element
/// hands its pressure and slip velocity to a caller's kernel as soon as it is marched, and only
/// the per-strip sums `Σ_i k p_i |w_i|` are kept: `O(NX + NY)` memory (≈ 6 KB at 50 × 50
/// instead of ≈ 62 KB). Strips are independent recurrences in FASTSIM, and the wear of a strip
/// needs only the slip and the pressure of its own elements (method.md §1.3), so nothing is
/// lost for wear; forces and per-element queries are not available (use [`Fastsim`]).
/// [`crate::wear::streamed_patch_wear`] is the Archard/Jendel kernel on it.
#[derive(Debug, Clone)]
pub struct FastsimStrips<const NX: usize, const NY: usize> {
    ys: [f64; NY],
    hs: [f64; NY],
    ss: [f64; NX],
    smid: [f64; NX],
    step: [f64; NX],
    q_ell: [f64; NX],
    q_par: [f64; NX],
    int_ell: f64,
    int_par: f64,
    half: [f64; NY],
    dx: [f64; NY],
    wx: [f64; NY],
    /// Slipping elements of the current block of ≤ 64 strips: bit `j − j0` of row `i`.
    slips: [u64; NX],
    /// Σ_i k p_i |w_i| per strip of the last solve.
    acc: [f64; NY],
    b: f64,
    ready: bool,
    solved: bool,
}

impl<const NX: usize, const NY: usize> Default for FastsimStrips<NX, NY> {
    fn default() -> Self {
        Self::empty()
    }
}

impl<const NX: usize, const NY: usize> FastsimStrips<NX, NY> {
    /// An all-zero workspace that refuses to solve until [`Self::init`] (a `const` initialiser,
    /// e.g. for a `static`: no temporary on the stack).
    pub const fn empty() -> Self {
        Self {
            ys: [0.0; NY],
            hs: [0.0; NY],
            ss: [0.0; NX],
            smid: [0.0; NX],
            step: [0.0; NX],
            q_ell: [0.0; NX],
            q_par: [0.0; NX],
            int_ell: 0.0,
            int_par: 0.0,
            half: [0.0; NY],
            dx: [0.0; NY],
            wx: [0.0; NY],
            slips: [0; NX],
            acc: [0.0; NY],
            b: 0.0,
            ready: false,
            solved: false,
        }
    }

    /// Precompute the normalised grid in place (as [`Fastsim::new`]). Fails for an empty grid.
    pub fn init(&mut self) -> Result<(), FastsimError> {
        self.ready = false;
        self.solved = false;
        if NX == 0 || NY == 0 {
            return Err(FastsimError::EmptyGrid);
        }
        let (ie, ip) = grid_tables(
            &mut self.ys,
            &mut self.hs,
            &mut self.ss,
            &mut self.smid,
            &mut self.step,
            &mut self.q_ell,
            &mut self.q_par,
        );
        self.int_ell = ie;
        self.int_par = ip;
        self.ready = true;
        Ok(())
    }

    /// New initialised workspace (by value; see [`Self::empty`] + [`Self::init`] to avoid the
    /// temporary).
    pub fn new() -> Result<Self, FastsimError> {
        let mut f = Self::empty();
        f.init()?;
        Ok(f)
    }

    /// March one tangential problem (as [`Fastsim::solve`]) and sum, per strip,
    /// `k(p, V|w|) · p · |w|` over its slipping elements with `|w| > 0`, where `p` is the
    /// elliptic (Hertz) element pressure \[Pa\] and `V|w|` the slip velocity \[m/s\], in the
    /// order of the elements from the leading edge (the order of the wear kernel on a stored
    /// field). `N = 0` gives all-zero sums.
    pub fn solve(
        &mut self,
        input: &FastsimInput,
        material: &Material,
        mut k: impl FnMut(f64, f64) -> f64,
    ) -> Result<(), FastsimError> {
        self.solve_elements(input, material, |e| k(e.pressure, e.slip_velocity))
    }

    /// [`Self::solve`] with the kernel given the whole [`SlipElement`] (its strip and cell
    /// length besides `p` and `V|w|`: an observer can place the element's wear, e.g. the wear
    /// diagnostics of the host). The sums are those of [`Self::solve`], bit for bit: the kernel
    /// only returns `k`, the marching and the sums are the same operations in the same order.
    /// The kernel is called row by row from the leading edge, strips ascending within a row
    /// (for `NY > 64`: so per block of 64 strips, block after block); every strip's elements
    /// come in marching order.
    pub fn solve_elements(
        &mut self,
        input: &FastsimInput,
        material: &Material,
        mut k: impl FnMut(&SlipElement) -> f64,
    ) -> Result<(), FastsimError> {
        let FastsimInput {
            a,
            b,
            normal_force: n,
            xi,
            eta,
            phi,
            mu,
            speed,
            bound,
        } = *input;
        self.solved = false;
        if !self.ready {
            return Err(FastsimError::EmptyGrid);
        }
        check_input(input, material)?;
        let cell = 2.0 / NX as f64;
        self.acc = [0.0; NY];
        self.b = b;
        if n == 0.0 {
            for (dx, &h) in self.dx.iter_mut().zip(self.hs.iter()) {
                *dx = a * h * cell;
            }
            self.solved = true;
            return Ok(());
        }
        let (flex, _) = flexibilities(a, b, material)?;
        let [l1, l2, l3] = flex;
        let bound_scale = match bound {
            Bound::Elliptic => n / (a * b * self.int_ell),
            Bound::Parabolic => n / (a * b * self.int_par),
        };
        let p_scale = n / (a * b * self.int_ell);
        let c = Row {
            l1,
            l3,
            eta,
            phi,
            eta_l2: eta / l2,
            phi_l3: phi / l3,
            p_scale,
            speed,
        };
        // Strips are independent recurrences (module docs): the stresses are marched strip by
        // strip with the strip's state in registers, the slipping elements marked per row;
        // then the wear kernel runs over the marked elements row by row, strips ascending —
        // the order of a row-by-row march. Blocks of 64 strips (one bit mask per row).
        let mut j0 = 0usize;
        while j0 < NY {
            let j1 = NY.min(j0 + 64);
            self.slips = [0; NX];
            // Strips two at a time (the two recurrences side by side: packed arithmetic on a
            // host; each lane the same operations as one strip), an odd last one alone.
            let mut j = j0;
            let set = (a, b, xi, phi, mu, bound_scale, bound);
            while j < j1 {
                let Some(sa) = self.strip_setup(j, j0, &c, set, cell) else {
                    break;
                };
                // Two strips at once only where the pair maps to packed arithmetic (x86-64,
                // SSE2); elsewhere (Cortex-M4F) one strip at a time, which is smaller code and,
                // lane for lane the same IEEE operations, bit-identical (the firmware digest
                // checks host = target).
                let pair = if cfg!(target_arch = "x86_64") && j + 1 < j1 {
                    self.strip_setup(j + 1, j0, &c, set, cell)
                } else {
                    None
                };
                let q = match bound {
                    Bound::Elliptic => &self.q_ell,
                    Bound::Parabolic => &self.q_par,
                };
                if let Some(sb) = pair {
                    march_pair(&c, [sa, sb], (&self.smid, &self.step, q), &mut self.slips);
                    j += 2;
                } else {
                    march_strip(&c, sa, (&self.smid, &self.step, q), &mut self.slips);
                    j += 1;
                }
            }
            for (&m, (&si, &qe)) in self.slips.iter().zip(self.ss.iter().zip(self.q_ell.iter())) {
                let mut mask = m;
                while mask != 0 {
                    let j = j0 + mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    let (Some(&half), Some(&wx), Some(&h), Some(&dx)) = (
                        self.half.get(j),
                        self.wx.get(j),
                        self.hs.get(j),
                        self.dx.get(j),
                    ) else {
                        break;
                    };
                    let wy = c.eta + c.phi * half * si;
                    let w2 = wx * wx + wy * wy;
                    if w2 > 0.0 {
                        let w = math::sqrt(w2);
                        let p = c.p_scale * h * qe;
                        let kk = k(&SlipElement {
                            strip: j,
                            dx,
                            pressure: p,
                            slip: w,
                            slip_velocity: c.speed * w,
                        });
                        if let Some(a) = self.acc.get_mut(j) {
                            *a += kk * p * w;
                        }
                    }
                }
            }
            j0 = j1;
        }
        self.solved = true;
        Ok(())
    }

    /// The constants of strip `j` (block from `j0`) of a solve, storing its `a h_j`, `Δx_j`
    /// and `ξ − φ y_j` for the wear pass; `None` out of range.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn strip_setup(
        &mut self,
        j: usize,
        j0: usize,
        c: &Row,
        (a, b, xi, phi, mu, bound_scale, bound): (f64, f64, f64, f64, f64, f64, Bound),
        cell: f64,
    ) -> Option<StripAt> {
        let (&yn, &h) = (self.ys.get(j)?, self.hs.get(j)?);
        let y = b * yn;
        let dx = a * h * cell;
        let gf = mu
            * bound_scale
            * match bound {
                Bound::Elliptic => h,
                Bound::Parabolic => h * h,
            };
        let rx = (xi / c.l1 - phi * y / c.l3) * dx;
        let half = a * h;
        *self.half.get_mut(j)? = half;
        *self.dx.get_mut(j)? = dx;
        *self.wx.get_mut(j)? = xi - phi * y;
        Some(StripAt {
            bit: 1u64 << (j - j0),
            dx,
            rx,
            gf,
            // `φ/L3 · a h_j · s̄_i` is `(φ/L3 · a h_j) · s̄_i`
            c3: c.phi_l3 * half,
        })
    }

    /// `true` after a successful [`Self::solve`].
    pub fn is_solved(&self) -> bool {
        self.solved
    }

    /// Lateral element width `2b/NY` of the last solution \[m\].
    pub fn strip_width(&self) -> f64 {
        2.0 * self.b / NY as f64
    }

    /// Strip `j` of the last solution: centre `y` \[m\], cell length `Δx_j` \[m\] and the sum of
    /// the kernel (see [`Self::solve`]); `None` out of range or before a solve.
    pub fn strip(&self, j: usize) -> Option<(f64, f64, f64)> {
        if !self.solved {
            return None;
        }
        Some((
            self.b * *self.ys.get(j)?,
            *self.dx.get(j)?,
            *self.acc.get(j)?,
        ))
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::boxed::Box;

    fn mat() -> Material {
        Material::default()
    }

    /// tractcurv data (reference.md §3), SI.
    fn tractcurv(xi: f64, bound: Bound) -> FastsimInput {
        FastsimInput {
            a: 6.304e-3,
            b: 12.61e-3,
            normal_force: 106_700.0,
            xi,
            eta: 0.0,
            phi: 0.0,
            mu: 0.33,
            speed: 10.0,
            bound,
        }
    }

    #[test]
    fn flexibilities_match_contact() {
        // CONTACT tractcurv prints FLX = 0.5491e-4, 0.6773e-4, 0.4526e-4 mm³/N for a = 6.304,
        // a/b = 0.5; 1 mm³/N = 1e-9 m/Pa.
        let (l, _) = flexibilities(6.304e-3, 2.0 * 6.304e-3, &mat()).unwrap();
        let want = [5.491e-5, 6.773e-5, 4.526e-5];
        for (g, w) in l.iter().zip(want) {
            let w_si = w * 1e-9;
            assert!((g / w_si - 1.0).abs() < 5e-4, "{g} vs {w_si}");
        }
    }

    /// CONTACT examples/fastsim (reference.md §3): pure Kalker flexibilities, and the spin case
    /// against CONTACT's elliptic-bound FASTSIM (which blends the L's: loose tolerances).
    #[test]
    fn contact_fastsim_example() {
        let (l, _) = flexibilities(8e-3, 4e-3, &mat()).unwrap();
        for (g, w) in l.iter().zip([5.000e-5, 5.233e-5, 4.079e-5]) {
            assert!((g / (w * 1e-9) - 1.0).abs() < 5e-4, "{g} vs {w}e-9");
        }
        let mut fs = Box::new(Fastsim50::new().unwrap());
        let inp = FastsimInput {
            a: 8e-3,
            b: 4e-3,
            normal_force: 82e3,
            xi: 0.0,
            eta: -6.25e-4,
            phi: 0.625,
            mu: 0.3,
            speed: 1.0,
            bound: Bound::Elliptic,
        };
        let r = fs.solve(&inp, &mat()).unwrap();
        let fy = r.fy / (0.3 * 82e3);
        assert!((fy / -0.6016 - 1.0).abs() < 0.015, "Fy/μN = {fy}");
        assert!((r.mz / -45.30 - 1.0).abs() < 0.05, "Mz = {} N·m", r.mz);
    }

    fn analytic_fx(kappa: f64) -> f64 {
        // Fx/(μN) = (2/π) ∫ f(κ, h(v)) dv, Gauss–Legendre on v = sin t for smoothness.
        let n = 4000;
        let mut s = 0.0;
        for k in 0..n {
            let t =
                -core::f64::consts::FRAC_PI_2 + (k as f64 + 0.5) * core::f64::consts::PI / n as f64;
            let h = t.cos();
            let f = if kappa <= 2.0 * h {
                2.0 * kappa * h * h - kappa * kappa * h + kappa.powi(3) / 6.0
            } else {
                4.0 * h.powi(3) / 3.0
            };
            s += f * h * core::f64::consts::PI / n as f64;
        }
        2.0 / core::f64::consts::PI * s
    }

    #[test]
    fn analytic_longitudinal_curve_parabolic() {
        let mut fs = Box::new(Fastsim50::new().unwrap());
        let table = [
            (1e-5, 0.0069),
            (4e-4, 0.2509),
            (8e-4, 0.4542),
            (1.2e-3, 0.6154),
            (1.6e-3, 0.7399),
            (2.0e-3, 0.8329),
            (2.4e-3, 0.8996),
            (2.8e-3, 0.9449),
            (3.2e-3, 0.9734),
            (3.6e-3, 0.9894),
            (4.0e-3, 0.9970),
            (4.4e-3, 0.9996),
        ];
        let mut worst: f64 = 0.0;
        for (xi, want) in table {
            let inp = tractcurv(xi, Bound::Parabolic);
            let r = fs.solve(&inp, &mat()).unwrap();
            let got = -r.fx / (inp.mu * inp.normal_force);
            // own analytic integral (independent oracle of the table)
            let pz = 2.0 * inp.normal_force / (core::f64::consts::PI * inp.a * inp.b);
            let kappa = inp.a * xi / (r.flexibility[0] * inp.mu * pz);
            let an = analytic_fx(kappa);
            assert!((an - want).abs() < 6e-4, "analytic {an} vs table {want}");
            let d = got - an;
            worst = worst.max(d.abs());
            assert!(d.abs() < 3e-4, "ξ={xi}: 50×50 {got} vs analytic {an}");
            std::println!("xi {xi:e}: fastsim {got:.5} analytic {an:.5} diff {d:+.2e}");
        }
        std::println!("worst |diff| {worst:e}");
    }

    #[test]
    fn small_creepage_limit() {
        let mut fs = Box::new(Fastsim50::new().unwrap());
        for bound in [Bound::Elliptic, Bound::Parabolic] {
            let inp = tractcurv(1e-6, bound);
            let r = fs.solve(&inp, &mat()).unwrap();
            let lin = -82e9 * inp.a * inp.b * r.coefficients.c11 * 1e-6;
            assert!((r.fx / lin - 1.0).abs() < 0.01, "{} vs {}", r.fx, lin);
            assert!(r.fy.abs() < 1e-9 * lin.abs());
            // lateral: Fy = −G c² C22 η
            let mut inp2 = inp;
            inp2.xi = 0.0;
            inp2.eta = 1e-6;
            let r = fs.solve(&inp2, &mat()).unwrap();
            let lin = -82e9 * inp.a * inp.b * r.coefficients.c22 * 1e-6;
            assert!((r.fy / lin - 1.0).abs() < 0.01, "{} vs {}", r.fy, lin);
        }
    }

    /// Kalker 1982 normalised cases (reference.md §3) mapped with the normalisation given
    /// there. They are NOT reproduced (see docs/mechanics.md): the continuous problem
    /// converges elsewhere. This test pins the 50 × 50 result against an independent
    /// (Python, 300 × 300 cell-centre) implementation of the same continuous problem.
    #[test]
    fn kalker_normalised_cases_vs_independent_port() {
        let cases = [
            (0.0, -2.0, 2.0, 4.0, 0.0, 0.20449),
            (1.0, -2.0, 2.0, 4.0, -0.52297, 0.22815),
            (1.0, -2.0, 2.0, 1.0, -0.43115, 0.82062),
        ];
        let mut fs = Box::new(Fastsim50::new().unwrap());
        for (ux, uy, fxn, fyn, tx, ty) in cases {
            let (gx, gy) = run_normalised(&mut *fs, ux, uy, fxn, fyn);
            assert!(
                (gx - tx).abs() < 5e-3 && (gy - ty).abs() < 5e-3,
                "{gx} {gy} vs {tx} {ty}"
            );
        }
    }

    /// Map Kalker's normalised inputs onto a physical problem; returns F/(μN).
    pub(super) fn run_normalised<const NX: usize, const NY: usize>(
        fs: &mut Fastsim<NX, NY>,
        ux: f64,
        uy: f64,
        fxn: f64,
        fyn: f64,
    ) -> (f64, f64) {
        // FX/FY = b/a; choose a = 1 cm.
        let a = 0.01;
        let b = if fyn != 0.0 { a * fxn / fyn } else { a };
        let n = 1e4;
        let mu = 0.3;
        let m = mat();
        let (l, _) = flexibilities(a, b, &m).unwrap();
        let z = 2.0 * n / (core::f64::consts::PI * a * b);
        let inp = FastsimInput {
            a,
            b,
            normal_force: n,
            xi: ux * mu * z * l[0] / a,
            eta: uy * mu * z * l[1] / a,
            phi: fyn * mu * z * l[2] / (a * a),
            mu,
            speed: 1.0,
            bound: Bound::Parabolic,
        };
        let r = fs.solve(&inp, &m).unwrap();
        (r.fx / (mu * n), r.fy / (mu * n))
    }

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64) / ((1u64 << 53) as f64)
    }

    #[test]
    fn force_bounded_and_symmetric() {
        let mut fs = Box::new(Fastsim::<24, 20>::new().unwrap());
        let mut seed = 12345u64;
        for k in 0..300 {
            let a = 2e-3 + 10e-3 * lcg(&mut seed);
            let b = 2e-3 + 10e-3 * lcg(&mut seed);
            let n = 1e3 + 1e5 * lcg(&mut seed);
            let sc = [1e-5, 1e-3, 1e-2, 1.0][k % 4];
            let xi = sc * (2.0 * lcg(&mut seed) - 1.0);
            let eta = sc * (2.0 * lcg(&mut seed) - 1.0);
            let phi = sc * 100.0 * (2.0 * lcg(&mut seed) - 1.0);
            let mu = 0.5 * lcg(&mut seed);
            let bound = if k % 2 == 0 {
                Bound::Elliptic
            } else {
                Bound::Parabolic
            };
            let inp = FastsimInput {
                a,
                b,
                normal_force: n,
                xi,
                eta,
                phi,
                mu,
                speed: 5.0,
                bound,
            };
            let r = fs.solve(&inp, &mat()).unwrap();
            let f = (r.fx * r.fx + r.fy * r.fy).sqrt();
            assert!(
                f <= mu * n * (1.0 + 1e-12),
                "case {k}: |F| = {f} > μN = {}",
                mu * n
            );
            let neg = FastsimInput {
                xi: -xi,
                eta: -eta,
                phi: -phi,
                ..inp
            };
            let q = fs.solve(&neg, &mat()).unwrap();
            let tol = 1e-12 * mu * n;
            assert!((q.fx + r.fx).abs() <= tol && (q.fy + r.fy).abs() <= tol);
            assert!((q.mz + r.mz).abs() <= tol * a.max(b));
            let mir = FastsimInput {
                eta: -eta,
                phi: -phi,
                ..inp
            };
            let q = fs.solve(&mir, &mat()).unwrap();
            assert!(
                (q.fx - r.fx).abs() <= 1e-9 * mu * n,
                "mirror fx {} {}",
                q.fx,
                r.fx
            );
            assert!((q.fy + r.fy).abs() <= 1e-9 * mu * n);
            assert!((q.mz + r.mz).abs() <= 1e-9 * mu * n * a.max(b));
        }
    }

    #[test]
    fn zero_creepage_and_zero_load() {
        let mut fs = Box::new(Fastsim50::new().unwrap());
        let inp = tractcurv(0.0, Bound::Elliptic);
        let r = fs.solve(&inp, &mat()).unwrap();
        assert_eq!((r.fx, r.fy, r.mz, r.slip_fraction), (0.0, 0.0, 0.0, 0.0));
        let e = fs.element(49, 25).unwrap();
        assert!(!e.slip && e.sliding_distance == 0.0 && e.pressure > 0.0);
        let z = FastsimInput {
            a: 0.0,
            b: 0.0,
            normal_force: 0.0,
            ..inp
        };
        let r = fs.solve(&z, &mat()).unwrap();
        assert_eq!((r.fx, r.fy), (0.0, 0.0));
        let bad = FastsimInput {
            normal_force: -1.0,
            ..inp
        };
        assert_eq!(fs.solve(&bad, &mat()), Err(FastsimError::NegativeForce));
        let bad = FastsimInput {
            xi: f64::NAN,
            ..inp
        };
        assert_eq!(fs.solve(&bad, &mat()), Err(FastsimError::NonFinite));
        assert!(fs.element(0, 0).is_none());
        assert_eq!(Fastsim::<0, 3>::new().err(), Some(FastsimError::EmptyGrid));
    }

    #[test]
    fn sign_convention_and_full_slip() {
        let mut fs = Box::new(Fastsim50::new().unwrap());
        let r = fs.solve(&tractcurv(1e-3, Bound::Elliptic), &mat()).unwrap();
        assert!(r.fx < 0.0 && r.slip_fraction > 0.0 && r.slip_fraction < 1.0);
        let inp = FastsimInput {
            eta: 1e-3,
            xi: 0.0,
            ..tractcurv(0.0, Bound::Elliptic)
        };
        let r = fs.solve(&inp, &mat()).unwrap();
        assert!(r.fy < 0.0);
        // positive spin alone ⇒ negative Fy (as CONTACT fastsim.inp)
        let inp = FastsimInput {
            phi: 0.1,
            xi: 0.0,
            ..tractcurv(0.0, Bound::Elliptic)
        };
        let r = fs.solve(&inp, &mat()).unwrap();
        assert!(r.fy < 0.0);
        // full slip: |F| → μN (elements exactly at the bound)
        let r = fs.solve(&tractcurv(0.5, Bound::Elliptic), &mat()).unwrap();
        assert!((-r.fx / (0.33 * 106_700.0) - 1.0).abs() < 1e-3, "{}", r.fx);
        let e = fs.element(10, 10).unwrap();
        assert!(e.slip && (e.slip_velocity - 10.0 * 0.5).abs() < 1e-9);
        assert!((e.sliding_distance / (0.5 * e.dx) - 1.0).abs() < 1e-10);
    }
}
