import { describe, expect, it } from 'vitest';
import { buildCalibrationGraph, CALIBRATION_TOKENS } from '../../../src/model/graph/calibration-block.ts';
import { createOrtWebRuntime } from '../../../src/model/runtime/ort-web.ts';

const runtime = createOrtWebRuntime({ numThreads: 1 });
const input = new Float32Array(CALIBRATION_TOKENS * 1024).map((_, i) => Math.sin(i * 0.37));

async function run(dtype: 'fp32' | 'q8') {
  const g = buildCalibrationGraph(dtype);
  const session = await runtime.createSession(g.model, g.externalData, { backend: 'wasm' });
  const out = await session.run({ [g.inputName]: runtime.float32(input, g.inputDims) });
  await session.release();
  return { g, out: Object.fromEntries(Object.entries(out).map(([k, v]) => [k, v.data as Float32Array])) };
}

const runs = new Map<string, ReturnType<typeof run>>();
const once = (dtype: 'fp32' | 'q8') => runs.get(dtype) ?? runs.set(dtype, run(dtype)).get(dtype)!;

describe('calibration block (a ViT-L block of Linear layers at 196 tokens)', () => {
  it('fp32 computes x·Wᵀ + b with the weights it lays out, and counts its FLOPs', async () => {
    const { g, out } = await once('fp32');
    expect(g.flops).toBe(2 * 196 * 1024 * (3072 + 1024 + 4096 + 4096));
    expect(out.qkv).toHaveLength(196 * 3072);
    expect(out.mlp).toHaveLength(196 * 1024);
    // qkv is the first layer: bias [3072] then weight [3072, 1024] at the start of weights.bin
    const data = g.externalData[0].data;
    const f32 = new Float32Array(data.buffer, data.byteOffset, 3072 + 3072 * 1024);
    const bias = f32.subarray(0, 3072);
    const weight = f32.subarray(3072);
    for (const [row, col] of [
      [0, 0],
      [17, 2000],
      [195, 3071],
    ]) {
      let sum = bias[col];
      for (let i = 0; i < 1024; i++) sum += input[row * 1024 + i] * weight[col * 1024 + i];
      expect(out.qkv[row * 3072 + col]).toBeCloseTo(sum, 4);
    }
  });

  it('int8 (DynamicQuantizeMatMul) gives the same outputs to within quantization error', async () => {
    const [a, b] = [(await once('fp32')).out, (await once('q8')).out];
    for (const name of ['qkv', 'proj', 'mlp']) {
      let err = 0;
      let ref = 0;
      for (let i = 0; i < a[name].length; i++) {
        err = Math.max(err, Math.abs(a[name][i] - b[name][i]));
        ref = Math.max(ref, Math.abs(a[name][i]));
      }
      expect(ref).toBeGreaterThan(0);
      expect(err / ref).toBeLessThan(0.05);
      expect(err / ref).toBeGreaterThan(0); // really quantized
    }
  });
});
