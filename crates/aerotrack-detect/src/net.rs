//! The detector's network: a few 3 × 3 convolutions down to a quarter of the input's
//! resolution, then two 1 × 1 heads, a centre heatmap (one logit per cell: is a vehicle's
//! centre here?) and the box (the logarithms of its width and height in input pixels, and
//! its centre's offset within the cell), as in CenterNet (Zhou et al. 2019) at toy scale. Every layer is a [`conv2d`]
//! on our fixed-order products and ReLU (exact), so a forward pass and a training step give
//! the same bits on every machine.

use candle_core::{DType, Device, Result as CResult, Tensor, Var};

use crate::conv::{Conv2d, conv2d};

/// One convolution's shape: input and output channels, kernel size, stride (padding keeps
/// the size at stride 1: `k / 2`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LayerShape {
    /// Input channels.
    pub input: usize,
    /// Output channels.
    pub output: usize,
    /// Kernel size (square).
    pub k: usize,
    /// Stride.
    pub stride: usize,
}

/// The backbone: 3 → 12 → 16 → 24 → 24 → 32 channels, the first two at stride 2, so the
/// heads see a cell of 4 × 4 input pixels with a receptive field of 31 × 31 (larger
/// vehicles are found on a coarser level of the image pyramid).
pub const BACKBONE: [LayerShape; 5] = [
    LayerShape {
        input: 3,
        output: 12,
        k: 3,
        stride: 2,
    },
    LayerShape {
        input: 12,
        output: 16,
        k: 3,
        stride: 2,
    },
    LayerShape {
        input: 16,
        output: 24,
        k: 3,
        stride: 1,
    },
    LayerShape {
        input: 24,
        output: 24,
        k: 3,
        stride: 1,
    },
    LayerShape {
        input: 24,
        output: 32,
        k: 3,
        stride: 1,
    },
];

/// Input pixels per heatmap cell along each axis.
pub const STRIDE: usize = 4;

/// Planes of the box head: ln w, ln h, the centre's offset across and down.
pub const BOX_PLANES: usize = 4;

/// A convolution's weight and bias.
#[derive(Debug)]
pub struct Layer {
    /// `(O, C, k, k)`.
    pub w: Var,
    /// `(O)`.
    pub b: Var,
    /// Its stride and padding.
    pub op: Conv2d,
}

impl Layer {
    /// He-initialised weights from `draw` (a uniform draw in [−1, 1) per call), zero bias.
    fn new(s: LayerShape, draw: &mut impl FnMut() -> f32) -> CResult<Self> {
        let fan_in = (s.input * s.k * s.k) as f32;
        // uniform in ±√(6 / fan_in): variance 2 / fan_in
        let bound = (6.0 / fan_in).sqrt();
        let n = s.output * s.input * s.k * s.k;
        let w: Vec<f32> = (0..n).map(|_| draw() * bound).collect();
        let dev = &Device::Cpu;
        Ok(Layer {
            w: Var::from_tensor(&Tensor::from_vec(w, (s.output, s.input, s.k, s.k), dev)?)?,
            b: Var::from_tensor(&Tensor::zeros(s.output, DType::F32, dev)?)?,
            op: Conv2d::new(s.stride, s.k / 2),
        })
    }

    fn forward(&self, x: &Tensor, grad: bool) -> CResult<Tensor> {
        if grad {
            conv2d(x, &self.w, &self.b, self.op)
        } else {
            conv2d(
                x,
                &self.w.as_tensor().detach(),
                &self.b.as_tensor().detach(),
                self.op,
            )
        }
    }
}

/// The network's outputs for a batch: heat logits `(N, 1, H/4, W/4)` and the box
/// `(N, 4, H/4, W/4)`: ln width, ln height (input pixels), and the centre's offset from
/// the cell's centre across and down (cells).
#[derive(Debug)]
pub struct Output {
    /// The centre heatmap's logits.
    pub heat: Tensor,
    /// ln w, ln h and the centre's offset (x, y) of the box of each cell.
    pub size: Tensor,
}

/// The detector's network.
#[derive(Debug)]
pub struct Net {
    /// The backbone's convolutions, in order.
    pub backbone: Vec<Layer>,
    /// The heatmap head (32 → 1, 1 × 1).
    pub heat: Layer,
    /// The box head (32 → 4, 1 × 1).
    pub size: Layer,
}

/// The heat head's initial bias: σ(−4.6) ≈ 0.01, the prior of a centre in a cell (as
/// CenterNet starts it, so the first steps are not spent unlearning a prior of ½).
pub const HEAT_PRIOR_LOGIT: f32 = -4.6;

impl Net {
    /// A fresh network whose weights come from `draw` (uniform in [−1, 1), called in a
    /// fixed order: layer by layer, each weight tensor in its memory order).
    ///
    /// # Errors
    /// Only candle's (allocation).
    pub fn new(mut draw: impl FnMut() -> f32) -> CResult<Self> {
        let backbone = BACKBONE
            .iter()
            .map(|s| Layer::new(*s, &mut draw))
            .collect::<CResult<Vec<_>>>()?;
        let last = BACKBONE[BACKBONE.len() - 1].output;
        let head = |output| LayerShape {
            input: last,
            output,
            k: 1,
            stride: 1,
        };
        let heat = Layer::new(head(1), &mut draw)?;
        heat.b
            .set(&Tensor::full(HEAT_PRIOR_LOGIT, 1, &Device::Cpu)?)?;
        let size = Layer::new(head(BOX_PLANES), &mut draw)?;
        Ok(Net {
            backbone,
            heat,
            size,
        })
    }

    /// Every trainable variable, in a fixed order (backbone, heat head, size head; each
    /// weight before its bias).
    pub fn vars(&self) -> Vec<Var> {
        self.backbone
            .iter()
            .chain([&self.heat, &self.size])
            .flat_map(|l| [l.w.clone(), l.b.clone()])
            .collect()
    }

    /// Trainable parameters.
    pub fn parameters(&self) -> usize {
        self.vars().iter().map(|v| v.as_tensor().elem_count()).sum()
    }

    /// The heads for a batch of images `(N, 3, H, W)` (H and W multiples of [`STRIDE`]).
    ///
    /// # Errors
    /// A shape the layers do not take, named by the convolution.
    pub fn forward(&self, x: &Tensor) -> CResult<Output> {
        self.run(x, true)
    }

    /// [`Net::forward`] on detached weights, for detection: the same bits, and candle
    /// records no graph for a backward pass that never comes.
    ///
    /// # Errors
    /// As [`Net::forward`].
    pub fn infer(&self, x: &Tensor) -> CResult<Output> {
        self.run(x, false)
    }

    fn run(&self, x: &Tensor, grad: bool) -> CResult<Output> {
        let mut h = x.clone();
        for l in &self.backbone {
            h = l.forward(&h, grad)?.relu()?;
        }
        Ok(Output {
            heat: self.heat.forward(&h, grad)?,
            size: self.size.forward(&h, grad)?,
        })
    }
}
