//! Predictor parameters (Table 1) and their validation.

use core::fmt;

use crate::Float;

/// The values of Table 1 of the paper, in SI units, and the two readings'
/// speed-limit gains (see [`SpeedLimitReading`]).
pub mod table1 {
    /// Actuator end stroke `theta_aSAT`, rad.
    pub const THETA_SAT_RAD: f64 = 0.524;
    /// Output speed saturation `omega_aSAT`, rad/s: the no-load speed at
    /// the nominal supply.
    pub const OMEGA_A_SAT_RAD_S: f64 = 1.047;
    /// Nominal supply voltage of the reference actuator, V.
    pub const V_NOM_V: f64 = 28.0;
    /// Table 1's speed-limit gain `K_vw` as printed, rad/(s V): the
    /// default `k_v_omega` of [`super::SpeedLimitReading::Capped`]. It is
    /// 0.7 x 1.047 = 0.7329 to three digits: in rad/s, the no-load speed
    /// at a 30 % supply decrease.
    pub const K_V_OMEGA_PRINTED: f64 = 0.733;
    /// The speed-limit gain `K_vw = omega_aSAT / V_nom`, rad/(s V)
    /// (= 0.037393): the default `k_v_omega` of
    /// [`super::SpeedLimitReading::PerVolt`]. With eq. (11) as a product,
    /// the printed 0.733 would put the no-load speed at a 1.43 V supply.
    pub const K_V_OMEGA_PER_VOLT: f64 = OMEGA_A_SAT_RAD_S / V_NOM_V;
    /// Output acceleration saturation `alpha_aSAT`, rad/s².
    pub const ALPHA_SAT_RAD_S2: f64 = 121.671;
    /// Position-loop pole `p_a` of eq. (8), rad/s.
    pub const P_A_RAD_S: f64 = 41.469;
    /// Speed-loop pole `p_v` of eq. (16), rad/s.
    pub const P_V_RAD_S: f64 = 207.345;
    /// Monitor sample time `T_M`, s.
    pub const T_M_S: f64 = 0.004;
    /// Fault-counter threshold `lat_PTM` (80 ms to 160 ms at 4 ms).
    pub const LAT: u16 = 40;
    /// Normalised-error threshold `u_th` of the OLM.
    pub const U_TH_OLM: f64 = 0.004;
    /// Normalised-error threshold `u_th` of the ILM.
    pub const U_TH_ILM: f64 = 0.002;
}

/// How the predictors read eq. (11), the speed saturation at the supply
/// `V_s`, from Table 1's two parameters `K_vw` (`k_v_omega`) and
/// `omega_aSAT` (`omega_a_sat`). The paper prints `omega_SAT = K_vw V_s`
/// with `K_vw = 0.733 rad/(s V)` and `omega_aSAT = 1.047 rad/s`, which do
/// not fit together as a product at a 28 V bus; each variant is one way to
/// make them fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum SpeedLimitReading {
    /// `omega_SAT = K_vw V_s`, with `K_vw = omega_aSAT / V_nom` by default
    /// (1.047 / 28 = 0.037393 rad/(s V)): eq. (11) as a product, its gain
    /// derived from the no-load speed at the 28 V nominal supply. The
    /// limit follows the supply: 0.7329 rad/s at a 30 % supply decrease
    /// (19.6 V). It describes an actuator whose rate is its voltage limit
    /// at 28 V, with no margin (`examples/no-voltage-margin.toml`); on one
    /// with margin it predicts a slower actuator than there is, and flags
    /// a healthy one at the low end of the supply range.
    PerVolt,
    /// `omega_SAT = min(omega_aSAT, K_vw V_s)`, with Table 1's printed
    /// `K_vw = 0.733` by default: `omega_aSAT` caps the limit, and `K_vw`
    /// lowers it only below `omega_aSAT / K_vw` = 1.43 V. Table 1's two
    /// parameters as printed, and the speed limit of an actuator whose rate
    /// is capped in software with voltage margin behind the cap: it keeps
    /// the rated 1.047 rad/s as long as the actuator can. The default.
    #[default]
    Capped,
}

impl SpeedLimitReading {
    /// Both readings, in the order a message lists their names
    /// (`per_volt`, then `capped`); the default is
    /// [`SpeedLimitReading::Capped`], the second.
    pub const ALL: [SpeedLimitReading; 2] = [SpeedLimitReading::PerVolt, SpeedLimitReading::Capped];

    /// Its name in a configuration file (`per_volt`, `capped`).
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            SpeedLimitReading::PerVolt => "per_volt",
            SpeedLimitReading::Capped => "capped",
        }
    }

    /// The reading named `name` ([`SpeedLimitReading::as_str`]), if any.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|r| r.as_str() == name)
    }

    /// The other reading.
    #[must_use]
    pub const fn other(self) -> Self {
        match self {
            SpeedLimitReading::PerVolt => SpeedLimitReading::Capped,
            SpeedLimitReading::Capped => SpeedLimitReading::PerVolt,
        }
    }

    /// The default `k_v_omega` of this reading, rad/(s V), for the speed
    /// saturation `omega_a_sat`, rad/s: `omega_a_sat / 28 V`
    /// ([`table1::V_NOM_V`]) read per volt, the printed 0.733 read capped
    /// ([`table1::K_V_OMEGA_PRINTED`], whatever `omega_a_sat`).
    #[must_use]
    pub fn default_k_v_omega(self, omega_a_sat: f64) -> f64 {
        match self {
            SpeedLimitReading::PerVolt => omega_a_sat / table1::V_NOM_V,
            SpeedLimitReading::Capped => table1::K_V_OMEGA_PRINTED,
        }
    }
}

/// Eq. (11) ready for the step: `omega_SAT = max(0, min(cap, k V_s))`,
/// with `cap` infinite when read per volt, so both readings are one
/// product, one comparison and one clamp at zero, with no branch on the
/// reading (and per volt, bit for bit `max(0, k V_s)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SpeedLimit<F> {
    k: F,
    cap: F,
}

impl<F: Float> SpeedLimit<F> {
    /// The limit of `params`, under their reading.
    pub(crate) fn of(params: &PredictorParams<F>) -> Self {
        Self {
            k: params.k_v_omega,
            cap: match params.speed_limit_reading {
                SpeedLimitReading::PerVolt => F::INFINITY,
                SpeedLimitReading::Capped => params.omega_a_sat,
            },
        }
    }

    /// `omega_SAT` at the supply reading `supply_v`, rad/s; a negative
    /// reading gives 0.
    #[inline(always)]
    pub(crate) fn at(self, supply_v: F) -> F {
        (self.k * supply_v).at_most(self.cap).max_zero()
    }
}

/// The lowest supply reading the monitors take as valid by default, V (a
/// project choice, not in the paper): 25 % of the 28 V nominal supply,
/// far below the lower limits of the aircraft 28 V DC power-quality
/// standards (about 16 V in MIL-STD-704's emergency operation). A reading
/// at or below it is a failed channel (an ADC offset, a stuck-low input)
/// or a lost supply. Eq. (11) read per volt would turn it into a speed
/// limit near zero, a predictor standing still that a jammed actuator
/// matches exactly, so such a sample is bad ([`crate::Ptm::step`]). A 30 %
/// supply decrease (FM4, 19.6 V) is well above it.
pub const DEFAULT_SUPPLY_MIN_V: f64 = 7.0;

/// Predictor parameters of Table 1, shared by the OLM and the ILM (the OLM
/// ignores `alpha_sat` and `p_v`), and the supply floor of the input check.
///
/// Plain data: it is validated when a predictor is built from it
/// ([`crate::Olm::new`], [`crate::Ilm::new`]), never in the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictorParams<F> {
    /// Actuator end stroke `theta_aSAT`, rad (limit of eqs. (10) and (22)).
    pub theta_sat: F,
    /// Speed-limit gain `K_vw` of eq. (11), rad/(s V) (finite, `> 0`):
    /// 1.047 / 28 by default, read per volt; Table 1's printed 0.733 when
    /// read capped ([`SpeedLimitReading::default_k_v_omega`]).
    pub k_v_omega: F,
    /// Speed saturation `omega_aSAT`, rad/s (finite, `> 0`; default
    /// 1.047): the cap of eq. (11) read capped. Read per volt the step
    /// does not use it; a configuration that leaves `k_v_omega` unset
    /// derives it from this (`omega_a_sat / 28 V`).
    pub omega_a_sat: F,
    /// How eq. (11) combines `k_v_omega` and `omega_a_sat` (default
    /// [`SpeedLimitReading::Capped`]).
    pub speed_limit_reading: SpeedLimitReading,
    /// Output acceleration saturation `alpha_aSAT`, rad/s² (eq. (19), ILM).
    pub alpha_sat: F,
    /// Position-loop pole `p_a`, rad/s (eqs. (8), (9), (18)).
    pub p_a: F,
    /// Speed-loop pole `p_v`, rad/s (eqs. (16), (19), ILM).
    pub p_v: F,
    /// Monitor sample time `T_M`, s.
    pub t_m: F,
    /// Supply readings at or below this are bad samples, V (default
    /// [`DEFAULT_SUPPLY_MIN_V`], 7 V; finite and `>= 0`). At 0 only zero
    /// and negative readings are screened, and a floor near zero gives up
    /// the protection: a stuck-low channel reading a few mV then makes a
    /// predictor that stands still, as a jammed actuator does.
    pub supply_min_v: F,
}

impl<F: Float> PredictorParams<F> {
    /// The defaults: Table 1, eq. (11) read capped (`k_v_omega = 0.733`
    /// as printed: [`SpeedLimitReading::Capped`]).
    #[must_use]
    pub fn table1() -> Self {
        Self::table1_read(SpeedLimitReading::default())
    }

    /// Table 1 with eq. (11) read as `reading`, `k_v_omega` at that
    /// reading's default ([`SpeedLimitReading::default_k_v_omega`]).
    #[must_use]
    pub fn table1_read(reading: SpeedLimitReading) -> Self {
        Self {
            theta_sat: F::from_f64(table1::THETA_SAT_RAD),
            k_v_omega: F::from_f64(reading.default_k_v_omega(table1::OMEGA_A_SAT_RAD_S)),
            omega_a_sat: F::from_f64(table1::OMEGA_A_SAT_RAD_S),
            speed_limit_reading: reading,
            alpha_sat: F::from_f64(table1::ALPHA_SAT_RAD_S2),
            p_a: F::from_f64(table1::P_A_RAD_S),
            p_v: F::from_f64(table1::P_V_RAD_S),
            t_m: F::from_f64(table1::T_M_S),
            supply_min_v: F::from_f64(DEFAULT_SUPPLY_MIN_V),
        }
    }

    /// Eq. (11): the speed saturation `omega_SAT` at the supply reading
    /// `supply_v`, rad/s, under [`PredictorParams::speed_limit_reading`]
    /// (0 for a negative reading). What the predictors' step computes.
    #[must_use]
    pub fn omega_sat(&self, supply_v: F) -> F {
        SpeedLimit::of(self).at(supply_v)
    }

    /// Checks what the OLM uses: `theta_sat`, `omega_a_sat`, `k_v_omega`,
    /// `p_a` and `t_m` finite and positive, and `p_a * t_m < 2`, the
    /// stability limit of the forward-Euler position loop (its pole is
    /// `1 - p_a t_m`). `omega_a_sat` is checked under both readings (the
    /// default `k_v_omega` per volt is derived from it, so it comes first).
    pub(crate) fn validate_olm(&self) -> Result<(), ParamError> {
        positive("theta_sat", self.theta_sat)?;
        self.validate_speed_limit()?;
        positive("p_a", self.p_a)?;
        positive("t_m", self.t_m)?;
        self.validate_common()?;
        below_two("p_a", self.p_a * self.t_m)
    }

    /// Eq. (11)'s parameters: `omega_a_sat`, then `k_v_omega`, finite and
    /// positive.
    fn validate_speed_limit(&self) -> Result<(), ParamError> {
        positive("omega_a_sat", self.omega_a_sat)?;
        positive("k_v_omega", self.k_v_omega)
    }

    /// Checks shared by both predictors: the end stroke is a deflection (at
    /// most pi rad: 30 would be degrees), and the supply floor is finite,
    /// not negative.
    fn validate_common(&self) -> Result<(), ParamError> {
        if self.theta_sat > F::from_f64(core::f64::consts::PI) {
            return Err(ParamError::TooLarge("theta_sat"));
        }
        if !self.supply_min_v.is_finite() {
            Err(ParamError::NonFinite("supply_min_v"))
        } else if self.supply_min_v < F::ZERO {
            Err(ParamError::Negative("supply_min_v"))
        } else {
            Ok(())
        }
    }

    /// Checks what the ILM uses: all seven parameters finite and positive,
    /// `p_a * t_m < 2`, `p_v * t_m < 2`, and the stability of the ILM's
    /// discrete position loop.
    ///
    /// Linearised, the ILM is `theta' = theta + T omega0`,
    /// `omega0' = omega0 + T p_v (p_a (theta_d - theta) - omega0)`, with the
    /// characteristic polynomial `z^2 - (2 - b) z + (1 - b + a b)`,
    /// `a = p_a T`, `b = p_v T`. By Jury's test, with `0 < b < 2`, its roots
    /// are inside the unit circle if and only if `a < 1`; so the ILM also
    /// requires `p_a * t_m < 1` ([`ParamError::UnstableIlmPositionLoop`]).
    pub(crate) fn validate_ilm(&self) -> Result<(), ParamError> {
        positive("theta_sat", self.theta_sat)?;
        self.validate_speed_limit()?;
        positive("alpha_sat", self.alpha_sat)?;
        positive("p_a", self.p_a)?;
        positive("p_v", self.p_v)?;
        positive("t_m", self.t_m)?;
        self.validate_common()?;
        below_two("p_a", self.p_a * self.t_m)?;
        below_two("p_v", self.p_v * self.t_m)?;
        if self.p_a * self.t_m < F::from_f64(1.0) {
            Ok(())
        } else {
            Err(ParamError::UnstableIlmPositionLoop)
        }
    }
}

/// Refuses a non-finite or non-positive value.
pub(crate) fn positive<F: Float>(name: &'static str, x: F) -> Result<(), ParamError> {
    if !x.is_finite() {
        Err(ParamError::NonFinite(name))
    } else if x > F::ZERO {
        Ok(())
    } else {
        Err(ParamError::NonPositive(name))
    }
}

/// Refuses a loop gain `pole * t_m` of 2 or more (forward-Euler pole
/// `1 - pole * t_m` on or outside the unit circle). A product that
/// overflowed to infinity is refused too.
fn below_two<F: Float>(name: &'static str, pole_times_t_m: F) -> Result<(), ParamError> {
    if pole_times_t_m < F::from_f64(2.0) {
        Ok(())
    } else {
        Err(ParamError::Unstable(name))
    }
}

/// A parameter refused when a monitor is built; it names the bad field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ParamError {
    /// The named parameter is NaN or infinite.
    NonFinite(&'static str),
    /// The named parameter is zero or negative.
    NonPositive(&'static str),
    /// The named parameter is negative.
    Negative(&'static str),
    /// The named parameter is beyond its physical range: `theta_sat`
    /// above pi rad (a deflection given in degrees), or `u_th` of 1 or
    /// more (an error of a whole end stroke, which a jam never reaches).
    TooLarge(&'static str),
    /// `name * t_m >= 2` for the named pole (`p_a` or `p_v`): the
    /// forward-Euler loop at the sample time `t_m` is unstable.
    Unstable(&'static str),
    /// `p_a * t_m >= 1`: the ILM's second-order discrete position loop is
    /// unstable at the sample time `t_m` (see [`PredictorParams`]).
    UnstableIlmPositionLoop,
    /// The named parameter is outside the range the second field states
    /// (`"below 1"`, `"an integer from 3 to 1000"`).
    Range(&'static str, &'static str),
}

impl ParamError {
    /// The name of the parameter at fault, as the fields of
    /// [`PredictorParams`] and [`crate::Fdl::new`] spell it.
    #[must_use]
    pub fn field(&self) -> &'static str {
        match *self {
            ParamError::NonFinite(f)
            | ParamError::NonPositive(f)
            | ParamError::Negative(f)
            | ParamError::TooLarge(f)
            | ParamError::Unstable(f)
            | ParamError::Range(f, _) => f,
            ParamError::UnstableIlmPositionLoop => "p_a",
        }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ParamError::NonFinite(name) => write!(f, "parameter `{name}` must be finite"),
            ParamError::NonPositive(name) => write!(f, "parameter `{name}` must be positive"),
            ParamError::Negative(name) => write!(f, "parameter `{name}` must not be negative"),
            ParamError::TooLarge(name) if name == "u_th" => write!(
                f,
                "parameter `{name}` must be below 1 (a residual of 1 is an error of a whole end \
                 stroke, which a jammed actuator never reaches: a threshold in per cent or mrad?)"
            ),
            ParamError::TooLarge(name) => write!(
                f,
                "parameter `{name}` is beyond its physical range (an end stroke above pi rad: \
                 degrees given for radians?)"
            ),
            ParamError::Unstable(name) => write!(
                f,
                "{name} * t_m must be below 2 (the discrete loop is unstable otherwise)"
            ),
            ParamError::UnstableIlmPositionLoop => f.write_str(
                "p_a * t_m must be below 1 for the ILM (its discrete position loop is unstable otherwise)",
            ),
            ParamError::Range(name, range) => write!(f, "parameter `{name}` must be {range}"),
        }
    }
}

impl core::error::Error for ParamError {}
