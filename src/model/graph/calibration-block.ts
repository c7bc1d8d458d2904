/**
 * A small graph that costs what the network costs per block: the four Linear layers of one ViT-L encoder block
 * (qkv 1024->3072, proj 1024->1024, fc1 1024->4096 + GELU, fc2 4096->1024) on 196 tokens (a 224 image), random
 * weights, in the same ops the model graphs use: Gemm(transB=1) for fp32, com.microsoft DynamicQuantizeMatMul on
 * int8 [in, out] weights with per-column scales (and FastGelu) for q8. Linear layers are ~95% of the network's
 * FLOPs, so how their time scales with threads is how the network's does. 4.9 GFLOP per pass; 50 MB of fp32 weights, 13 MB int8.
 */
import { quantizeLinearWeight } from '../../checkpoint/quantize-int8.ts';
import { ElemType, OnnxGraphBuilder } from './onnx-builder.ts';

export const CALIBRATION_TOKENS = 196;
const C = 1024;
const LAYERS = [
  { name: 'qkv', outDim: 3 * C, inDim: C },
  { name: 'proj', outDim: C, inDim: C },
  { name: 'fc1', outDim: 4 * C, inDim: C },
  { name: 'fc2', outDim: C, inDim: 4 * C },
] as const;

export interface CalibrationGraph {
  model: Uint8Array;
  /** One external data file, `weights.bin`. */
  externalData: { path: string; data: Uint8Array }[];
  /** The graph input: [CALIBRATION_TOKENS, 1024] float32. */
  inputName: string;
  inputDims: [number, number];
  /** Multiply-adds x 2 of one pass. */
  flops: number;
}

/** Uniform in [-a, a] from a fast xorshift (weight values do not change the time of dense kernels). */
function randomFloats(n: number, a: number, seed: number): Float32Array {
  const out = new Float32Array(n);
  let s = seed >>> 0 || 1;
  for (let i = 0; i < n; i++) {
    s ^= s << 13;
    s ^= s >>> 17;
    s ^= s << 5;
    out[i] = ((s >>> 0) / 4294967296 - 0.5) * 2 * a;
  }
  return out;
}

export function buildCalibrationGraph(dtype: 'fp32' | 'q8'): CalibrationGraph {
  const g = new OnnxGraphBuilder(`calibration_${dtype}`);
  const chunks: Uint8Array[] = [];
  let at = 0;
  const external = (name: string, elem: ElemType, dims: number[], view: ArrayBufferView): string => {
    const bytes = new Uint8Array(view.buffer, view.byteOffset, view.byteLength);
    const value = g.externalInitializer(name, elem, dims, {
      location: 'weights.bin',
      offset: at,
      length: bytes.length,
    });
    chunks.push(bytes);
    at += bytes.length;
    return value;
  };
  const x = g.input('x', ElemType.FLOAT, [CALIBRATION_TOKENS, C]);
  const linear = (input: string, layer: (typeof LAYERS)[number], seed: number): string => {
    const { name, outDim, inDim } = layer;
    const w = randomFloats(outDim * inDim, 0.03, seed);
    const bias = external(`${name}.bias`, ElemType.FLOAT, [outDim], randomFloats(outDim, 0.01, seed + 1));
    if (dtype === 'fp32')
      return g.node('Gemm', [input, external(`${name}.weight`, ElemType.FLOAT, [outDim, inDim], w), bias], {
        transB: 1,
      });
    const q = quantizeLinearWeight(w, outDim, inDim);
    const wq = external(`${name}.weight`, ElemType.INT8, [inDim, outDim], q.values);
    const scale = external(`${name}.weight_scale`, ElemType.FLOAT, [outDim], q.scales);
    return g.node('DynamicQuantizeMatMul', [input, wq, scale, '', bias], {}, 'com.microsoft');
  };
  const [qkv, proj, fc1, fc2] = LAYERS;
  g.output(linear(x, qkv, 11), 'qkv', ElemType.FLOAT, [CALIBRATION_TOKENS, qkv.outDim]);
  g.output(linear(x, proj, 21), 'proj', ElemType.FLOAT, [CALIBRATION_TOKENS, C]);
  // The GELU the model graphs use with such weights (layers.ts mlp): exact for fp32, FastGelu after an int8 fc1.
  const fc1Out = linear(x, fc1, 31);
  const hidden =
    dtype === 'fp32'
      ? g.node('Gelu', [fc1Out], { approximate: 'none' })
      : g.node('FastGelu', [fc1Out], {}, 'com.microsoft');
  g.output(linear(hidden, fc2, 41), 'mlp', ElemType.FLOAT, [CALIBRATION_TOKENS, C]);
  const data = new Uint8Array(at);
  let o = 0;
  for (const c of chunks) {
    data.set(c, o);
    o += c.length;
  }
  return {
    model: g.toModelBytes(),
    externalData: [{ path: 'weights.bin', data }],
    inputName: 'x',
    inputDims: [CALIBRATION_TOKENS, C],
    flops: LAYERS.reduce((a, l) => a + 2 * CALIBRATION_TOKENS * l.inDim * l.outDim, 0),
  };
}
