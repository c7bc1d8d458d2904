/**
 * Transformer building blocks on 2-D token activations [N, C], taking every weight as stored in the
 * checkpoint (no Transpose/Reshape of initializers): Linear = Gemm(transB=1), LayerNormalization-17,
 * exact GELU (Gelu-20), MatMul+Softmax attention with 2D RoPE on q and k.
 *
 * dtype-parametric: activations are in `computeType`; a stored weight of another dtype gets one Cast
 * (ORT folds it at load). Graph inputs and outputs stay float32 (cast at the boundary).
 *
 * float16 numerics (ort-performance.md §5; the reference's AMP eval is the model): LayerNormalization keeps its
 * statistics in f32 inside both GPU EPs, and Softmax in f16 is accurate enough, so neither is wrapped in Casts.
 * Attention scores: q is multiplied by the scale (1/8 for head_dim 64, exact in f16) *before* q·kᵀ, so the
 * f16 MatMul accumulates values 8x smaller (no overflow of the unscaled dot product). The residual stream stays
 * f16, as under torch autocast. The pose head runs in float32 (`float32Region`), as the reference does with
 * autocast disabled for it; decoder.ts also applies dec_norm there, on the f16 stream cast up.
 */
import type { Checkpoint } from '../checkpoint.ts';
import type { WeightDtype } from '../../checkpoint/dtypes.ts';
import { type Dim, ElemType, OnnxGraphBuilder, float } from './onnx-builder.ts';
import type { WeightLayout } from './initializers.ts';
import { q8ScaleKey } from '../../checkpoint/convert-q8.ts';

export type ComputeType = 'float32' | 'float16';

/**
 * 'plain': MatMul + Softmax + MatMul (portable: correct on every backend, SwiftShader WebGPU included).
 * 'mha': com.microsoft MultiHeadAttention on [1, N, C] (fewer nodes; flash attention on the native WebGPU EP,
 * which is wrong on adapters with subgroups < 8, ort-performance.md §1.3). RoPE is the same in both.
 */
export type AttentionKind = 'plain' | 'mha';

/**
 * How int8 (q8) weights enter DynamicQuantizeMatMul, whose activations are uint8.
 * 'signed': as stored (MLAS's u8·s8 kernel). Exact in onnxruntime-web WASM (it widens to int16 before multiplying)
 * and on CPUs with int8 dot products (x86 VNNI, ARM), but on x86 without VNNI (AVX2, AVX-512F) ORT's u8·s8 kernel
 * sums pairs of products in saturating int16 (vpmaddubsw), which wrecked the poses (59° on the golden model, AMD
 * EPYC Zen 1). 'unsigned': each weight + 128 as uint8 with zero point 128 (u8·u8 kernel, exact everywhere); the
 * shift is constant-folded by ORT at load, so it costs load time and a transient copy, not inference time.
 */
export type Int8WeightForm = 'signed' | 'unsigned';

const STORED_ELEM: Record<WeightDtype, ElemType> = {
  F32: ElemType.FLOAT,
  F16: ElemType.FLOAT16,
  BF16: ElemType.BFLOAT16,
  I8: ElemType.INT8,
};
const COMPUTE_ELEM: Record<ComputeType, ElemType> = { float32: ElemType.FLOAT, float16: ElemType.FLOAT16 };

const LN_EPS = 1e-6;
/** Zero point of 'unsigned' int8 weights: int8 w is uint8 w + 128. */
const UNSIGNED_ZERO_POINT = 128;

/** RoPE tables of one token grid, as graph values: cos [N, head_dim] and signed sin [N, head_dim]. */
export interface RopeValues {
  cos: string;
  sin: string;
}

export class NetBuilder {
  readonly g: OnnxGraphBuilder;
  /** Element type of the activations being built: the compute type, or FLOAT inside `float32Region`. */
  private elemNow: ElemType;
  private readonly weightValues = new Map<string, string>();
  private readonly usedKeys: string[] = [];

  constructor(
    name: string,
    private readonly checkpoint: Checkpoint,
    private readonly layout: (keys: readonly string[]) => WeightLayout,
    readonly computeType: ComputeType,
    readonly attention: AttentionKind = 'plain',
    readonly int8Weights: Int8WeightForm = 'unsigned',
  ) {
    this.g = new OnnxGraphBuilder(name);
    this.elemNow = COMPUTE_ELEM[computeType];
  }

  /** Element type of the activations at this point of the build. */
  get elem(): ElemType {
    return this.elemNow;
  }

  /**
   * Builds `fn` with float32 activations and weights whatever the compute type (the pose head). `toFloat32`
   * casts a value of the compute type into the region; values returned by `fn` are float32.
   */
  float32Region<T>(fn: (toFloat32: (v: string) => string) => T): T {
    const saved = this.elemNow;
    this.elemNow = ElemType.FLOAT;
    try {
      return fn((v) => (saved === ElemType.FLOAT ? v : this.g.node('Cast', [v], { to: ElemType.FLOAT })));
    } finally {
      this.elemNow = saved;
    }
  }

  /** Value name of a checkpoint tensor in the current element type (external initializer, plus a Cast if needed). */
  w(key: string): string {
    const cacheKey = `${this.elemNow}:${key}`;
    const hit = this.weightValues.get(cacheKey);
    if (hit) return hit;
    const tensor = this.checkpoint.tensors.get(key);
    if (!tensor) throw new Error(`graph needs tensor ${key}, not in the checkpoint`);
    // The initializer is created in finish(), once the layout of all used keys is known.
    if (!this.usedKeys.includes(key)) this.usedKeys.push(key);
    const stored = STORED_ELEM[tensor.dtype];
    // int8 weights are operands of DynamicQuantizeMatMul as they are.
    const value =
      stored === this.elemNow || stored === ElemType.INT8
        ? key
        : this.g.scope(key, () => this.g.node('Cast', [key], { to: this.elemNow }));
    this.weightValues.set(cacheKey, value);
    return value;
  }

  /** A float scalar/vector constant in the current element type. */
  constant(values: readonly number[], dims: readonly number[] = [values.length]): string {
    return this.elemNow === ElemType.FLOAT16 ? this.g.float16s(values, dims) : this.g.float32s(values, dims);
  }

  /** A float32 graph input, cast to the compute type. */
  input(name: string, shape: readonly Dim[]): string {
    const v = this.g.input(name, ElemType.FLOAT, shape);
    return this.elem === ElemType.FLOAT ? v : this.g.scope(name, () => this.g.node('Cast', [v], { to: this.elem }));
  }

  /** A float32 value (computed in-graph) in the current element type. */
  fromFloat32(v: string): string {
    return this.elem === ElemType.FLOAT ? v : this.g.node('Cast', [v], { to: this.elem });
  }

  /** Declares a float32 graph output. */
  output(value: string, name: string, shape: readonly Dim[]): void {
    const v =
      this.elem === ElemType.FLOAT
        ? value
        : this.g.scope(name, () => this.g.node('Cast', [value], { to: ElemType.FLOAT }));
    this.g.output(v, name, ElemType.FLOAT, shape);
  }

  scope<T>(name: string, fn: () => T): T {
    return this.g.scope(name, fn);
  }

  /** Adds the external initializers for every weight used, and returns the model bytes and its layout. */
  finish(): { model: Uint8Array; layout: WeightLayout; keys: string[] } {
    const layout = this.layout(this.usedKeys);
    for (const key of this.usedKeys) {
      const t = this.checkpoint.tensors.get(key)!;
      this.g.externalInitializer(key, STORED_ELEM[t.dtype], t.shape, layout.locate(key));
    }
    return { model: this.g.toModelBytes(), layout, keys: [...this.usedKeys] };
  }

  // ---- layers --------------------------------------------------------------------------------------

  /**
   * nn.Linear on [N, in]: Gemm(x, W[out,in], b, transB=1). With an int8 weight (q8 file: [in, out] + per-column
   * scale): com.microsoft DynamicQuantizeMatMul, which quantizes x to uint8 per tensor at run time and computes
   * in integers, float32 in and out (the fastest int8 form in onnxruntime-web WASM, `reloc3r bench int8-matmul`).
   */
  linear(x: string, name: string): string {
    const key = `${name}.weight`;
    if (this.checkpoint.tensors.get(key)?.dtype === 'I8') {
      if (this.elemNow !== ElemType.FLOAT) throw new Error('int8 weights need float32 compute');
      return this.scope(name, () => {
        const [weight, zeroPoint] =
          this.int8Weights === 'signed'
            ? [this.w(key), '']
            : [this.unsignedInt8Weight(key), this.g.uint8s([UNSIGNED_ZERO_POINT], [])];
        return this.g.node(
          'DynamicQuantizeMatMul',
          [x, weight, this.w(q8ScaleKey(key)), zeroPoint, this.w(`${name}.bias`)],
          {},
          'com.microsoft',
        );
      });
    }
    return this.scope(name, () => this.g.node('Gemm', [x, this.w(key), this.w(`${name}.bias`)], { transB: 1 }));
  }

  /**
   * The int8 weight `key` as uint8 (value + 128), from nodes on the initializer that ORT folds at load; one folded
   * copy per weight, however many layers use it (both decoder views share their blocks).
   */
  private unsignedInt8Weight(key: string): string {
    const cacheKey = `${key}:uint8`;
    const hit = this.weightValues.get(cacheKey);
    if (hit) return hit;
    const g = this.g;
    const wide = g.node('Cast', [this.w(key)], { to: ElemType.INT32 });
    const shifted = g.node('Add', [wide, g.int32s([UNSIGNED_ZERO_POINT], [])]);
    const value = g.node('Cast', [shifted], { to: ElemType.UINT8 });
    this.weightValues.set(cacheKey, value);
    return value;
  }

  /**
   * A 1x1 Conv of stored weight [out, in, 1, 1] applied to tokens [N, in] as Gemm(transB=1) on the weight viewed
   * as [out, in] (a Reshape of an initializer, folded by ORT at load): MLAS prepacks a Gemm weight but not a Conv
   * weight, and the channels-first Transpose disappears.
   */
  conv1x1AsLinear(x: string, name: string, outDim: number): string {
    const key = `${name}.weight`;
    const cacheKey = `${this.elemNow}:${key}:as2d`; // one folded copy per weight, whichever view uses it
    let w = this.weightValues.get(cacheKey);
    if (!w) {
      w = this.g.node('Reshape', [this.w(key), this.g.int64s([outDim, -1])]);
      this.weightValues.set(cacheKey, w);
    }
    return this.g.node('Gemm', [x, w, this.w(`${name}.bias`)], { transB: 1 });
  }

  layerNorm(x: string, name: string): string {
    return this.scope(name, () =>
      this.g.node('LayerNormalization', [x, this.w(`${name}.weight`), this.w(`${name}.bias`)], {
        axis: -1,
        epsilon: float(LN_EPS),
      }),
    );
  }

  add(a: string, b: string): string {
    return this.g.node('Add', [a, b]);
  }

  /**
   * fc1 -> GELU -> fc2. Exact GELU (Gelu-20, erf), except after an int8 fc1 (q8 files): com.microsoft FastGelu
   * (tanh form), ~1.6x cheaper on CPU/WASM, whose deviation is far inside what int8 already costs
   * (results/int8-speed-2026-12-16.md).
   */
  mlp(x: string, name: string): string {
    return this.scope(name, () => {
      const fc1 = this.linear(x, `${name}.fc1`);
      const h = this.isInt8(`${name}.fc1`)
        ? this.g.node('FastGelu', [fc1], {}, 'com.microsoft')
        : this.g.node('Gelu', [fc1], { approximate: 'none' });
      return this.linear(h, `${name}.fc2`);
    });
  }

  private isInt8(linearName: string): boolean {
    return this.checkpoint.tensors.get(`${linearName}.weight`)?.dtype === 'I8';
  }

  /**
   * 2D RoPE on x [A, N, head_dim] (3-D; croco RoPE2D): out = x·cos + swap(x)·sinSigned, where swap exchanges the
   * two quarters inside each half (rotate-half pairing) and sinSigned carries the minus of the first quarter.
   * The tables are computed in TS from the token grid (rope.ts). The swap gathers whole quarters of the view
   * [A, N, half, quarter, head_dim/4] (blocks of head_dim/4 values): 2-4x cheaper on CPU/WASM than gathering the
   * head_dim values one by one, and the same values.
   */
  rope(x: string, r: RopeValues, headDim: number): string {
    const g = this.g;
    const quarters = g.node('Reshape', [x, g.int64s([0, 0, 2, 2, headDim / 4])]);
    const swappedQuarters = g.node('Gather', [quarters, g.int64s([1, 0])], { axis: -2 });
    const swapped = g.node('Reshape', [swappedQuarters, g.int64s([0, 0, headDim])]);
    return this.add(g.node('Mul', [x, r.cos]), g.node('Mul', [swapped, r.sin]));
  }

  /**
   * softmax(q·kᵀ·scale)·v on [.., heads, Nq, d] and [.., heads, Nk, d]. `onProbabilities` receives the softmax
   * output [.., heads, Nq, Nk] (what the cross-attention probe exports).
   */
  private attentionCore(
    q: string,
    k: string,
    v: string,
    headDim: number,
    onProbabilities?: (probabilities: string) => void,
  ): string {
    const kt = this.g.node('Transpose', [k], { perm: [0, 2, 1] });
    const scale = this.constant([1 / Math.sqrt(headDim)], []);
    // float16: scale q first, so the f16 MatMul never holds the unscaled q·k (8x larger at head_dim 64).
    // float32 keeps the reference's order (scores · scale), which the parity tests pin.
    const scores =
      this.elemNow === ElemType.FLOAT16
        ? this.g.node('MatMul', [this.g.node('Mul', [q, scale]), kt])
        : this.g.node('Mul', [this.g.node('MatMul', [q, kt]), scale]);
    const probabilities = this.g.node('Softmax', [scores], { axis: -1 });
    onProbabilities?.(probabilities);
    return this.g.node('MatMul', [probabilities, v]);
  }

  /** [N, heads·d] -> [heads, N, d] */
  private splitHeads(x: string, heads: number, headDim: number): string {
    const r = this.g.node('Reshape', [x, this.g.int64s([-1, heads, headDim])]);
    return this.g.node('Transpose', [r], { perm: [1, 0, 2] });
  }

  /** [heads, N, d] -> [N, heads·d] */
  private mergeHeads(x: string, heads: number, headDim: number): string {
    const t = this.g.node('Transpose', [x], { perm: [1, 0, 2] });
    return this.g.node('Reshape', [t, this.g.int64s([-1, heads * headDim])]);
  }

  /** [N, heads·d] -> [N, heads, d] with RoPE (tables [N, d] viewed as [N, 1, d]) -> [1, N, heads·d], for MHA. */
  private ropeTokenMajor(x: string, heads: number, headDim: number, r: RopeValues): string {
    const g = this.g;
    const view = (t: string) => g.node('Reshape', [t, g.int64s([-1, 1, headDim])]);
    const h = g.node('Reshape', [x, g.int64s([-1, heads, headDim])]);
    const rotated = this.rope(h, { cos: view(r.cos), sin: view(r.sin) }, headDim);
    return g.node('Reshape', [rotated, g.int64s([1, -1, heads * headDim])]);
  }

  /** MultiHeadAttention on q, k (both already rotated) and v, each [1, N, heads·d]; returns [N, heads·d]. */
  private mha(q: string, k: string, v: string, heads: number, headDim: number): string {
    const o = this.g.node(
      'MultiHeadAttention',
      [q, k, v],
      { num_heads: heads, scale: float(1 / Math.sqrt(headDim)) },
      'com.microsoft',
    );
    return this.g.node('Reshape', [o, this.g.int64s([-1, heads * headDim])]);
  }

  /** croco Attention: qkv Linear, RoPE on q and k, attention, proj. */
  selfAttention(x: string, name: string, heads: number, headDim: number, rope: RopeValues): string {
    return this.scope(name, () => {
      const qkv = this.linear(x, `${name}.qkv`); // [N, 3·C], rows [q | k | v], heads contiguous
      if (this.attention === 'mha') {
        const [q, k, v] = this.g.nodeN('Split', [qkv], 3, { axis: 1, num_outputs: 3 }); // [N, C] each
        const v3 = this.g.node('Reshape', [v, this.g.int64s([1, -1, heads * headDim])]);
        const o = this.mha(
          this.ropeTokenMajor(q, heads, headDim, rope),
          this.ropeTokenMajor(k, heads, headDim, rope),
          v3,
          heads,
          headDim,
        );
        return this.linear(o, `${name}.proj`);
      }
      const r = this.g.node('Reshape', [qkv, this.g.int64s([-1, 3 * heads, headDim])]);
      const t = this.g.node('Transpose', [r], { perm: [1, 0, 2] }); // [3·heads, N, d]
      const [q, k, v] = this.g.nodeN('Split', [t], 3, { axis: 0, num_outputs: 3 });
      const o = this.attentionCore(this.rope(q, rope, headDim), this.rope(k, rope, headDim), v, headDim);
      return this.linear(this.mergeHeads(o, heads, headDim), `${name}.proj`);
    });
  }

  /**
   * croco CrossAttention: q from x (own positions), k and v from the memory y (its positions).
   * `onProbabilities` (plain attention only: MultiHeadAttention never materialises them) receives the
   * probabilities [heads, Nx, Ny].
   */
  crossAttention(
    x: string,
    y: string,
    name: string,
    heads: number,
    headDim: number,
    ropeX: RopeValues,
    ropeY: RopeValues,
    onProbabilities?: (probabilities: string) => void,
  ): string {
    return this.scope(name, () => {
      if (onProbabilities && this.attention === 'mha') {
        throw new Error('cross-attention probabilities need plain attention (MultiHeadAttention hides them)');
      }
      const qLin = this.linear(x, `${name}.projq`);
      const kLin = this.linear(y, `${name}.projk`);
      const vLin = this.linear(y, `${name}.projv`);
      if (this.attention === 'mha') {
        const v3 = this.g.node('Reshape', [vLin, this.g.int64s([1, -1, heads * headDim])]);
        const o = this.mha(
          this.ropeTokenMajor(qLin, heads, headDim, ropeX),
          this.ropeTokenMajor(kLin, heads, headDim, ropeY),
          v3,
          heads,
          headDim,
        );
        return this.linear(o, `${name}.proj`);
      }
      const q = this.rope(this.splitHeads(qLin, heads, headDim), ropeX, headDim);
      const k = this.rope(this.splitHeads(kLin, heads, headDim), ropeY, headDim);
      const v = this.splitHeads(vLin, heads, headDim);
      const o = this.attentionCore(q, k, v, headDim, onProbabilities);
      return this.linear(this.mergeHeads(o, heads, headDim), `${name}.proj`);
    });
  }
}
