//! Order and lag selection (section 2.3 of the paper): information criteria over the state order
//! n and a rule for the lag l.
//!
//! # Criteria
//! With N_eff = Σ_s (N_s − k − l + 1) windows and R̂ the standardised residual covariance of the
//! output equation, AIC(n) = N_eff·log|R̂| + 2λ(n) (the paper's eq. 6), AICc adds the small-sample
//! correction 2λ(λ+1)/(N_eff − λ − 1), BIC uses λ·ln N_eff and HQ (Hannan–Quinn) 2λ·ln ln N_eff.
//! λ(n) is a choice, see [`ParamCount`];
//! channel counts m, q in λ are those kept after dropping constant channels.
//!
//! # Lag rules
//! [`LagRule::Paper`] is the paper's procedure: l = 1, 2, …; at each l every n is fitted on that
//! lag's own windows; if log|R̂(n*)| < 0 at n* = argmin AIC, stop and take (l, n*); else go on
//! while AIC(n*) keeps decreasing (if it does not, the previous lag is taken) up to l_max. Its
//! test depends on units (we make it unit-free by standardising, so log|R̂| < 0 means the
//! prediction error is smaller than the signal), and its AIC comparison across lags is biased:
//! N_eff shrinks as l grows, so AIC falls for no reason other than fewer terms.
//!
//! [`LagRule::CommonSample`] (the default) removes that bias: every lag l = 1..=l_max is evaluated
//! on the same windows, t = l_max..=N_s − k_max of every segment (k_max the largest horizon used),
//! and the pair (l, n) with the smallest criterion is chosen (ties go to the smaller l, then the
//! smaller n). Under [`PastRule::Search`] and [`OrderRule::Search`] the returned model is the
//! common-sample fit of that pair (it uses at most l_max − l + k_max − k fewer windows per
//! segment than a refit would, a negligible loss that keeps the model identical to its row of
//! the table).
//!
//! [`LagRule::Parsimonious`] asks for practical rather than statistical significance. With
//! thousands of windows AIC rewards any lag that lowers log|R̂| at all, so it keeps taking l_max
//! on data whose predictability grows slowly with the past (camera images of a robot's world
//! do). This rule evaluates the same common-sample table, takes at each lag l the order n*(l)
//! that minimises the criterion, and chooses the smallest l whose log|R̂(n*(l))| is within
//! q·[`SearchParams::lag_tolerance`] of the best over all lags: longer pasts together lower the
//! geometric-mean one-step error variance per output by less than that many nats (0.1: about
//! 10 %). Comparing with the best lag rather than the next one keeps a pure delay (no gain until
//! l = d) from stopping the search early.
//!
//! # The model
//! The lag rule's (l, n) is the paper's answer ([`Identification::search_lag`],
//! [`Identification::search_order`]; Table 1). The returned model is then, by default, refitted
//! for prediction ([`PastRule::Arx`]) with the past p̂, the VARX order of smallest AIC (the CVA
//! literature's long past, which a Kalman gain needs to be accurate), and the horizon
//! f = max(p̂, ⌈n_max/q⌉); its order minimises HQ on the one-step residual covariance of that
//! fit's output equation ([`OrderRule::Innovation`], [`SearchParams::innovation_criterion`];
//! BIC, the rule before it, misses weakly excited modes HQ finds). On records of at most
//! [`SearchParams::short_record`] samples, where AIC's VARX order is short of the memory the
//! predictor needs, the model is refitted at that order with a past 1.5 times as long
//! ([`SearchParams::short_past_factor`]). SIPPY's criterion, AIC on the noise-free simulation
//! error ([`OrderRule::Simulation`]), is an option: it cannot see a mode that the inputs excite
//! only weakly but the noise drives, and AIC is not consistent, so it misses the order both
//! ways on short records. Without inputs the search's order is kept. If the refit has too few
//! windows (many short segments) the search's own fit is returned.
//!
//! # Horizon
//! k(l) = max(l, ⌈n_max/q⌉) unless [`SearchParams::horizon`] fixes it, so the largest order
//! searched is reachable; at each lag the orders searched are 1..=min(n_max, l(m+q), kq).

use serde::{Deserialize, Serialize};

use crate::cva::{
    Centring, CvaMethod, CvaParams, Engine, GainMethod, IoData, LagFit, Scaling, default_horizon,
};
use crate::error::{Error, Result};
use crate::linalg::mm;
use crate::model::{EstimatorKind, StateSpaceModel};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};
use std::sync::atomic::{AtomicBool, Ordering};

/// Default largest state order searched.
pub const DEFAULT_MAX_ORDER: usize = 10;

/// Information criterion minimised over the order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Criterion {
    /// Akaike: N·log|R̂| + 2λ (the paper).
    #[default]
    #[serde(alias = "aic")]
    Aic,
    /// Corrected AIC: AIC + 2λ(λ+1)/(N − λ − 1) (infinite when N ≤ λ + 1).
    #[serde(alias = "aicc")]
    Aicc,
    /// Schwarz: N·log|R̂| + λ·ln N.
    #[serde(alias = "bic")]
    Bic,
    /// Hannan–Quinn: N·log|R̂| + 2λ·ln ln N (the penalty taken as 0 for N < e), the
    /// smallest penalty rate that is still consistent for the order.
    #[serde(alias = "hq")]
    Hq,
}

/// How λ(n), the number of free parameters, is counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ParamCount {
    /// Larimore's count for the innovation form: n(2q+m) + qm + q(q+1)/2.
    #[default]
    #[serde(alias = "larimore")]
    Larimore,
    /// Every entry of Θ = [A B; C D] and of the symmetric R̂: (n+q)(n+m) + q(q+1)/2.
    #[serde(alias = "full")]
    Full,
}

impl ParamCount {
    /// λ(n) for q outputs and m inputs.
    pub fn count(self, n: usize, q: usize, m: usize) -> usize {
        let r = q * (q + 1) / 2;
        match self {
            ParamCount::Larimore => n * (2 * q + m) + q * m + r,
            ParamCount::Full => (n + q) * (n + m) + r,
        }
    }
}

impl Criterion {
    /// Its usual short name (`"AIC"`, `"AICc"`, `"BIC"`, `"HQ"`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Criterion::Aic => "AIC",
            Criterion::Aicc => "AICc",
            Criterion::Bic => "BIC",
            Criterion::Hq => "HQ",
        }
    }

    /// The criterion value for N_eff windows, log|R̂| and λ parameters.
    pub fn value(self, n_eff: usize, log_det_r: f64, params: usize) -> f64 {
        let n = n_eff as f64;
        let k = params as f64;
        let fit = n * log_det_r;
        match self {
            Criterion::Aic => fit + 2.0 * k,
            Criterion::Aicc => {
                if n > k + 1.0 {
                    fit + 2.0 * k + 2.0 * k * (k + 1.0) / (n - k - 1.0)
                } else {
                    f64::INFINITY
                }
            }
            Criterion::Bic => fit + k * n.ln(),
            Criterion::Hq => fit + 2.0 * k * n.ln().ln().max(0.0),
        }
    }
}

/// How the lag l is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum LagRule {
    /// All lags on a common sample, global minimum of the criterion over (l, n).
    #[default]
    #[serde(alias = "common_sample")]
    CommonSample,
    /// The paper's rule: increase l until log|R̂| < 0 or the criterion stops decreasing.
    #[serde(alias = "paper")]
    Paper,
    /// The smallest lag whose log|R̂| is within q·[`SearchParams::lag_tolerance`] of the best
    /// lag's, all lags on a common sample (see the module documentation).
    #[serde(alias = "parsimonious")]
    Parsimonious,
}

/// How the past length of the returned model's state fit is chosen (see the module
/// documentation, "The model").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum PastRule {
    /// p = the VARX order that minimises AIC over p = 1..=[`SearchParams::max_past`] (capped by
    /// the data; times [`SearchParams::past_factor`], 1 by default), the CVA literature's
    /// long-past rule, and the horizon f = max(p̂, ⌈n_max/q⌉) of that VARX order unless
    /// [`SearchParams::horizon`] fixes it.
    #[default]
    #[serde(alias = "arx")]
    Arx,
    /// The lag search's own fit: p = the chosen lag l (the paper's model).
    #[serde(alias = "search")]
    Search,
    /// A fixed past length p (horizon f = p unless [`SearchParams::horizon`] fixes it).
    #[serde(alias = "fixed")]
    Fixed(usize),
}

/// How the order n of the returned model is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum OrderRule {
    /// [`SearchParams::innovation_criterion`] (Hannan–Quinn by default,
    /// N_eff·ln|R̂_n| + 2λ(n)·ln ln N_eff) of the one-step residual of the state fit's output
    /// equation ([`SearchParams::param_count`]'s λ, R̂_n in the standardised scale), over the
    /// orders of the fit with the chosen past. The innovation model's likelihood sees every
    /// mode, those excited by the noise as well as those excited by the inputs; HQ and BIC,
    /// unlike AIC, are consistent for the order, and HQ's lighter penalty finds weakly excited
    /// modes BIC misses (`scripts/order_study.py`). Without inputs the lag search's order is
    /// kept, as under [`OrderRule::Simulation`].
    #[default]
    #[serde(alias = "innovation")]
    Innovation,
    /// AIC of the noise-free simulation error on the state fit's own data,
    /// N·ln V_n + 2n(q + m), V_n the mean squared simulation error per standardised output
    /// (SIPPY's criterion for its subspace methods). It sees only the modes the inputs excite.
    #[serde(alias = "simulation")]
    Simulation,
    /// The lag search's order n* (the paper's AIC on log|R̂| at the chosen lag).
    #[serde(alias = "search")]
    Search,
}

/// Settings of the order and lag search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SearchParams {
    /// Largest lag l tried (default 5).
    pub max_lag: usize,
    /// Largest order n tried; `None` means [`DEFAULT_MAX_ORDER`].
    pub max_order: Option<usize>,
    /// Fixed horizon k; `None` means k = max(l, ⌈n_max/q⌉).
    pub horizon: Option<usize>,
    /// The criterion minimised.
    pub criterion: Criterion,
    /// How λ(n) is counted.
    pub param_count: ParamCount,
    /// How the lag is chosen.
    pub lag_rule: LagRule,
    /// [`LagRule::Parsimonious`]'s tolerance, in nats of log|R̂| per output (default 0.1).
    pub lag_tolerance: f64,
    /// Which CCA defines the state.
    pub method: CvaMethod,
    /// Relative ridge for covariances (see [`CvaParams::regularization`]).
    pub regularization: f64,
    /// Relative threshold for constant channels (see [`CvaParams::drop_tolerance`]).
    pub drop_tolerance: f64,
    /// How the returned model's past length is chosen.
    pub past: PastRule,
    /// Largest past length [`PastRule::Arx`] tries (default 20, SIPPY's horizon).
    pub max_past: usize,
    /// [`PastRule::Arx`] chooses the order on the refit at p̂ (the VARX order of smallest AIC)
    /// and, for a factor above 1, refits the model at that order with the past
    /// p = ⌈`past_factor` · p̂⌉, capped as the VARX search is by `max_past` and the data, and
    /// p̂'s horizon f = max(p̂, ⌈n_max/q⌉) unless [`SearchParams::horizon`] fixes it; in
    /// [1, 10], default 1 (but see [`SearchParams::short_record`]); ignored by the other past
    /// rules. Should the segments be too short for that past's windows, the longest shorter
    /// one down to p̂ that fits is taken (then the search's own fit). A longer past is a longer
    /// memory for the predictor: on `scripts/order_study.py`'s systems 1.5 lowers the held-out
    /// one-step log det by 0.030 at N = 1,000 and 0.006 at 5,000, for 1.1–1.4× the time of
    /// the fit at p̂. The order stays p̂'s fit's: a longer past's own criterion overshoots it.
    pub past_factor: f64,
    /// Records of at most this many samples (all segments together) are refitted with the
    /// larger of [`SearchParams::past_factor`] and [`SearchParams::short_past_factor`] under
    /// [`PastRule::Arx`]: on short records AIC's VARX order is short of the memory the
    /// predictor needs. 0 turns it off (then `past_factor` alone applies, and 1 keeps p̂).
    pub short_record: usize,
    /// The least past factor of a short record (see [`SearchParams::short_record`]); in
    /// [1, 10].
    pub short_past_factor: f64,
    /// How the returned model's order is chosen.
    pub order_rule: OrderRule,
    /// The criterion [`OrderRule::Innovation`] minimises (default [`Criterion::Hq`]).
    pub innovation_criterion: Criterion,
    /// How the returned model estimates its state.
    pub estimator: EstimatorKind,
    /// How its Kalman gain is obtained.
    pub gain: GainMethod,
    /// Which channel offsets are removed before identification.
    pub centre: Centring,
}

impl Default for SearchParams {
    fn default() -> Self {
        let c = CvaParams::default();
        Self {
            max_lag: 5,
            max_order: None,
            horizon: None,
            criterion: Criterion::default(),
            param_count: ParamCount::default(),
            lag_rule: LagRule::default(),
            lag_tolerance: 0.1,
            method: c.method,
            regularization: c.regularization,
            drop_tolerance: c.drop_tolerance,
            past: PastRule::default(),
            max_past: DEFAULT_MAX_PAST,
            past_factor: 1.0,
            short_record: DEFAULT_SHORT_RECORD,
            short_past_factor: 1.5,
            order_rule: OrderRule::default(),
            innovation_criterion: Criterion::Hq,
            estimator: c.estimator,
            gain: c.gain,
            centre: c.centre,
        }
    }
}

impl SearchParams {
    /// The paper's recipe: its lag rule, the literal CCA, the lag search's own (l, n) and the
    /// finite-window state estimate.
    #[must_use]
    pub fn paper() -> Self {
        Self {
            lag_rule: LagRule::Paper,
            method: CvaMethod::PaperLiteral,
            past: PastRule::Search,
            order_rule: OrderRule::Search,
            estimator: EstimatorKind::Window,
            centre: Centring::Always,
            ..Self::default()
        }
    }
}

impl SearchParams {
    /// Checks the parameters before any numerics.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for `max_lag` = 0 or > 100, `max_order` = Some(0) or > 1000,
    /// `horizon` = Some(0) or > 100, a `lag_tolerance` that is negative or not finite, and
    /// invalid tolerances.
    pub fn validate(&self) -> Result<()> {
        if self.max_lag == 0 || self.max_lag > 100 {
            return Err(Error::InvalidParameter {
                name: "max_lag",
                reason: format!("must be in 1..=100, got {}", self.max_lag),
            });
        }
        if let Some(n) = self.max_order
            && (n == 0 || n > 1000)
        {
            return Err(Error::InvalidParameter {
                name: "max_order",
                reason: format!("must be in 1..=1000, got {n}"),
            });
        }
        if let Some(k) = self.horizon
            && k > 100
        {
            return Err(Error::InvalidParameter {
                name: "horizon",
                reason: format!("must be in 1..=100, got {k}"),
            });
        }
        if self.max_past == 0 || self.max_past > 100 {
            return Err(Error::InvalidParameter {
                name: "max_past",
                reason: format!("must be in 1..=100, got {}", self.max_past),
            });
        }
        if let PastRule::Fixed(p) = self.past
            && (p == 0 || p > 100)
        {
            return Err(Error::InvalidParameter {
                name: "past",
                reason: format!("a fixed past length must be in 1..=100, got {p}"),
            });
        }
        if !(self.past_factor.is_finite() && (1.0..=10.0).contains(&self.past_factor)) {
            return Err(Error::InvalidParameter {
                name: "past_factor",
                reason: format!("must be in [1, 10], got {}", self.past_factor),
            });
        }
        if !(self.short_past_factor.is_finite() && (1.0..=10.0).contains(&self.short_past_factor)) {
            return Err(Error::InvalidParameter {
                name: "short_past_factor",
                reason: format!("must be in [1, 10], got {}", self.short_past_factor),
            });
        }
        if !(self.lag_tolerance.is_finite() && self.lag_tolerance >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "lag_tolerance",
                reason: format!("must be finite and ≥ 0, got {}", self.lag_tolerance),
            });
        }
        self.cva_params().validate()
    }

    /// The per-fit settings implied by these search settings.
    pub fn cva_params(&self) -> CvaParams {
        CvaParams {
            method: self.method,
            horizon: self.horizon,
            regularization: self.regularization,
            drop_tolerance: self.drop_tolerance,
            estimator: self.estimator,
            gain: self.gain,
            centre: self.centre,
        }
    }
}

/// One evaluated (l, n).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchRow {
    /// Lag l.
    pub lag: usize,
    /// Horizon k.
    pub horizon: usize,
    /// Order n.
    pub order: usize,
    /// log|R̂| (standardised scale).
    pub log_det_r: f64,
    /// Criterion value.
    pub criterion: f64,
    /// Number of windows used.
    pub n_eff: usize,
    /// λ(n).
    pub params: usize,
}

/// Why the search stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    /// [`LagRule::Paper`]: log|R̂(n*)| < 0 at the chosen lag.
    LogDetNegative,
    /// [`LagRule::Paper`]: the criterion at the best order did not decrease from the previous lag
    /// (the previous lag is taken).
    CriterionStoppedDecreasing,
    /// [`LagRule::Paper`]: l_max was reached (or no larger lag has enough samples).
    MaxLagReached,
    /// [`LagRule::CommonSample`]: global minimum over all (l, n) on the common sample.
    CommonSampleMinimum,
    /// [`LagRule::Parsimonious`]: the smallest lag within the tolerance of the best lag.
    WithinTolerance,
}

/// Result of [`identify`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Identification {
    /// The selected model.
    pub model: StateSpaceModel,
    /// Every (l, n) evaluated, in evaluation order.
    pub table: Vec<SearchRow>,
    /// Which rule ended the search.
    pub stop: StopReason,
    /// Canonical correlations at every lag evaluated (index l − 1).
    pub canonical_correlations: Vec<Vec<f64>>,
    /// The lag the lag rule chose (the paper's Table 1 quantity). The model's own past length,
    /// [`StateSpaceModel::lag`], equals it under [`PastRule::Search`].
    pub search_lag: usize,
    /// The order the lag rule chose at [`Identification::search_lag`].
    pub search_order: usize,
    /// [`PastRule::Arx`]'s criterion for p = 1, 2, … (empty under the other rules).
    pub past_criterion: Vec<f64>,
    /// The past length of the fit the order was chosen on: p̂ under [`PastRule::Arx`] (the
    /// search's lag when even p̂'s windows do not fit the segments), the model's own past
    /// [`StateSpaceModel::lag`] unless a past factor lengthened it (the order is chosen on
    /// p̂'s fit, the model refitted at that order with the longer past). 0 when read from JSON
    /// written before it was recorded.
    #[serde(default)]
    pub order_past: usize,
    /// The order rule's criterion for n = 1, 2, … ([`OrderRule::Innovation`]'s
    /// [`SearchParams::innovation_criterion`], HQ by default, or
    /// [`OrderRule::Simulation`]'s AIC; empty under [`OrderRule::Search`] and without inputs;
    /// `None` for an order not evaluated, past the simulation search's stop, or whose
    /// simulation diverges).
    pub order_criterion: Vec<Option<f64>>,
    /// The settings used.
    pub params: SearchParams,
}

impl Identification {
    /// The row of the smallest criterion in the search table, the first one on ties (smaller
    /// lag, then smaller order): what [`LagRule::CommonSample`] takes, whatever rule chose this
    /// model. NaN rows are left out; `None` if no row is left.
    #[must_use]
    pub fn criterion_minimum(&self) -> Option<&SearchRow> {
        criterion_minimum(&self.table)
    }
}

/// The first row of smallest criterion, NaN rows left out.
fn criterion_minimum(table: &[SearchRow]) -> Option<&SearchRow> {
    let numbers = table.iter().filter(|r| !r.criterion.is_nan());
    numbers.reduce(|b, r| if r.criterion < b.criterion { r } else { b })
}

/// Identifies a model, choosing l and n as set in `params` (see the module documentation).
///
/// # Errors
/// [`Error::InvalidParameter`] for invalid parameters (before any numerics),
/// [`Error::TooFewSamples`] when not even l = 1 has enough windows, [`Error::Empty`] when every
/// output is constant.
pub fn identify(data: &IoData, params: &SearchParams) -> Result<Identification> {
    identify_cancellable(data, params, None)
}

/// [`identify`], returning [`Error::Cancelled`] soon after `cancel` is raised (it is checked
/// between the fits of the lag search, the stages of the past search and the orders of the
/// simulation criterion).
///
/// # Errors
/// As [`identify`], and [`Error::Cancelled`].
pub fn identify_cancellable(
    data: &IoData,
    params: &SearchParams,
    cancel: Option<&AtomicBool>,
) -> Result<Identification> {
    let check = || {
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            Err(Error::Cancelled)
        } else {
            Ok(())
        }
    };
    params.validate()?;
    let eps = params.regularization;
    let n_max = params.max_order.unwrap_or(DEFAULT_MAX_ORDER);
    let l_max = params.max_lag;
    // The horizon of lag l with q kept outputs.
    let horizon_of =
        |l: usize, q: usize| params.horizon.unwrap_or_else(|| default_horizon(l, n_max, q));
    let (mut engine, varx) = centred_engine(
        data,
        params.centre,
        params.drop_tolerance,
        TestPast::Search(params.max_past),
        eps,
        |q| (l_max, (1..=l_max).map(|l| horizon_of(l, q)).max().unwrap_or(1)),
    )?;
    let (m, q) = (engine.m, engine.q);
    let horizon = |l: usize| horizon_of(l, q);
    let n_cap = |l: usize| n_max.min(l * (m + q)).min(horizon(l) * q);

    let mut table = Vec::new();
    let mut canon = Vec::new();
    // Fits every order at lag l; returns (best order, its criterion, its log|R̂|).
    let eval_lag = |lf: &LagFit, table: &mut Vec<SearchRow>| -> Result<(usize, f64, f64)> {
        let mut best = (0, f64::INFINITY, f64::INFINITY);
        let log_dets = lf.order_log_dets(lf.max_order(), eps)?;
        for (n, log_det_r) in (1..).zip(log_dets) {
            let lambda = params.param_count.count(n, q, m);
            let crit = params.criterion.value(lf.n_eff, log_det_r, lambda);
            table.push(SearchRow {
                lag: lf.lag,
                horizon: lf.horizon,
                order: n,
                log_det_r,
                criterion: crit,
                n_eff: lf.n_eff,
                params: lambda,
            });
            // A NaN criterion never wins over a number.
            if best.0 == 0 || crit < best.1 || best.1.is_nan() {
                best = (n, crit, log_det_r);
            }
        }
        Ok(best)
    };

    // The common-sample Gram matrix, kept to refit the chosen lag with its state equation
    // should the search's fit become the model.
    let mut search_gram = None;
    let (lf, order, stop) = match params.lag_rule {
        LagRule::CommonSample | LagRule::Parsimonious => {
            // Per lag: its fit, the criterion's best order and that order's log|R̂|. The fits
            // need no state equation to be compared.
            let mut fits: Vec<(LagFit, usize, f64)> = Vec::with_capacity(l_max);
            let common = engine.common_gram()?;
            for l in 1..=l_max {
                check()?;
                let lf = engine.lag_fit_common(
                    &common,
                    l,
                    horizon(l),
                    n_cap(l),
                    params.method,
                    eps,
                    false,
                )?;
                let (n, _, ld) = eval_lag(&lf, &mut table)?;
                canon.push(lf.canon.clone());
                fits.push((lf, n, ld));
            }
            let (pick, stop) = if params.lag_rule == LagRule::CommonSample {
                // Lag l sits at fits[l - 1]: every lag was fitted, in order.
                let first_min = criterion_minimum(&table).map(|r| r.lag - 1);
                (first_min, StopReason::CommonSampleMinimum)
            } else {
                let best = fits.iter().map(|f| f.2).fold(f64::INFINITY, f64::min);
                let bound = best + params.lag_tolerance * q as f64;
                (fits.iter().position(|f| f.2 <= bound), StopReason::WithinTolerance)
            };
            let i = pick.ok_or_else(|| {
                Error::Numerical(format!(
                    "lag search: every fit up to lag {l_max} gave a NaN criterion or log|R̂|, \
                     so no lag can be chosen"
                ))
            })?;
            let (lf, n, _) = fits.swap_remove(i);
            search_gram = Some(common);
            (lf, n, stop)
        }
        LagRule::Paper => {
            let mut prev: Option<(LagFit, usize, f64)> = None;
            let mut result = None;
            for l in 1..=l_max {
                check()?;
                let lf = match engine.lag_fit(l, horizon(l), false, n_cap(l), params.method, eps) {
                    Ok(lf) => lf,
                    Err(Error::TooFewSamples { .. }) if prev.is_some() => break,
                    Err(e) => return Err(e),
                };
                let (n, crit, ld) = eval_lag(&lf, &mut table)?;
                canon.push(lf.canon.clone());
                if ld < 0.0 {
                    result = Some((lf, n, StopReason::LogDetNegative));
                    break;
                }
                if let Some((_, _, pc)) = &prev
                    && crit >= *pc
                {
                    let (plf, pn, _) =
                        prev.take().ok_or_else(|| Error::Numerical("lag search".into()))?;
                    result = Some((plf, pn, StopReason::CriterionStoppedDecreasing));
                    break;
                }
                prev = Some((lf, n, crit));
            }
            match result {
                Some(r) => r,
                None => {
                    let (lf, n, _) =
                        prev.ok_or_else(|| Error::Numerical("empty lag search".into()))?;
                    (lf, n, StopReason::MaxLagReached)
                }
            }
        }
    };
    let (search_lag, search_order) = (lf.lag, order);
    // The search's fit with its state equation (the same fit, the moments of the next state
    // added), when it is to be the model.
    let full_search_fit = |engine: &Engine, lf: LagFit| -> Result<LagFit> {
        match &search_gram {
            Some(cg) if !lf.has_state_moments() => engine.lag_fit_common(
                cg,
                lf.lag,
                lf.horizon,
                lf.max_order(),
                params.method,
                eps,
                true,
            ),
            _ => Ok(lf),
        }
    };
    // The returned model: the search's fit or a refit with a longer past.
    let mut past_criterion = Vec::new();
    // The refit's past, and the shortest past to fall back to before the search's own fit.
    let refit = match params.past {
        PastRule::Search => None,
        PastRule::Fixed(p) => Some((p, p)),
        PastRule::Arx => {
            check()?;
            // The intercept test's search, on the same data, when `Centring::Auto` ran it.
            let (p, crit) = match varx {
                Some(found) => found,
                None => arx_past(&mut engine, data, m, q, params.max_past, eps)?,
            };
            past_criterion = crit;
            // ⌈factor · p̂⌉ within the search's cap (never below p̂; a factor of 1, on a record
            // longer than `short_record`, keeps p̂ exactly). The product is shrunk by a few ulps
            // first, so that 1.1 · 50 is 55 and not 56.
            let factor = if data.n_samples() <= params.short_record {
                params.past_factor.max(params.short_past_factor)
            } else {
                params.past_factor
            };
            let scaled = factor * p as f64 * (1.0 - 4.0 * f64::EPSILON);
            let longer = (scaled.ceil() as usize).min(past_cap(data, m, q, params.max_past));
            Some((longer.max(p), p))
        }
    };
    // The order's fit: the search's, or the refit at the shortest past (p̂ for `Arx`); and the
    // model's fit, when a longer past is asked for: the order is chosen on p̂'s fit, and the
    // model refitted at that order with the longer past, its memory for prediction (a longer
    // past's own order criterion overshoots: `scripts/order_study.py`).
    let (lf, model_fit) = match refit {
        None => (full_search_fit(&engine, lf)?, None),
        Some((longest, shortest)) => {
            // The horizon stays that of the shortest past (p̂ for `Arx`): the future of p̂
            // already spans the orders.
            let f = params.horizon.unwrap_or_else(|| default_horizon(shortest, n_max, q));
            let mut fit_at = |p: usize| -> Result<Option<LagFit>> {
                check()?;
                let cap = n_max.min(p * (m + q)).min(f * q);
                engine.reshape(p, f);
                match engine.lag_fit(p, f, false, cap, params.method, eps) {
                    Ok(fit) => Ok(Some(fit)),
                    Err(Error::TooFewSamples { .. }) => Ok(None),
                    Err(e) => Err(e),
                }
            };
            match fit_at(shortest)? {
                // Segments too short for the shortest past's windows keep the search's own fit.
                None => (full_search_fit(&engine, lf)?, None),
                Some(order_fit) => {
                    // The longest past from the one asked for down to the shortest whose
                    // windows fit the segments and whose fit succeeds (p̂'s own fit, which
                    // chose the order, stays the model should none).
                    let mut longer = None;
                    for p in (shortest + 1..=longest).rev() {
                        match fit_at(p) {
                            Ok(Some(fit)) => {
                                longer = Some(fit);
                                break;
                            }
                            Ok(None) | Err(Error::Numerical(_)) => {}
                            Err(e) => return Err(e),
                        }
                    }
                    (order_fit, longer)
                }
            }
        }
    };
    let mut order_criterion = Vec::new();
    // The search's order is capped by the fit the model is built from.
    let model_cap = model_fit.as_ref().unwrap_or(&lf).max_order();
    let order = match params.order_rule {
        // Without inputs every zero-state simulation is zero: nothing to compare.
        OrderRule::Search | OrderRule::Simulation | OrderRule::Innovation if m == 0 => {
            order.min(model_cap)
        }
        OrderRule::Search => order.min(model_cap),
        OrderRule::Innovation => {
            check()?;
            let log_dets = lf.order_log_dets(lf.max_order(), eps)?;
            order_criterion = (1..)
                .zip(log_dets)
                .map(|(n, ld)| {
                    let lambda = params.param_count.count(n, q, m);
                    params.innovation_criterion.value(lf.n_eff, ld, lambda)
                })
                .collect();
            first_minimum(&order_criterion).map_or(order.min(lf.max_order()), |i| i + 1)
        }
        OrderRule::Simulation => {
            check()?;
            order_criterion = simulation_criteria(&engine, &lf, eps, &check)?;
            first_minimum(&order_criterion).map_or(order.min(lf.max_order()), |i| i + 1)
        }
    };
    // The chosen order first; should it have no stable predictor gain, the next best orders of
    // the order criterion, in its order.
    let mut candidates = vec![order];
    if !order_criterion.is_empty() {
        let mut ranked: Vec<usize> = (0..order_criterion.len())
            .filter(|&i| order_criterion[i].is_finite() && i + 1 != order)
            .collect();
        ranked.sort_by(|&a, &b| order_criterion[a].total_cmp(&order_criterion[b]));
        candidates.extend(ranked.into_iter().map(|i| i + 1));
    }
    let mut built = None;
    let mut first_error = None;
    // The model's fit first (the longer past's, if any); should no candidate order have a
    // stable predictor gain there, p̂'s own fit, which chose the order.
    'fits: for fit in model_fit.iter().chain(std::iter::once(&lf)) {
        for &n in candidates.iter().filter(|&&n| n <= fit.max_order()) {
            let of = fit.order_fit(n, eps)?;
            match engine.model(fit, &of, params.method, params.estimator, params.gain) {
                Ok(model) => {
                    built = Some(model);
                    break 'fits;
                }
                Err(e @ Error::Numerical(_)) => {
                    first_error.get_or_insert(e);
                }
                Err(e) => return Err(e),
            }
        }
    }
    let model = match built {
        Some(model) => model,
        None => return Err(first_error.unwrap_or_else(|| Error::Numerical("no model".into()))),
    };
    Ok(Identification {
        model,
        table,
        stop,
        canonical_correlations: canon,
        search_lag,
        search_order,
        order_past: lf.lag,
        past_criterion,
        order_criterion: order_criterion.iter().map(|v| v.is_finite().then_some(*v)).collect(),
        params: params.clone(),
    })
}

/// Index of the first smallest finite value.
fn first_minimum(values: &[f64]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, &v) in values.iter().enumerate() {
        if v.is_finite() && best.is_none_or(|b| v < values[b]) {
            best = Some(i);
        }
    }
    best
}

/// [`PastRule::Arx`]'s choice: the past length and the criterion of its last search.
type ArxPast = (usize, Vec<f64>);

/// Default of [`SearchParams::short_record`]: at N = 5,000 a past 1.5 times p̂ still lowered
/// the held-out one-step log det by 0.006 on average, at 10,000 by 0.002
/// (`scripts/order_study.py`'s tuning systems).
pub const DEFAULT_SHORT_RECORD: usize = 5000;

/// Default of [`SearchParams::max_past`] (SIPPY's horizon).
pub const DEFAULT_MAX_PAST: usize = 20;

/// The 99.9 % quantile of χ² with `dof` degrees of freedom (Wilson–Hilferty; within 3 % of the
/// exact value for one degree of freedom, closer for more).
fn chi2_quantile_999(dof: usize) -> f64 {
    const Z: f64 = 3.090_232_306_167_813; // the standard normal's 99.9 % quantile
    let k = dof.max(1) as f64;
    let h = 2.0 / (9.0 * k);
    k * (1.0 - h + Z * h.sqrt()).powi(3)
}

/// How [`centred_engine`] chooses the VARX past of its intercept test.
#[derive(Debug, Clone, Copy)]
pub(crate) enum TestPast {
    /// [`PastRule::Arx`]'s search up to this bound (the search is then reused by the refit).
    Search(usize),
    /// This past (a single fit's own lag: no search).
    Fixed(usize),
}

/// The identification engine for `data` with the offsets `centre` asks for, its common sample at
/// the (l_max, k_max) that `shape` gives for the number of kept outputs. Under
/// [`Centring::Auto`] the engine is first built without offsets and the VARX model of the past
/// `past` gives is tested for an intercept ([`Engine::arx_offset_statistic`] beyond χ²_q's
/// 99.9 % quantile): with one, every channel is centred; a search's (p, criterion) on the
/// uncentred data is returned for reuse when it stands.
pub(crate) fn centred_engine(
    data: &IoData,
    centre: Centring,
    drop_tolerance: f64,
    past: TestPast,
    eps: f64,
    shape: impl Fn(usize) -> (usize, usize),
) -> Result<(Engine, Option<ArxPast>)> {
    let first = if centre == Centring::Auto { Centring::Never } else { centre };
    let scaling = Scaling::from_data_centred(data, drop_tolerance, first)?;
    let (m, q) = (scaling.kept_inputs.len(), scaling.kept_outputs.len());
    let (l_max, k_max) = shape(q);
    let mut engine = Engine::new(data, scaling, l_max, k_max);
    if centre != Centring::Auto {
        return Ok((engine, None));
    }
    let (p, search) = match past {
        TestPast::Search(max_past) => {
            let (p, crit) = arx_past(&mut engine, data, m, q, max_past, eps)?;
            (p, Some((p, crit)))
        }
        TestPast::Fixed(p) => {
            let p = p.max(1);
            engine.reshape(p, 1);
            (p, None)
        }
    };
    if engine.arx_offset_statistic(p, eps)? > chi2_quantile_999(q) {
        let scaling = Scaling::from_data_centred(data, drop_tolerance, Centring::Always)?;
        return Ok((Engine::new(data, scaling, l_max, k_max), None));
    }
    engine.reshape(l_max, k_max);
    Ok((engine, search))
}

/// Largest past length [`PastRule::Arx`] may try: at most `max_past`, and small enough that the
/// VARX regression has at least ten windows per parameter row.
fn past_cap(data: &IoData, m: usize, q: usize, max_past: usize) -> usize {
    let d = m + q;
    let segs = data.segments().len();
    let total = data.n_samples();
    let mut p = max_past;
    while p > 1 && total.saturating_sub(segs * p) < 10 * (p * d + m + 1) {
        p -= 1;
    }
    p
}

/// [`PastRule::Arx`]: the VARX order of smallest AIC, searched first up to 8 and, while the
/// minimum lies within 2 of the bound, again with the bound 4 higher, up to the cap of
/// [`past_cap`]; returns it and the criterion of the last search.
fn arx_past(
    engine: &mut Engine,
    data: &IoData,
    m: usize,
    q: usize,
    max_past: usize,
    eps: f64,
) -> Result<ArxPast> {
    let cap = past_cap(data, m, q, max_past);
    let mut bound = cap.min(8);
    loop {
        engine.reshape(bound, 1);
        let crit = engine.arx_criteria(eps)?;
        let p = first_minimum(&crit).map_or(1, |i| i + 1);
        if p + 2 <= bound || bound == cap {
            return Ok((p, crit));
        }
        bound = cap.min(bound + 4);
    }
}

/// [`OrderRule::Simulation`]'s criterion for the orders of a fit: each segment simulated from a
/// zero state with the order-n model (standardised scale), V_n the mean squared error per output
/// and sample, criterion N·ln V_n + 2n(q + m). Orders are tried upwards and the search stops
/// three orders after the best so far (later entries are then infinite, as are orders whose
/// simulation diverges).
///
/// Only the state recursion runs sample by sample; the error follows from second moments,
/// Σ‖y − C x − D u‖² = tr Σyyᵀ − 2 tr(Θ_y Σφyᵀ) + tr(Θ_y Σφφᵀ Θ_yᵀ) with φ = [x; u] and
/// Θ_y = [C D], the moments with x formed by two matrix products over the simulated states.
fn simulation_criteria(
    engine: &Engine,
    lf: &LagFit,
    eps: f64,
    check: &dyn Fn() -> Result<()>,
) -> Result<Vec<f64>> {
    let (m, q) = (engine.m, engine.q);
    let d = m + q;
    let zs = engine.standardised();
    let total: usize = zs.iter().map(|z| z.len() / d).sum();
    let szz = engine.zero_lag_products();
    let trace_yy: f64 = (m..d).map(|i| szz[(i, i)]).sum();
    let max_n = lf.max_order();
    let mut out = vec![f64::INFINITY; max_n];
    let mut best: Option<usize> = None;
    let inputs: Vec<Vec<f64>> = zs
        .iter()
        .map(|z| z.chunks_exact(d).flat_map(|r| r[..m].iter().copied()).collect())
        .collect();
    let mut states = Vec::new();
    for n in 1..=max_n {
        if let Some(b) = best
            && n > b + 3
        {
            break;
        }
        check()?;
        let of = lf.order_fit(n, eps)?;
        let th = of.theta.as_ref();
        let sim = Simulator::new(th, n, m);
        let mut sxx = Mat::<f64>::zeros(n, n);
        let mut sxz = Mat::<f64>::zeros(n, d);
        let mut diverged = false;
        // Chunks of CHUNK samples keep the state buffer in cache; the state carries over.
        'segments: for (z, u) in zs.iter().zip(&inputs) {
            let rows = z.len() / d;
            let mut x = vec![0.0; n];
            for start in (0..rows).step_by(CHUNK) {
                let len = CHUNK.min(rows - start);
                // Every entry is written by the simulation: no need to clear the buffer.
                states.resize(len * n, 0.0);
                let uc = &u[start * m..(start + len) * m];
                if !sim.run(uc, &mut x, &mut states) {
                    diverged = true;
                    break 'segments;
                }
                let xs = MatRef::from_row_major_slice(&states, len, n);
                let zr = MatRef::from_row_major_slice(&z[start * d..(start + len) * d], len, d);
                matmul(sxx.as_mut(), Accum::Add, xs.transpose(), xs, 1.0, Par::Seq);
                matmul(sxz.as_mut(), Accum::Add, xs.transpose(), zr, 1.0, Par::Seq);
            }
        }
        // A state above 1e100 in magnitude (or not finite) anywhere makes its squared sum
        // exceed 1e200 (or not finite): the simulation diverged.
        if diverged || !(0..n).all(|i| sxx[(i, i)] <= 1e200) {
            continue;
        }
        // φ = [x; u]: Σφφᵀ and Σφyᵀ from the state moments and the data's own.
        let nm = n + m;
        let sphi = Mat::from_fn(nm, nm, |i, j| match (i < n, j < n) {
            (true, true) => sxx[(i, j)],
            (true, false) => sxz[(i, j - n)],
            (false, true) => sxz[(j, i - n)],
            (false, false) => szz[(i - n, j - n)],
        });
        let sphiy =
            Mat::from_fn(nm, q, |i, j| if i < n { sxz[(i, m + j)] } else { szz[(i - n, m + j)] });
        let thy = th.submatrix(n, 0, q, nm);
        let quad = mm(thy, sphi.as_ref());
        let mut sse = trace_yy;
        for i in 0..q {
            for j in 0..nm {
                sse += thy[(i, j)] * (quad[(i, j)] - 2.0 * sphiy[(j, i)]);
            }
        }
        let v = sse / (total * q) as f64;
        if v > 0.0 && v.is_finite() {
            out[n - 1] = total as f64 * v.ln() + 2.0 * (n * (q + m)) as f64;
            if best.is_none_or(|b| out[n - 1] < out[b - 1]) {
                best = Some(n);
            }
        }
    }
    Ok(out)
}

/// Samples per block of the simulation recursion (see [`Simulator`]).
const BLOCK: usize = 4;
/// Samples simulated per call of [`Simulator::run`] by [`simulation_criteria`] (a multiple of
/// [`BLOCK`]).
const CHUNK: usize = 4096;

/// The simulation of the order-n model Θ = [A B; C D] over stretches of samples, with what
/// every stretch shares precomputed.
///
/// The recursion runs in blocks of four samples, x(t+j) = Aʲ x(t) + v_j with v_j =
/// Σ_{i<j} A^{j−1−i} B u(t+i) for j = 1..=4: the forced parts v of every block come from one
/// matrix product, and the four products with x(t) are independent, so only one lies on the
/// chain from block to block. Orders up to 12 run on fixed-size arrays.
struct Simulator {
    a: Mat<f64>,
    b: Mat<f64>,
    /// powers[j] = A^{j+1}.
    powers: Vec<Mat<f64>>,
    /// G (BLOCK·n × BLOCK·m): block (j, i) = A^{j−i} B for i ≤ j, so that Vᵀ = G Uᵀ holds in
    /// column k the v_1..v_4 of block k, from the inputs of block k as one row of BLOCK·m.
    g: Mat<f64>,
}

impl Simulator {
    fn new(th: MatRef<'_, f64>, n: usize, m: usize) -> Self {
        let a = th.submatrix(0, 0, n, n).to_owned();
        let b = th.submatrix(0, n, n, m).to_owned();
        // ab[i] = Aⁱ B.
        let mut powers = vec![a.clone()];
        let mut ab = vec![b.clone()];
        for j in 1..BLOCK {
            powers.push(mm(a.as_ref(), powers[j - 1].as_ref()));
            ab.push(mm(a.as_ref(), ab[j - 1].as_ref()));
        }
        let g = Mat::from_fn(BLOCK * n, BLOCK * m, |r, c| {
            let (j, i) = (r / n, c / m);
            if i <= j { ab[j - i][(r % n, c % m)] } else { 0.0 }
        });
        Self { a, b, powers, g }
    }

    /// Simulates a stretch from the state `x` and the standardised inputs `u` (row-major
    /// N×m): writes x(t) row by row into `states` (N×n, row-major) and leaves the state after
    /// the stretch in `x`; returns false when the final state has an entry above 1e100 in
    /// magnitude or not finite (the states within the stretch are checked by the caller).
    fn run(&self, u: &[f64], x: &mut Vec<f64>, states: &mut [f64]) -> bool {
        let (n, m) = (self.b.nrows(), self.b.ncols());
        let rows = states.len() / n;
        let full = rows / BLOCK;
        let ublocks = MatRef::from_row_major_slice(&u[..full * BLOCK * m], full, BLOCK * m);
        let vt = mm(self.g.as_ref(), ublocks.transpose());
        let powers = &self.powers;
        macro_rules! fixed {
            ($($k:literal)*) => {
                match n {
                    $($k => recursion_fixed::<$k>(powers, vt.as_ref(), x, states),)*
                    _ => recursion(powers, vt.as_ref(), x, states),
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8 9 10 11 12);
        // The last rows % BLOCK samples one by one.
        let (a, b) = (&self.a, &self.b);
        for t in full * BLOCK..rows {
            states[t * n..(t + 1) * n].copy_from_slice(x);
            let ut = &u[t * m..(t + 1) * m];
            *x = (0..n)
                .map(|i| {
                    let bu: f64 = (0..m).map(|k| b[(i, k)] * ut[k]).sum();
                    bu + (0..n).map(|j| a[(i, j)] * x[j]).sum::<f64>()
                })
                .collect();
        }
        bounded(x)
    }
}

/// Every entry finite and at most 1e100 in magnitude.
fn bounded(x: &[f64]) -> bool {
    x.iter().all(|v| v.abs() <= 1e100)
}

/// The blocked recursion of [`Simulator::run`] over the full blocks (columns of `vt`), from the
/// state `x`, which it leaves at the state after them.
fn recursion(powers: &[Mat<f64>], vt: MatRef<'_, f64>, x: &mut [f64], states: &mut [f64]) {
    let n = powers[0].nrows();
    let mut next = vec![0.0; BLOCK * n];
    for blk in 0..vt.ncols() {
        let base = blk * BLOCK;
        states[base * n..(base + 1) * n].copy_from_slice(x);
        for (slot, &v) in next.iter_mut().zip(vt.col(blk).iter()) {
            *slot = v;
        }
        for (j, p) in powers.iter().enumerate() {
            for (c, &xv) in x.iter().enumerate() {
                for r in 0..n {
                    next[j * n + r] += p[(r, c)] * xv;
                }
            }
        }
        states[(base + 1) * n..(base + BLOCK) * n].copy_from_slice(&next[..(BLOCK - 1) * n]);
        x.copy_from_slice(&next[(BLOCK - 1) * n..]);
    }
}

/// [`recursion`] for order N, on fixed-size arrays.
fn recursion_fixed<const N: usize>(
    powers: &[Mat<f64>],
    vt: MatRef<'_, f64>,
    state: &mut [f64],
    states: &mut [f64],
) {
    // pw[j][c] = column c of A^{j+1}.
    let pw: [[[f64; N]; N]; BLOCK] = std::array::from_fn(|j| {
        std::array::from_fn(|c| std::array::from_fn(|r| powers[j][(r, c)]))
    });
    let mut x = [0.0; N];
    x.copy_from_slice(state);
    let (rows_v, cols_v) = (vt.nrows(), vt.ncols());
    debug_assert_eq!(rows_v, BLOCK * N);
    for blk in 0..cols_v {
        let v = vt.col(blk);
        let base = blk * BLOCK;
        states[base * N..(base + 1) * N].copy_from_slice(&x);
        let mut xs = [[0.0; N]; BLOCK];
        for (j, xj) in xs.iter_mut().enumerate() {
            for (r, xr) in xj.iter_mut().enumerate() {
                *xr = v[j * N + r];
            }
            for (p, &xv) in pw[j].iter().zip(&x) {
                for (xr, pr) in xj.iter_mut().zip(p) {
                    *xr += pr * xv;
                }
            }
        }
        for (j, xj) in xs.iter().take(BLOCK - 1).enumerate() {
            states[(base + 1 + j) * N..(base + 2 + j) * N].copy_from_slice(xj);
        }
        x = xs[BLOCK - 1];
    }
    state.copy_from_slice(&x);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cva::{Centring, IoSegment};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A second-order system driven by held inputs in {−1, 0, 1} with output noise, in segments
    /// of the given lengths.
    fn data(lengths: &[usize], seed: u64) -> IoData {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let parts: Vec<(Vec<f64>, Vec<f64>)> = lengths
            .iter()
            .map(|&len| {
                let (mut x, mut u, mut us, mut ys) = ([0.0f64; 2], [0.0f64; 2], vec![], vec![]);
                for t in 0..len {
                    if t % 3 == 0 {
                        u = [rng.random_range(-1..=1) as f64, rng.random_range(-1..=1) as f64];
                    }
                    let e: [f64; 3] = std::array::from_fn(|_| rng.random_range(-0.3..0.3));
                    ys.extend([x[0] + e[0], x[1] - 0.5 * x[0] + e[1], x[0] + 0.2 * u[0] + e[2]]);
                    us.extend(u);
                    x = [0.8 * x[0] - 0.3 * x[1] + u[0], 0.4 * x[0] + 0.6 * x[1] + u[1]];
                }
                (us, ys)
            })
            .collect();
        let refs: Vec<(&[f64], &[f64])> = parts.iter().map(|(u, y)| (&u[..], &y[..])).collect();
        IoData::from_row_major_segments(&refs, 2, 3).expect("valid data")
    }

    /// The criterion of one order by the plain recursion, error by error.
    fn direct(engine: &Engine, lf: &LagFit, n: usize) -> f64 {
        let (m, q) = (engine.m, engine.q);
        let d = m + q;
        let th = lf.order_fit(n, 0.0).expect("fit").theta;
        let (mut sse, mut total) = (0.0, 0);
        for z in engine.standardised() {
            let mut x = vec![0.0; n];
            for row in z.chunks_exact(d) {
                let phi: Vec<f64> = x.iter().chain(&row[..m]).copied().collect();
                let out: Vec<f64> =
                    (0..n + q).map(|i| (0..n + m).map(|j| th[(i, j)] * phi[j]).sum()).collect();
                sse += (0..q).map(|i| (row[m + i] - out[n + i]).powi(2)).sum::<f64>();
                x.copy_from_slice(&out[..n]);
                total += 1;
            }
        }
        let v = sse / (total * q) as f64;
        total as f64 * v.ln() + 2.0 * (n * (q + m)) as f64
    }

    /// log det of the residual covariance of y(t) regressed on [u(t); z(t−1..t−p)] (and a
    /// constant), by explicit least squares over every segment's windows t = l..n−1.
    fn direct_varx_log_det(engine: &Engine, l: usize, p: usize, constant: bool) -> f64 {
        let (m, q) = (engine.m, engine.q);
        let d = m + q;
        let (mut rows, mut targets) = (Vec::new(), Vec::new());
        for z in engine.standardised() {
            let n = z.len() / d;
            for t in l..n {
                let mut r: Vec<f64> = z[t * d..t * d + m].to_vec();
                for i in 1..=p {
                    r.extend_from_slice(&z[(t - i) * d..(t - i + 1) * d]);
                }
                if constant {
                    r.push(1.0);
                }
                rows.push(r);
                targets.push(z[t * d + m..(t + 1) * d].to_vec());
            }
        }
        let k = rows[0].len();
        let x = Mat::from_fn(rows.len(), k, |i, j| rows[i][j]);
        let y = Mat::from_fn(rows.len(), q, |i, j| targets[i][j]);
        // Normal equations through a Cholesky factor: X'X β = X'Y.
        let l = crate::linalg::chol_lower((x.transpose() * &x).as_ref(), 0.0, "X'X").expect("chol");
        let mut beta = x.transpose() * &y;
        crate::linalg::solve_l(l.as_ref(), &mut beta);
        crate::linalg::solve_lt(l.as_ref(), &mut beta);
        let e = &y - &x * &beta;
        let r = e.transpose() * &e * (1.0 / rows.len() as f64);
        crate::linalg::log_det_spd(r.as_ref(), 0.0)
    }

    #[test]
    fn the_intercept_statistic_is_the_explicit_likelihood_ratio() {
        // Three segments, one too short for the windows; an offset on the second output.
        let mut data = data(&[900, 5, 1300], 17);
        let segs: Vec<crate::cva::IoSegment> = data
            .segments()
            .iter()
            .map(|s| {
                let y = Mat::from_fn(s.y.nrows(), 3, |i, j| s.y[(i, j)] + [0.0, 0.4, 0.0][j]);
                crate::cva::IoSegment { u: s.u.clone(), y }
            })
            .collect();
        let biased = IoData::new(segs).expect("data");
        for (d, offset) in [(&mut data, false), (&mut biased.clone(), true)] {
            let scaling = Scaling::from_data_centred(d, 1e-12, Centring::Never).expect("scaling");
            let mut engine = Engine::new(d, scaling, 6, 1);
            engine.reshape(6, 1);
            for p in [1, 3, 6] {
                let got = engine.arx_offset_statistic(p, 0.0).expect("statistic");
                let n_eff = [900usize, 1300].iter().map(|n| n - 6).sum::<usize>() as f64;
                let want = n_eff
                    * (direct_varx_log_det(&engine, 6, p, false)
                        - direct_varx_log_det(&engine, 6, p, true));
                assert!((got - want).abs() < 1e-6 * (1.0 + want.abs()), "p = {p}: {got} vs {want}");
                // A sensor offset is far beyond χ²₃'s 99.9 % quantile; none, far below it.
                if offset {
                    assert!(got > 10.0 * chi2_quantile_999(3), "p = {p}: {got}");
                } else {
                    assert!(got < chi2_quantile_999(3), "p = {p}: {got}");
                }
            }
            assert!(matches!(
                engine.arx_offset_statistic(7, 0.0),
                Err(Error::InvalidParameter { name: "past", .. })
            ));
        }
        // Wilson–Hilferty against tabulated quantiles.
        for (dof, exact) in [(1, 10.828), (3, 16.266), (11, 31.264)] {
            let approx = chi2_quantile_999(dof);
            assert!((approx / exact - 1.0).abs() < 0.035, "{dof}: {approx} vs {exact}");
        }
    }

    #[test]
    fn all_orders_log_dets_equal_each_orders_own_fit() {
        let data = data(&[3000, 1500], 11);
        let scaling = Scaling::from_data_centred(&data, 1e-12, Centring::Auto).expect("scaling");
        let mut engine = Engine::new(&data, scaling, 4, 4);
        engine.reshape(4, 4);
        let lf = engine.lag_fit(4, 4, false, 10, CvaMethod::default(), 1e-10).expect("lag fit");
        let all = lf.order_log_dets(10, 1e-10).expect("log dets");
        assert_eq!(all.len(), 10);
        for (n, ld) in (1..).zip(&all) {
            let own = lf.order_fit(n, 1e-10).expect("fit").log_det_r;
            assert!((ld - own).abs() < 1e-8 * (1.0 + own.abs()), "n = {n}: {ld} vs {own}");
        }
        // Each added state can only explain more of the output.
        assert!(all.windows(2).all(|w| w[1] <= w[0] + 1e-9), "{all:?}");
        // The common-sample Gram matrix gives every lag the same fit as its own Gram matrix on
        // that sample.
        let common = engine.common_gram().expect("common Gram");
        for l in 1..=4 {
            let a = engine.lag_fit_common(&common, l, 4, 6, CvaMethod::default(), 1e-10, false);
            let b = engine.lag_fit(l, 4, true, 6, CvaMethod::default(), 1e-10);
            let (a, b) = (a.expect("common"), b.expect("own"));
            assert_eq!(a.canon, b.canon);
            assert_eq!(a.n_eff, b.n_eff);
        }
    }

    #[test]
    fn the_innovation_rule_finds_the_order_of_known_systems() {
        use cvasoccer_testkit::{error_covariance, generate, kalman_predict, log_det};
        for (seed, n) in [(31, 2), (32, 3), (33, 4), (34, 5), (35, 6)] {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let sys = cvasoccer_testkit::random_stable_system(n, 5, 2, 0.3, 0.3, &mut rng);
            let (u, y) = generate(&sys, 4000, &mut rng);
            let (uv, yv) = generate(&sys, 20_000, &mut rng);
            let data = IoData::single(u, y).expect("data");
            let val = IoData::single(uv.clone(), yv.clone()).expect("validation data");
            let id = identify(&data, &SearchParams::default()).expect("identify");
            assert_eq!(id.model.order(), n, "seed {seed}: {:?}", id.order_criterion);
            // A record this short is refitted with a past 1.5 times p̂'s; the order is chosen
            // on p̂'s fit, which is the model without the short-record rule.
            let at_p = SearchParams { short_record: 0, ..SearchParams::default() };
            let at_p = identify(&data, &at_p).expect("identify");
            let p = at_p.model.lag();
            assert_eq!((id.order_past, at_p.order_past), (p, p), "seed {seed}");
            assert_eq!(id.model.lag(), (3 * p).div_ceil(2), "seed {seed}");
            assert_eq!(id.model.horizon(), at_p.model.horizon(), "seed {seed}");
            assert_eq!(id.order_criterion, at_p.order_criterion, "seed {seed}");
            // The criterion is HQ on the state's log|R̂| of p̂'s fit.
            let q = 5;
            let lambda = ParamCount::Larimore.count(n, q, 2);
            let want = Criterion::Hq.value(at_p.model.n_eff(), at_p.model.log_det_r(), lambda);
            let got = id.order_criterion[n - 1].expect("evaluated");
            assert!((got - want).abs() < 1e-7 * want.abs(), "seed {seed}: {got} vs {want}");
            let model = &id.model;
            // One-step prediction on fresh data close to the true Kalman predictor's.
            let truth = kalman_predict(&sys, uv.as_ref(), yv.as_ref());
            let truth = log_det(error_covariance(yv.as_ref(), truth.as_ref(), 100).as_ref());
            let pred = model.predict(&val, 1).expect("predict");
            let delta =
                log_det(error_covariance(yv.as_ref(), pred[0].as_ref(), 100).as_ref()) - truth;
            assert!((0.0..0.05).contains(&delta), "seed {seed}: Δ log det {delta}");
        }
    }

    #[test]
    fn a_past_factor_lengthens_the_varx_past_within_its_cap() {
        let mut rng = ChaCha8Rng::seed_from_u64(36);
        let sys = cvasoccer_testkit::random_stable_system(3, 4, 2, 0.3, 0.3, &mut rng);
        let (u, y) = cvasoccer_testkit::generate(&sys, 1500, &mut rng);
        let data = IoData::single(u, y).expect("data");
        // A cap of 15, so that 10 p̂ exceeds it.
        let (max_past, cap) = (15, past_cap(&data, 2, 4, 15));
        // Both ways to p̂: the centring test's VARX search (`Auto`) and the refit's own.
        // Without the short-record rule, which would lengthen the default's past too.
        let short_record = 0;
        for centre in [Centring::Auto, Centring::Always] {
            let base = SearchParams { centre, max_past, short_record, ..SearchParams::default() };
            let base = identify(&data, &base).expect("identify");
            let p = base.model.lag();
            // p̂ is the VARX criterion's minimum.
            assert_eq!(first_minimum(&base.past_criterion), Some(p - 1), "{centre:?}");
            assert!(p < cap && 10 * p > cap, "the test needs p̂ = {p} < cap {cap} < 10 p̂");
            for (factor, want) in [(1.5, (3 * p).div_ceil(2)), (10.0, cap)] {
                let params = SearchParams {
                    past_factor: factor,
                    centre,
                    max_past,
                    short_record,
                    ..SearchParams::default()
                };
                let id = identify(&data, &params).expect("identify");
                assert_eq!(id.model.lag(), want.min(cap), "{centre:?}, factor {factor}, p̂ = {p}");
                // The horizon stays p̂'s.
                assert_eq!(id.model.horizon(), base.model.horizon(), "{centre:?}, {factor}");
                // The VARX search itself is the same: its criterion and p̂ are unchanged, and
                // so are the order's fit and the order.
                assert_eq!(id.past_criterion, base.past_criterion);
                assert_eq!(id.order_past, p);
                assert_eq!(id.order_criterion, base.order_criterion);
                assert_eq!(id.model.order(), base.model.order());
            }
            // The default on this short record (1,500 samples) is the factor 1.5, bit for bit;
            // with a factor above it the larger one applies, and a record one sample longer
            // than `short_record` keeps p̂.
            let params = |past_factor, short_record| SearchParams {
                past_factor,
                short_record,
                centre,
                max_past,
                ..SearchParams::default()
            };
            let default = identify(&data, &params(1.0, DEFAULT_SHORT_RECORD)).expect("identify");
            let factor = identify(&data, &params(1.5, 0)).expect("identify");
            assert_eq!(default.model.lag(), (3 * p).div_ceil(2));
            assert_eq!(default.model.log_det_r(), factor.model.log_det_r());
            assert_eq!(default.model.k().as_ref(), factor.model.k().as_ref());
            let larger = identify(&data, &params(10.0, 1500)).expect("identify");
            assert_eq!(larger.model.lag(), cap);
            // A factor below the short record's gives way to it.
            let smaller = identify(&data, &params(1.2, 1500)).expect("identify");
            assert_eq!(smaller.model.lag(), (3 * p).div_ceil(2));
            assert_eq!(smaller.model.log_det_r(), default.model.log_det_r());
            let longer = identify(&data, &params(1.0, 1499)).expect("identify");
            assert_eq!(longer.model.lag(), p);
        }
        for bad in [0.5, f64::NAN, 11.0] {
            let params = SearchParams { past_factor: bad, ..SearchParams::default() };
            let err = identify(&data, &params).expect_err("bad factor").to_string();
            assert!(err.contains("past_factor"), "{err}");
            let params = SearchParams { short_past_factor: bad, ..SearchParams::default() };
            let err = identify(&data, &params).expect_err("bad factor").to_string();
            assert!(err.contains("short_past_factor"), "{err}");
        }
    }

    #[test]
    fn a_past_too_long_for_short_segments_falls_back_to_the_longest_that_fits() {
        // 1000 segments of 12 samples: windows of p + f samples, f = max(p̂, ⌈10 / q⌉) = 5 with
        // q = 2 and p̂ ≤ 5, fit the segments up to p = 7 (7 + 5 = 12), while the VARX search
        // allows more.
        let mut rng = ChaCha8Rng::seed_from_u64(37);
        let sys = cvasoccer_testkit::random_stable_system(2, 2, 2, 0.3, 0.3, &mut rng);
        let (u, y) = cvasoccer_testkit::generate(&sys, 12_000, &mut rng);
        let segments = (0..1000)
            .map(|s| IoSegment {
                u: u.subrows(12 * s, 12).to_owned(),
                y: y.subrows(12 * s, 12).to_owned(),
            })
            .collect();
        let data = IoData::new(segments).expect("data");
        let base = identify(&data, &SearchParams::default()).expect("identify");
        let p = base.model.lag();
        assert!(p <= 5 && past_cap(&data, 2, 2, DEFAULT_MAX_PAST) > 7, "p̂ = {p}");
        assert_eq!(base.model.horizon(), 5);
        let params = SearchParams { past_factor: 10.0, ..SearchParams::default() };
        let id = identify(&data, &params).expect("identify");
        assert_eq!((id.model.lag(), id.model.horizon()), (7, 5));
        // The order is p̂'s fit's: the default's criterion and order.
        assert_eq!((id.order_past, base.order_past), (p, p));
        assert_eq!(id.order_criterion, base.order_criterion);
        assert_eq!(id.model.order(), base.model.order());
        // The model is what a fixed past of 7 with that horizon gives at that order, to
        // rounding (the engine reaches p = 7 here through the longer pasts tried first).
        let fixed = SearchParams {
            past: PastRule::Fixed(7),
            horizon: Some(5),
            max_order: Some(base.model.order()),
            ..params
        };
        let fixed = identify(&data, &fixed).expect("identify");
        let (a, b) = (id.model.log_det_r(), fixed.model.log_det_r());
        assert!((a - b).abs() < 1e-12 * b.abs(), "{a} vs {b}");
        assert_eq!(id.model.order(), fixed.model.order());
    }

    #[test]
    fn each_criterion_prices_a_parameter_as_its_formula_says() {
        // 1000 windows, log|R̂| = -2, 30 parameters.
        let fit = 1000.0 * -2.0;
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9 * b.abs();
        assert!(close(Criterion::Aic.value(1000, -2.0, 30), fit + 60.0));
        assert!(close(Criterion::Bic.value(1000, -2.0, 30), fit + 30.0 * 1000f64.ln()));
        // HQ: 2 ln ln 1000 = 3.865 per parameter, between AIC's 2 and BIC's 6.908.
        let hq = Criterion::Hq.value(1000, -2.0, 30);
        assert!(close(hq, fit + 60.0 * 1000f64.ln().ln()), "{hq}");
        assert!((hq - fit) / 30.0 > 3.86 && (hq - fit) / 30.0 < 3.87);
        // Below e windows ln ln N is negative: no penalty rather than a reward.
        assert_eq!(Criterion::Hq.value(2, -2.0, 30), 2.0 * -2.0);
        assert_eq!(Criterion::Hq.name(), "HQ");
    }

    #[test]
    fn simulation_criterion_equals_the_direct_simulation() {
        // Segment lengths that are not multiples of the block, and enough orders for the
        // generic (n > 12) path.
        let data = data(&[1203, 798, 5001], 3);
        let scaling = Scaling::from_data_centred(&data, 1e-12, Centring::Always).expect("scaling");
        let mut engine = Engine::new(&data, scaling, 6, 6);
        engine.reshape(6, 6);
        let lf = engine.lag_fit(6, 6, false, 14, CvaMethod::default(), 0.0).expect("lag fit");
        assert_eq!(lf.max_order(), 14);
        let crit = simulation_criteria(&engine, &lf, 0.0, &|| Ok(())).expect("criteria");
        let tried: Vec<usize> = (1..=14).filter(|&n| crit[n - 1].is_finite()).collect();
        assert!(tried.len() >= 5, "orders tried: {tried:?}");
        // The true order wins.
        assert_eq!(first_minimum(&crit), Some(1));
        for n in tried {
            let want = direct(&engine, &lf, n);
            assert!(
                (crit[n - 1] - want).abs() < 1e-6 * want.abs(),
                "n = {n}: {} vs {want}",
                crit[n - 1]
            );
        }
        // Orders past the patience of three after the best are not tried.
        let best = first_minimum(&crit).expect("a minimum") + 1;
        assert!(crit[best + 3..].iter().all(|v| v.is_infinite()));
    }

    #[test]
    fn blocked_simulation_equals_the_plain_recursion() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (m, rows) = (2, 1003);
        let u: Vec<f64> = (0..rows * m).map(|_| rng.random_range(-1.0..1.0)).collect();
        for n in [1, 4, 12, 13] {
            // A scaled to spectral norm below one (Frobenius bound), B and the output rows random.
            let th = Mat::from_fn(n + 3, n + m, |_, _| rng.random_range(-1.0..1.0));
            let fro = th.as_ref().submatrix(0, 0, n, n).norm_l2();
            let th = Mat::from_fn(n + 3, n + m, |i, j| {
                if i < n && j < n { 0.9 * th[(i, j)] / fro } else { th[(i, j)] }
            });
            let mut states = vec![0.0; rows * n];
            // In two stretches, the second from the state the first left.
            let sim = Simulator::new(th.as_ref(), n, m);
            let mut x0 = vec![0.0; n];
            let (first, second) = states.split_at_mut(401 * n);
            assert!(sim.run(&u[..401 * m], &mut x0, first));
            assert!(sim.run(&u[401 * m..], &mut x0, second));
            let mut x = vec![0.0; n];
            for t in 0..rows {
                for i in 0..n {
                    let got = states[t * n + i];
                    assert!((got - x[i]).abs() < 1e-9 * (1.0 + x[i].abs()), "n {n} t {t}");
                }
                x = (0..n)
                    .map(|i| {
                        (0..n).map(|j| th[(i, j)] * x[j]).sum::<f64>()
                            + (0..m).map(|k| th[(i, n + k)] * u[t * m + k]).sum::<f64>()
                    })
                    .collect();
            }
            // An unstable A is reported, not returned as numbers.
            let unstable = Mat::from_fn(n + 3, n + m, |i, j| {
                if i < n && j < n { if i == j { 1.5 } else { 0.0 } } else { th[(i, j)] }
            });
            let mut x0 = vec![0.0; n];
            assert!(!Simulator::new(unstable.as_ref(), n, m).run(&u, &mut x0, &mut states));
        }
    }
}
