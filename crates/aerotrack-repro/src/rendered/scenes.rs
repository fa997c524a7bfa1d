//! The label noise of `detector_p` that the scene makes: the SRM's validation states that
//! the label-noise floor reads with a second noise seed ([`super::versus`]), each rendered
//! again in [`OTHER_SCENES`] other scenes (another sun, ground, clutter, confusers and
//! vehicle colour; the same simulator state, camera, blur and sensor noise seed) and read by
//! the same detector. The SRM's inputs hold none of the scene, so what the readings of one
//! state differ by across scenes is error no SRM can remove; the noise floor, which keeps the
//! scene, does not count it.
//!
//! The readings are cached as `scenes.csv` beside the states, stamped with the detector, the
//! settings and the page's code fingerprint (which covers this file), so a rerun renders
//! nothing and a change here renders them again.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::Path;
use std::time::Instant;

use aerotrack_detect::train::Detector;
use aerotrack_recognition::train::inputs;
use aerotrack_recognition::{DataConfig, TrainConfig, generate_visiting};
use aerotrack_registry::error::{Result, ToolError, io, write_atomic};
use aerotrack_render::{FrameState, RenderSettings, Renderer, Scene};
use aerotrack_sim::World;

use super::versus::{SrmOnDetector, States};
use super::{RenderedSettings, detect_error};

/// Other scenes each state is read in.
pub const OTHER_SCENES: usize = 4;

/// What the states read in other scenes show.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneFloor {
    /// States read (the noise floor's validation states).
    pub states: usize,
    /// Other scenes each.
    pub scenes: usize,
    /// Mean |p − p′| between a state's reading in its own scene and in another: the label
    /// noise measured as the noise floor is, with the scene redrawn instead of the noise.
    pub pair: f64,
    /// Mean over the states of the mean distance of its 1 + `scenes` readings to their median:
    /// the least MAE on those readings of any predictor that gives a state one value whatever
    /// its scene (in-sample, so if anything low).
    pub spread: f64,
    /// The same with each reading predicted by the median of the state's other readings
    /// (out of sample, with a median of fewer readings: if anything high).
    pub loo: f64,
    /// Standard errors over the states of `spread` and `loo`.
    pub se: (f64, f64),
    /// The SRM's MAE against the other scenes' readings.
    pub srm_vs_scenes: f64,
    /// The SRM's MAE against all 1 + `scenes` readings (beside `spread`).
    pub srm_vs_all: f64,
    /// Each state's index, the SRM's prediction and its readings (its own scene's first).
    pub readings: Vec<(usize, f64, Vec<f64>)>,
}

/// CSV header of the readings on the page.
pub const HEADER: &str = "index,srm,scene,detector_p";

/// The readings as the page's CSV rows (scene 0: the state's own).
pub fn csv_rows(f: &SceneFloor) -> String {
    let mut out = format!("{HEADER}\n");
    for (i, q, all) in &f.readings {
        for (k, p) in all.iter().enumerate() {
            out.push_str(&format!("{i},{q:.6},{k},{p:.6}\n"));
        }
    }
    out
}

/// The seed of state `index`'s `k`-th other scene (`k` ≥ 1), from its episode's seed.
fn other_seed(episode_seed: u64, k: usize) -> u64 {
    let mut h = aerotrack_files::Fnv64::new();
    h.write(b"aerotrack rendered other scene");
    h.write(&episode_seed.to_le_bytes());
    h.write(&(k as u64).to_le_bytes());
    h.finish()
}

/// The SRM's validation states that the noise floor reads (a second noise seed's reading),
/// in data-set order.
fn floor_states(states: &States) -> Result<Vec<usize>> {
    let split = states.data.split(TrainConfig::default().val_fraction)?;
    let val: BTreeSet<usize> = split.val.into_iter().collect();
    let mut out: Vec<usize> = states
        .noise
        .iter()
        .map(|(i, _)| *i)
        .filter(|i| val.contains(i))
        .collect();
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

/// Reads the noise floor's states in other scenes (or loads them from the cache) and
/// measures what the scene adds to the label noise.
///
/// # Errors
/// Rendering, detection, the SRM's checkpoint or writing failures.
pub fn floor(
    s: &RenderedSettings,
    world: &World,
    cache: &Path,
    det: &Detector,
    states: &States,
    srm: &SrmOnDetector,
) -> Result<SceneFloor> {
    let t0 = Instant::now();
    let wanted = floor_states(states)?;
    let path = cache.join("scenes.csv");
    let stamp = format!(
        "# weights {} calibration {} width {} scenes {OTHER_SCENES} code {}",
        aerotrack_detect::checkpoint::weights_hash(&det.net).map_err(detect_error)?,
        serde_json::to_string(&det.calibration)
            .map_err(|e| ToolError::Inconsistent(e.to_string()))?,
        s.width,
        crate::provenance::rendered_code_hash()
    );
    let mut readings = cached(&path, &stamp)?;
    if wanted
        .iter()
        .any(|i| readings.get(i).is_none_or(|r| r.len() != OTHER_SCENES))
    {
        readings = render(s, world, det, &wanted)?;
        let mut text = format!("{stamp}\nindex,scene,detector_p\n");
        for (i, r) in &readings {
            for (k, p) in r.iter().enumerate() {
                text.push_str(&format!("{i},{},{p:.6}\n", k + 1));
            }
        }
        write_atomic(&path, text.as_bytes())?;
        aerotrack_cli::cli::say(format_args!(
            "scenes: {} states read in {OTHER_SCENES} other scenes in {:.0} s",
            wanted.len(),
            t0.elapsed().as_secs_f64()
        ));
    }
    let own: HashMap<usize, f64> = states.rows.iter().map(|r| (r.index, r.detector)).collect();
    let (srm_net, _) = aerotrack_recognition::load(&srm.dir)?;
    let samples: Vec<_> = wanted.iter().map(|&i| states.data.samples[i]).collect();
    let pred = srm_net.predict(&inputs(&samples))?;
    let (mut pair, mut vs, mut vs_all) = (0.0, 0.0, 0.0);
    let (mut spread, mut loo) = (Vec::new(), Vec::new());
    let mut kept = Vec::with_capacity(wanted.len());
    for (&i, &q) in wanted.iter().zip(&pred) {
        let (Some(&p0), Some(others)) = (own.get(&i), readings.get(&i)) else {
            continue;
        };
        let q = f64::from(q);
        let mut all = vec![p0];
        all.extend_from_slice(others);
        let k = others.len() as f64;
        pair += others.iter().map(|p| (p - p0).abs()).sum::<f64>() / k;
        vs += others.iter().map(|p| (p - q).abs()).sum::<f64>() / k;
        let m = median(&all);
        let len = all.len() as f64;
        spread.push(all.iter().map(|p| (p - m).abs()).sum::<f64>() / len);
        loo.push(
            (0..all.len())
                .map(|j| {
                    let mut rest = all.clone();
                    let pj = rest.remove(j);
                    (pj - median(&rest)).abs()
                })
                .sum::<f64>()
                / len,
        );
        vs_all += all.iter().map(|p| (p - q).abs()).sum::<f64>() / len;
        kept.push((i, q, all));
    }
    let c = kept.len().max(1) as f64;
    Ok(SceneFloor {
        states: kept.len(),
        scenes: OTHER_SCENES,
        pair: pair / c,
        spread: mean(&spread),
        loo: mean(&loo),
        se: (standard_error(&spread), standard_error(&loo)),
        srm_vs_scenes: vs / c,
        srm_vs_all: vs_all / c,
        readings: kept,
    })
}

/// The mean (0 for none).
fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

/// The standard error of the mean (0 below two values).
fn standard_error(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return 0.0;
    }
    let m = mean(x);
    let var = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64;
    (var / x.len() as f64).sqrt()
}

/// The median of a non-empty list (the mean of the middle two for an even length).
fn median(x: &[f64]) -> f64 {
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let h = v.len() / 2;
    if v.len() % 2 == 1 {
        v[h]
    } else {
        0.5 * (v[h - 1] + v[h])
    }
}

/// The readings of an earlier run with the same `stamp`, by state; none when the file is
/// missing or another run's.
fn cached(path: &Path, stamp: &str) -> Result<BTreeMap<usize, Vec<f64>>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(BTreeMap::new()),
        Err(e) => return Err(io(path, e)),
    };
    let mut lines = text.lines();
    if lines.next() != Some(stamp) || lines.next() != Some("index,scene,detector_p") {
        return Ok(BTreeMap::new());
    }
    let mut out: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let parsed = match f[..] {
            [i, k, p] => i
                .parse::<usize>()
                .ok()
                .zip(k.parse::<usize>().ok())
                .zip(p.parse::<f64>().ok()),
            _ => None,
        };
        let Some(((i, k), p)) = parsed else {
            return Ok(BTreeMap::new());
        };
        let r = out.entry(i).or_default();
        if k != r.len() + 1 {
            return Ok(BTreeMap::new());
        }
        r.push(p);
    }
    Ok(out)
}

/// Renders each of `wanted` (data-set indices) in [`OTHER_SCENES`] other scenes and reads it.
fn render(
    s: &RenderedSettings,
    world: &World,
    det: &Detector,
    wanted: &[usize],
) -> Result<BTreeMap<usize, Vec<f64>>> {
    let wanted: BTreeSet<usize> = wanted.iter().copied().collect();
    let mut renderers: HashMap<&'static str, (Renderer, RenderSettings)> = HashMap::new();
    let mut out = BTreeMap::new();
    let (mut index, mut failed) = (0usize, None);
    generate_visiting(&DataConfig::default(), world, &mut |v| {
        let i = index;
        index += 1;
        if failed.is_some() || !wanted.contains(&i) {
            return;
        }
        let mut read = || -> Result<Vec<f64>> {
            if !renderers.contains_key(v.scenario) {
                let cfg = world.config(v.scenario)?;
                let sim = cfg.get();
                let render = RenderSettings {
                    width: s.width,
                    height: s.width * 3 / 4,
                    threads: s.threads,
                    noise_seed: 0,
                    ..RenderSettings::for_config(sim)
                };
                let r = Renderer::new(&sim.camera, &sim.target, &render)
                    .map_err(|e| ToolError::Inconsistent(format!("renderer: {e}")))?;
                renderers.insert(v.scenario, (r, render));
            }
            let Some((renderer, render)) = renderers.get_mut(v.scenario) else {
                return Err(ToolError::Inconsistent(
                    "no renderer for the scenario".into(),
                ));
            };
            let state = FrameState::from_step(v.info, v.previous);
            (1..=OTHER_SCENES)
                .map(|k| {
                    let scene = Scene::new(other_seed(v.seed, k), render)
                        .map_err(|e| ToolError::Inconsistent(format!("scene: {e}")))?;
                    let frame = renderer.render(&scene, &state);
                    let dims = (frame.width as usize, frame.height as usize);
                    let top = det
                        .probability(&frame.rgb, dims, v.info.camera.zoom, 0.05)
                        .map_err(detect_error)?;
                    Ok(top.map_or(0.0, |(_, p)| p))
                })
                .collect()
        };
        match read() {
            Ok(r) => {
                out.insert(i, r);
            }
            Err(e) => failed = Some(e),
        }
    })?;
    match failed {
        Some(e) => Err(e),
        None => Ok(out),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_and_the_other_scenes_seeds() {
        assert_eq!(median(&[0.3, 0.1, 0.2]), 0.2);
        assert_eq!(median(&[0.4, 0.1, 0.2, 0.3]), 0.25);
        assert_eq!(mean(&[1.0, 2.0, 3.0]), 2.0);
        // the sample variance of 1..4 is 5/3
        let se = standard_error(&[1.0, 2.0, 3.0, 4.0]);
        assert!((se - (5.0f64 / 3.0 / 4.0).sqrt()).abs() < 1e-12, "{se}");
        assert_eq!(standard_error(&[1.0]), 0.0);
        // every other scene is its own, and none is the episode's
        let seeds: BTreeSet<u64> = (1..=OTHER_SCENES).map(|k| other_seed(7, k)).collect();
        assert_eq!(seeds.len(), OTHER_SCENES);
        assert!(!seeds.contains(&7));
        assert_ne!(other_seed(7, 1), other_seed(8, 1));
    }

    #[test]
    fn a_cache_of_another_run_or_a_broken_one_is_not_read() {
        let dir = std::env::temp_dir().join(format!("aerotrack-scenes-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("scenes.csv");
        std::fs::write(&path, "# a\nindex,scene,detector_p\n3,1,0.5\n3,2,0.25\n").unwrap();
        let read = cached(&path, "# a").unwrap();
        assert_eq!(read.get(&3), Some(&vec![0.5, 0.25]));
        assert!(cached(&path, "# b").unwrap().is_empty());
        std::fs::write(&path, "# a\nindex,scene,detector_p\n3,2,0.5\n").unwrap();
        assert!(cached(&path, "# a").unwrap().is_empty());
        assert!(cached(&dir.join("none.csv"), "# a").unwrap().is_empty());
        let _ = std::fs::remove_dir_all(dir);
    }
}
