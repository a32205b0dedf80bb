//! The project's monitors by name: the OLM and ILM PTMs of Table 1, and
//! the project's MON lane, [`StandardLane`]. A monitor joins the lane by
//! joining its list.

use crate::coil::CoilMonitor;
use crate::fdl::Fdl;
use crate::float::Float;
use crate::ilm::Ilm;
use crate::jam::JamMonitor;
use crate::olm::Olm;
use crate::params::table1;
use crate::psutemp::PsuTempMonitor;
use crate::ptm::Ptm;
use crate::supply::SupplyMonitor;
use crate::transducer::TransducerMonitor;
use crate::vdemand::VdemandMonitor;
use crate::watchdog::WatchdogMonitor;
use crate::xcurrent::XCurrentMonitor;
use crate::xposition::XPositionMonitor;

/// The OLM position-tracking monitor.
pub type OlmPtm<F> = Ptm<F, Olm<F>>;
/// The ILM position-tracking monitor.
pub type IlmPtm<F> = Ptm<F, Ilm<F>>;

impl<F: Float> OlmPtm<F> {
    /// The OLM PTM of Table 1: `u_th = 0.004`, `lat = 40`.
    #[must_use]
    pub fn table1() -> Self {
        Ptm::new(
            Olm::table1(),
            Fdl::new_unchecked(F::from_f64(table1::U_TH_OLM), table1::LAT),
        )
    }
}

impl<F: Float> IlmPtm<F> {
    /// The ILM PTM of Table 1: `u_th = 0.002`, `lat = 40`.
    #[must_use]
    pub fn table1() -> Self {
        Ptm::new(
            Ilm::table1(),
            Fdl::new_unchecked(F::from_f64(table1::U_TH_ILM), table1::LAT),
        )
    }
}

/// The paper's two position-tracking monitors, the OLM and the ILM: the
/// lane its Table 2 speaks of (tests and campaigns about the paper's
/// results use it, whatever else the project's lane holds).
pub type PaperLane<F> = (OlmPtm<F>, IlmPtm<F>);

/// The project's MON lane: the monitors the simulation, `ema simulate`,
/// `ema monitor`, `ema reproduce` and the flight build run. A monitor
/// joins the lane by joining this list: the paper's two PTMs, which
/// detect, and the isolators of the paper's list of health monitors: the
/// current monitor ([`CoilMonitor`], item 2), the cross-lane current
/// monitor ([`XCurrentMonitor`], 3), the in-lane transducer monitor
/// ([`TransducerMonitor`], 4), the cross-lane position monitor
/// ([`XPositionMonitor`], 5), the supply voltage monitor
/// ([`SupplyMonitor`], 6), the PSU temperature monitor ([`PsuTempMonitor`],
/// 7), the MON lane's watchdog of the CON lane and the link
/// ([`WatchdogMonitor`], 8) and the cross-lane voltage-demand monitor
/// ([`VdemandMonitor`], 9); and the jam isolator ([`JamMonitor`]), which
/// names what the PTMs see with the current at its limit.
pub type StandardLane<F> = (
    OlmPtm<F>,
    IlmPtm<F>,
    CoilMonitor<F>,
    XCurrentMonitor<F>,
    TransducerMonitor<F>,
    XPositionMonitor<F>,
    SupplyMonitor<F>,
    PsuTempMonitor<F>,
    WatchdogMonitor<F>,
    VdemandMonitor<F>,
    JamMonitor<F>,
);
