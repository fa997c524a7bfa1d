//! CPU kernels for the small recurrent networks of aerotrack, shared by its learning
//! crates: candle [`ops`] with hand-written backward passes (a linear layer, Mish and tanh,
//! a whole GRU layer over replayed sequences, a multi-discrete policy head), the
//! candle-free [`frozen`] forward of the recurrent body for rollouts and deployment,
//! [`Adam`] on flat state that can be checkpointed, and the SIMD dispatch ([`cpu`]) they
//! run under.
//!
//! Two contracts hold everywhere: every op's backward matches finite differences and the
//! plain candle composition of the same maths (tested by the crates that compose them),
//! and the frozen forward gives the same bits at batch 1 and batch N and on every SIMD
//! build. Matrix products run through [`gemm`], our own fixed-order kernel, on the calling
//! thread only, so no kernel ever wakes a thread pool, and the training gives the same bits
//! at every SIMD level ([`cpu::SimdLevel`], forced with `AEROTRACK_SIMD`) and thread count.
//!
//! # Example
//! ```
//! use aerotrack_kernels::frozen::{FrozenNet, NetShape, Scratch};
//!
//! // A tiny recurrent body with every weight 0.01: 3 inputs, 4 hidden units, 2 outputs.
//! let shape = NetShape { input: 3, hidden: 4, out: 2 };
//! let values: Vec<Vec<f32>> = shape
//!     .parameter_specs()
//!     .iter()
//!     .map(|(_, dims)| vec![0.01; dims.iter().product()])
//!     .collect();
//! let net = FrozenNet::from_values(shape, &values)?;
//! let (mut h, mut out) = (vec![0.0; 4], vec![0.0; 2]);
//! let mut scratch = Scratch::new(4);
//! net.step(&[1.0, 2.0, 3.0], &mut h, &mut scratch, &mut out);
//! assert!(h.iter().all(|v| *v != 0.0), "the GRU state moved");
//!
//! // a batch of one gives the same bits as one step
//! let (mut h2, mut out2) = (vec![0.0; 4], vec![0.0; 2]);
//! net.step_batch(&[[1.0, 2.0, 3.0]], &mut h2, &mut scratch, &mut out2);
//! assert_eq!(out, out2);
//! # Ok::<(), aerotrack_kernels::KernelError>(())
//! ```
//!
//! # References
//! - Cho et al. 2014 and PyTorch `nn.GRU` (the GRU cell and its gate order r, z, n).
//! - Misra 2019, *Mish: A Self Regularized Non-Monotonic Activation Function*.
//! - Kingma & Ba 2015, *Adam: A Method for Stochastic Optimization*.
//! - Van Zee & van de Geijn 2015, *BLIS: A Framework for Rapidly Instantiating BLAS
//!   Functionality* (the packed panels and register tile of [`gemm`]).

pub mod adam;
pub mod cpu;
pub mod error;
pub mod frozen;
pub mod gemm;
pub mod math;
pub mod ops;

pub use adam::Adam;
pub use cpu::SimdLevel;
pub use error::{KernelError, Result};
pub use frozen::{FrozenNet, NetShape, Scratch};
