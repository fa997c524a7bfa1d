//! The detector of the rendered world: it looks at the camera's images and says where the
//! vehicle is and how sure it is, so that the paper's pipeline (a detector's recognition
//! probability supervising the state recognition model) can run from pixels.
//!
//! Everything it trains runs on aerotrack's own fixed-order kernels, so a detector trained
//! here has the same bits on every x86-64 and at every SIMD level:
//!
//! - [`conv`]: a 2-D convolution as a candle op, forward and backward, on
//!   [`aerotrack_kernels::gemm`];
//! - [`loss`]: the centre heatmap's focal loss as one op, on the `libm` crate's functions;
//! - [`net`]: the network, a small centre-heatmap detector (a few 3 × 3 convolutions, a
//!   heatmap head and a box-size head);
//! - [`target`]: an image's training targets from its truth box;
//! - [`boxes`]: boxes, IoU, the heatmap's peaks decoded into scored boxes, non-maximum
//!   suppression and the dropping of boxes that are parts of a better one;
//! - [`metrics`]: AP50 and false positives per frame over held-out frames;
//! - [`data`]: the frames, camera states around a tracked vehicle rendered and labelled
//!   from the truth buffer;
//! - [`pyramid`]: the image pyramid and which level owns which vehicle size;
//! - [`train`]: training on crops of the frames, and the whole-frame detector;
//! - [`calibrate`]: the score made a probability (Platt scaling) and its calibration error;
//! - [`sensor`]: the detector as the agent's sensor, each simulator frame rendered and read,
//!   and [`sensor::Seeing`], any controller behind it;
//! - [`classical`]: the floor, a centre–surround local-contrast detector with no learning;
//! - [`math`]: σ and softplus on the `libm` crate, shared by the ops.
//!
//! The convolution lives here, not in `aerotrack-kernels`, because only the rendered world's
//! networks use it: the engine-free agents' code, and with it the fingerprint their results
//! are filed under, stay as they are.
//!
//! # Example
//! ```
//! use aerotrack_detect::conv::{Conv2d, conv2d};
//! use candle_core::{Device, Tensor};
//!
//! // one 1-channel 4 × 4 image, a 3 × 3 box filter, padding 1: the output is 4 × 4 too
//! let x = Tensor::ones((1, 1, 4, 4), candle_core::DType::F32, &Device::Cpu)?;
//! let w = Tensor::ones((1, 1, 3, 3), candle_core::DType::F32, &Device::Cpu)?;
//! let b = Tensor::zeros(1, candle_core::DType::F32, &Device::Cpu)?;
//! let y = conv2d(&x, &w, &b, Conv2d::new(1, 1))?;
//! assert_eq!(y.dims(), &[1, 1, 4, 4]);
//! // a corner sees 4 pixels of the image, the middle 9
//! let v = y.flatten_all()?.to_vec1::<f32>()?;
//! assert_eq!((v[0], v[5]), (4.0, 9.0));
//! # Ok::<(), candle_core::Error>(())
//! ```

pub mod boxes;
pub mod calibrate;
pub mod checkpoint;
pub mod classical;
pub mod conv;
pub mod data;
pub mod error;
pub mod loss;
pub mod math;
pub mod metrics;
pub mod net;
pub mod pyramid;
pub mod sensor;
pub mod target;
pub mod train;

pub use error::{DetectError, Result};
