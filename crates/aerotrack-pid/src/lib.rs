//! The PID baseline of the paper (§4.1): a discrete PID per image axis on the detector's
//! pixel error — x drives yaw, y drives pitch — with the zoom held at 50×.
//!
//! The paper writes u_k = Kp·e_k + Ki·Σe_j + Kd·(e_k − e_{k−1}) with Kp = −0.005,
//! Ki = 0.003, Kd = 0.003 on "the Euclidean distance from the image center to the object
//! centroid". A distance has no sign and cannot steer two axes, so the controller applies
//! the law per axis to the signed errors x and y (pixels, relative to the image centre).
//! With the printed signs the 10 Hz loop is unstable (the integral and derivative terms push
//! the wrong way: a closed-loop pole ≈ 1.2 at 50×); [`PidGains::paper`] therefore gives Ki
//! and Kd the sign of Kp (poles ≈ 0.95 at 50×), and [`PidGains::literal`] keeps the printed
//! signs as the named variant `pid-literal`. [`closed_loop_poles`] computes the poles of
//! either for any zoom and latency; docs/MODEL.md tabulates them.
//!
//! # Example
//! ```
//! use aerotrack_pid::{PidController, PidGains, closed_loop_poles};
//! use aerotrack_sim::{Controller, Env, Scenario, SimConfig};
//!
//! let config = Scenario::builtin("normal")?.apply(&SimConfig::default())?;
//! let mut pid = PidController::new(PidGains::paper(), config.get());
//! let mut env = Env::new(&config);
//! let mut obs = env.reset(3);
//! for _ in 0..400 {
//!     let action = pid.act(&obs, env.info());
//!     obs = env.step(&action).observation;
//!     assert!(env.info().visible);
//! }
//! // At 50× the sign-corrected loop is stable, the literal one is not.
//! let g = config.get().camera.focal_px(50.0).to_radians(); // px per degree
//! assert!(closed_loop_poles(&PidGains::paper(), g, 1).iter().all(|p| p.norm() < 1.0));
//! assert!(closed_loop_poles(&PidGains::literal(), g, 1).iter().any(|p| p.norm() > 1.0));
//! # Ok::<(), aerotrack_sim::SimError>(())
//! ```
//!
//! # References
//! - The paper, §4.1 (the PID law, gains, 50× zoom).
//! - `docs/MODEL.md` §4 (per-axis errors, sign convention, the literal variant, the
//!   closed-loop poles), each with its reason.
//!
//! # The lost state
//!
//! While the signal is lost the observation is [0, 0, z/z_max, 0, 0]. The paper does not say
//! how its PID read that, and the readings give very different robustness, so three are named
//! controllers ([`LostReading`]): `pid` (the error reads 0, the integral keeps commanding),
//! `pid-reset` (the loop restarts as at an episode's start while f = 0, so the camera holds)
//! and `pid-corner` (x = y = 0 read as the image's top-left corner, as a detector that
//! reports corner-origin pixels would give, so the loop drives the camera away).

mod discrete;
mod poles;
mod zoom;

pub use discrete::DiscretePid;
pub use poles::{Complex, closed_loop_poles};
pub use zoom::{InvalidTuning, PID_ZOOM, ZoomTuning, ZoomingPid};

use aerotrack_sim::{Action, Command, Controller, Observation, SimConfig, StepInfo};
use serde::{Deserialize, Serialize};

/// PID gains in degrees of command per pixel of error (per step for Ki, per pixel of change
/// for Kd).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PidGains {
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain (on the running sum of errors).
    pub ki: f64,
    /// Derivative gain (on the change of the error since the last step).
    pub kd: f64,
}

impl PidGains {
    /// The paper's magnitudes (0.005, 0.003, 0.003) with Ki and Kd taking Kp's sign — the
    /// default, because with the printed signs the 10 Hz loop is unstable and with these it
    /// is stable at 50× (docs/MODEL.md §4).
    pub fn paper() -> Self {
        Self {
            kp: -0.005,
            ki: -0.003,
            kd: -0.003,
        }
    }

    /// The gains exactly as printed in §4.1: Kp = −0.005, Ki = 0.003, Kd = 0.003.
    pub fn literal() -> Self {
        Self {
            kp: -0.005,
            ki: 0.003,
            kd: 0.003,
        }
    }
}

/// How a PID reads the lost observation [0, 0, z/z_max, 0, 0] (f = 0). Which one the paper's
/// PID used is not known; docs/MODEL.md §4 gives each one's reason.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LostReading {
    /// `pid`: the error reads 0; the integral keeps its state and keeps commanding, the
    /// derivative sees the jump to 0 (a loop that nobody told about the loss).
    Zero,
    /// `pid-reset`: while f = 0 the loop is cleared (integral and last error, as at an
    /// episode's start) and commands nothing, so the camera holds its pose.
    Reset,
    /// `pid-corner`: x = y = 0 read as the image's top-left corner, an error of
    /// (−w/2, −h/2) pixels, as a loop on corner-origin detector pixels would see it.
    Corner,
}

/// One axis of the discrete PID law.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Axis {
    sum: f64,
    previous: f64,
}

impl Axis {
    fn update(&mut self, g: &PidGains, e: f64) -> f64 {
        self.sum += e;
        let u = g.kp * e + g.ki * self.sum + g.kd * (e - self.previous);
        self.previous = e;
        u
    }
}

/// The PID baseline: continuous commands, yaw from x, pitch from y, zoom held at
/// `hold_zoom` (the paper: 50×), roll held at 0.
///
/// When the signal is lost the observation is [0, 0, z, 0, 0] and the controller reads it
/// as its [`LostReading`] says (default [`LostReading::Zero`]).
#[derive(Clone, Debug)]
pub struct PidController {
    name: &'static str,
    gains: PidGains,
    lost: LostReading,
    width: f64,
    height: f64,
    zoom_max: f64,
    hold_zoom: f64,
    yaw: Axis,
    pitch: Axis,
}

impl PidController {
    /// A PID controller for a world (the image size and zoom range come from its camera).
    pub fn new(gains: PidGains, config: &SimConfig) -> Self {
        let name = if gains == PidGains::literal() {
            "pid-literal"
        } else {
            "pid"
        };
        Self {
            name,
            gains,
            lost: LostReading::Zero,
            width: f64::from(config.camera.width()),
            height: f64::from(config.camera.height()),
            zoom_max: config.camera.zoom_max(),
            hold_zoom: 50.0,
            yaw: Axis::default(),
            pitch: Axis::default(),
        }
    }

    /// The same controller reading the lost state as `lost`; with the default gains it is
    /// named `pid`, `pid-reset` or `pid-corner`.
    pub fn with_lost_reading(mut self, lost: LostReading) -> Self {
        self.lost = lost;
        if self.gains == PidGains::paper() {
            self.name = match lost {
                LostReading::Zero => "pid",
                LostReading::Reset => "pid-reset",
                LostReading::Corner => "pid-corner",
            };
        }
        self
    }

    /// The gains in use.
    pub fn gains(&self) -> &PidGains {
        &self.gains
    }

    /// How it reads the lost state.
    pub fn lost_reading(&self) -> LostReading {
        self.lost
    }
}

impl Controller for PidController {
    fn name(&self) -> &str {
        self.name
    }

    fn reset(&mut self, _seed: u64) {
        self.yaw = Axis::default();
        self.pitch = Axis::default();
    }

    fn act(&mut self, observation: &Observation, _truth: &StepInfo) -> Action {
        let zoom = observation.zoom_fraction() * self.zoom_max;
        let (ex, ey) = match self.lost {
            _ if observation.found() => {
                (observation.x() * self.width, observation.y() * self.height)
            }
            LostReading::Zero => (0.0, 0.0),
            LostReading::Corner => (-0.5 * self.width, -0.5 * self.height),
            LostReading::Reset => {
                self.yaw = Axis::default();
                self.pitch = Axis::default();
                return Action::Continuous(Command {
                    pitch_deg: 0.0,
                    yaw_deg: 0.0,
                    roll_deg: 0.0,
                    zoom: self.hold_zoom - zoom,
                });
            }
        };
        Action::Continuous(Command {
            pitch_deg: self.pitch.update(&self.gains, ey),
            yaw_deg: self.yaw.update(&self.gains, ex),
            roll_deg: 0.0,
            zoom: self.hold_zoom - zoom,
        })
    }
}
