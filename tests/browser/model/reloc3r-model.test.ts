/**
 * Reloc3rModel in headless Chromium through the module the app uses (src/model + onnxruntime-web):
 * golden parity on WASM for every reloc3r-small case. Golden files come from ../shared through Vite's
 * /@fs/ route (vitest.config.ts provides the prefix; server.fs.allow lists ../shared).
 */
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { expectedTensorShapes } from '../../../src/model/checkpoint.ts';
import { DEFAULT_RELOC3R_CONFIG, type Reloc3rConfig, parseReloc3rConfig } from '../../../src/model/config.ts';
import { type PairPrediction, Reloc3rModel } from '../../../src/model/reloc3r-model.ts';
import { createOrtWebRuntime } from '../../../src/model/runtime/ort-web.ts';
import type { OrtRuntime } from '../../../src/model/runtime/types.ts';
import { weightsSource } from '../../../src/worker/model-source.ts';
import { parseSafetensorsHeader } from '../../../src/checkpoint/safetensors.ts';
import {
  GOLDEN_CASES,
  PARITY_TOLERANCE,
  type ReadFile,
  loadGoldenCase,
  maxAbsDiff,
  measureParity,
} from '../../support/reloc3r-golden.ts';
import { randomCheckpoint } from '../../support/safetensors-writer.ts';
import { fetchShared, sharedUrl } from '../support/shared.ts';

const readGolden: ReadFile = (p) => fetchShared(`golden/reloc3r-small/${p}`);
const runtime = createOrtWebRuntime({ numThreads: 1 });
let model: Reloc3rModel;

beforeAll(async () => {
  const config = parseReloc3rConfig(JSON.parse(new TextDecoder().decode(await readGolden('config.json'))));
  const bytes = await readGolden('model.safetensors');
  model = await Reloc3rModel.create({
    runtime,
    config,
    index: parseSafetensorsHeader(bytes, bytes.byteLength),
    weights: bytes,
    backend: 'wasm',
    debugOutputs: true,
  });
});
afterAll(() => model?.dispose());

describe('Reloc3rModel parity in Chromium (onnxruntime-web WASM)', () => {
  it('runs crossOriginIsolated, on onnxruntime-web wasm', () => {
    expect(crossOriginIsolated).toBe(true);
    expect(model.info).toMatchObject({
      runtime: 'onnxruntime-web',
      backend: 'wasm',
      computeType: 'float32',
      layout: 'ranges',
    });
  });

  it.each(GOLDEN_CASES.map((c) => c.name))('%s: raw rot9/t and both poses within 1e-5', async (name) => {
    const err = await measureParity(
      model,
      await loadGoldenCase(
        GOLDEN_CASES.find((c) => c.name === name)!,
        readGolden,
      ),
    );
    console.info(`[parity chromium wasm] ${name}: ${JSON.stringify(err)}`);
    for (const k of ['rot9', 't', 'pose', 'encOut', 'decOut'] as const)
      expect(err[k]).toBeLessThanOrEqual(PARITY_TOLERANCE[k]);
  });

  it("loads the weights from a URL (ORT fetches the file itself, 'whole-file' layout)", async () => {
    const config = model.config;
    const first = await readGolden('model.safetensors');
    const m = await Reloc3rModel.create({
      runtime,
      config,
      index: parseSafetensorsHeader(first, first.byteLength),
      weights: sharedUrl('golden/reloc3r-small/model.safetensors'),
      debugOutputs: true,
    });
    expect(m.info.layout).toBe('whole-file');
    const err = await measureParity(m, await loadGoldenCase(GOLDEN_CASES[0], readGolden));
    expect(err.rot9).toBeLessThanOrEqual(PARITY_TOLERANCE.rot9);
    expect(err.t).toBeLessThanOrEqual(PARITY_TOLERANCE.t);
    await m.dispose();
  });
});

describe("the app's weights path: a Blob read by byte ranges, each session's buffers freed once it exists", () => {
  it.each([1, 2])(
    'encoder as %i session(s): keeps golden parity, every buffer handed to ORT detached after create',
    async (encoderParts) => {
      const bytes = await readGolden('model.safetensors');
      const handed: Uint8Array[] = [];
      const recording: OrtRuntime = {
        ...runtime,
        createSession(graph, externalData, config) {
          for (const e of externalData) if (e.data instanceof Uint8Array) handed.push(e.data);
          return runtime.createSession(graph, externalData, config);
        },
      };
      const m = await Reloc3rModel.create({
        runtime: recording,
        config: model.config,
        index: parseSafetensorsHeader(bytes, bytes.byteLength),
        weights: weightsSource(new Blob([bytes as BlobPart])),
        encoderParts,
        debugOutputs: true,
      });
      expect(m.info.layout).toBe('ranges');
      expect(m.info.encoder.sessions).toBe(encoderParts);
      expect(handed.length).toBe(m.info.encoder.externalParts + m.info.decoder.externalParts);
      expect(handed.map((b) => b.byteLength)).toEqual(handed.map(() => 0));
      for (const spec of encoderParts === 1 ? [GOLDEN_CASES[0]] : GOLDEN_CASES) {
        const err = await measureParity(m, await loadGoldenCase(spec, readGolden));
        for (const k of ['rot9', 't', 'pose', 'encOut', 'decOut'] as const)
          expect(err[k], `${spec.name} ${k}`).toBeLessThanOrEqual(PARITY_TOLERANCE[k]);
      }
      await m.dispose();
    },
  );

  it('takes the session memory options (prepacking off, arena on) with the same outputs', async () => {
    const bytes = await readGolden('model.safetensors');
    const m = await Reloc3rModel.create({
      runtime,
      config: model.config,
      index: parseSafetensorsHeader(bytes, bytes.byteLength),
      weights: weightsSource(new Blob([bytes as BlobPart])),
      sessionMemory: { prepacking: false, cpuArena: true, memPattern: true },
      debugOutputs: true,
    });
    const err = await measureParity(m, await loadGoldenCase(GOLDEN_CASES[1], readGolden));
    for (const k of ['rot9', 't', 'pose'] as const) expect(err[k]).toBeLessThanOrEqual(PARITY_TOLERANCE[k]);
    await m.dispose();
  });
});

describe('Reloc3rModel on WebGPU (JSEP, SwiftShader in CI)', () => {
  // The small golden model takes ~60 s per pair on SwiftShader, so this checks the WebGPU kernels on a tiny
  // random model (head width 4·4² = 64) against the WASM run of the same graph, which the golden cases pin.
  const tiny: Reloc3rConfig = {
    ...DEFAULT_RELOC3R_CONFIG,
    patchSize: 4,
    encEmbedDim: 32,
    encDepth: 1,
    encNumHeads: 2,
    decEmbedDim: 24,
    decDepth: 1,
    decNumHeads: 2,
  };

  it('plain and MultiHeadAttention graphs match WASM within 1e-4 on a landscape/portrait pair with different token counts', async () => {
    const adapter = await navigator.gpu?.requestAdapter();
    expect(adapter, 'Chromium must run with --enable-unsafe-webgpu').toBeTruthy();
    const bytes = randomCheckpoint(expectedTensorShapes(tiny), 7);
    const index = parseSafetensorsHeader(bytes, bytes.byteLength);
    const image = (h: number, w: number, phase: number) =>
      Float32Array.from({ length: 3 * h * w }, (_, i) => Math.sin(i * 0.37 + phase));
    const [a, b] = [image(32, 48, 0), image(40, 24, 1)];
    const runs: { label: string; out: PairPrediction }[] = [];
    for (const [backend, attention] of [
      ['wasm', 'plain'],
      ['webgpu', 'plain'],
      ['webgpu', 'mha'],
    ] as const) {
      const t0 = performance.now();
      const m = await Reloc3rModel.create({ runtime, config: tiny, index, weights: bytes, backend, attention });
      const t1 = performance.now();
      expect(m.info.backend).toBe(backend);
      runs.push({
        label: `${backend}/${attention}`,
        out: await m.decode(await m.encode(a, 32, 48), await m.encode(b, 40, 24)),
      });
      console.info(
        `[${backend}/${attention}] create ${(t1 - t0).toFixed(0)} ms, encode x2 + decode ${(performance.now() - t1).toFixed(0)} ms`,
      );
      await m.dispose();
    }
    const wasm = runs[0].out;
    const errOf = (gpu: PairPrediction) =>
      Math.max(
        ...(['view1', 'view2'] as const).flatMap((v) => [
          maxAbsDiff(gpu[v].rot9, wasm[v].rot9),
          maxAbsDiff(gpu[v].t, wasm[v].t),
        ]),
      );
    const errs = Object.fromEntries(runs.slice(1).map((r) => [r.label, errOf(r.out)]));
    console.info(`[webgpu vs wasm/plain, tiny random model] max |Δ| = ${JSON.stringify(errs)}`);
    expect(Math.max(...wasm.view2.rot9.map(Math.abs))).toBeGreaterThan(1e-3); // a non-degenerate output
    for (const e of Object.values(errs)) expect(e).toBeLessThanOrEqual(1e-4);
  });
});
