//! The MON lane's mode logic: the architecture of the paper's conclusion,
//! in which the PTMs detect and the other monitors isolate.
//!
//! - `Normal`: nothing detected, nothing isolated.
//! - `FailOperative`: a fault isolated that the actuator tolerates, no PTM
//!   flag: a coil (one, or two: the drive runs on the coils left,
//!   [`crate::Isolation::lost_coils`] tells the CON lane which to switch
//!   off), a redundant sensor (the lane that read it moves to its twin
//!   where there is one), the cross-lane link, a supply breakdown or a
//!   cooling loss (the actuator runs on, degraded, and the PTMs watch it).
//! - `FailSafe`: a PTM's flag (the actuator no longer tracks its demand,
//!   whatever the cause), or a fault no reconfiguration tolerates
//!   ([`crate::Isolation::intolerable`]: all three coils, the resolver,
//!   both RVDTs or one and the link, a hung lane, corrupted CON outputs, a
//!   jam). Every bridge shorts its
//!   coil, so the motor damps the surface, which floats under the
//!   aerodynamic load. Latched: only a reset of the lane leaves it.
//!
//! The PTMs decide the fail-safe engagement; the isolation names the fault.
//! A coil fault that leaves the actuator tracking is tolerated (the drive
//! reconfigures, the mode is fail-operative); one that does not is caught
//! by the PTMs, as the paper's Table 2 measures.

/// A sensor of the actuator system as the MON lane names it: the names
/// are those of `--fault`'s `SENSOR` (the simulation checks that the two
/// lists agree).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Sensor {
    /// Supply voltage sensor (SVS).
    Svs,
    /// PSU temperature sensor (TS).
    Ts,
    /// CON-lane current sensor, phase a.
    CsA1,
    /// CON-lane current sensor, phase b.
    CsB1,
    /// CON-lane current sensor, phase c.
    CsC1,
    /// MON-lane current sensor, phase a.
    CsA2,
    /// MON-lane current sensor, phase b.
    CsB2,
    /// MON-lane current sensor, phase c.
    CsC2,
    /// Phase-voltage sensor, phase a.
    VsA,
    /// Phase-voltage sensor, phase b.
    VsB,
    /// Phase-voltage sensor, phase c.
    VsC,
    /// Motor-shaft resolver (CON lane).
    Resolver,
    /// Output-lever RVDT of the CON lane.
    Rvdt1,
    /// Output-lever RVDT of the MON lane.
    Rvdt2,
}

impl Sensor {
    /// The number of sensors.
    pub const COUNT: usize = 14;

    /// Every sensor, in order (`ALL[s as usize] == s`).
    pub const ALL: [Sensor; Sensor::COUNT] = [
        Sensor::Svs,
        Sensor::Ts,
        Sensor::CsA1,
        Sensor::CsB1,
        Sensor::CsC1,
        Sensor::CsA2,
        Sensor::CsB2,
        Sensor::CsC2,
        Sensor::VsA,
        Sensor::VsB,
        Sensor::VsC,
        Sensor::Resolver,
        Sensor::Rvdt1,
        Sensor::Rvdt2,
    ];

    /// The CON lane's current sensors, `[a, b, c]`.
    pub const CS1: [Sensor; 3] = [Sensor::CsA1, Sensor::CsB1, Sensor::CsC1];
    /// The MON lane's current sensors, `[a, b, c]`.
    pub const CS2: [Sensor; 3] = [Sensor::CsA2, Sensor::CsB2, Sensor::CsC2];
    /// The phase-voltage sensors, `[a, b, c]`.
    pub const VS: [Sensor; 3] = [Sensor::VsA, Sensor::VsB, Sensor::VsC];

    /// Its name (`svs`, `cs_a1`, `rvdt2`, ...).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Sensor::Svs => "svs",
            Sensor::Ts => "ts",
            Sensor::CsA1 => "cs_a1",
            Sensor::CsB1 => "cs_b1",
            Sensor::CsC1 => "cs_c1",
            Sensor::CsA2 => "cs_a2",
            Sensor::CsB2 => "cs_b2",
            Sensor::CsC2 => "cs_c2",
            Sensor::VsA => "vs_a",
            Sensor::VsB => "vs_b",
            Sensor::VsC => "vs_c",
            Sensor::Resolver => "resolver",
            Sensor::Rvdt1 => "rvdt1",
            Sensor::Rvdt2 => "rvdt2",
        }
    }

    /// Whether the actuator keeps working, reconfigured, without it
    /// (module doc): every sensor but the resolver, which the CON lane
    /// needs to commutate and which has no twin.
    #[must_use]
    pub const fn tolerated(self) -> bool {
        !matches!(self, Sensor::Resolver)
    }
}

/// How a sensor has failed, as the isolators tell it: the names of the
/// sensor faults of `--fault`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SensorFault {
    /// Its reading is offset (`sensor_bias`).
    Bias,
    /// Its reading is frozen (`sensor_stuck`).
    Stuck,
    /// Its signal is lost (`sensor_open`).
    Open,
}

impl SensorFault {
    /// Its fault kind's name (`sensor_bias`, `sensor_stuck`, `sensor_open`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            SensorFault::Bias => "sensor_bias",
            SensorFault::Stuck => "sensor_stuck",
            SensorFault::Open => "sensor_open",
        }
    }
}

/// One of the two lanes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Lane {
    /// The control (CON) lane.
    Con,
    /// The monitor (MON) lane.
    Mon,
}

impl Lane {
    /// Both lanes, `[con, mon]`.
    pub const ALL: [Lane; 2] = [Lane::Con, Lane::Mon];

    /// Its name (`con`, `mon`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Lane::Con => "con",
            Lane::Mon => "mon",
        }
    }
}

/// The faults the lanes have isolated (latched), as the isolating
/// monitors name them. Each field is one fault kind of `--fault`, with its
/// identity (the phase, the sensor, the lane) and without its size.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Isolation {
    /// Coils isolated as open, `[a, b, c]` (`open_coil`).
    pub open_coil: [bool; 3],
    /// Coils isolated as shorted (`short_coil`).
    pub short_coil: [bool; 3],
    /// Sensors isolated as failed, and how, indexed as [`Sensor::ALL`].
    pub sensor: [Option<SensorFault>; Sensor::COUNT],
    /// A supply voltage breakdown (`supply`).
    pub supply: bool,
    /// The PSU's cooling degraded (`cooling_loss`).
    pub cooling_loss: bool,
    /// A lane that stopped updating its outputs, `[con, mon]`
    /// (`lane_hang`).
    pub lane_hang: [bool; 2],
    /// The CON lane's outputs corrupted (`con_output_error`).
    pub con_output_error: bool,
    /// The cross-lane data link lost (`link_loss`).
    pub link_loss: bool,
    /// The output jammed (`jam`).
    pub jam: bool,
}

impl Isolation {
    /// Nothing isolated.
    pub const NONE: Self = Self {
        open_coil: [false; 3],
        short_coil: [false; 3],
        sensor: [None; Sensor::COUNT],
        supply: false,
        cooling_loss: false,
        lane_hang: [false; 2],
        con_output_error: false,
        link_loss: false,
        jam: false,
    };

    /// True when nothing is isolated.
    #[must_use]
    #[inline]
    pub fn is_none(&self) -> bool {
        *self == Self::NONE
    }

    /// Marks coil `k` (0..3) open; any other `k` is ignored.
    pub fn set_open_coil(&mut self, k: usize) {
        if let Some(c) = self.open_coil.get_mut(k) {
            *c = true;
        }
    }

    /// Marks coil `k` (0..3) shorted; any other `k` is ignored.
    pub fn set_short_coil(&mut self, k: usize) {
        if let Some(c) = self.short_coil.get_mut(k) {
            *c = true;
        }
    }

    /// Marks `sensor` failed as `fault`, unless it is already isolated
    /// (the first isolation stands).
    pub fn set_sensor(&mut self, sensor: Sensor, fault: SensorFault) {
        if let Some(s) = self.sensor.get_mut(sensor as usize)
            && s.is_none()
        {
            *s = Some(fault);
        }
    }

    /// How `sensor` is isolated, if it is.
    #[must_use]
    #[inline]
    pub fn sensor_fault(&self, sensor: Sensor) -> Option<SensorFault> {
        self.sensor.get(sensor as usize).copied().flatten()
    }

    /// Marks `lane` hung.
    pub fn set_lane_hang(&mut self, lane: Lane) {
        if let Some(l) = self.lane_hang.get_mut(lane as usize) {
            *l = true;
        }
    }

    /// What both name (where both name a sensor, `self`'s kind stands).
    #[must_use]
    #[inline]
    pub fn union(&self, other: &Self) -> Self {
        let or = |a: [bool; 3], b: [bool; 3]| [a[0] | b[0], a[1] | b[1], a[2] | b[2]];
        let mut sensor = self.sensor;
        for (s, o) in sensor.iter_mut().zip(other.sensor) {
            if s.is_none() {
                *s = o;
            }
        }
        Self {
            open_coil: or(self.open_coil, other.open_coil),
            short_coil: or(self.short_coil, other.short_coil),
            sensor,
            supply: self.supply | other.supply,
            cooling_loss: self.cooling_loss | other.cooling_loss,
            lane_hang: [
                self.lane_hang[0] | other.lane_hang[0],
                self.lane_hang[1] | other.lane_hang[1],
            ],
            con_output_error: self.con_output_error | other.con_output_error,
            link_loss: self.link_loss | other.link_loss,
            jam: self.jam | other.jam,
        }
    }

    /// The coils the drive must switch off, `[a, b, c]`: those isolated
    /// open or shorted, and those whose CON-lane current sensor is lost
    /// (the CON lane cannot regulate them).
    #[must_use]
    #[inline]
    pub fn lost_coils(&self) -> [bool; 3] {
        let (o, s) = (self.open_coil, self.short_coil);
        let cs = |k: usize| {
            Sensor::CS1
                .get(k)
                .is_some_and(|&c| self.sensor_fault(c).is_some())
        };
        [
            o[0] | s[0] | cs(0),
            o[1] | s[1] | cs(1),
            o[2] | s[2] | cs(2),
        ]
    }

    /// The isolated shorted coils whose drag the CON lane may make up
    /// (`ema_control::reconfig`): those whose phase-voltage sensor is not
    /// isolated. The current monitor tells a short from an open coil by
    /// the terminal voltage, so with that phase's VS lost a dead reading
    /// can name an open coil shorted; the coils left making up a drag
    /// that is not there push the actuator off its demand, which costs
    /// more than a real short's drag left as it is.
    #[must_use]
    #[inline]
    pub fn compensable_shorts(&self) -> [bool; 3] {
        let vs_ok = |k: usize| {
            Sensor::VS
                .get(k)
                .is_some_and(|&v| self.sensor_fault(v).is_none())
        };
        let s = self.short_coil;
        [s[0] && vs_ok(0), s[1] && vs_ok(1), s[2] && vs_ok(2)]
    }

    /// How many coils are lost.
    #[must_use]
    #[inline]
    pub fn lost_coil_count(&self) -> usize {
        let [a, b, c] = self.lost_coils();
        usize::from(a) + usize::from(b) + usize::from(c)
    }

    /// Whether a lane is left without the output's position: both RVDTs
    /// lost, or one and the cross-lane link, over which each lane reads
    /// the other's RVDT once its own is lost (the CON lane RVDT2 after
    /// RVDT1, the MON lane's PTMs RVDT1 after RVDT2).
    #[must_use]
    #[inline]
    pub fn position_lost(&self) -> bool {
        let r1 = self.sensor_fault(Sensor::Rvdt1).is_some();
        let r2 = self.sensor_fault(Sensor::Rvdt2).is_some();
        (r1 && r2) || ((r1 || r2) && self.link_loss)
    }

    /// Whether something is isolated that no reconfiguration tolerates:
    /// three coils, the resolver, the output's position
    /// ([`Isolation::position_lost`]), a hung lane, corrupted CON outputs
    /// or a jam.
    #[must_use]
    #[inline]
    pub fn intolerable(&self) -> bool {
        let sensor = Sensor::ALL
            .iter()
            .any(|&s| !s.tolerated() && self.sensor_fault(s).is_some());
        self.lost_coil_count() >= 3
            || sensor
            || self.position_lost()
            || self.lane_hang[0]
            || self.lane_hang[1]
            || self.con_output_error
            || self.jam
    }
}

/// The actuator's operating mode.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Mode {
    /// Nothing detected, nothing isolated.
    #[default]
    Normal,
    /// A tolerated fault isolated and the actuator reconfigured around it
    /// (a coil, a redundant sensor, the link, the supply, the cooling).
    FailOperative,
    /// Every bridge off and every coil shorted: the surface floats, damped.
    FailSafe,
}

impl Mode {
    /// Its name in files: `normal`, `fail_operative`, `fail_safe`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Mode::Normal => "normal",
            Mode::FailOperative => "fail_operative",
            Mode::FailSafe => "fail_safe",
        }
    }

    /// Every mode, in order of severity.
    pub const ALL: [Mode; 3] = [Mode::Normal, Mode::FailOperative, Mode::FailSafe];

    /// The mode after `self` given whether a detector (PTM) has flagged
    /// and what is isolated (module doc). Fail-safe is latched.
    #[must_use]
    #[inline]
    pub fn next(self, detected: bool, isolation: &Isolation) -> Mode {
        if self == Mode::FailSafe || detected || isolation.intolerable() {
            Mode::FailSafe
        } else if !isolation.is_none() {
            Mode::FailOperative
        } else {
            Mode::Normal
        }
    }
}

impl core::fmt::Display for Mode {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::format;
    use std::vec;
    use std::vec::Vec;

    fn iso(open: &[usize], short: &[usize]) -> Isolation {
        let mut i = Isolation::NONE;
        for &k in open {
            i.set_open_coil(k);
        }
        for &k in short {
            i.set_short_coil(k);
        }
        i
    }

    #[test]
    fn every_transition() {
        let none = Isolation::NONE;
        // normal -> normal, -> fail_operative, -> fail_safe (PTM, or all coils).
        assert_eq!(Mode::Normal.next(false, &none), Mode::Normal);
        assert_eq!(
            Mode::Normal.next(false, &iso(&[1], &[])),
            Mode::FailOperative
        );
        assert_eq!(
            Mode::Normal.next(false, &iso(&[], &[2])),
            Mode::FailOperative
        );
        assert_eq!(Mode::Normal.next(true, &none), Mode::FailSafe);
        assert_eq!(
            Mode::Normal.next(false, &iso(&[0, 1], &[2])),
            Mode::FailSafe
        );
        // fail_operative -> fail_operative (a second coil), -> fail_safe.
        let one = iso(&[0], &[]);
        assert_eq!(Mode::FailOperative.next(false, &one), Mode::FailOperative);
        assert_eq!(
            Mode::FailOperative.next(false, &iso(&[0], &[1])),
            Mode::FailOperative
        );
        assert_eq!(Mode::FailOperative.next(true, &one), Mode::FailSafe);
        // fail_safe is latched.
        assert_eq!(Mode::FailSafe.next(false, &none), Mode::FailSafe);
        assert_eq!(
            Mode::ALL.map(Mode::name),
            ["normal", "fail_operative", "fail_safe"]
        );
    }

    /// One fault identity as an isolator names it: the atoms of the
    /// isolation logic.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    enum Atom {
        OpenCoil(usize),
        ShortCoil(usize),
        Sensor(Sensor, SensorFault),
        Supply,
        CoolingLoss,
        LaneHang(Lane),
        ConOutputError,
        LinkLoss,
        Jam,
    }

    const FAULTS: [SensorFault; 3] = [SensorFault::Bias, SensorFault::Stuck, SensorFault::Open];

    fn atoms() -> Vec<Atom> {
        let mut v = Vec::new();
        for k in 0..3 {
            v.push(Atom::OpenCoil(k));
            v.push(Atom::ShortCoil(k));
        }
        for s in Sensor::ALL {
            for f in FAULTS {
                v.push(Atom::Sensor(s, f));
            }
        }
        v.extend([Atom::Supply, Atom::CoolingLoss]);
        v.extend(Lane::ALL.map(Atom::LaneHang));
        v.extend([Atom::ConOutputError, Atom::LinkLoss, Atom::Jam]);
        v
    }

    /// What one monitor naming `a` isolates, through the setters.
    fn named(a: Atom) -> Isolation {
        let mut i = Isolation::NONE;
        match a {
            Atom::OpenCoil(k) => i.set_open_coil(k),
            Atom::ShortCoil(k) => i.set_short_coil(k),
            Atom::Sensor(s, f) => i.set_sensor(s, f),
            Atom::Supply => i.supply = true,
            Atom::CoolingLoss => i.cooling_loss = true,
            Atom::LaneHang(l) => i.set_lane_hang(l),
            Atom::ConOutputError => i.con_output_error = true,
            Atom::LinkLoss => i.link_loss = true,
            Atom::Jam => i.jam = true,
        }
        i
    }

    /// Every identity `i` names, read back field by field.
    fn identities(i: &Isolation) -> Vec<Atom> {
        let mut v = Vec::new();
        for k in 0..3 {
            if i.open_coil[k] {
                v.push(Atom::OpenCoil(k));
            }
            if i.short_coil[k] {
                v.push(Atom::ShortCoil(k));
            }
        }
        for s in Sensor::ALL {
            if let Some(f) = i.sensor_fault(s) {
                v.push(Atom::Sensor(s, f));
            }
        }
        let flags = [
            (i.supply, Atom::Supply),
            (i.cooling_loss, Atom::CoolingLoss),
            (i.lane_hang[0], Atom::LaneHang(Lane::Con)),
            (i.lane_hang[1], Atom::LaneHang(Lane::Mon)),
            (i.con_output_error, Atom::ConOutputError),
            (i.link_loss, Atom::LinkLoss),
            (i.jam, Atom::Jam),
        ];
        v.extend(flags.iter().filter(|f| f.0).map(|f| f.1));
        v
    }

    /// The coil an atom loses, if any: its own, or the one its CON-lane
    /// current sensor regulates.
    fn lost_coil(a: Atom) -> Option<usize> {
        match a {
            Atom::OpenCoil(k) | Atom::ShortCoil(k) => Some(k),
            Atom::Sensor(s, _) => Sensor::CS1.iter().position(|&c| c == s),
            _ => None,
        }
    }

    /// The rules, written out again from the module doc: the mode of a set
    /// of named atoms.
    fn rule(prev: Mode, detected: bool, set: &[Atom]) -> Mode {
        let mut lost = [false; 3];
        for k in set.iter().filter_map(|&a| lost_coil(a)) {
            lost[k] = true;
        }
        let has = |x: Atom| set.contains(&x);
        let rvdt = |s: Sensor| FAULTS.iter().any(|&f| has(Atom::Sensor(s, f)));
        let (r1, r2) = (rvdt(Sensor::Rvdt1), rvdt(Sensor::Rvdt2));
        let position_lost = (r1 && r2) || ((r1 || r2) && has(Atom::LinkLoss));
        let intolerable = lost.iter().filter(|&&l| l).count() >= 3
            || position_lost
            || set.iter().any(|a| {
                matches!(
                    a,
                    Atom::Sensor(Sensor::Resolver, _)
                        | Atom::LaneHang(_)
                        | Atom::ConOutputError
                        | Atom::Jam
                )
            });
        if prev == Mode::FailSafe || detected || intolerable {
            Mode::FailSafe
        } else if set.is_empty() {
            Mode::Normal
        } else {
            Mode::FailOperative
        }
    }

    fn same_sensor(a: Atom, b: Atom) -> bool {
        matches!((a, b), (Atom::Sensor(s, f), Atom::Sensor(t, g)) if s == t && f != g)
    }

    #[test]
    fn the_isolation_logic_on_every_atom_and_every_pair() {
        let all = atoms();
        assert_eq!(all.len(), 55);
        let none = Isolation::NONE;
        for prev in Mode::ALL {
            for detected in [false, true] {
                let want = rule(prev, detected, &[]);
                assert_eq!(prev.next(detected, &none), want);
            }
        }
        // Each atom alone: one identity, its own, distinct from every
        // other's; fail-operative if tolerated, fail-safe if not.
        for (j, &a) in all.iter().enumerate() {
            let i = named(a);
            assert_eq!(identities(&i), [a], "{a:?}");
            for &b in &all[..j] {
                assert_ne!(i, named(b), "{a:?} and {b:?}");
            }
            for (k, &lost) in i.lost_coils().iter().enumerate() {
                assert_eq!(lost, lost_coil(a) == Some(k), "{a:?}");
            }
            let alone = Mode::Normal.next(false, &i);
            let tolerated = alone == Mode::FailOperative;
            assert_eq!(tolerated, !i.intolerable(), "{a:?}");
            assert_ne!(alone, Mode::Normal, "{a:?}");
            for prev in Mode::ALL {
                for detected in [false, true] {
                    let m = prev.next(detected, &i);
                    assert_eq!(m, rule(prev, detected, &[a]), "{a:?} {prev:?} {detected}");
                    if detected || prev == Mode::FailSafe {
                        assert_eq!(m, Mode::FailSafe, "{a:?} {prev:?} {detected}");
                    }
                }
            }
        }
        // Every pair, as two monitors name it (the union of their
        // isolations), in both orders.
        for &a in &all {
            let ia = named(a);
            assert_eq!(ia.union(&ia), ia, "idempotent: {a:?}");
            assert_eq!(ia.union(&none), ia);
            assert_eq!(none.union(&ia), ia);
            for &b in &all {
                let ib = named(b);
                let u = ia.union(&ib);
                // The same as one monitor naming both, in that order.
                let mut one = ia;
                for id in identities(&ib) {
                    match id {
                        Atom::Sensor(s, f) => one.set_sensor(s, f),
                        other => one = one.union(&named(other)),
                    }
                }
                assert_eq!(u, one, "{a:?} {b:?}");
                if same_sensor(a, b) {
                    // A sensor named twice: the first stands.
                    assert_eq!(identities(&u), [a], "{a:?} {b:?}");
                    assert_eq!(identities(&ib.union(&ia)), [b], "{a:?} {b:?}");
                } else {
                    assert_eq!(u, ib.union(&ia), "commutative: {a:?} {b:?}");
                    let mut want = vec![a, b];
                    want.dedup();
                    let mut got = identities(&u);
                    got.sort_by_key(|x| format!("{x:?}"));
                    want.sort_by_key(|x| format!("{x:?}"));
                    assert_eq!(got, want, "{a:?} {b:?}");
                }
                assert_eq!(u.union(&u), u);
                let set: Vec<Atom> = identities(&u);
                for prev in Mode::ALL {
                    for detected in [false, true] {
                        let m = prev.next(detected, &u);
                        assert_eq!(m, rule(prev, detected, &set), "{a:?} {b:?} {prev:?}");
                        let worse = prev.next(detected, &ia).max(prev.next(detected, &ib));
                        assert!(m >= worse, "{a:?} {b:?} {prev:?} {detected}");
                    }
                }
            }
        }
    }

    #[test]
    fn three_lost_coils_are_intolerable_however_they_are_lost() {
        // Each coil lost as open, as shorted, or through any fault of its
        // CON-lane current sensor: every combination of three phases is
        // fail-safe, every combination of two (a third coil healthy, its
        // MON-lane sensor failed or not) fail-operative.
        let ways = |k: usize| {
            let mut v = vec![Atom::OpenCoil(k), Atom::ShortCoil(k)];
            v.extend(FAULTS.map(|f| Atom::Sensor(Sensor::CS1[k], f)));
            v
        };
        let mut n = 0;
        for a in ways(0) {
            for b in ways(1) {
                for c in ways(2) {
                    let u = named(a).union(&named(b)).union(&named(c));
                    assert_eq!(u.lost_coils(), [true; 3]);
                    assert_eq!(
                        Mode::Normal.next(false, &u),
                        Mode::FailSafe,
                        "{a:?} {b:?} {c:?}"
                    );
                    n += 1;
                    for (x, y, k) in [(a, b, 2), (a, c, 1), (b, c, 0)] {
                        let two = named(x).union(&named(y));
                        assert_eq!(two.lost_coil_count(), 2);
                        let mon = named(Atom::Sensor(Sensor::CS2[k], SensorFault::Open));
                        for i in [two, two.union(&mon)] {
                            assert_eq!(Mode::Normal.next(false, &i), Mode::FailOperative);
                        }
                    }
                }
            }
        }
        assert_eq!(n, 125);
        // Two atoms on one coil lose one coil.
        let u =
            named(Atom::OpenCoil(1)).union(&named(Atom::Sensor(Sensor::CsB1, SensorFault::Stuck)));
        assert_eq!(u.lost_coils(), [false, true, false]);
    }

    /// A short is made up for only where its phase's VS still tells a
    /// short from an open coil.
    #[test]
    fn shorts_are_compensable_where_their_vs_is_not_lost() {
        let mut i = Isolation::NONE;
        i.set_short_coil(0);
        i.set_short_coil(1);
        i.set_open_coil(2);
        assert_eq!(i.compensable_shorts(), [true, true, false]);
        i.set_sensor(Sensor::VsB, SensorFault::Open);
        i.set_sensor(Sensor::VsC, SensorFault::Bias);
        assert_eq!(i.compensable_shorts(), [true, false, false]);
        assert_eq!(Isolation::NONE.compensable_shorts(), [false; 3]);
    }
}
