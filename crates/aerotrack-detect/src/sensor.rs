//! The detector as the agent's sensor: each simulator frame is rendered and the detector's
//! top box becomes the observation, in place of the simulator's noise model of a detector
//! (docs/MODEL.md §1, "Sensor"). [`DetectorSensor`] turns a frame's truth into the
//! observation a controller receives; [`Seeing`] puts it in front of any [`Controller`], so
//! every protocol of `aerotrack-eval` runs with the detector in the loop unchanged.
//!
//! It keeps the simulator's sensor contract: the observation after step t carries the
//! detection of frame t − 1 (the reset frame's own at reset), its zoom entry is current,
//! and during a signal cut the controller receives exactly the lost state while the
//! detector keeps running, so the first frame after the cut carries the last frame of it.
//! What it reads of the truth is what a camera on the UAV would have: the frame it renders
//! (drawn from the simulator's state, as the simulator's own sensor draws from it) and the
//! camera's zoom. The observation's entries from the top box: its centre's offset from the
//! image centre over the image's width and height, its area over the image's, and f = 1
//! when its score reaches the operating threshold [`SensorSettings::found_score`]; beside
//! it, the calibrated probability that it is the vehicle (`detector_p`).

use std::sync::{Arc, Mutex};
use std::time::Instant;

use aerotrack_render::{FrameState, RenderSettings, Renderer, Scene};
use aerotrack_sim::{Action, Controller, Observation, SimConfig, StepInfo};

use crate::boxes::Detection;
use crate::error::{DetectError, Result};
use crate::train::Detector;

/// How the sensor renders and reads a frame.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorSettings {
    /// The frames' width in pixels (the height is three quarters of it); the detector's
    /// own training resolution is the natural choice.
    pub width: u32,
    /// Rendering threads.
    pub threads: usize,
    /// Boxes scoring under this are not reported (nor is their `detector_p`).
    pub min_score: f64,
    /// The raw score at which the top box counts as the vehicle found (f = 1): a
    /// detector's operating threshold, as a deployed detector reports a box or not.
    pub found_score: f64,
}

impl Default for SensorSettings {
    /// 512 × 384 (the detector's trials), one thread, boxes from 0.05, found at a score of
    /// 0.5 (the threshold its false positives a frame are reported at, docs/MODEL.md §8).
    fn default() -> Self {
        Self {
            width: 512,
            threads: 1,
            min_score: 0.05,
            found_score: 0.5,
        }
    }
}

/// One frame as the detector read it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// The episode's seed.
    pub seed: u64,
    /// The frame (0: the reset frame).
    pub step: u32,
    /// The top box and its probability of being the vehicle (`None`: no box).
    pub top: Option<(Detection, f64)>,
    /// The calibrated probability (0 without a box): `detector_p`.
    pub detector_p: f64,
    /// The observation the controller received at this frame (the reading of the frame
    /// before, the lost state in a cut).
    pub observation: Observation,
}

/// Where a sensor copies every reading, for a caller that does not hold the controller (an
/// evaluation runs its controllers inside worker threads).
pub type Sink = Arc<Mutex<Vec<Reading>>>;

/// The rendered camera and the detector behind it, for one world.
pub struct DetectorSensor {
    detector: Arc<Detector>,
    renderer: Renderer,
    render: RenderSettings,
    settings: SensorSettings,
    zoom_max: f64,
    scene: Option<Scene>,
    seed: u64,
    previous: Option<StepInfo>,
    pending: Option<Option<(Detection, f64)>>,
    sink: Option<Sink>,
    /// Seconds spent rendering and detecting so far.
    spent: (f64, f64),
}

impl std::fmt::Debug for DetectorSensor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DetectorSensor")
            .field("settings", &self.settings)
            .field("seed", &self.seed)
            .finish_non_exhaustive()
    }
}

impl DetectorSensor {
    /// A sensor for the world `config` (its camera, vehicle and the teacher's haze and blur
    /// become the renderer's).
    ///
    /// # Errors
    /// Render settings out of range (the width), a thread pool that cannot start.
    pub fn new(
        detector: Arc<Detector>,
        config: &SimConfig,
        settings: SensorSettings,
    ) -> Result<Self> {
        let render = RenderSettings {
            width: settings.width,
            height: settings.width * 3 / 4,
            threads: settings.threads,
            ..RenderSettings::for_config(config)
        };
        let renderer = Renderer::new(&config.camera, &config.target, &render)?;
        Ok(Self {
            detector,
            renderer,
            render,
            settings,
            zoom_max: config.camera.zoom_max(),
            scene: None,
            seed: 0,
            previous: None,
            pending: None,
            sink: None,
            spent: (0.0, 0.0),
        })
    }

    /// Copies every reading into `sink` from now on.
    pub fn with_sink(mut self, sink: Sink) -> Self {
        self.sink = Some(sink);
        self
    }

    /// Starts an episode: the scene of its seed, no earlier frame.
    ///
    /// # Errors
    /// The scene cannot be made from the render settings.
    pub fn reset(&mut self, seed: u64) -> Result<()> {
        if self.scene.as_ref().is_none_or(|s| s.seed() != seed) {
            self.scene = Some(Scene::new(seed, &self.render)?);
        }
        self.seed = seed;
        self.previous = None;
        self.pending = None;
        Ok(())
    }

    /// Renders and reads the frame whose truth is `info`: its top box and `detector_p`.
    ///
    /// # Errors
    /// No episode started; candle's.
    fn read(&mut self, info: &StepInfo) -> Result<Option<(Detection, f64)>> {
        let scene = self
            .scene
            .as_ref()
            .ok_or_else(|| DetectError::Settings("sensor: a frame read before reset".into()))?;
        let clock = Instant::now();
        let state = FrameState::from_step(info, self.previous.as_ref());
        let frame = self.renderer.render(scene, &state);
        let rendered = Instant::now();
        let dims = (frame.width as usize, frame.height as usize);
        let top = self.detector.probability(
            &frame.rgb,
            dims,
            info.camera.zoom,
            self.settings.min_score,
        )?;
        self.spent.0 += (rendered - clock).as_secs_f64();
        self.spent.1 += rendered.elapsed().as_secs_f64();
        self.previous = Some(*info);
        Ok(top)
    }

    /// Seconds this sensor has spent rendering frames and running the detector on them
    /// (machine-dependent).
    pub fn seconds(&self) -> (f64, f64) {
        self.spent
    }

    /// Reads the frame whose truth is `info` and returns it with the observation a
    /// controller receives there: the reading of the frame before (of this one at the reset
    /// frame), the current zoom, the lost state during a signal cut. Each frame is read
    /// once, in order; the reading goes to the sink, if any.
    ///
    /// # Errors
    /// No episode started; candle's; a poisoned sink.
    pub fn observe(&mut self, info: &StepInfo) -> Result<Reading> {
        let top = self.read(info)?;
        let delivered = self.pending.replace(top).unwrap_or(top);
        let zoom_fraction = info.camera.zoom / self.zoom_max;
        let observation = if info.signal_cut {
            Observation::lost(zoom_fraction)
        } else {
            self.observation_of(delivered, zoom_fraction)
        };
        let reading = Reading {
            seed: self.seed,
            step: info.step,
            top,
            detector_p: top.map_or(0.0, |(_, p)| p),
            observation,
        };
        if let Some(sink) = &self.sink {
            sink.lock()
                .map_err(|_| {
                    DetectError::Settings("sensor: the readings' sink is poisoned".into())
                })?
                .push(reading);
        }
        Ok(reading)
    }

    /// A reading as the paper's s_t.
    fn observation_of(&self, top: Option<(Detection, f64)>, zoom_fraction: f64) -> Observation {
        let Some((d, _)) = top.filter(|(d, _)| d.score >= self.settings.found_score) else {
            return Observation::lost(zoom_fraction);
        };
        let (w, h) = (f64::from(self.render.width), f64::from(self.render.height));
        let (cx, cy) = d.bbox.centre();
        let area = (d.bbox.x1 - d.bbox.x0) * (d.bbox.y1 - d.bbox.y0);
        Observation([
            (cx - w / 2.0) / w,
            (cy - h / 2.0) / h,
            zoom_fraction,
            area / (w * h),
            1.0,
        ])
    }
}

/// A controller that sees through the detector: it acts on the [`DetectorSensor`]'s
/// observation instead of the simulator's, and on the same truth (which only privileged
/// controllers read).
pub struct Seeing {
    sensor: DetectorSensor,
    inner: Box<dyn Controller>,
    name: String,
    failed: Option<DetectError>,
}

impl Seeing {
    /// `inner` behind `sensor`; its name gains "+detector".
    pub fn new(inner: Box<dyn Controller>, sensor: DetectorSensor) -> Self {
        let name = format!("{}+detector", inner.name());
        Self {
            sensor,
            inner,
            name,
            failed: None,
        }
    }

    /// The sensor (e.g. to read the episode's last frame, on which no controller acts).
    pub fn sensor_mut(&mut self) -> &mut DetectorSensor {
        &mut self.sensor
    }

    /// The first error the sensor met (the controller then acts on the lost state), so a
    /// caller can refuse the episode instead of reporting it.
    pub fn failure(&self) -> Option<&DetectError> {
        self.failed.as_ref()
    }
}

impl Controller for Seeing {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, seed: u64) {
        if let Err(e) = self.sensor.reset(seed) {
            self.failed.get_or_insert(e);
        }
        self.inner.reset(seed);
    }

    fn act(&mut self, observation: &Observation, truth: &StepInfo) -> Action {
        let seen = match self.sensor.observe(truth) {
            Ok(r) => r.observation,
            Err(e) => {
                self.failed.get_or_insert(e);
                Observation::lost(observation.zoom_fraction())
            }
        };
        self.inner.act(&seen, truth)
    }
}
