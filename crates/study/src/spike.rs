//! Table 4.3's switched-volume pressure spike, found by an observer at every solver step.

use softswitch_core::RunReport;
use softswitch_core::components::Port;
use softswitch_core::simulate::{Observer, Sample};

/// The switched-volume pressure spike of each period (thesis section 4.1, Table 4.3): the peak
/// P_switch from the moment the valve's load port has closed (t3) until the period ends, i.e.
/// during the transition to tank, where the thesis' spike happens. The peak over the whole
/// period would include the load-port-open plateau.
#[derive(Clone, Debug, Default)]
pub struct SpikeObserver {
    load_was_open: bool,
    current: Option<f64>,
    last: Option<f64>,
}

impl SpikeObserver {
    /// The spike of the last finished period, Pa (`None` if its load port never closed).
    pub fn last(&self) -> Option<f64> {
        self.last
    }
}

impl Observer for SpikeObserver {
    fn observe(&mut self, s: &Sample) {
        if s.model.ports_open(s.eval).0 {
            self.load_was_open = true;
        } else if self.load_was_open {
            let p = s.model.pressure(Port::node(0), s.state);
            self.current = Some(self.current.map_or(p, |c| c.max(p)));
        }
    }

    fn period_done(&mut self, _period: u32, _report: &RunReport) {
        self.last = self.current.take();
        self.load_was_open = false;
    }
}
