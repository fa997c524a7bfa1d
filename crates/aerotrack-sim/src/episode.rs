//! The one episode driver: a controller acting in an [`Env`] for a fixed number of steps,
//! frame by frame, as an iterator. Evaluation, the examples, the training's validation and
//! the tests all run their episodes through it, so "reset, act on the last observation,
//! step" is written once.

use crate::env::Env;
use crate::types::{Action, Controller, Observation, StepInfo};

/// One frame of an episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// The frame number: 0 is the reset frame, t the frame after step t.
    pub step: u32,
    /// The action that led to this frame (`None` for the reset frame).
    pub action: Option<Action>,
    /// The observation the controller receives at this frame.
    pub observation: Observation,
    /// r_t of the step into this frame (`None` for the reset frame).
    pub reward: Option<f64>,
    /// The ground truth of this frame.
    pub info: StepInfo,
}

/// An episode in progress: yields the reset frame, then one frame per step until `steps`
/// steps are done. Made by [`Env::episode`].
pub struct Episode<'a> {
    env: &'a mut Env,
    controller: &'a mut dyn Controller,
    steps: u32,
    done: u32,
    started: bool,
    observation: Observation,
}

impl std::fmt::Debug for Episode<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Episode")
            .field("controller", &self.controller.name())
            .field("steps", &self.steps)
            .field("done", &self.done)
            .finish_non_exhaustive()
    }
}

impl Env {
    /// Starts an episode of `controller` in this environment: resets both with `seed`, and
    /// returns the frames (the reset frame, then one per step) as an iterator of `steps + 1`
    /// items. The controller acts on each frame's observation and ground truth (which only
    /// privileged controllers read) to produce the next.
    pub fn episode<'a>(
        &'a mut self,
        controller: &'a mut dyn Controller,
        seed: u64,
        steps: u32,
    ) -> Episode<'a> {
        let observation = self.reset(seed);
        controller.reset(seed);
        Episode {
            env: self,
            controller,
            steps,
            done: 0,
            started: false,
            observation,
        }
    }
}

impl Iterator for Episode<'_> {
    type Item = Frame;

    fn next(&mut self) -> Option<Frame> {
        if !self.started {
            self.started = true;
            return Some(Frame {
                step: 0,
                action: None,
                observation: self.observation,
                reward: None,
                info: *self.env.info(),
            });
        }
        if self.done >= self.steps {
            return None;
        }
        let action = self.controller.act(&self.observation, self.env.info());
        let result = self.env.step(&action);
        self.done += 1;
        self.observation = result.observation;
        Some(Frame {
            step: result.info.step,
            action: Some(action),
            observation: result.observation,
            reward: Some(result.reward),
            info: result.info,
        })
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = (self.steps - self.done) as usize + usize::from(!self.started);
        (left, Some(left))
    }
}

impl ExactSizeIterator for Episode<'_> {}
