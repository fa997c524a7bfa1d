//! Cost of one step of each model (the simulator's hot path; docs/MODEL.md §0 budgets a
//! whole simulator step at 200 ns). Throughput is in steps.

// criterion_group! expands to an undocumented `pub fn`.
#![allow(missing_docs)]

use aerotrack_dynamics::{
    Motion, Uav, UavConfig, Vehicle, VehicleConfig, VehicleDisturbance, VehicleState, Vibration,
    VibrationConfig,
};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec2;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::hint::black_box;

const DT: f64 = 0.1;

fn vehicle_configs() -> [(&'static str, VehicleConfig); 5] {
    let with = |motion, disturbance| VehicleConfig {
        motion,
        disturbance,
        ..VehicleConfig::default()
    };
    [
        (
            "rectilinear",
            with(Motion::Rectilinear, VehicleDisturbance::None),
        ),
        ("s-curve", with(Motion::s_curve(), VehicleDisturbance::None)),
        ("random", with(Motion::random(), VehicleDisturbance::None)),
        (
            "speed",
            with(Motion::Rectilinear, VehicleDisturbance::speed()),
        ),
        (
            "direction",
            with(Motion::Rectilinear, VehicleDisturbance::direction()),
        ),
    ]
}

fn start() -> VehicleState {
    VehicleState {
        position: DVec2::ZERO,
        heading_rad: 0.3,
        speed_mps: 12.0,
        turn_rate_rad_s: 0.0,
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("dynamics");
    group.throughput(Throughput::Elements(1));
    for (name, config) in vehicle_configs() {
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        let mut vehicle = Vehicle::new(&config, start(), &mut rng);
        group.bench_function(format!("vehicle/{name}"), |b| {
            b.iter(|| {
                vehicle.step(black_box(DT), &mut rng);
                black_box(vehicle.state().position)
            })
        });
    }
    let mut rng = Pcg64Mcg::seed_from_u64(2);
    let vehicle = Vehicle::new(&VehicleConfig::default(), start(), &mut rng);
    let mut uav = Uav::new(&UavConfig::default(), vehicle.state(), &mut rng);
    group.bench_function("uav/step", |b| {
        b.iter(|| {
            uav.step(black_box(vehicle.state()), black_box(DT), &mut rng);
            black_box(uav.state().position)
        })
    });
    group.bench_function("uav/step_with_velocity", |b| {
        b.iter(|| {
            uav.step_with_velocity(
                black_box(vehicle.state().position),
                black_box(vehicle.velocity()),
                black_box(DT),
                &mut rng,
            );
            black_box(uav.state().position)
        })
    });
    let mut vibration = Vibration::new(&VibrationConfig::default(), DT, &mut rng);
    group.bench_function("vibration/step", |b| {
        b.iter(|| black_box(vibration.step(&mut rng)))
    });
    let config = VehicleConfig {
        motion: Motion::random(),
        ..VehicleConfig::default()
    };
    let mut vehicle = Vehicle::new(&config, start(), &mut rng);
    let mut uav = Uav::new(&UavConfig::default(), vehicle.state(), &mut rng);
    group.bench_function("all/random+uav+vibration", |b| {
        b.iter(|| {
            vehicle.step(DT, &mut rng);
            uav.step_with_velocity(vehicle.state().position, vehicle.velocity(), DT, &mut rng);
            black_box(vibration.step(&mut rng));
            black_box(uav.state().position)
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
