/**
 * Browser fp16 conversion: the golden small model streamed from a Blob into an OPFS file (opfsByteWriter),
 * byte-identical to the in-memory conversion, and a cached fp16 copy (cacheFp16Copy on the OPFS weights cache)
 * that Reloc3rModel loads from its blob: URL (ORT WASM, fp32 compute) close to the golden outputs; and the app
 * worker's fp16 path (src/worker/model-source.ts) with the fp16 choice forced on WASM: the copy is made once,
 * listed by the cache (size, remove), and loaded instead of the fp32 file.
 */
import { bytesSource } from '../../../src/checkpoint/byte-source.ts';
import { afterAll, describe, expect, it } from 'vitest';
import { convertCheckpointToFp16, memoryByteWriter } from '../../../src/checkpoint/convert-fp16.ts';
import { parseReloc3rConfig } from '../../../src/model/config.ts';
import { Reloc3rModel } from '../../../src/model/reloc3r-model.ts';
import { createOrtWebRuntime } from '../../../src/model/runtime/ort-web.ts';
import { parseSafetensorsHeader } from '../../../src/checkpoint/safetensors.ts';
import { openBrowserWeightsCache } from '../../../src/weights/cache-browser.ts';
import { cacheFp16Copy } from '../../../src/weights/fp16-cache.ts';
import { convertBlobToFp16, opfsByteWriter } from '../../../src/weights/fp16-browser.ts';
import { readWeightIndex } from '../../../src/checkpoint/read-weight-index.ts';
import { resolveForLoad, weightsSource } from '../../../src/worker/model-source.ts';
import { GOLDEN_CASES, loadGoldenCase, measureParity } from '../../support/reloc3r-golden.ts';
import { fetchShared } from '../support/shared.ts';

const golden = await fetchShared('golden/reloc3r-small/model.safetensors');
const configBytes = await fetchShared('golden/reloc3r-small/config.json');
const CACHE_NAME = 'reloc3r-fp16-test';
const LOAD_CACHE_NAME = 'reloc3r-fp16-load-test';

async function expected(): Promise<Uint8Array> {
  const w = memoryByteWriter();
  await convertCheckpointToFp16(bytesSource(golden), w);
  return w.bytes();
}

const equalBytes = (a: Uint8Array, b: Uint8Array): boolean =>
  a.byteLength === b.byteLength && a.every((v, i) => v === b[i]);

afterAll(async () => {
  const root = await navigator.storage.getDirectory();
  await root.removeEntry('fp16-test.safetensors').catch(() => undefined);
  await root.removeEntry(CACHE_NAME, { recursive: true }).catch(() => undefined);
  await root.removeEntry(LOAD_CACHE_NAME, { recursive: true }).catch(() => undefined);
});

async function seededCache(name: string) {
  const cache = await openBrowserWeightsCache({ backend: 'opfs', name, chunkBytes: 4 << 20 });
  await cache.writeSmallFile('Reloc3r-224', 'model.safetensors', golden);
  await cache.writeSmallFile('Reloc3r-224', 'config.json', configBytes);
  await cache.writeManifest({
    version: 1,
    model: 'Reloc3r-224',
    format: 'safetensors',
    weightsFile: 'model.safetensors',
    configFile: 'config.json',
    files: [
      { name: 'model.safetensors', size: golden.byteLength, etag: null, url: 'test' },
      { name: 'config.json', size: configBytes.byteLength, etag: null, url: 'test' },
    ],
    source: 'test',
    savedAt: '',
    notice: null,
  });
  return cache;
}

describe('fp16 conversion in the browser', () => {
  it('streams a Blob into an OPFS file, identical to the in-memory conversion', async () => {
    const root = await navigator.storage.getDirectory();
    const handle = await root.getFileHandle('fp16-test.safetensors', { create: true });
    const report = await convertBlobToFp16(new Blob([golden as Uint8Array<ArrayBuffer>]), await opfsByteWriter(handle));
    expect(report).toMatchObject({ tensors: 102, converted: 102, overflowTensors: [] });
    const file = new Uint8Array(await (await handle.getFile()).arrayBuffer());
    expect(file.byteLength).toBe(report.outputBytes);
    expect(equalBytes(file, await expected())).toBe(true);
    const header = parseSafetensorsHeader(file, file.byteLength);
    expect([...header.tensors.values()].every((t) => t.dtype === 'F16')).toBe(true);
  });

  it('keeps a cached fp16 copy (OPFS weights cache) that loads and runs from its blob: URL', async () => {
    const cache = await openBrowserWeightsCache({ backend: 'opfs', name: CACHE_NAME, chunkBytes: 4 << 20 });
    await cache.writeSmallFile('Reloc3r-224', 'model.safetensors', golden);
    await cache.writeSmallFile('Reloc3r-224', 'config.json', configBytes);
    await cache.writeManifest({
      version: 1,
      model: 'Reloc3r-224',
      format: 'safetensors',
      weightsFile: 'model.safetensors',
      configFile: 'config.json',
      files: [{ name: 'model.safetensors', size: golden.byteLength, etag: null, url: 'test' }],
      source: 'test',
      savedAt: '',
      notice: null,
    });
    const { manifest } = await cacheFp16Copy(cache, 'Reloc3r-224');
    const blob = await cache.getFile(manifest.model, 'model.safetensors');
    expect(blob?.size).toBe(manifest.files[0].size);
    expect(equalBytes(new Uint8Array(await blob!.arrayBuffer()), await expected())).toBe(true);
    const src = await cache.openRange(manifest.model, 'model.safetensors');
    const index = await readWeightIndex(src);
    const weights = await cache.weightsForOrt(manifest.model);
    if (weights.kind !== 'url') throw new Error('expected a blob: URL');
    const config = parseReloc3rConfig(
      JSON.parse(new TextDecoder().decode((await cache.readSmallFile(manifest.model, 'config.json'))!)),
    );
    const model = await Reloc3rModel.create({
      runtime: createOrtWebRuntime(),
      config,
      index,
      weights: weights.url,
      layout: 'whole-file',
      debugOutputs: true,
    });
    weights.revoke();
    expect(model.info.weightDtypes).toEqual(['F16']);
    const read = async (p: string) => fetchShared(`golden/reloc3r-small/${p}`);
    const err = await measureParity(model, await loadGoldenCase(GOLDEN_CASES[0], read));
    console.info(`[fp16 cached copy, ORT WASM in Chromium] case-224 pose max |Δ| = ${err.pose.toExponential(2)}`);
    expect(err.pose).toBeLessThan(1e-2);
    expect(err.pose).toBeGreaterThan(1e-6);
    await model.dispose();
  });

  it("the worker's fp16 load (forced on WASM: fp32 compute, fp16 copy weights): the copy is made once, listed, loaded and removable", async () => {
    const cache = await seededCache(LOAD_CACHE_NAME);
    // No server is reachable under this URL: every byte must come from the cache.
    const spec = {
      kind: 'catalog' as const,
      model: 'Reloc3r-224' as const,
      server: { kind: 'folder' as const, url: 'http://127.0.0.1:9/none' },
    };
    const conversions: number[] = [];
    const first = await resolveForLoad(spec, 'fp16', {
      cache: async () => cache,
      onConvertProgress: (p) => conversions.push(p.tensorsDone),
    });
    expect(first.fp16Copy).toEqual({ model: 'Reloc3r-224-fp16', converted: true });
    expect(conversions.at(-1)).toBe(102);
    const copy = await cache.getFile('Reloc3r-224-fp16', 'model.safetensors');
    expect(equalBytes(new Uint8Array(await copy!.arrayBuffer()), await expected())).toBe(true);
    expect(first.weightsBytes).toBe(copy!.size);
    const model = await Reloc3rModel.create({
      runtime: createOrtWebRuntime(),
      config: first.config,
      index: first.index,
      weights: weightsSource(first.weights),
      backend: 'wasm',
      computeType: 'float32',
      debugOutputs: true,
    });
    expect(model.info.weightDtypes).toEqual(['F16']);
    expect(model.info.computeType).toBe('float32');
    const read = async (p: string) => fetchShared(`golden/reloc3r-small/${p}`);
    const err = await measureParity(model, await loadGoldenCase(GOLDEN_CASES[0], read));
    expect(err.pose).toBeLessThan(1e-2);
    expect(err.pose).toBeGreaterThan(1e-6);
    await model.dispose();

    const again: number[] = [];
    const second = await resolveForLoad(spec, 'fp16', {
      cache: async () => cache,
      onConvertProgress: (p) => again.push(p.tensorsDone),
    });
    expect(second.fp16Copy).toEqual({ model: 'Reloc3r-224-fp16', converted: false });
    expect(again).toEqual([]);

    const listed = await cache.list();
    expect(listed.map((m) => [m.model, m.complete])).toEqual([
      ['Reloc3r-224', true],
      ['Reloc3r-224-fp16', true],
    ]);
    const copyEntry = listed.find((m) => m.model === 'Reloc3r-224-fp16')!;
    expect(copyEntry.bytes).toBeGreaterThanOrEqual(copy!.size);
    expect(copyEntry.bytes).toBeLessThan(golden.byteLength * 0.55);
    await cache.remove('Reloc3r-224-fp16');
    expect((await cache.list()).map((m) => m.model)).toEqual(['Reloc3r-224']);
  });
});
