//! A small multilayer perceptron with hand-written backpropagation over batches, and Adam: the
//! numerics of the PPO trainer ([`crate::train::ppo`]).
//!
//! The parameters sit in one flat vector of `f64` in the order of
//! [`crate::policy::Policy::parameters`] (per layer the weights row by row, `out × in`, then
//! the bias), so a trained network becomes a policy file with `set_parameters`; Adam keeps
//! them in double precision. Hidden layers use the [`Activation`] (tanh by default,
//! [`math::tanh_f32`]; ReLU as DeepRacer's own networks); the last layer is linear.
//!
//! The passes run in single precision, as DeepRacer's networks train (TensorFlow's float32):
//! the inputs and each weight as it is used are rounded to `f32`, the activations and every
//! sum are `f32`, and a pass's weight gradients are added to the `f64` gradient at its end.
//! Twice the lanes of double precision per instruction (eight in AVX2, four in `simd128`) and
//! a tanh of half the terms; a policy file says so (`"precision": "f32"`,
//! [`crate::policy::Precision`]) and drives with the same arithmetic.
//!
//! A batch is laid out unit-major: a layer's values are `units × n`, sample `j` in column `j`,
//! so every inner loop runs along the samples, contiguous, and vectorises. Each output still
//! sums its inputs in their order (`0 + w₀x₀ + w₁x₁ + … + b`, as `Policy::act` does), so a
//! batch of one is the policy's forward pass bit for bit. Sums over the samples (the weights'
//! gradients) run in eight interleaved lanes added pairwise at the end: a fixed order, the same
//! on every target. No operation is fused (Rust never contracts `a × b + c`), so natively and
//! in wasm the numbers are the same.
//!
//! ```
//! use reward_studio::train::nn::{Mlp, Tape};
//! use reward_studio::util::rng::SplitMix64;
//! let net = Mlp::new(&[3, 4, 2], &mut SplitMix64::new(1), 1.0);
//! let mut tape = Tape::default();
//! let y = net.forward(&[0.1, -0.2, 0.3], &mut tape).to_vec();
//! let mut grad = vec![0.0; net.params.len()];
//! net.backward(&mut tape, &[1.0, 0.0], &mut grad); // d y[0] / d params
//! // Check one weight against a finite difference (wide enough for single precision).
//! let mut moved = net.clone();
//! moved.params[5] += 1e-3;
//! let y2 = moved.forward(&[0.1, -0.2, 0.3], &mut tape)[0];
//! assert!((f64::from(y2 - y[0]) / 1e-3 - grad[5]).abs() < 1e-3);
//! ```

pub use crate::policy::Activation;
use crate::util::math;
use crate::util::rng::SplitMix64;

#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    /// Input size, hidden sizes, output size.
    pub sizes: Vec<usize>,
    pub params: Vec<f64>,
    /// The hidden layers' activation.
    pub activation: Activation,
}

/// What a forward pass keeps for the backward pass: every layer's values (after the activation
/// for the hidden ones), the input first, each `units × n`; and the backward pass's scratch.
#[derive(Clone, Debug, Default)]
pub struct Tape {
    /// Samples in the pass.
    n: usize,
    activations: Vec<Vec<f32>>,
    delta: Vec<f32>,
    previous: Vec<f32>,
    /// A layer's input sample-major, and its weight gradients before they are widened.
    transposed: Vec<f32>,
    weight_gradients: Vec<f32>,
}

impl Tape {
    /// The input of a pass of `n` samples through `net`, emptied for the caller to fill.
    fn input(&mut self, net: &Mlp, n: usize) -> &mut Vec<f32> {
        self.n = n;
        self.activations.resize_with(net.sizes.len(), Vec::new);
        let input = &mut self.activations[0];
        input.clear();
        input
    }
}

impl Mlp {
    /// Weights drawn from N(0, 1/fan_in) (the last layer's scaled by `last_scale`: small for a
    /// policy head, so the first policy is nearly uniform), biases zero; tanh hidden layers.
    pub fn new(sizes: &[usize], rng: &mut SplitMix64, last_scale: f64) -> Self {
        Self::with_activation(sizes, rng, last_scale, Activation::Tanh)
    }

    /// [`Self::new`] with the hidden layers' activation; ReLU layers are drawn from
    /// N(0, 2/fan_in) (He et al. 2015), so that their outputs keep their spread.
    pub fn with_activation(
        sizes: &[usize],
        rng: &mut SplitMix64,
        last_scale: f64,
        activation: Activation,
    ) -> Self {
        let gain = match activation {
            Activation::Tanh => 1.0,
            Activation::Relu => 2.0,
        };
        let mut params = Vec::new();
        let layers = sizes.len() - 1;
        for (l, w) in sizes.windows(2).enumerate() {
            let (inputs, outputs) = (w[0], w[1]);
            let scale = if l + 1 == layers {
                (1.0 / inputs.max(1) as f64).sqrt() * last_scale
            } else {
                (gain / inputs.max(1) as f64).sqrt()
            };
            params.extend((0..inputs * outputs).map(|_| scale * rng.normal()));
            params.extend(std::iter::repeat_n(0.0, outputs));
        }
        Self {
            sizes: sizes.to_vec(),
            params,
            activation,
        }
    }

    pub fn outputs(&self) -> usize {
        *self.sizes.last().expect("an MLP has sizes")
    }

    /// Layer `l`'s weights (`out × in`) and bias.
    fn layer(&self, l: usize) -> (&[f64], &[f64]) {
        let offset = self.offset(l);
        let (inputs, outputs) = (self.sizes[l], self.sizes[l + 1]);
        let (weights, rest) = self.params[offset..].split_at(inputs * outputs);
        (weights, &rest[..outputs])
    }

    /// Where layer `l` starts in [`Self::params`].
    fn offset(&self, l: usize) -> usize {
        self.sizes
            .windows(2)
            .take(l)
            .map(|w| w[0] * w[1] + w[1])
            .sum()
    }

    /// The output for one input `x` (rounded to single precision); the tape keeps what
    /// [`Self::backward`] needs.
    pub fn forward<'t>(&self, x: &[f64], tape: &'t mut Tape) -> &'t [f32] {
        let input = tape.input(self, 1);
        input.extend(x[..self.sizes[0]].iter().map(|v| *v as f32));
        self.run(tape)
    }

    /// The outputs (`outputs × n`, unit-major) for `n` inputs given unit-major (`inputs × n`:
    /// input unit `i` of sample `j` at `i·n + j`).
    pub fn forward_batch<'t>(&self, inputs: &[f32], n: usize, tape: &'t mut Tape) -> &'t [f32] {
        let input = tape.input(self, n);
        input.extend_from_slice(&inputs[..self.sizes[0] * n]);
        self.run(tape)
    }

    /// The layers over the input on the tape.
    fn run<'t>(&self, tape: &'t mut Tape) -> &'t [f32] {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { avx2::run(self, tape) };
        }
        self.run_here(tape)
    }

    #[inline(always)]
    fn run_here<'t>(&self, tape: &'t mut Tape) -> &'t [f32] {
        let layers = self.sizes.len() - 1;
        let n = tape.n;
        for l in 0..layers {
            let (weights, bias) = self.layer(l);
            let (done, rest) = tape.activations.split_at_mut(l + 1);
            let out = &mut rest[0];
            // Every value is written below.
            out.resize(self.sizes[l + 1] * n, 0.0);
            affine(weights, bias, &done[l], n, out);
            if l + 1 < layers {
                activate(self.activation, out);
            }
        }
        &tape.activations[layers]
    }

    /// Add d(Σ grad_out · output)/d params to `grad`, for the pass recorded on `tape`;
    /// `grad_out` is unit-major as the outputs are.
    pub fn backward(&self, tape: &mut Tape, grad_out: &[f32], grad: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { avx2::backward(self, tape, grad_out, grad) };
        }
        self.backward_here(tape, grad_out, grad);
    }

    #[inline(always)]
    fn backward_here(&self, tape: &mut Tape, grad_out: &[f32], grad: &mut [f64]) {
        let layers = self.sizes.len() - 1;
        let n = tape.n;
        let Tape {
            activations,
            delta,
            previous,
            transposed,
            weight_gradients,
            ..
        } = tape;
        // d loss / d z of the current layer (the last layer is linear).
        delta.clear();
        delta.extend_from_slice(&grad_out[..self.outputs() * n]);
        for l in (0..layers).rev() {
            let offset = self.offset(l);
            let (inputs, outputs) = (self.sizes[l], self.sizes[l + 1]);
            let (grad_w, rest) = grad[offset..].split_at_mut(inputs * outputs);
            let grad_b = &mut rest[..outputs];
            add_bias_gradients(delta, n, grad_b);
            if outputs >= WIDE {
                let scratch = (&mut *transposed, &mut *weight_gradients);
                add_wide_weight_gradients(delta, &activations[l], n, scratch, grad_w);
            } else {
                add_weight_gradients(delta, &activations[l], n, grad_w);
            }
            if l == 0 {
                break;
            }
            // Through the weights, then through the activation (from its stored output).
            let (weights, _) = self.layer(l);
            // Every value is written below.
            previous.resize(inputs * n, 0.0);
            back_through(weights, delta, n, previous);
            activation_derivative(self.activation, &activations[l], previous);
            std::mem::swap(delta, previous);
        }
    }
}

/// A network's weights fixed for acting, one observation at a time (the rollout's driving):
/// each layer's weights transposed and rounded to `f32` once, so a pass's loops run along a
/// layer's outputs and vectorise. The same operations in the same order as [`Mlp::forward`] —
/// each output sums from −0 over its inputs in order, then adds the bias — so the same bits.
#[derive(Clone, Debug)]
pub struct Frozen {
    activation: Activation,
    /// Per layer: the outputs, the weights `in × out` (input-major) and the bias.
    layers: Vec<(usize, Vec<f32>, Vec<f32>)>,
}

impl Frozen {
    pub fn new(net: &Mlp) -> Self {
        let layers = (0..net.sizes.len() - 1)
            .map(|l| {
                let (inputs, outputs) = (net.sizes[l], net.sizes[l + 1]);
                let (weights, bias) = net.layer(l);
                let transposed = (0..inputs * outputs)
                    .map(|t| weights[(t % outputs) * inputs + t / outputs] as f32)
                    .collect();
                (
                    outputs,
                    transposed,
                    bias.iter().map(|b| *b as f32).collect(),
                )
            })
            .collect();
        Self {
            activation: net.activation,
            layers,
        }
    }

    /// The outputs for one input `x` (rounded to single precision), as [`Mlp::forward`]
    /// gives them; `scratch` holds the layers' values.
    pub fn forward<'s>(&self, x: &[f64], scratch: &'s mut (Vec<f32>, Vec<f32>)) -> &'s [f32] {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { avx2::frozen_forward(self, x, scratch) };
        }
        self.forward_here(x, scratch)
    }

    #[inline(always)]
    fn forward_here<'s>(&self, x: &[f64], scratch: &'s mut (Vec<f32>, Vec<f32>)) -> &'s [f32] {
        let (input, output) = scratch;
        let inputs = self
            .layers
            .first()
            .map_or(0, |(o, w, _)| w.len() / (*o).max(1));
        input.clear();
        input.extend(x[..inputs].iter().map(|v| *v as f32));
        let last = self.layers.len() - 1;
        for (l, (outputs, weights, bias)) in self.layers.iter().enumerate() {
            output.clear();
            output.resize(*outputs, -0.0);
            for (v, row) in input.iter().zip(weights.chunks_exact(*outputs)) {
                for (z, w) in output.iter_mut().zip(row) {
                    *z += w * v;
                }
            }
            for (z, b) in output.iter_mut().zip(bias) {
                *z += b;
            }
            if l < last {
                activate(self.activation, output);
            }
            std::mem::swap(input, output);
        }
        input
    }
}

/// The passes and Adam's step compiled for AVX2, taken where the CPU has it (natively on
/// x86-64): the layers' loops then take eight columns per instruction instead of SSE2's four.
/// The operations are the same IEEE ones, one by one and in the same order (no FMA: Rust never
/// fuses `a × b + c`), so the numbers are too; wasm's `simd128` takes four columns.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Adam, Frozen, Mlp, Tape};

    #[target_feature(enable = "avx2")]
    pub(super) fn adam_step(adam: &mut Adam, params: &mut [f64], grad: &[f64]) {
        adam.step_here(params, grad);
    }

    #[target_feature(enable = "avx2")]
    pub(super) fn frozen_forward<'s>(
        net: &Frozen,
        x: &[f64],
        scratch: &'s mut (Vec<f32>, Vec<f32>),
    ) -> &'s [f32] {
        net.forward_here(x, scratch)
    }

    #[target_feature(enable = "avx2")]
    pub(super) fn run<'t>(net: &Mlp, tape: &'t mut Tape) -> &'t [f32] {
        net.run_here(tape)
    }

    #[target_feature(enable = "avx2")]
    pub(super) fn backward(net: &Mlp, tape: &mut Tape, grad_out: &[f32], grad: &mut [f64]) {
        net.backward_here(tape, grad_out, grad);
    }
}

/// Columns a layer's loops take at once: a block of the minibatch, held in registers.
const COLUMNS: usize = 16;

/// `out = W x + b` over a batch (`x`: `in × n`, `out`: `out × n`, unit-major), each weight and
/// bias rounded to `f32` as it is used; each output sums from −0 (as `Iterator::sum` does) in
/// its inputs' order, then adds the bias, so every column is what a batch of one gives. Two
/// outputs are taken at once (two independent sums that share the loads of `x`).
#[inline(always)]
fn affine(weights: &[f64], bias: &[f64], x: &[f32], n: usize, out: &mut [f32]) {
    let inputs = x.len() / n.max(1);
    let mut rows = out
        .chunks_exact_mut(n)
        .zip(weights.chunks_exact(inputs))
        .zip(bias);
    loop {
        match (rows.next(), rows.next()) {
            (Some(((z0, w0), b0)), Some(((z1, w1), b1))) => {
                affine_rows([w0, w1], [*b0, *b1], x, n, [z0, z1]);
            }
            (Some(((z, w), b)), None) => {
                affine_rows([w], [*b], x, n, [z]);
                return;
            }
            _ => return,
        }
    }
}

/// `R` output rows of [`affine`]: [`COLUMNS`] columns at a time, the rows' sums independent
/// and each in its inputs' order, then the columns left one by one.
#[inline(always)]
fn affine_rows<const R: usize>(
    w: [&[f64]; R],
    b: [f64; R],
    x: &[f32],
    n: usize,
    z: [&mut [f32]; R],
) {
    let b = b.map(|b| b as f32);
    let mut c = 0;
    while c + COLUMNS <= n {
        let mut s = [[-0.0; COLUMNS]; R];
        for (i, x_row) in x.chunks_exact(n).enumerate() {
            let xs = array::<COLUMNS>(x_row, c);
            for r in 0..R {
                let a = w[r][i] as f32;
                for j in 0..COLUMNS {
                    s[r][j] += a * xs[j];
                }
            }
        }
        for r in 0..R {
            let o = array_mut::<COLUMNS>(z[r], c);
            for j in 0..COLUMNS {
                o[j] = s[r][j] + b[r];
            }
        }
        c += COLUMNS;
    }
    for r in 0..R {
        affine_rest(w[r], b[r], x, n, c, z[r]);
    }
}

/// The columns from `c` on of one output row of [`affine`], one by one.
#[inline(always)]
fn affine_rest(w_row: &[f64], b: f32, x: &[f32], n: usize, c: usize, z_row: &mut [f32]) {
    for (j, out) in z_row.iter_mut().enumerate().skip(c) {
        let mut z = -0.0;
        for (i, w) in w_row.iter().enumerate() {
            z += *w as f32 * x[i * n + j];
        }
        *out = z + b;
    }
}

/// The `N` values of `values` from `at`, as an array (so that the loops over them unroll into
/// vector operations): [`COLUMNS`] of a row, or [`LANES`].
#[inline(always)]
fn array<const N: usize>(values: &[f32], at: usize) -> &[f32; N] {
    values[at..at + N].try_into().expect("a slice of N values")
}

#[inline(always)]
fn array_mut<const N: usize>(values: &mut [f32], at: usize) -> &mut [f32; N] {
    (&mut values[at..at + N])
        .try_into()
        .expect("a slice of N values")
}

#[inline(always)]
fn activate(activation: Activation, values: &mut [f32]) {
    match activation {
        Activation::Tanh => values.iter_mut().for_each(|v| *v = math::tanh_f32(*v)),
        Activation::Relu => values
            .iter_mut()
            .for_each(|v| *v = if *v > 0.0 { *v } else { 0.0 }),
    }
}

/// `d` times the activation's derivative, from the activation's output `a`.
#[inline(always)]
fn activation_derivative(activation: Activation, a: &[f32], d: &mut [f32]) {
    match activation {
        Activation::Tanh => d.iter_mut().zip(a).for_each(|(d, a)| *d *= 1.0 - a * a),
        Activation::Relu => d
            .iter_mut()
            .zip(a)
            .for_each(|(d, a)| *d = if *a > 0.0 { *d } else { 0.0 }),
    }
}

/// `grad_b[k] += Σⱼ δ[k][j]`, each sum in `f32` ([`lane_sum`]).
#[inline(always)]
fn add_bias_gradients(delta: &[f32], n: usize, grad_b: &mut [f64]) {
    for (d, g_b) in delta.chunks_exact(n).zip(grad_b) {
        *g_b += f64::from(lane_sum(d));
    }
}

/// `grad_w[k][i] += Σⱼ δ[k][j] x[i][j]` for a layer of few outputs (below [`WIDE`]): each sum
/// along the samples in [`lane_dots`]' lanes, four inputs at a time (four independent sums that
/// share the loads of δ).
#[inline(always)]
fn add_weight_gradients(delta: &[f32], x: &[f32], n: usize, grad_w: &mut [f64]) {
    let inputs = x.len() / n.max(1);
    for (d, g_row) in delta.chunks_exact(n).zip(grad_w.chunks_exact_mut(inputs)) {
        let (quads, rest) = g_row.as_chunks_mut::<4>();
        for (q, g) in quads.iter_mut().enumerate() {
            let row = |r: usize| &x[(4 * q + r) * n..(4 * q + r + 1) * n];
            let sums = lane_dots(d, [row(0), row(1), row(2), row(3)]);
            for (g, s) in g.iter_mut().zip(sums) {
                *g += f64::from(s);
            }
        }
        let done = quads.len() * 4;
        for (r, g) in rest.iter_mut().enumerate() {
            let i = done + r;
            *g += f64::from(lane_dots(d, [&x[i * n..(i + 1) * n]])[0]);
        }
    }
}

/// Outputs from which a layer's weight gradients are a matrix product over its input
/// transposed ([`add_wide_weight_gradients`]) rather than sums along the samples.
const WIDE: usize = 8;

/// [`add_weight_gradients`] for a layer of many outputs, as the matrix product `δ xᵀ`: the
/// input sample-major (rows of [`LANES`]-padded width), then for four outputs at a time and
/// [`LANES`] inputs at a time, `Σⱼ δ[k][j] · xᵀ[j][i..]` with the samples in order, in `f32`
/// into `scratch` and then widened onto `grad_w`.
#[inline(always)]
fn add_wide_weight_gradients(
    delta: &[f32],
    x: &[f32],
    n: usize,
    (transposed, scratch): (&mut Vec<f32>, &mut Vec<f32>),
    grad_w: &mut [f64],
) {
    let inputs = x.len() / n.max(1);
    let outputs = delta.len() / n.max(1);
    let stride = inputs.next_multiple_of(LANES);
    // Every value is written below (the padding too, zeros), and every one of `scratch` by
    // `outer_rows`: no buffer is cleared first.
    transposed.resize(n * stride, 0.0);
    for (i, row) in x.chunks_exact(n).enumerate() {
        for (j, v) in row.iter().enumerate() {
            transposed[j * stride + i] = *v;
        }
    }
    if stride > inputs {
        for row in transposed.chunks_exact_mut(stride) {
            row[inputs..].fill(0.0);
        }
    }
    scratch.resize(outputs * stride, 0.0);
    let delta_row = |k: usize| &delta[k * n..(k + 1) * n];
    let mut rows = scratch.chunks_exact_mut(stride);
    let mut k = 0;
    while k + 4 <= outputs {
        let mut g = || rows.next().expect("a row per output");
        let g = [g(), g(), g(), g()];
        let d = [0, 1, 2, 3].map(|r| delta_row(k + r));
        outer_rows(d, transposed, n, stride, g);
        k += 4;
    }
    for g in rows {
        outer_rows([delta_row(k)], transposed, n, stride, [g]);
        k += 1;
    }
    for (g_row, s_row) in grad_w
        .chunks_exact_mut(inputs)
        .zip(scratch.chunks_exact(stride))
    {
        for (g, s) in g_row.iter_mut().zip(s_row) {
            *g += f64::from(*s);
        }
    }
}

/// `g[r][i] = Σⱼ d[r][j] · xᵀ[j][i]` for `R` rows, [`LANES`] inputs at a time.
#[inline(always)]
fn outer_rows<const R: usize>(
    d: [&[f32]; R],
    transposed: &[f32],
    n: usize,
    stride: usize,
    g: [&mut [f32]; R],
) {
    let mut c = 0;
    while c < stride {
        let mut acc = [[0.0; LANES]; R];
        for (j, row) in transposed.chunks_exact(stride).take(n).enumerate() {
            let xs = array::<LANES>(row, c);
            for r in 0..R {
                let dj = d[r][j];
                for l in 0..LANES {
                    acc[r][l] += dj * xs[l];
                }
            }
        }
        for r in 0..R {
            *array_mut::<LANES>(g[r], c) = acc[r];
        }
        c += LANES;
    }
}

/// `previous[i][j] = Σₖ W[k][i] δ[k][j]`, each sum from +0 with k in order, the weights
/// rounded to `f32`.
#[inline(always)]
fn back_through(weights: &[f64], delta: &[f32], n: usize, previous: &mut [f32]) {
    let inputs = previous.len() / n.max(1);
    let outputs = delta.len() / n.max(1);
    for (i, p_row) in previous.chunks_exact_mut(n).enumerate() {
        let mut c = 0;
        while c + COLUMNS <= n {
            let mut p = [0.0; COLUMNS];
            for k in 0..outputs {
                let w = weights[k * inputs + i] as f32;
                let d = array::<COLUMNS>(delta, k * n + c);
                for j in 0..COLUMNS {
                    p[j] += w * d[j];
                }
            }
            *array_mut::<COLUMNS>(p_row, c) = p;
            c += COLUMNS;
        }
        for (j, p) in p_row.iter_mut().enumerate().skip(c) {
            let mut sum = 0.0;
            for k in 0..outputs {
                sum += weights[k * inputs + i] as f32 * delta[k * n + j];
            }
            *p = sum;
        }
    }
}

/// Lanes of the sums over a batch: element `j` goes to lane `j mod 8`.
const LANES: usize = 8;

/// Σⱼ aⱼ bᵣⱼ for each of the `R` rows `b`, each in eight lanes added pairwise
/// ([`add_lanes`]); the rows' sums are independent (they only share the loads of `a`), each
/// in the same order whatever `R`.
#[inline(always)]
fn lane_dots<const R: usize>(a: &[f32], b: [&[f32]; R]) -> [f32; R] {
    let mut acc = [[0.0; LANES]; R];
    let (a_chunks, a_tail) = a.as_chunks::<LANES>();
    for (q, x) in a_chunks.iter().enumerate() {
        for r in 0..R {
            let y = array::<LANES>(b[r], q * LANES);
            for l in 0..LANES {
                acc[r][l] += x[l] * y[l];
            }
        }
    }
    // The rest padded with zeros, which add nothing (and keep every index fixed, so the
    // accumulators stay in registers).
    if !a_tail.is_empty() {
        let done = a_chunks.len() * LANES;
        let x = padded(a_tail);
        for r in 0..R {
            let y = padded(&b[r][done..]);
            for l in 0..LANES {
                acc[r][l] += x[l] * y[l];
            }
        }
    }
    acc.map(add_lanes)
}

/// Up to [`LANES`] values, then zeros.
#[inline(always)]
fn padded(values: &[f32]) -> [f32; LANES] {
    let mut out = [0.0; LANES];
    let n = values.len().min(LANES);
    out[..n].copy_from_slice(&values[..n]);
    out
}

/// `((l₀ + l₁) + (l₂ + l₃)) + ((l₄ + l₅) + (l₆ + l₇))`.
#[inline(always)]
fn add_lanes(l: [f32; LANES]) -> f32 {
    ((l[0] + l[1]) + (l[2] + l[3])) + ((l[4] + l[5]) + (l[6] + l[7]))
}

/// Σ aⱼ in the lanes of [`lane_dots`].
#[inline(always)]
fn lane_sum(a: &[f32]) -> f32 {
    let mut acc = [0.0; LANES];
    let (chunks, rest) = a.as_chunks::<LANES>();
    for x in chunks {
        for l in 0..LANES {
            acc[l] += x[l];
        }
    }
    if !rest.is_empty() {
        let x = padded(rest);
        for l in 0..LANES {
            acc[l] += x[l];
        }
    }
    add_lanes(acc)
}

/// Kingma and Ba's Adam (β₁ 0.9, β₂ 0.999, ε 1e-8).
#[derive(Clone, Debug, PartialEq)]
pub struct Adam {
    pub learning_rate: f64,
    m: Vec<f64>,
    v: Vec<f64>,
    t: i32,
}

impl Adam {
    pub fn new(parameters: usize, learning_rate: f64) -> Self {
        Self {
            learning_rate,
            m: vec![0.0; parameters],
            v: vec![0.0; parameters],
            t: 0,
        }
    }

    /// One descent step along `grad` (the gradient of the loss to minimise).
    pub fn step(&mut self, params: &mut [f64], grad: &[f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { avx2::adam_step(self, params, grad) };
        }
        self.step_here(params, grad);
    }

    #[inline(always)]
    fn step_here(&mut self, params: &mut [f64], grad: &[f64]) {
        const B1: f64 = 0.9;
        const B2: f64 = 0.999;
        self.t = self.t.saturating_add(1);
        let c1 = 1.0 - B1.powi(self.t);
        let c2 = 1.0 - B2.powi(self.t);
        for (((p, g), m), v) in params
            .iter_mut()
            .zip(grad)
            .zip(&mut self.m)
            .zip(&mut self.v)
        {
            *m = B1 * *m + (1.0 - B1) * g;
            *v = B2 * *v + (1.0 - B2) * g * g;
            *p -= self.learning_rate * (*m / c1) / ((*v / c2).sqrt() + 1e-8);
        }
    }
}

/// Scale `grad` down so its Euclidean norm is at most `max_norm`.
pub fn clip_norm(grad: &mut [f64], max_norm: f64) {
    let norm = grad.iter().map(|g| g * g).sum::<f64>().sqrt();
    if norm > max_norm && norm.is_finite() {
        let s = max_norm / norm;
        grad.iter_mut().for_each(|g| *g *= s);
    } else if !norm.is_finite() {
        grad.iter_mut().for_each(|g| *g = 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seven samples (values of `f32`), and the same unit-major (so the lanes' remainder is
    /// used).
    fn batch_of_seven(inputs: usize) -> (Vec<Vec<f64>>, Vec<f32>) {
        let mut rng = SplitMix64::new(17);
        let samples: Vec<Vec<f64>> = (0..7)
            .map(|_| {
                (0..inputs)
                    .map(|_| f64::from(rng.normal() as f32))
                    .collect()
            })
            .collect();
        let unit_major = (0..inputs)
            .flat_map(|i| samples.iter().map(move |s| s[i] as f32))
            .collect();
        (samples, unit_major)
    }

    #[test]
    fn batch_gradients_match_finite_differences_through_two_hidden_layers() {
        for activation in [Activation::Tanh, Activation::Relu] {
            let mut rng = SplitMix64::new(3);
            // A first layer of nine outputs (a matrix product, one row past the fours), the
            // others of few (sums along the samples).
            let mut net = Mlp::with_activation(&[4, 9, 3, 2], &mut rng, 1.0, activation);
            // Biases off zero too: a sample whose ReLU units are all off would sit on the
            // next layer's kink at exactly 0.
            net.params.iter_mut().for_each(|p| *p += 0.1 * rng.normal());
            let (_, x) = batch_of_seven(4);
            let weights_out: Vec<f32> = (0..14).map(|k| 0.3 * k as f32 - 1.9).collect();
            let loss = |n: &Mlp| {
                let mut tape = Tape::default();
                let y = n.forward_batch(&x, 7, &mut tape);
                y.iter()
                    .zip(&weights_out)
                    .map(|(y, c)| f64::from(*y) * f64::from(*c))
                    .sum::<f64>()
            };
            let mut tape = Tape::default();
            net.forward_batch(&x, 7, &mut tape);
            let mut grad = vec![0.0; net.params.len()];
            net.backward(&mut tape, &weights_out, &mut grad);
            // Steps wide enough for single precision: the loss is good to ~1e-6, so the
            // difference quotient to ~1e-3; a wrong gradient is off by its own size.
            for (i, analytic) in grad.iter().enumerate() {
                let h = 1e-3;
                let mut plus = net.clone();
                plus.params[i] += h;
                let mut minus = net.clone();
                minus.params[i] -= h;
                let numeric = (loss(&plus) - loss(&minus)) / (2.0 * h);
                assert!(
                    (numeric - analytic).abs() < 2e-3 * analytic.abs().max(1.0),
                    "{activation:?} param {i}: {numeric} vs {analytic}"
                );
            }
        }
    }

    #[test]
    fn a_batch_is_its_samples_one_by_one() {
        let mut rng = SplitMix64::new(4);
        let net = Mlp::new(&[6, 9, 3], &mut rng, 1.0);
        let (samples, x) = batch_of_seven(6);
        let mut tape = Tape::default();
        let batch = net.forward_batch(&x, 7, &mut tape).to_vec();
        let mut one = Tape::default();
        let mut summed = vec![0.0; net.params.len()];
        for (j, sample) in samples.iter().enumerate() {
            let y = net.forward(sample, &mut one).to_vec();
            for (k, y) in y.iter().enumerate() {
                // Bit for bit: each output sums its inputs in the same order.
                assert_eq!(y.to_bits(), batch[k * 7 + j].to_bits());
            }
            net.backward(&mut one, &[1.0, -2.0, 0.5], &mut summed);
        }
        let grad_out: Vec<f32> = [1.0, -2.0, 0.5]
            .iter()
            .flat_map(|c| std::iter::repeat_n(*c, 7))
            .collect();
        let mut grad = vec![0.0; net.params.len()];
        net.backward(&mut tape, &grad_out, &mut grad);
        // The lanes sum in another order, in single precision: equal to its rounding.
        for (a, b) in grad.iter().zip(&summed) {
            assert!((a - b).abs() <= 1e-6 * b.abs().max(1.0), "{a} vs {b}");
        }
    }

    #[test]
    fn a_frozen_network_acts_as_the_network_bit_for_bit() {
        for activation in [Activation::Tanh, Activation::Relu] {
            let mut rng = SplitMix64::new(6);
            let net = Mlp::with_activation(&[6, 11, 9, 3], &mut rng, 1.0, activation);
            let frozen = Frozen::new(&net);
            let (samples, _) = batch_of_seven(6);
            let (mut tape, mut scratch) = (Tape::default(), Default::default());
            for sample in &samples {
                let expected: Vec<u32> = net
                    .forward(sample, &mut tape)
                    .iter()
                    .map(|y| y.to_bits())
                    .collect();
                let got: Vec<u32> = frozen
                    .forward(sample, &mut scratch)
                    .iter()
                    .map(|y| y.to_bits())
                    .collect();
                assert_eq!(got, expected, "{activation:?}");
            }
        }
    }

    #[test]
    fn the_layout_is_the_policy_files() {
        use crate::deepracer::action_space::ActionSpace;
        use crate::policy::Policy;
        use crate::policy::observation::ObservationSpec;
        let spec = ObservationSpec::default();
        let mut rng = SplitMix64::new(9);
        let net = Mlp::new(&[spec.len(), 6, 2], &mut rng, 1.0);
        let mut policy = Policy::zeros(spec.clone(), &[6], ActionSpace::default());
        policy.precision = crate::policy::Precision::F32;
        policy.set_parameters(&net.params);
        let x: Vec<f64> = (0..spec.len()).map(|i| 0.1 * i as f64 - 0.3).collect();
        let y = net.forward(&x, &mut Tape::default()).to_vec();
        let action = policy.act(&x);
        let expected = ActionSpace::default();
        let ActionSpace::Continuous {
            speed_mps,
            steering_angle_deg,
        } = expected
        else {
            unreachable!()
        };
        assert_eq!(
            action.steering_angle_deg,
            steering_angle_deg.from_unit(math::tanh(f64::from(y[0])))
        );
        let speed = speed_mps.from_unit(math::tanh(f64::from(y[1])));
        assert_eq!(action.speed_mps, speed);
    }

    #[test]
    fn adam_minimises_a_quadratic() {
        // f(p) = (p0 − 3)² + 10 (p1 + 1)².
        let mut p = vec![0.0, 0.0];
        let mut adam = Adam::new(2, 0.05);
        for _ in 0..2000 {
            let g = [2.0 * (p[0] - 3.0), 20.0 * (p[1] + 1.0)];
            adam.step(&mut p, &g);
        }
        assert!(
            (p[0] - 3.0).abs() < 1e-3 && (p[1] + 1.0).abs() < 1e-3,
            "{p:?}"
        );
        let mut g = vec![3.0, 4.0];
        clip_norm(&mut g, 1.0);
        assert!((g[0] - 0.6).abs() < 1e-12 && (g[1] - 0.8).abs() < 1e-12);
    }
}
