//! Training the detector on crops of its frames, and running it on a whole frame.
//!
//! Each step draws a batch of crops (`crop × crop` level pixels): with
//! [`TrainSettings::positive_share`] a crop holding a vehicle at the level that owns its size
//! ([`crate::pyramid::owner`]), its centre anywhere but the outer 8 pixels; with
//! [`TrainSettings::confuser_share`] a crop centred near a vehicle-sized confuser (the hard
//! negatives); else a crop anywhere at any level. Every crop's targets come from the truth
//! box at that level, whatever the crop was drawn for, so a vehicle a confuser crop happens to
//! hold is a positive too. A vehicle with less than a quarter of itself visible is not a
//! target. The loss is the focal loss over the batch's centres plus
//! [`TrainSettings::size_weight`] × the L1 error of the box (ln w, ln h, the centre's offset) at
//! the centres, both over
//! the number of centres (at least one); Adam with the gradient's norm clipped at 10.
//!
//! **Hard negatives mined from whole frames** (bootstrapping, Sung & Poggio 1998): every
//! [`TrainSettings::mine_every`] steps the detector as it stands runs on
//! [`TrainSettings::mine_frames`] whole training frames, and each of its boxes scoring at
//! least [`TrainSettings::mine_score`] that is not the vehicle (IoU below 0.5 with the truth,
//! AP50's rule) joins a pool of the latest [`MINED_POOL`]. From then on a crop is drawn
//! around one of them with [`TrainSettings::mined_share`] (its level the one that reported
//! it), the rest as before; its targets still come from the truth, so a near miss of the
//! vehicle teaches the vehicle's true box. The confusers' crops teach the negatives we know
//! of; mining finds the ones the detector itself makes (trees, rocks, road marks).

use aerotrack_kernels::Adam;
use aerotrack_kernels::ops::sum_all;
use candle_core::{Device, Tensor};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::boxes::{BBox, Detection, PART_INSIDE, nms, peaks, suppress_parts};
use crate::calibrate::ZoomCalibration;
use crate::data::FrameSample;
use crate::error::Result;
use crate::loss::focal_loss;
use crate::net::{BOX_PLANES, Net, STRIDE};
use crate::pyramid::{crop, level_size, owner, reports};
use crate::target::{Targets, targets};

/// The training settings.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrainSettings {
    /// Root seed of the weights and the crops.
    pub seed: u64,
    /// Optimiser steps.
    pub steps: usize,
    /// Crops a step.
    pub batch: usize,
    /// A crop's side, level pixels (a multiple of 4).
    pub crop: usize,
    /// Pyramid levels (the last owns every larger vehicle).
    pub levels: usize,
    /// Adam's learning rate.
    pub lr: f64,
    /// Share of crops drawn around the vehicle.
    pub positive_share: f64,
    /// Share drawn around a confuser.
    pub confuser_share: f64,
    /// The size loss's weight beside the focal loss.
    pub size_weight: f64,
    /// The least visible share of a vehicle that is a target.
    pub min_visible: f64,
    /// Steps between two mining rounds of hard negatives (0: no mining).
    pub mine_every: usize,
    /// Whole training frames a mining round runs the detector on.
    pub mine_frames: usize,
    /// The least score of a box that is mined.
    pub mine_score: f64,
    /// Share of crops drawn around mined boxes, once there are any.
    pub mined_share: f64,
}

/// The most mined boxes kept (the latest).
pub const MINED_POOL: usize = 4_000;

/// A mined false positive: its frame, the level that reported it, its centre there.
#[derive(Clone, Copy, Debug)]
struct Mined {
    frame: usize,
    level: usize,
    centre: (f64, f64),
}

impl Default for TrainSettings {
    fn default() -> Self {
        Self {
            seed: 0,
            steps: 3_000,
            batch: 16,
            crop: 64,
            // five: a fifth level raised every size band's AP50 on the held-out frames over
            // 1-400x and halved the false boxes a frame (docs/MODEL.md section 8)
            levels: 5,
            lr: 2e-3,
            positive_share: 0.5,
            confuser_share: 0.25,
            size_weight: 1.0,
            min_visible: 0.25,
            mine_every: 0,
            mine_frames: 200,
            mine_score: 0.3,
            mined_share: 0.25,
        }
    }
}

/// A trained detector: its network, the settings it was trained with, and the scaling
/// that makes its top box's score a probability ([`Detector::probability`]).
#[derive(Debug)]
pub struct Detector {
    /// The network.
    pub net: Net,
    /// How it was trained (the pyramid's levels are read from it).
    pub settings: TrainSettings,
    /// The top box's score and the camera's zoom → the probability that the box is the
    /// vehicle: the identity until fitted on held-out frames ([`ZoomCalibration::fit`]).
    pub calibration: ZoomCalibration,
}

/// A frame's vehicle if it is a target (visible enough), with the level that owns it.
fn target_of(f: &FrameSample, s: &TrainSettings) -> Option<(usize, BBox)> {
    let b = f.truth.filter(|_| f.visible_fraction >= s.min_visible)?;
    Some((owner(b.longer_side(), s.levels), b))
}

/// A pyramid level's pixels per level pixel's frame pixels: 2ᵏ.
fn scale_of(k: usize) -> f64 {
    (1u64 << k) as f64
}

/// One crop: its level, its corner in level pixels, and its targets.
struct Crop {
    level: usize,
    corner: (i64, i64),
    targets: Targets,
}

/// A corner that puts the level-pixel point (cx, cy) anywhere in the crop but its outer 8
/// pixels.
fn corner_around(rng: &mut Pcg64Mcg, (cx, cy): (f64, f64), side: usize) -> (i64, i64) {
    let m = 8.0f64.min(side as f64 / 4.0);
    let mut one = |c: f64| (c - m - rng.random::<f64>() * (side as f64 - 2.0 * m)).floor() as i64;
    (one(cx), one(cy))
}

/// Draws one crop of frame `f` as the settings say, or around the mined box `mined` (of
/// this frame) when given.
fn draw_crop(
    rng: &mut Pcg64Mcg,
    f: &FrameSample,
    s: &TrainSettings,
    mined: Option<&Mined>,
) -> Crop {
    let side = s.crop;
    let owned = target_of(f, s);
    let (level, corner) = match mined {
        Some(m) => (m.level, corner_around(rng, m.centre, side)),
        None => draw_corner(rng, f, s, owned),
    };
    let shifted = owned
        .filter(|(k, _)| *k == level)
        .map(|(k, b)| b.to_level(scale_of(k), (corner.0 as f64, corner.1 as f64)));
    let cells = side / STRIDE;
    // a vehicle whose centre falls outside the crop is not this crop's target
    let inside = shifted.filter(|b| {
        let (cx, cy) = b.centre();
        cx >= 0.0 && cy >= 0.0 && cx < side as f64 && cy < side as f64
    });
    Crop {
        level,
        corner,
        targets: targets(inside.as_ref(), cells, cells),
    }
}

/// A crop's level and corner in frame `f`: around its vehicle, around a confuser, or
/// anywhere, by the shares.
fn draw_corner(
    rng: &mut Pcg64Mcg,
    f: &FrameSample,
    s: &TrainSettings,
    owned: Option<(usize, BBox)>,
) -> (usize, (i64, i64)) {
    let u = rng.random::<f64>();
    let side = s.crop;
    let (w, h) = (f.width as usize, f.height as usize);
    let around = |rng: &mut Pcg64Mcg, b: &BBox, k: usize| {
        let (cx, cy) = b.centre();
        corner_around(rng, (cx / scale_of(k), cy / scale_of(k)), side)
    };
    match owned {
        Some((k, b)) if u < s.positive_share => (k, around(rng, &b, k)),
        _ if u < s.positive_share + s.confuser_share && !f.confusers.is_empty() => {
            let c = f.confusers[rng.random_range(0..f.confusers.len())];
            let k = owner(c.longer_side(), s.levels);
            (k, around(rng, &c, k))
        }
        _ => {
            let k = rng.random_range(0..s.levels);
            let (lw, lh) = level_size(w, h, k);
            let x = rng.random_range(0..=lw.saturating_sub(side)) as i64;
            let y = rng.random_range(0..=lh.saturating_sub(side)) as i64;
            (k, (x, y))
        }
    }
}

/// The batch's inputs and stacked targets, and its number of centres. A crop is drawn
/// around a mined box with the mined share when the pool holds any (one more uniform
/// then: an empty pool draws exactly what training without mining draws).
fn batch(
    rng: &mut Pcg64Mcg,
    frames: &[FrameSample],
    s: &TrainSettings,
    mined: &[Mined],
) -> Result<(Tensor, [Tensor; 3], f64)> {
    let side = s.crop;
    let cells = side / STRIDE;
    let (mut x, mut heat, mut size, mut mask) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for _ in 0..s.batch {
        let pick = (!mined.is_empty() && rng.random::<f64>() < s.mined_share)
            .then(|| &mined[rng.random_range(0..mined.len())]);
        let f = match pick {
            Some(m) => &frames[m.frame],
            None => &frames[rng.random_range(0..frames.len())],
        };
        let c = draw_crop(rng, f, s, pick);
        crop(
            &f.rgb,
            (f.width as usize, f.height as usize),
            c.level,
            c.corner,
            (side, side),
            &mut x,
        );
        heat.extend_from_slice(&c.targets.heat);
        size.extend_from_slice(&c.targets.size);
        mask.extend_from_slice(&c.targets.size_mask);
    }
    let centres = heat.iter().filter(|v| **v == 1.0).count().max(1) as f64;
    let dev = &Device::Cpu;
    let n = s.batch;
    Ok((
        Tensor::from_vec(x, (n, 3, side, side), dev)?,
        [
            Tensor::from_vec(heat, (n, 1, cells, cells), dev)?,
            Tensor::from_vec(size, (n, BOX_PLANES, cells, cells), dev)?,
            Tensor::from_vec(mask, (n, BOX_PLANES, cells, cells), dev)?,
        ],
        centres,
    ))
}

/// Trains a detector on `frames` (each with its truth), calling `progress(step, loss)` after
/// every step.
///
/// # Errors
/// Settings that make no crop (a zero batch, a crop not a multiple of 4), candle's.
pub fn train(
    frames: &[FrameSample],
    s: &TrainSettings,
    mut progress: impl FnMut(usize, f64),
) -> Result<Detector> {
    if frames.is_empty()
        || s.batch == 0
        || s.crop == 0
        || !s.crop.is_multiple_of(STRIDE)
        || s.levels == 0
    {
        return Err(crate::error::DetectError::Settings(format!(
            "training needs frames, a batch of at least 1, levels of at least 1 and a crop side that is a positive multiple of {STRIDE}; got {} frames, batch {}, levels {}, crop {}",
            frames.len(),
            s.batch,
            s.levels,
            s.crop
        )));
    }
    let mut init = Pcg64Mcg::seed_from_u64(s.seed);
    let net = Net::new(|| init.random_range(-1.0f32..1.0))?;
    let vars = net.vars();
    let mut adam = Adam::new(&vars, s.lr, 0.9, 0.999, 1e-8);
    let mut rng = Pcg64Mcg::seed_from_u64(s.seed ^ 0x5eed_c0de);
    let mut mined = Vec::new();
    for step in 0..s.steps {
        if s.mine_every > 0 && step > 0 && step.is_multiple_of(s.mine_every) {
            mine(&net, frames, s, step / s.mine_every, &mut mined)?;
        }
        let (x, [heat, size, mask], centres) = batch(&mut rng, frames, s, &mined)?;
        let out = net.forward(&x)?;
        let focal = focal_loss(&out.heat, &heat)?;
        let l1 = sum_all(&((&out.size - &size)?.abs()? * &mask)?)?;
        let loss = ((focal + (l1 * s.size_weight)?)? / centres)?;
        let value = f64::from(loss.to_scalar::<f32>()?);
        let grads = loss.backward()?;
        adam.step(&vars, &grads, 10.0)?;
        progress(step, value);
    }
    Ok(Detector {
        net,
        settings: s.clone(),
        calibration: ZoomCalibration::IDENTITY,
    })
}

/// One mining round: the network as it stands on `s.mine_frames` training frames (drawn
/// from the round's own stream), its boxes that are not the vehicle added to `pool`, the
/// oldest dropped beyond [`MINED_POOL`].
fn mine(
    net: &Net,
    frames: &[FrameSample],
    s: &TrainSettings,
    round: usize,
    pool: &mut Vec<Mined>,
) -> Result<()> {
    let mut rng = Pcg64Mcg::seed_from_u64(s.seed ^ 0x6d69_6e65 ^ ((round as u64) << 32));
    for _ in 0..s.mine_frames.min(frames.len()) {
        let i = rng.random_range(0..frames.len());
        let f = &frames[i];
        let dims = (f.width as usize, f.height as usize);
        for d in detect_with(net, s.levels, &f.rgb, dims, s.mine_score)? {
            if f.truth.is_some_and(|t| t.iou(&d.bbox) >= 0.5) {
                continue;
            }
            let level = owner(d.bbox.longer_side(), s.levels);
            let (cx, cy) = d.bbox.centre();
            let k = scale_of(level);
            pool.push(Mined {
                frame: i,
                level,
                centre: (cx / k, cy / k),
            });
        }
    }
    let extra = pool.len().saturating_sub(MINED_POOL);
    pool.drain(..extra);
    Ok(())
}

/// The boxes of a frame by `net` on a pyramid of `levels` ([`Detector::detect`]).
fn detect_with(
    net: &Net,
    levels: usize,
    rgb: &[u8],
    (width, height): (usize, usize),
    min_score: f64,
) -> Result<Vec<Detection>> {
    let mut all = Vec::new();
    for k in 0..levels {
        let (lw, lh) = level_size(width, height, k);
        if lw < STRIDE || lh < STRIDE {
            break;
        }
        let (pw, ph) = (lw.div_ceil(STRIDE) * STRIDE, lh.div_ceil(STRIDE) * STRIDE);
        let mut x = Vec::with_capacity(3 * pw * ph);
        crop(rgb, (width, height), k, (0, 0), (pw, ph), &mut x);
        let out = net.infer(&Tensor::from_vec(x, (1, 3, ph, pw), &Device::Cpu)?)?;
        let heat = out.heat.flatten_all()?.to_vec1::<f32>()?;
        let size = out.size.flatten_all()?.to_vec1::<f32>()?;
        let d = scale_of(k);
        all.extend(
            peaks(&heat, &size, (ph / STRIDE, pw / STRIDE), min_score, d)
                .into_iter()
                .filter(|p| reports(k, levels, p.bbox.longer_side() / d)),
        );
    }
    Ok(nms(all, 0.5))
}

impl Detector {
    /// The boxes of a frame (`rgb`, `width × height`), best first: every level of the
    /// pyramid run whole (padded to a multiple of 4), each level's peaks scoring at least
    /// `min_score` kept where their size is in that level's band, then non-maximum
    /// suppression at IoU 0.5 across the levels, then the parts of a better box dropped
    /// ([`suppress_parts`] at [`PART_INSIDE`]; the mining of hard negatives sees the parts).
    ///
    /// # Errors
    /// Candle's.
    pub fn detect(
        &self,
        rgb: &[u8],
        dims: (usize, usize),
        min_score: f64,
    ) -> Result<Vec<Detection>> {
        let boxes = detect_with(&self.net, self.settings.levels, rgb, dims, min_score)?;
        Ok(suppress_parts(boxes, PART_INSIDE))
    }

    /// The frame's top box after non-maximum suppression and its calibrated probability of
    /// being the vehicle at the camera's `zoom` (`detector_p`), truth-free; `None` when no
    /// box scores at least `min_score`.
    ///
    /// # Errors
    /// Candle's.
    pub fn probability(
        &self,
        rgb: &[u8],
        dims: (usize, usize),
        zoom: f64,
        min_score: f64,
    ) -> Result<Option<(Detection, f64)>> {
        let top = self.detect(rgb, dims, min_score)?.into_iter().next();
        Ok(top.map(|d| (d, self.calibration.apply(d.score, zoom))))
    }
}
