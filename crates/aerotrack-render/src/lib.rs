//! The rendered world: the PTZ camera's view of the procedural desert, drawn on the CPU.
//!
//! Given the state of a step ([`FrameState`]: the camera's position, pose and zoom, the
//! vehicle's position and heading), a [`Renderer`] draws what the camera sees in a
//! [`Scene`] drawn from the episode's seed: the RGB frame (8-bit sRGB), the range of every
//! pixel and an object-id buffer, from which the [`Truth`] (the vehicle's visible mask, box,
//! visible fraction, occluders) is read without image analysis.
//!
//! - **One world.** The ground is [`aerotrack_geometry::Terrain`], the height function the
//!   simulator can use too; flat by default. The vehicle is the world's
//!   [`aerotrack_geometry::VehicleBox`] standing on it with the heading of the dynamics.
//! - **The camera's physics are the teacher's laws**: Koschmieder haze exp(−3.912 R / V) with
//!   the teacher's visibility, motion blur along the image motion of the exposure (its
//!   length the teacher's blur), optics and turbulence blur, sensor noise from a
//!   counter-based hash of (seed, frame, pixel) that moves no other random stream.
//! - **The same bits on every thread count and every x86-64**: each pixel is a function of
//!   the frame and of its own coordinates, rows are split into fixed bands, every
//!   transcendental is the `libm` crate's, and there are no intrinsics (Rust never contracts
//!   `a * b + c` into a fused multiply-add on its own). The per-pixel passes run in one of
//!   two builds of the same code, baseline x86-64 or AVX2 ([`SimdBuild`], forced to the
//!   baseline by `AEROTRACK_SIMD=baseline`), which give the same bits.
//! - **Speed**: on an idle 2-core Zen 3 (AVX2) VM one thread renders 31.8 frames/s at
//!   512 × 384 and 121 at 256 × 192 (the targets are 25 and 100), against the simulator's
//!   step of 0.69 µs there; about 187 M instructions a frame at 512 × 384 and 47 M at
//!   256 × 192 in the AVX2 build, 221 M and 55 M in the baseline one, which runs as fast on
//!   that machine (`benches/render.rs`; the sittings, the method and the peers' figures:
//!   `docs/RENDER.md`).
//!
//! Writers for PNG, APNG and GIF and the whole episode's pages are in [`write`](mod@write) and
//! [`episode`]. Settings are not part of the world's hash ([`RenderSettings`]).
//!
//! `docs/MODEL.md` ("The rendered world") says what the scene models and what it does not.

mod error;
mod frame;
mod hash;
mod render;
mod scene;
mod settings;
mod simd;

pub mod episode;
pub mod font;
pub mod write;

pub use error::{RenderError, Result};
pub use frame::{
    Frame, FrameState, ID_GROUND, ID_OBJECT0, ID_SKY, ID_VEHICLE, Occluder, Truth, forward_of,
};
pub use render::{BAND_ROWS, Renderer, forward_of_state};
pub use scene::{CELL_M, Object, ObjectKind, Scene};
pub use settings::{
    MAX_DENSITY_PER_HA, MAX_SIDE, MAX_SLOPE, MAX_THREADS, MIN_SIDE, RenderSettings,
};
pub use simd::{LEVEL_VARIABLE, SimdBuild};
