//! The tuning runs (ignored by default: `cargo test --release -p aerotrack-predictive --test
//! it tune -- --ignored --nocapture`): the constants were chosen on episodes of another root
//! seed than the tests', so the tests measure what the tuning did not see.

use aerotrack_predictive::{PredictiveController, PredictiveTuning};
use aerotrack_sim::{Controller, Env, STABILITY_SCENARIOS, ValidConfig, World};

use crate::{config, run, seed, summarise};

/// The root seed of the tuning episodes.
const TUNE_ROOT: u64 = 1_000;

fn score(t: PredictiveTuning, episodes: u64) -> (f64, usize, f64, usize) {
    let make = move |cfg: &ValidConfig| -> Box<dyn Controller> {
        Box::new(PredictiveController::with_tuning(cfg.get(), t))
    };
    let (mut cle, mut lost, mut zoom) = (0.0, 0, 0.0);
    for name in STABILITY_SCENARIOS {
        let s = summarise(&World::paper(), name, TUNE_ROOT, episodes, &make);
        cle += s.cle_deg / STABILITY_SCENARIOS.len() as f64;
        zoom += s.zoom_tail / STABILITY_SCENARIOS.len() as f64;
        lost += s.lost_frames;
    }
    let cfg = config("robustness");
    let mut env = Env::new(&cfg);
    let mut c = PredictiveController::with_tuning(cfg.get(), t);
    let mut recovered = 0;
    for ep in 0..50 {
        let (infos, _) = run(&mut env, &mut c, seed("robustness", TUNE_ROOT, ep));
        recovered += usize::from(infos[301..].iter().all(|i| i.visible));
    }
    (cle, lost, zoom, recovered)
}

#[test]
#[ignore = "tuning sweep, run by hand"]
fn tune() {
    let base = PredictiveTuning::default();
    let report = |label: &str, t: PredictiveTuning| {
        let (cle, lost, zoom, rec) = score(t, 10);
        eprintln!("{label:<28} CLE {cle:.4}°  lost {lost:>4}  zoom {zoom:6.1}  recovered {rec}/50");
    };
    report("default", base);
    for q in [0.01, 0.02, 0.03, 0.1] {
        report(
            &format!("accel_noise {q}"),
            PredictiveTuning {
                accel_noise: q,
                ..base
            },
        );
    }
    for q in [0.1, 3.0] {
        report(
            &format!("accel_noise_lost {q}"),
            PredictiveTuning {
                accel_noise_lost: q,
                ..base
            },
        );
    }
    for f in [0.0, 0.02, 0.04] {
        report(
            &format!("noise_floor {f}"),
            PredictiveTuning {
                noise_floor_deg: f,
                ..base
            },
        );
    }
    for m in [1.0, 1.1, 1.5] {
        report(
            &format!("slew_margin {m}"),
            PredictiveTuning {
                slew_margin: m,
                ..base
            },
        );
    }
    for f in [0.4, 0.8] {
        report(
            &format!("fov_fill {f}"),
            PredictiveTuning {
                fov_fill: f,
                ..base
            },
        );
    }
    for n in [2, 10, 20] {
        report(
            &format!("coast_frames {n}"),
            PredictiveTuning {
                coast_frames: n,
                ..base
            },
        );
    }
    for z in [25.0, 100.0, 200.0] {
        report(
            &format!("search_zoom {z}"),
            PredictiveTuning {
                search_zoom: z,
                ..base
            },
        );
    }
}

/// The filter's error against the true line of sight (diagnostic).
#[test]
#[ignore = "diagnostic, run by hand"]
fn filter_error() {
    use aerotrack_sim::geometry::aim_at;
    for name in ["rectilinear", "random", "direction", "vibration"] {
        let cfg = config(name);
        let mut env = Env::new(&cfg);
        let mut c = PredictiveController::new(cfg.get());
        let (mut se_now_p, mut se_now_t, mut se_pred_p, mut se_pred_t, mut n) =
            (0.0, 0.0, 0.0, 0.0, 0.0);
        let (mut bias_p, mut bias_t) = (0.0, 0.0);
        for ep in 0..10 {
            let s = seed(name, TUNE_ROOT, ep);
            let mut obs = env.reset(s);
            c.reset(s);
            let mut infos = vec![*env.info()];
            let mut est = Vec::new();
            for _ in 0..400 {
                let a = c.act(&obs, env.info());
                let (p, t) = c.filters();
                est.push((*p, *t));
                let r = env.step(&a);
                obs = r.observation;
                infos.push(r.info);
            }
            let los = |i: &aerotrack_sim::StepInfo| aim_at(i.uav_position, i.vehicle_position);
            let (p0, t0) = los(&infos[0]);
            let (_, est0t) = est[0];
            let off_t = t0 - est0t.angle;
            for k in 2..399 {
                let (fp, ft) = est[k];
                let (tp, tt) = los(&infos[k - 1]);
                let cos = libm::cos(tt.to_radians());
                let ep_ = aerotrack_sim::geometry::wrap_deg(fp.angle + p0 - tp) * cos;
                let et = ft.angle + off_t - tt;
                se_now_p += ep_ * ep_;
                se_now_t += et * et;
                bias_p += ep_;
                bias_t += et;
                let (tp2, tt2) = los(&infos[k + 1]);
                let ep2 = aerotrack_sim::geometry::wrap_deg(fp.angle_at(0.2) + p0 - tp2) * cos;
                let et2 = ft.angle_at(0.2) + off_t - tt2;
                se_pred_p += ep2 * ep2;
                se_pred_t += et2 * et2;
                n += 1.0;
            }
        }
        eprintln!(
            "{name:<12} rms now pan {:.4} tilt {:.4}; rms 2-step pan {:.4} tilt {:.4}; bias pan {:.4} tilt {:.4}",
            (se_now_p / n).sqrt(),
            (se_now_t / n).sqrt(),
            (se_pred_p / n).sqrt(),
            (se_pred_t / n).sqrt(),
            bias_p / n,
            bias_t / n
        );
    }
}

/// Lost frames over many more episodes than the tests run (diagnostic).
#[test]
#[ignore = "diagnostic, run by hand"]
fn broad_loss_check() {
    let make = |cfg: &ValidConfig| -> Box<dyn Controller> {
        Box::new(PredictiveController::new(cfg.get()))
    };
    for root in [TUNE_ROOT, 2 * TUNE_ROOT] {
        for name in STABILITY_SCENARIOS {
            let s = summarise(&World::paper(), name, root, 100, &make);
            eprintln!(
                "root {root} {name:<12} lost frames {:>4} in {:>3}/100 episodes, CLE {:.4}°, zoom {:.1}",
                s.lost_frames, s.lost_episodes, s.cle_deg, s.zoom_tail
            );
        }
    }
}
