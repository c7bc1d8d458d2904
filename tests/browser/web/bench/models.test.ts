/**
 * The benchmark page's model sources in Chromium: a model in the app's weights cache (written here as the cache
 * stores it), a checkpoint URL (Vite's /@fs route, which answers Range requests), and the random small model; a
 * cached model run through the bench worker on WASM.
 */
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { openBrowserWeightsCache } from '../../../../src/weights/cache-browser.ts';
import { adapterInfo } from '../../../../web/bench/adapter-info.ts';
import { cachedModels, prepareModel } from '../../../../web/bench/models.ts';
import { EXAMPLE_PAIR } from '../../../../web/pair/example-pair.ts';
import { runPlan, type BenchEnvironment } from '../../../../web/bench/runner.ts';
import { fetchShared, sharedUrl } from '../../support/shared.ts';

// Reloc3r-512 here: other browser tests use the Reloc3r-224 entry of the same cache.
const MODEL = 'Reloc3r-512';
const golden = await fetchShared('golden/reloc3r-small/model.safetensors');
const configBytes = await fetchShared('golden/reloc3r-small/config.json');

beforeAll(async () => {
  const cache = await openBrowserWeightsCache();
  await cache.remove(MODEL);
  await cache.writeSmallFile(MODEL, 'model.safetensors', golden);
  await cache.writeSmallFile(MODEL, 'config.json', configBytes);
  await cache.writeManifest({
    version: 1,
    model: MODEL,
    format: 'safetensors',
    weightsFile: 'model.safetensors',
    configFile: 'config.json',
    files: [],
    source: 'test',
    savedAt: new Date().toISOString(),
    notice: null,
  });
});

afterAll(async () => {
  await (await openBrowserWeightsCache()).remove(MODEL);
});

describe('benchmark page models', () => {
  it('lists a model in the app cache and reads its weights and config from there', async () => {
    expect(await cachedModels()).toContain(MODEL);
    const m = await prepareModel({ kind: 'cached', model: MODEL });
    expect(m).toMatchObject({
      source: `cached:${MODEL}`,
      weightsBytes: golden.byteLength,
      config: { encEmbedDim: 128, decEmbedDim: 96, encDepth: 2 },
    });
    expect(m.label).toContain('from the cache');
    expect(m.weights.kind).toBe('blob');
  });

  it('takes a checkpoint URL, sizing it with a Range request', async () => {
    const m = await prepareModel({
      kind: 'url',
      url: sharedUrl('golden/reloc3r-small/model.safetensors'),
      configUrl: sharedUrl('golden/reloc3r-small/config.json'),
    });
    expect(m).toMatchObject({ source: 'url', weightsBytes: golden.byteLength, config: { encEmbedDim: 128 } });
  });

  it('copies a checkpoint URL into OPFS once and hands the worker that OPFS File', async () => {
    const url = sharedUrl('golden/reloc3r-small/model.safetensors');
    const dir = await (await navigator.storage.getDirectory()).getDirectoryHandle('reloc3r-bench', { create: true });
    for await (const name of dir.keys()) await dir.removeEntry(name);
    const first: string[] = [];
    const m = await prepareModel({ kind: 'opfs', url }, (s) => first.push(s));
    expect(first.some((s) => s.startsWith('Copying'))).toBe(true);
    if (m.weights.kind !== 'blob') throw new Error('expected the OPFS File');
    expect(m.weights.blob).toBeInstanceOf(File);
    const copy = new Uint8Array(await m.weights.blob.arrayBuffer());
    expect(copy.byteLength).toBe(golden.byteLength);
    expect(copy.findIndex((b, i) => b !== golden[i])).toBe(-1); // (toEqual on 37 MB stalls the page)
    const again: string[] = [];
    const m2 = await prepareModel({ kind: 'opfs', url }, (s) => again.push(s));
    expect(again).toEqual([]); // the copy is there: no second download
    expect(m2.weightsBytes).toBe(golden.byteLength);
  });

  it('generates the small random model in the page', async () => {
    const messages: string[] = [];
    const m = await prepareModel({ kind: 'random-small' }, (s) => messages.push(s));
    expect(m.label).toContain('random weights, small golden architecture');
    expect(m.weightsBytes).toBeGreaterThan(30e6);
    expect(messages.at(-1)).toMatch(/^Random weights generated in/);
  });

  it('runs the cached model through the bench worker on WASM', async () => {
    const environment: BenchEnvironment = {
      userAgent: navigator.userAgent,
      crossOriginIsolated,
      hardwareConcurrency: navigator.hardwareConcurrency,
      deviceMemoryGiB: null,
      adapter: await adapterInfo(undefined),
    };
    // The example pair from public/ (served at the root in Vitest too).
    const images = await Promise.all(EXAMPLE_PAIR.map(async (p) => (await fetch(`/${p}`)).blob()));
    expect(images.map((b) => b.type)).toEqual(['image/jpeg', 'image/jpeg']);
    const report = await runPlan(
      {
        images: [images[0], images[1]],
        model: { kind: 'cached', model: MODEL },
        configs: [{ id: 'wasm-1t', label: 'WASM fp32, 1 thread', backend: 'wasm', computeType: 'float32', threads: 1 }],
        modes: [224],
        runs: 1,
        warmup: 0,
      },
      { environment },
    );
    expect(report.model.source).toBe(`cached:${MODEL}`);
    expect(report.runs).toHaveLength(1);
    expect(report.runs[0].error).toBeUndefined();
    expect(report.runs[0].results[0]).toMatchObject({ mode: 224, inputShape: [224, 224], finite: true });
  });
});
