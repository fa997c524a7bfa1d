//! The trainer's observation hook: called once per episode start and once per active
//! environment's step, its observation is what the policy learns from, and the trainer's
//! time split adds up.

use std::sync::{Arc, Mutex};

use aerotrack_ppo::sight::Sight;
use aerotrack_ppo::{RewardModel, Trainer};
use aerotrack_sim::{Observation, SimConfig, StepInfo};

use crate::{tiny, weight_bits};

/// Counts its calls and sees the vehicle nowhere (the lost state at the current zoom).
struct Blind {
    calls: Arc<Mutex<(u64, u64)>>,
    zoom_max: f64,
}

impl Sight for Blind {
    fn reset(
        &mut self,
        _slot: usize,
        _world: usize,
        config: &SimConfig,
        _seed: u64,
        info: &StepInfo,
    ) -> Result<Observation, String> {
        self.zoom_max = config.camera.zoom_max();
        self.calls.lock().unwrap().0 += 1;
        Ok(Observation::lost(info.camera.zoom / self.zoom_max))
    }

    fn see(&mut self, _slot: usize, info: &StepInfo) -> Result<Observation, String> {
        self.calls.lock().unwrap().1 += 1;
        Ok(Observation::lost(info.camera.zoom / self.zoom_max))
    }

    fn seconds(&self) -> Vec<(&'static str, f64)> {
        vec![("nothing", 0.0)]
    }
}

fn trained(sight: Option<Box<dyn Sight>>) -> Trainer {
    let mut t = Trainer::new(
        tiny(),
        RewardModel::teacher(),
        &aerotrack_sim::World::paper(),
    )
    .unwrap();
    if let Some(s) = sight {
        t = t.with_sight(s);
    }
    t.train(&mut |_| {}, &mut |_| Ok(())).unwrap();
    t
}

#[test]
fn a_sight_is_asked_once_per_episode_start_and_step_and_is_what_the_policy_learns_from() {
    let calls = Arc::new(Mutex::new((0, 0)));
    let blind = trained(Some(Box::new(Blind {
        calls: calls.clone(),
        zoom_max: 1.0,
    })));
    let (resets, sees) = *calls.lock().unwrap();
    let steps: u64 = blind.log().iter().map(|r| u64::from(r.steps)).sum();
    assert_eq!(resets, tiny().episodes);
    assert_eq!(sees, steps);
    let t = blind.timings();
    assert_eq!(t.env_steps, steps);
    assert!(t.total > 0.0 && t.sight > 0.0 && t.step > 0.0 && t.act > 0.0);
    assert!(t.collect > 0.0);
    assert!(t.step + t.act + t.update + t.collect + t.sight <= t.total * 1.000_001);
    assert_eq!(blind.sight_seconds(), vec![("nothing", 0.0)]);
    // the simulator's sensor sees the vehicle; a blind policy learns something else
    let seeing = trained(None);
    assert_ne!(weight_bits(&seeing), weight_bits(&blind));
    assert!(seeing.sight_seconds().is_empty() && seeing.timings().sight == 0.0);
    // and without a sight the run is the run it always was
    assert_eq!(weight_bits(&seeing), weight_bits(&trained(None)));
}
