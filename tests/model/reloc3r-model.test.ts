/**
 * Reloc3rModel on onnxruntime-node (CPU EP): parity with every golden reloc3r-small case, and the model's
 * behaviours (encode once / decode many, F16 and BF16 checkpoints, tensor order, layouts, input checks).
 */
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import type { Reloc3rConfig } from '../../src/model/config.ts';
import { Reloc3rModel } from '../../src/model/reloc3r-model.ts';
import { ortNodeRuntime } from '../../src/model/runtime/ort-node.ts';
import { parseSafetensorsHeader } from '../../src/checkpoint/safetensors.ts';
import {
  GOLDEN_CASES,
  type GoldenCase,
  PARITY_TOLERANCE,
  loadGoldenCase,
  maxAbsDiff,
  measureParity,
} from '../support/reloc3r-golden.ts';
import {
  rawSafetensorsHeader,
  bytesOf,
  f32View,
  fromBf16,
  fromF16,
  readSafetensorsEntries,
  toBf16,
  toF16,
  writeSafetensors,
} from '../support/safetensors-writer.ts';
import { buildModel, goldenCaseFolders, readGolden, smallModelFiles } from '../support/small-model.ts';

let config: Reloc3rConfig;
let bytes: Uint8Array;
let model: Reloc3rModel;
let mhaModel: Reloc3rModel;
const cases = new Map<string, GoldenCase>();

beforeAll(async () => {
  ({ config, bytes } = await smallModelFiles());
  model = await buildModel(ortNodeRuntime, bytes, config);
  mhaModel = await buildModel(ortNodeRuntime, bytes, config, { attention: 'mha' });
  for (const spec of GOLDEN_CASES) cases.set(spec.name, await loadGoldenCase(spec, readGolden));
});
afterAll(() => Promise.all([model?.dispose(), mhaModel?.dispose()]));

describe('Reloc3rModel parity (onnxruntime-node, CPU)', () => {
  it('covers every case-* folder of golden/reloc3r-small', async () => {
    expect(GOLDEN_CASES.map((c) => c.name).sort()).toEqual(await goldenCaseFolders());
  });

  it.each(GOLDEN_CASES.map((c) => c.name))('%s: raw rot9/t and both poses within 1e-5', async (name) => {
    const err = await measureParity(model, cases.get(name)!);
    console.info(`[parity onnxruntime-node cpu] ${name}: ${JSON.stringify(err)}`);
    expect(err.rot9).toBeLessThanOrEqual(PARITY_TOLERANCE.rot9);
    expect(err.t).toBeLessThanOrEqual(PARITY_TOLERANCE.t);
    expect(err.pose).toBeLessThanOrEqual(PARITY_TOLERANCE.pose);
    expect(err.encOut).toBeLessThanOrEqual(PARITY_TOLERANCE.encOut);
    expect(err.decOut).toBeLessThanOrEqual(PARITY_TOLERANCE.decOut);
  });

  it.each(GOLDEN_CASES.map((c) => c.name))(
    '%s, MultiHeadAttention graph: raw rot9/t and both poses within 1e-5',
    async (name) => {
      const err = await measureParity(mhaModel, cases.get(name)!);
      console.info(`[parity onnxruntime-node cpu, mha] ${name}: ${JSON.stringify(err)}`);
      for (const k of ['rot9', 't', 'pose', 'encOut', 'decOut'] as const)
        expect(err[k]).toBeLessThanOrEqual(PARITY_TOLERANCE[k]);
    },
  );

  it('reports what it runs', () => {
    expect(model.info).toMatchObject({
      runtime: 'onnxruntime-node',
      backend: 'cpu',
      computeType: 'float32',
      attention: 'plain',
      weightDtypes: ['F32'],
      layout: 'ranges',
    });
    expect(mhaModel.info.attention).toBe('mha');
  });
});

describe('Reloc3rModel behaviour', () => {
  it('reuses encoded tokens across decodes; swapping the inputs swaps the heads', async () => {
    const c = cases.get('case-224-vs-512x384')!;
    const [i1, i2] = c.images;
    const e1 = await model.encode(i1.data, i1.height, i1.width);
    const e2 = await model.encode(i2.data, i2.height, i2.width);
    expect([e1.rows, e1.cols, e1.numTokens, e2.rows, e2.cols, e2.numTokens]).toEqual([14, 14, 196, 24, 32, 768]);
    expect(e1.tokens.dims).toEqual([1, 196, config.decEmbedDim]);
    const a = await model.decode(e1, e2);
    const again = await model.decode(e1, e2);
    expect(Array.from(again.view2.rot9)).toEqual(Array.from(a.view2.rot9));
    const swapped = await model.decode(e2, e1);
    expect(maxAbsDiff(swapped.view1.rot9, a.view2.rot9)).toBeLessThanOrEqual(1e-6);
    expect(maxAbsDiff(swapped.view2.t, a.view1.t)).toBeLessThanOrEqual(1e-6);
    expect(maxAbsDiff(a.view2.rot9, c.rot9[1])).toBeLessThanOrEqual(1e-5);
  });

  it('runs concurrent calls one at a time with correct results', async () => {
    const c = cases.get('case-512x384-vs-512x288')!;
    const [i1, i2] = c.images;
    const [e1, e2] = await Promise.all([
      model.encode(i1.data, i1.height, i1.width),
      model.encode(i2.data, i2.height, i2.width),
    ]);
    const [p, q] = await Promise.all([model.decode(e1, e2), model.decode(e2, e1)]);
    expect(maxAbsDiff(p.view2.rot9, c.rot9[1])).toBeLessThanOrEqual(1e-5);
    expect(maxAbsDiff(q.view1.rot9, c.rot9[1])).toBeLessThanOrEqual(1e-5);
  });

  it('rejects images whose size is not a multiple of the patch size or does not match the data', async () => {
    expect(() => model.encode(new Float32Array(3 * 200 * 224), 200, 224)).toThrow(
      /not a positive multiple of the patch size 16/,
    );
    expect(() => model.encode(new Float32Array(10), 224, 224)).toThrow(/expected 3\*224\*224/);
  });

  it('rejects tokens from a model of another width', async () => {
    const c = cases.get('case-224')!;
    const e = await model.encode(c.images[0].data, 224, 224);
    const foreign = { ...e, tokens: ortNodeRuntime.float32(new Float32Array(196 * 8), [1, 196, 8]) };
    expect(() => model.decode(e, foreign)).toThrow(/do not fit this model/);
  });

  it("gives the same outputs with the 'whole-file' layout and with the tensors stored in reverse order", async () => {
    const c = cases.get('case-224')!;
    const reversed = writeSafetensors(readSafetensorsEntries(bytes).reverse());
    for (const [file, layout] of [
      [bytes, 'whole-file'],
      [reversed, 'ranges'],
      [reversed, 'whole-file'],
    ] as const) {
      const m = await buildModel(ortNodeRuntime, file, config, { layout });
      const err = await measureParity(m, c);
      expect(err.rot9).toBeLessThanOrEqual(1e-5);
      expect(err.t).toBeLessThanOrEqual(1e-5);
      await m.dispose();
    }
  });

  it('loads from a byte source, reading each byte of the file at most once and no header bytes', async () => {
    const reads: [number, number][] = [];
    const reader = {
      size: bytes.byteLength,
      read: async (offset: number, length: number) => {
        reads.push([offset, length]);
        return bytes.slice(offset, offset + length);
      },
    };
    const m = await Reloc3rModel.create({
      runtime: ortNodeRuntime,
      config,
      index: parseSafetensorsHeader(bytes, bytes.byteLength),
      weights: reader,
      debugOutputs: true,
    });
    const err = await measureParity(m, cases.get('case-512x384-vs-512x288')!);
    expect(err.rot9).toBeLessThanOrEqual(1e-5);
    expect(err.t).toBeLessThanOrEqual(1e-5);
    const index = parseSafetensorsHeader(bytes, bytes.byteLength);
    const { dataStart } = rawSafetensorsHeader(bytes);
    const total = reads.reduce((a, [, n]) => a + n, 0);
    expect(total).toBe(bytes.byteLength - dataStart); // golden tensors are contiguous: every data byte once
    expect(Math.min(...reads.map(([o]) => o))).toBe(dataStart);
    await m.dispose();
    const short = {
      size: bytes.byteLength,
      read: async (offset: number, length: number) => bytes.slice(offset, offset + length - 1),
    };
    await expect(Reloc3rModel.create({ runtime: ortNodeRuntime, config, index, weights: short })).rejects.toThrow(
      /read \d+ of \d+ bytes/,
    );
  });

  it('splits the encoder into two sessions: golden parity on every case, each file byte read once', async () => {
    const reads: [number, number][] = [];
    const reader = {
      size: bytes.byteLength,
      read: async (offset: number, length: number) => {
        reads.push([offset, length]);
        return bytes.slice(offset, offset + length);
      },
    };
    const index = parseSafetensorsHeader(bytes, bytes.byteLength);
    const m = await Reloc3rModel.create({
      runtime: ortNodeRuntime,
      config,
      index,
      weights: reader,
      encoderParts: 2,
      debugOutputs: true,
    });
    expect(m.info.encoder.sessions).toBe(2);
    expect(model.info.encoder.sessions).toBe(1);
    expect(m.info.encoder.externalParts).toBeGreaterThan(model.info.encoder.externalParts);
    const { dataStart } = rawSafetensorsHeader(bytes);
    expect(reads.reduce((a, [, n]) => a + n, 0)).toBe(bytes.byteLength - dataStart);
    for (const spec of GOLDEN_CASES) {
      const err = await measureParity(m, cases.get(spec.name)!);
      for (const k of ['rot9', 't', 'pose', 'encOut', 'decOut'] as const)
        expect(err[k], `${spec.name} ${k}`).toBeLessThanOrEqual(PARITY_TOLERANCE[k]);
    }
    await m.dispose();
    for (const parts of [0, 3, 1.5]) {
      await expect(
        Reloc3rModel.create({ runtime: ortNodeRuntime, config, index, weights: bytes, encoderParts: parts }),
      ).rejects.toThrow(/encoderParts must be an integer from 1 to the encoder depth 2/);
    }
  });

  it.each([
    ['F16', toF16, fromF16],
    ['BF16', toBf16, fromBf16],
  ] as const)(
    'loads a %s checkpoint, computing in float32 exactly as on its upcast values',
    async (dtype, down, up) => {
      const entries = readSafetensorsEntries(bytes);
      const half = entries.map((e) => ({ ...e, dtype, bytes: bytesOf(down(f32View(e.bytes))) }));
      const upcast = entries.map((e) => ({ ...e, bytes: bytesOf(up(down(f32View(e.bytes)))) }));
      const mHalf = await buildModel(ortNodeRuntime, writeSafetensors(half), config);
      const mUp = await buildModel(ortNodeRuntime, writeSafetensors(upcast), config);
      expect(mHalf.info.weightDtypes).toEqual([dtype]);
      expect(mHalf.info.computeType).toBe('float32');
      const c = cases.get('case-224')!;
      const run = async (m: Reloc3rModel) => {
        const [i1, i2] = c.images;
        return m.decode(await m.encode(i1.data, i1.height, i1.width), await m.encode(i2.data, i2.height, i2.width));
      };
      const [a, b] = [await run(mHalf), await run(mUp)];
      expect(maxAbsDiff(a.view2.rot9, b.view2.rot9)).toBeLessThanOrEqual(1e-6);
      expect(maxAbsDiff(a.view1.t, b.view1.t)).toBeLessThanOrEqual(1e-6);
      // Rounded weights still give nearly the reference pose (a sanity bound, not parity).
      const drift = maxAbsDiff(a.view2.rot9, c.rot9[1]);
      console.info(`[${dtype} weights] max |rot9 - golden| = ${drift}`);
      expect(drift).toBeLessThan(0.05);
      await Promise.all([mHalf.dispose(), mUp.dispose()]);
    },
  );

  it('computes in float16 when asked (weights cast in-graph; for WebGPU with shader-f16), close to the fp32 reference', async () => {
    const m = await buildModel(ortNodeRuntime, bytes, config, { computeType: 'float16', debugOutputs: false });
    expect(m.info.computeType).toBe('float16');
    const c = cases.get('case-224')!;
    const [i1, i2] = c.images;
    const out = await m.decode(
      await m.encode(i1.data, i1.height, i1.width),
      await m.encode(i2.data, i2.height, i2.width),
    );
    const err = Math.max(
      maxAbsDiff(out.view1.rot9, c.rot9[0]),
      maxAbsDiff(out.view2.rot9, c.rot9[1]),
      maxAbsDiff(out.view2.t, c.t[1]),
    );
    console.info(`[fp16 compute, onnxruntime-node cpu] case-224 max |Δ| raw = ${err}`);
    expect(err).toBeLessThan(5e-3);
    expect(err).toBeGreaterThan(1e-6); // weights rounded to f16 (ORT CPU keeps f32 activations: see fp16-emulation.test.ts)
    await m.dispose();
  });

  it('refuses a URL string or the wasm backend on onnxruntime-node, and runs nothing after dispose', async () => {
    const index = parseSafetensorsHeader(bytes, bytes.byteLength);
    await expect(
      Reloc3rModel.create({ runtime: ortNodeRuntime, config, index, weights: '/models/x.safetensors' }),
    ).rejects.toThrow(/needs the weights as bytes/);
    await expect(buildModel(ortNodeRuntime, bytes, config, { backend: 'wasm' })).rejects.toThrow(/no backend 'wasm'/);
    await expect(
      Reloc3rModel.create({
        runtime: ortNodeRuntime,
        config,
        index,
        weights: bytes.subarray(0, bytes.byteLength - 4),
      }),
    ).rejects.toThrow(/weights hold/);
    const m = await buildModel(ortNodeRuntime, bytes, config);
    await m.dispose();
    await expect(m.encode(new Float32Array(3 * 16 * 16), 16, 16)).rejects.toThrow(/disposed/);
  });
});
