/**
 * onnxruntime-web's CPU-only build (ort-web-cpu.ts), which the app's worker uses for WASM sessions: golden parity
 * on the app's weights path (a Blob read by byte ranges, the encoder in 2 sessions), the same outputs as the
 * default (JSEP) build's WASM, and a clear refusal of WebGPU.
 */
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { parseReloc3rConfig, type Reloc3rConfig } from '../../../../src/model/config.ts';
import { Reloc3rModel } from '../../../../src/model/reloc3r-model.ts';
import { createOrtWebCpuRuntime, ortWebCpuFacts } from '../../../../src/model/runtime/ort-web-cpu.ts';
import { createOrtWebRuntime } from '../../../../src/model/runtime/ort-web.ts';
import type { OrtRuntime } from '../../../../src/model/runtime/types.ts';
import { ortBuildFor, weightsSource } from '../../../../src/worker/model-source.ts';
import { parseSafetensorsHeader } from '../../../../src/checkpoint/safetensors.ts';
import {
  GOLDEN_CASES,
  PARITY_TOLERANCE,
  type ReadFile,
  loadGoldenCase,
  maxAbsDiff,
  measureParity,
} from '../../../support/reloc3r-golden.ts';
import { fetchShared } from '../../support/shared.ts';

const readGolden: ReadFile = (p) => fetchShared(`golden/reloc3r-small/${p}`);
const cpu = createOrtWebCpuRuntime({ numThreads: 1 });
let config: Reloc3rConfig;
let bytes: Uint8Array;
let model: Reloc3rModel;

const create = (runtime: OrtRuntime, backend: 'wasm' | 'webgpu' = 'wasm') =>
  Reloc3rModel.create({
    runtime,
    config,
    index: parseSafetensorsHeader(bytes, bytes.byteLength),
    weights: weightsSource(new Blob([bytes as BlobPart])),
    backend,
    encoderParts: 2,
    debugOutputs: true,
  });

beforeAll(async () => {
  config = parseReloc3rConfig(JSON.parse(new TextDecoder().decode(await readGolden('config.json'))));
  bytes = await readGolden('model.safetensors');
  model = await create(cpu);
});
afterAll(() => model?.dispose());

describe("onnxruntime-web's CPU-only build (the app's WASM sessions)", () => {
  it('is what the worker picks for WASM, and WebGPU stays on the default build', () => {
    expect(ortBuildFor('wasm')).toBe('cpu');
    expect(ortBuildFor('webgpu')).toBe('default');
    expect(ortWebCpuFacts()).toMatchObject({ version: '1.31.1', wasmThreads: 1 });
    expect(model.info).toMatchObject({ runtime: 'onnxruntime-web', backend: 'wasm', layout: 'ranges' });
    expect(model.info.encoder.sessions).toBe(2);
  });

  it.each(GOLDEN_CASES.map((c) => c.name))('%s: golden parity within 1e-5', async (name) => {
    const err = await measureParity(
      model,
      await loadGoldenCase(
        GOLDEN_CASES.find((c) => c.name === name)!,
        readGolden,
      ),
    );
    console.info(`[parity chromium wasm cpu build] ${name}: ${JSON.stringify(err)}`);
    for (const k of ['rot9', 't', 'pose', 'encOut', 'decOut'] as const)
      expect(err[k]).toBeLessThanOrEqual(PARITY_TOLERANCE[k]);
  });

  it("gives the default (JSEP) build's WASM outputs", async () => {
    const jsep = await create(createOrtWebRuntime({ numThreads: 1 }));
    const c = await loadGoldenCase(GOLDEN_CASES[0], readGolden);
    const [i1, i2] = c.images;
    const run = async (m: Reloc3rModel) =>
      m.decode(await m.encode(i1.data, i1.height, i1.width), await m.encode(i2.data, i2.height, i2.width));
    const [a, b] = [await run(model), await run(jsep)];
    const diff = Math.max(maxAbsDiff(a.view1.rot9, b.view1.rot9), maxAbsDiff(a.view2.t, b.view2.t));
    console.info(`[cpu vs jsep build] ${GOLDEN_CASES[0].name}: max |diff| ${diff}`);
    expect(diff).toBeLessThanOrEqual(1e-6);
    await jsep.dispose();
  });

  it('refuses WebGPU with a message naming the build', async () => {
    expect(cpu.backends).toEqual(['wasm']);
    await expect(create(cpu, 'webgpu')).rejects.toThrow(/no backend 'webgpu'/);
  });
});
