//! The sensor channels of the loop: each sensor's error model (from the
//! plant), its own noise stream, and its fault state.
//!
//! Noise: one ChaCha8 stream per sensor, all keyed by the run's seed and
//! told apart by the stream number (the sensor's index in
//! [`SensorId::ALL`]), so adding a sensor or sampling one more often never
//! shifts the draws of another. A draw is taken at every reading, faulted or
//! not, so a fault does not shift later noise either.

use crate::SensorId;
use ema_plant::SensorParams;
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// One sensor of the loop.
#[derive(Debug, Clone)]
pub(crate) struct Channel {
    params: SensorParams,
    rng: ChaCha8Rng,
    /// Sum of the injected biases, sensor unit.
    fault_bias: f64,
    /// Reads zero (signal lost).
    open: bool,
    /// Frozen at the first reading after the stuck fault.
    stuck: bool,
    stuck_value: Option<f64>,
}

impl Channel {
    fn new(params: SensorParams, seed: u64, stream: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        Self {
            params,
            rng,
            fault_bias: 0.0,
            open: false,
            stuck: false,
            stuck_value: None,
        }
    }

    /// The reading of the measurand `true_value` at time `t_s`: the plant's
    /// error model (bias, drift, noise, range, quantisation) with the
    /// injected bias added to its own (so a biased reading still saturates
    /// at full scale, wraps, and reads in whole counts, as the converter's
    /// does), then the other injected faults (stuck at its first faulted
    /// reading, open reads 0).
    #[inline(always)]
    pub fn read(&mut self, true_value: f64, t_s: f64) -> f64 {
        let n: f64 = StandardNormal.sample(&mut self.rng);
        let y = self.params.measure(true_value + self.fault_bias, t_s, n);
        if self.open {
            return 0.0;
        }
        if self.stuck {
            return *self.stuck_value.get_or_insert(y);
        }
        y
    }

    /// The reading of a transducer with windings (an RVDT, the resolver):
    /// as [`Channel::read`], but an open fault is not applied to the
    /// reading; it is returned, for the winding model to apply
    /// ([`rvdt_secondaries`], [`resolver_outputs`]).
    #[inline(always)]
    pub fn read_windings(&mut self, true_value: f64, t_s: f64) -> (f64, bool) {
        let open = self.open;
        self.open = false;
        let y = self.read(true_value, t_s);
        self.open = open;
        (y, open)
    }
}

/// The excitation of an RVDT's demodulated secondaries: their sum, V.
pub const RVDT_EXCITATION_V: f64 = 6.0;

/// An RVDT's two demodulated secondary voltages `[v_a, v_b]` for the
/// position `theta` (rad) on a full scale `full_scale_rad`:
/// `v_a,b = (E / 2) (1 +- theta / full_scale)`, their sum the excitation
/// `E`. With the winding `open`, `v_a` reads 0.
#[inline]
pub fn rvdt_secondaries(theta: f64, full_scale_rad: f64, open: bool) -> [f64; 2] {
    let half = 0.5 * RVDT_EXCITATION_V;
    let x = theta / full_scale_rad;
    [if open { 0.0 } else { half * (1.0 + x) }, half * (1.0 - x)]
}

/// The position an RVDT's demodulator gives from its secondaries,
/// `full_scale (v_a - v_b) / (v_a + v_b)`, rad (0 for a zero sum).
#[inline]
pub fn rvdt_position(v: [f64; 2], full_scale_rad: f64) -> f64 {
    let sum = v[0] + v[1];
    if sum == 0.0 {
        0.0
    } else {
        full_scale_rad * (v[0] - v[1]) / sum
    }
}

/// The resolver's outputs `[sin, cos]` of the angle `theta` (unit
/// amplitude); with its sine winding `open`, the sine reads 0.
#[inline]
pub fn resolver_outputs(theta: f64, open: bool) -> [f64; 2] {
    [if open { 0.0 } else { theta.sin() }, theta.cos()]
}

/// All the sensors, indexed as [`SensorId::ALL`].
#[derive(Debug, Clone)]
pub(crate) struct SensorBank {
    ch: [Channel; ema_plant::SENSOR_COUNT],
}

impl SensorBank {
    /// The sensors of `p`, with noise streams keyed by `seed`.
    pub fn new(p: &ema_plant::SensorsParams, seed: u64) -> Self {
        Self {
            ch: SensorId::ALL.map(|id| Channel::new(*p.get(id), seed, id as u64)),
        }
    }

    /// The channel of a sensor.
    #[inline]
    pub fn get(&mut self, id: SensorId) -> &mut Channel {
        &mut self.ch[id as usize]
    }

    /// Adds a bias fault, sensor unit.
    pub fn add_bias(&mut self, id: SensorId, bias: f64) {
        self.get(id).fault_bias += bias;
    }

    /// Freezes the sensor at its next reading.
    pub fn set_stuck(&mut self, id: SensorId) {
        let c = self.get(id);
        if !c.stuck {
            c.stuck = true;
            c.stuck_value = None;
        }
    }

    /// The sensor's signal is lost: it reads 0.
    pub fn set_open(&mut self, id: SensorId) {
        self.get(id).open = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_index_is_the_place_in_all() {
        for (k, id) in SensorId::ALL.into_iter().enumerate() {
            assert_eq!(id as usize, k);
        }
    }

    #[test]
    fn streams_are_independent_of_each_other() {
        let p = ema_plant::SensorsParams::default();
        let mut a = SensorBank::new(&p, 7);
        let mut b = SensorBank::new(&p, 7);
        // Reading RVDT1 many times in bank a does not change RVDT2's draws.
        for _ in 0..100 {
            a.get(SensorId::Rvdt1).read(0.1, 0.0);
        }
        for _ in 0..10 {
            let x = a.get(SensorId::Rvdt2).read(0.1, 0.0);
            let y = b.get(SensorId::Rvdt2).read(0.1, 0.0);
            assert_eq!(x.to_bits(), y.to_bits());
        }
    }

    #[test]
    fn faults_act_on_the_reading() {
        let p = ema_plant::SensorsParams::default();
        let mut s = SensorBank::new(&p, 1);
        s.add_bias(SensorId::Svs, 2.0);
        let r = s.get(SensorId::Svs).read(28.0, 0.0);
        assert!((r - 30.0).abs() < 0.5);
        // A biased reading stays within the converter's range, in whole
        // counts: the resolver wraps into [-pi, pi), the RVDT clips.
        s.add_bias(SensorId::Resolver, 10.0);
        let r = s.get(SensorId::Resolver).read(3.0, 0.0);
        assert!(
            (-std::f64::consts::PI..std::f64::consts::PI).contains(&r),
            "{r}"
        );
        let count = 2.0 * std::f64::consts::PI / 16384.0;
        assert!(((r / count).round() * count - r).abs() < 1e-12, "{r}");
        s.add_bias(SensorId::Rvdt1, 5.0);
        let r = s.get(SensorId::Rvdt1).read(0.1, 0.0);
        assert!((r - 0.6).abs() < 1e-9, "{r}");
        s.set_stuck(SensorId::Rvdt2);
        let first = s.get(SensorId::Rvdt2).read(0.1, 0.0);
        let later = s.get(SensorId::Rvdt2).read(0.3, 1.0);
        assert_eq!(first, later);
        s.set_open(SensorId::CsA1);
        assert_eq!(s.get(SensorId::CsA1).read(1.0, 0.0), 0.0);
    }
}
