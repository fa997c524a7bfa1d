//! What the networks read and what they are rewarded with in training, beyond the
//! simulator's own observation and reward: the input row of [`crate::config::Inputs`] (the
//! paper's s_t, s_t with the previous action, or either with a filter's line of sight) and the training reward of
//! [`crate::config::TrainReward`] (`docs/MODEL.md` §6, "Ours").

use aerotrack_predictive::PredictiveController;
use aerotrack_sim::geometry::Intrinsics;
use aerotrack_sim::{Action, Observation, SimConfig};

use crate::config::{Inputs, TrainConfig, TrainReward};
use crate::net::HEADS;

/// One input row, [`Inputs::MAX`] wide; the network reads the first `inputs.width()`.
pub type InputRow = [f32; Inputs::MAX];

/// The action indices of "no change" on every head (the previous action at an episode's
/// start).
pub const NO_ACTION: [u8; HEADS] = [Action::MAX as u8; HEADS];

/// The input row for observation `obs` (scaled by `scale`, as `TrainConfig::obs_scale`)
/// when the previous action's indices were `last`: for [`Inputs::ObservationAction`] the
/// four action values (−2..=2) divided by 2 follow the observation; for the inputs with the
/// filtered line of sight ([`Inputs::has_estimate`]) the filter's values `estimate` (zeros
/// when it is `None`) come next: after the action values when the inputs hold them, right
/// after the observation otherwise.
pub fn input_row(
    inputs: Inputs,
    obs: &Observation,
    scale: &[f32; 5],
    last: [u8; HEADS],
    estimate: Option<[f32; Inputs::ESTIMATE]>,
) -> InputRow {
    let mut row = [0.0f32; Inputs::MAX];
    row[..Observation::DIM].copy_from_slice(&obs.scaled(scale));
    if inputs.has_action() {
        for (k, &a) in last.iter().enumerate() {
            row[Observation::DIM + k] = (f32::from(a) - f32::from(Action::MAX as u8)) / 2.0;
        }
    }
    if let (true, Some(e)) = (inputs.has_estimate(), estimate) {
        let at = Observation::DIM + if inputs.has_action() { Action::AXES } else { 0 };
        row[at..at + Inputs::ESTIMATE].copy_from_slice(&e);
    }
    row
}

/// The filter's values an agent with the filtered line of sight reads, each of
/// order one: the aim (pitch, yaw) in maximal steps and the zoom room (log2), each clamped
/// to ±4 and halved, and the frames since the last detection, capped at 20, over 10.
pub fn estimate_values(e: &aerotrack_predictive::Estimate) -> [f32; Inputs::ESTIMATE] {
    let half = |v: f64| {
        if v.is_nan() {
            0.0
        } else {
            (v.clamp(-4.0, 4.0) / 2.0) as f32
        }
    };
    [
        half(e.aim_steps[0]),
        half(e.aim_steps[1]),
        half(e.zoom_room_log2),
        e.misses.min(20) as f32 / 10.0,
    ]
}

/// The filter an agent with the filtered line of sight keeps (`None` for the other inputs):
/// fed each observation before the agent acts and each of its commands after.
pub fn estimator(inputs: Inputs, world: &SimConfig) -> Option<PredictiveController> {
    inputs
        .has_estimate()
        .then(|| PredictiveController::new(world))
}

/// Feeds `obs` to the filter (if any) and gives its values for the input row.
pub fn observe(
    filter: Option<&mut PredictiveController>,
    obs: &Observation,
) -> Option<[f32; Inputs::ESTIMATE]> {
    filter.map(|f| {
        f.observe(obs);
        estimate_values(&f.estimate())
    })
}

/// The observed centre's angle off the optical axis in degrees, from the observation alone
/// (its reported x/w, y/h and zoom) and the camera's intrinsics; 0 when nothing is reported.
pub fn observed_off_axis_deg(obs: &Observation, camera: &Intrinsics) -> f64 {
    if !obs.found() {
        return 0.0;
    }
    let zoom = camera.clamp_zoom(obs.zoom_fraction() * camera.zoom_max());
    let dx = obs.x() * f64::from(camera.width());
    let dy = obs.y() * f64::from(camera.height());
    libm::atan(libm::hypot(dx, dy) / camera.focal_px(zoom)).to_degrees()
}

/// The reward a run trains on, computed from the simulator's reward, the recognition
/// probability it used and the observation the agent receives next (never the ground
/// truth).
#[derive(Clone, Copy, Debug)]
pub struct TrainingReward {
    kind: TrainReward,
    p_term: bool,
    m: f64,
    weight: f64,
    scale_deg: f64,
    camera: Intrinsics,
}

impl TrainingReward {
    /// The training reward of `cfg` in a world whose base config is `world`.
    pub fn new(cfg: &TrainConfig, world: &SimConfig) -> Self {
        Self {
            kind: cfg.reward,
            p_term: cfg.p_term,
            m: world.reward.m,
            weight: cfg.centring_weight,
            scale_deg: cfg.centring_scale_deg,
            camera: world.camera,
        }
    }

    /// r_t for training: `env_reward` is the simulator's (the paper's), `p` the recognition
    /// probability in it, `obs` the observation it was computed from.
    pub fn reward(&self, env_reward: f64, p: f64, obs: &Observation) -> f64 {
        let found = obs.found();
        match self.kind {
            TrainReward::Paper => {
                if self.p_term || !found {
                    env_reward
                } else {
                    env_reward - self.m * p
                }
            }
            TrainReward::Degrees => {
                if !found {
                    return -self.weight;
                }
                let e = observed_off_axis_deg(obs, &self.camera);
                let p_part = if self.p_term { self.m * p } else { 0.0 };
                p_part - self.weight * e / (e + self.scale_deg)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use aerotrack_sim::{Env, SensorMode};

    #[test]
    fn the_row_is_the_scaled_observation_then_the_last_action_over_two() {
        let obs = Observation([0.01, -0.02, 0.5, 1e-3, 1.0]);
        let scale = [10.0, 10.0, 1.0, 100.0, 1.0];
        let paper = input_row(Inputs::Observation, &obs, &scale, [0, 1, 2, 4], None);
        assert_eq!(&paper[..5], &obs.scaled(&scale));
        assert!(paper[5..].iter().all(|v| *v == 0.0));
        let ours = input_row(Inputs::ObservationAction, &obs, &scale, [0, 1, 2, 4], None);
        assert_eq!(&ours[..5], &paper[..5]);
        assert_eq!(&ours[5..9], &[-1.0, -0.5, 0.0, 1.0]);
        assert!(ours[9..].iter().all(|v| *v == 0.0));
        let start = input_row(Inputs::ObservationAction, &obs, &scale, NO_ACTION, None);
        assert!(start[5..].iter().all(|v| *v == 0.0));
        // the filter's values follow the action, for the inputs that hold them only
        let e = Some([0.5, -1.0, 2.0, 0.1]);
        let filtered = input_row(
            Inputs::ObservationActionEstimate,
            &obs,
            &scale,
            [0, 1, 2, 4],
            e,
        );
        assert_eq!(&filtered[..9], &ours[..9]);
        assert_eq!(&filtered[9..13], &[0.5, -1.0, 2.0, 0.1]);
        assert_eq!(
            input_row(Inputs::ObservationAction, &obs, &scale, [0, 1, 2, 4], e),
            ours
        );
        assert_eq!(Inputs::ObservationActionEstimate.width(), 13);
        // without the previous action the filter's values follow the observation
        let plain = input_row(Inputs::ObservationEstimate, &obs, &scale, [0, 1, 2, 4], e);
        assert_eq!(&plain[..5], &paper[..5]);
        assert_eq!(&plain[5..9], &[0.5, -1.0, 2.0, 0.1]);
        assert!(plain[9..].iter().all(|v| *v == 0.0));
        assert_eq!(Inputs::ObservationEstimate.width(), 9);
        assert!(Inputs::ObservationEstimate.has_estimate());
        assert!(!Inputs::ObservationEstimate.has_action());
    }

    #[test]
    fn the_filter_values_are_clamped_halved_and_finite() {
        let e = aerotrack_predictive::Estimate {
            aim_steps: [0.5, -9.0],
            zoom_room_log2: f64::NAN,
            misses: 35,
        };
        assert_eq!(estimate_values(&e), [0.25, -2.0, 0.0, 2.0]);
        let e = aerotrack_predictive::Estimate {
            aim_steps: [0.0, 3.0],
            zoom_room_log2: -1.0,
            misses: 4,
        };
        assert_eq!(estimate_values(&e), [0.0, 1.5, -0.5, 0.4]);
        // only the inputs with the filter keep one
        let world = SimConfig::default();
        assert!(estimator(Inputs::ObservationAction, &world).is_none());
        assert!(estimator(Inputs::ObservationEstimate, &world).is_some());
        let mut f = estimator(Inputs::ObservationActionEstimate, &world).unwrap();
        let values = observe(Some(&mut f), &Observation::lost(0.125)).unwrap();
        assert!(values.iter().all(|v| v.is_finite()), "{values:?}");
        assert_eq!(observe(None, &Observation::lost(0.125)), None);
    }

    #[test]
    fn the_observed_angle_is_the_true_one_for_an_ideal_sensor() {
        let mut cfg = SimConfig::default();
        cfg.sensor.mode = SensorMode::Ideal;
        let valid = aerotrack_sim::Scenario::builtin("random")
            .unwrap()
            .apply(&cfg)
            .unwrap();
        let mut env = Env::new(&valid);
        let mut obs = env.reset(3);
        let mut checked = 0;
        for t in 0..60 {
            // small moves back and forth, so the vehicle stays in view off the centre
            let w = if t % 2 == 0 { 1 } else { -1 };
            let a = Action::Discrete([w, -w, 0, 0]);
            if obs.found() {
                let truth = env.info().cle_deg().unwrap();
                let seen = observed_off_axis_deg(&obs, &cfg.camera);
                assert!(
                    (truth - seen).abs() < 1e-9 * truth.max(1.0),
                    "{truth} {seen}"
                );
                checked += 1;
            }
            obs = env.step(&a).observation;
        }
        assert!(checked > 30, "{checked}");
        assert_eq!(
            observed_off_axis_deg(&Observation::lost(0.5), &cfg.camera),
            0.0
        );
    }

    #[test]
    fn the_training_rewards_follow_their_formulas() {
        let world = SimConfig::default();
        let paper = TrainConfig::default();
        let found = Observation([0.05, 0.0, 1.0, 1e-3, 1.0]);
        let lost = Observation::lost(1.0);
        let r = TrainingReward::new(&paper, &world);
        assert_eq!(r.reward(0.042, 0.9, &found), 0.042);
        assert_eq!(r.reward(-0.1, 0.0, &lost), -0.1);
        let no_p = TrainingReward::new(
            &TrainConfig {
                p_term: false,
                ..paper.clone()
            },
            &world,
        );
        assert!((no_p.reward(0.042, 0.9, &found) - (0.042 - 0.09)).abs() < 1e-15);
        assert_eq!(no_p.reward(-0.1, 0.0, &lost), -0.1);
        let deg = TrainConfig {
            reward: TrainReward::Degrees,
            centring_weight: 0.2,
            ..paper
        };
        let d = TrainingReward::new(&deg, &world);
        let e = observed_off_axis_deg(&found, &world.camera);
        let want = 0.1 * 0.9 - 0.2 * e / (e + 0.25);
        assert!((d.reward(123.0, 0.9, &found) - want).abs() < 1e-15);
        assert_eq!(d.reward(123.0, 0.9, &lost), -0.2);
        // at 400x, x/w = 0.05 is 51 px, about 0.114 degrees off the axis
        assert!((e - 0.1146).abs() < 1e-3, "{e}");
    }
}
