import { bytesSource } from '../../src/checkpoint/byte-source.ts';
import { readFileSync } from 'node:fs';
import { mkdtemp, readFile, rm, writeFile } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, afterEach, beforeAll, beforeEach, describe, expect, it } from 'vitest';
import { convertCheckpointToFp16, memoryByteWriter, type Fp16Progress } from '../../src/checkpoint/convert-fp16.ts';
import { NodeWeightsCache } from '../../src/weights/cache-node.ts';
import { probeWebGpu, chooseBackend } from '../../src/worker/backend-select.ts';
import {
  encoderPartsFor,
  fp16ProgressInfo,
  localFp16Notice,
  ModelSourceError,
  modelSourceOf,
  pickCheckpointFiles,
  resolveCatalogModel,
  resolveForLoad,
  resolveLocalFiles,
  type CatalogCache,
} from '../../src/worker/model-source.ts';
import type { ModelServer } from '../../src/worker/protocol.ts';
import { goldenRepoFiles, start, type HfServer } from '../support/hf-server.ts';
import { smallModelDir } from '../support/paths.ts';

const file = (name: string, bytes: Uint8Array | string = 'x') => new File([bytes as BlobPart], name);
const golden = () => new Uint8Array(readFileSync(join(smallModelDir, 'model.safetensors')));
const goldenConfig = () => readFileSync(join(smallModelDir, 'config.json'), 'utf8');

describe('local checkpoint files', () => {
  it('picks the checkpoint and the optional config.json', () => {
    const w = file('model.safetensors');
    const c = file('config.json');
    expect(pickCheckpointFiles([c, w])).toEqual({ weights: w, config: c });
    expect(pickCheckpointFiles([w])).toEqual({ weights: w, config: null });
    const pth = file('Reloc3r-512.pth');
    expect(pickCheckpointFiles([pth, file('notes.txt')]).weights).toBe(pth);
    expect(() => pickCheckpointFiles([])).toThrow(ModelSourceError);
    expect(() => pickCheckpointFiles([c])).toThrow(/only a config.json/);
    expect(() => pickCheckpointFiles([w, pth])).toThrow(/open one checkpoint file/);
  });

  it('reads the golden checkpoint header and config without loading the weights', async () => {
    const r = await resolveLocalFiles([file('model.safetensors', golden()), file('config.json', goldenConfig())]);
    expect(r.index.format).toBe('safetensors');
    expect(r.index.tensors.size).toBe(102);
    expect(r.configFrom).toBe('config.json');
    expect(r.config.encEmbedDim).toBe(128);
    expect(Buffer.from(await r.weights.arrayBuffer()).equals(golden())).toBe(true);
    expect(r.weightsBytes).toBe(golden().byteLength);
    expect(r.origin).toBe('model.safetensors + config.json');
    const alone = await resolveLocalFiles([file('model.safetensors', golden())]);
    expect(alone.configFrom).toBe('defaults');
    expect(alone.notices.join(' ')).toContain('official Reloc3r architecture is assumed');
  });

  it('says clearly when a file is not a checkpoint or the config is not JSON', async () => {
    await expect(resolveLocalFiles([file('model.safetensors', '<!doctype html><html>502</html>')])).rejects.toThrow(
      /is not a Reloc3r checkpoint/,
    );
    await expect(
      resolveLocalFiles([file('model.safetensors', golden()), file('config.json', '{oops')]),
    ).rejects.toThrow(/config.json is not valid JSON/);
  });
});

describe('model server setting', () => {
  it('hub endpoint vs plain folder', () => {
    expect(modelSourceOf({ kind: 'hub', url: 'https://hf-mirror.com' })).toEqual({ endpoint: 'https://hf-mirror.com' });
    expect(modelSourceOf({ kind: 'folder', url: 'http://127.0.0.1:8000/r224' })).toEqual({
      baseUrl: 'http://127.0.0.1:8000/r224',
    });
    expect(modelSourceOf({ kind: 'hub', url: ' ' })).toEqual({});
  });
});

const fp16Golden = async (): Promise<Uint8Array> => {
  const bytes = golden();
  const w = memoryByteWriter();
  await convertCheckpointToFp16(bytesSource(bytes), w);
  return w.bytes();
};

describe('fp16 with a local file: its own weights, and a notice when they are not F16', () => {
  it('an fp32 file gets the notice only with fp16; an fp16 file needs none', async () => {
    const fp32 = await resolveLocalFiles([file('model.safetensors', golden())], { weights: 'fp16' });
    expect(fp32.notices.join(' ')).toMatch(
      /fp16 uses a local file's own weights: model\.safetensors holds F32 tensors, cast to fp16/,
    );
    expect(fp32.fp16Copy).toBeNull();
    expect([...fp32.index.tensors.values()].every((t) => t.dtype === 'F32')).toBe(true);
    const plain = await resolveLocalFiles([file('model.safetensors', golden())], { weights: 'fp32' });
    expect(plain.notices.join(' ')).not.toContain('fp16');
    const half = await resolveLocalFiles([file('model-fp16.safetensors', await fp16Golden())], { weights: 'fp16' });
    expect(half.notices.join(' ')).not.toContain('fp16 uses');
    expect([...half.index.tensors.values()].every((t) => t.dtype === 'F16')).toBe(true);
    expect(
      localFp16Notice('x.pth', {
        format: 'pth',
        metadata: {},
        notes: [],
        tensors: new Map([
          ['a', { dtype: 'BF16', shape: [1], byteOffset: 0, byteLength: 2 }],
          ['b', { dtype: 'I64', shape: [1], byteOffset: 2, byteLength: 8 }],
        ]),
      }),
    ).toMatch(/x\.pth holds BF16 tensors/);
  });
});

describe('fp16ProgressInfo', () => {
  it('turns conversion progress into the byte progress of the model card', () => {
    const p: Fp16Progress = {
      bytesRead: 25e6,
      totalBytes: 100e6,
      bytesWritten: 12e6,
      tensorsDone: 10,
      tensorsTotal: 40,
      tensor: 'x',
    };
    expect(fp16ProgressInfo(p, 500)).toEqual({
      file: 'model.safetensors',
      loaded: 25e6,
      total: 100e6,
      percent: 25,
      bytesPerSecond: 50e6,
      etaSeconds: 1.5,
      resumedFrom: 0,
      attempt: 1,
      done: false,
    });
    expect(fp16ProgressInfo({ ...p, bytesRead: 0, tensorsDone: 0 }, 0)).toMatchObject({
      percent: 0,
      bytesPerSecond: 0,
      etaSeconds: null,
      done: false,
    });
    expect(fp16ProgressInfo({ ...p, bytesRead: 100e6, tensor: null }, 2000)).toMatchObject({
      percent: 100,
      etaSeconds: 0,
      done: true,
    });
  });
});

describe("catalog models with fp16 weights: the cache's fp16 copy, converted once", () => {
  let server: HfServer;
  let dir: string;
  let cache: NodeWeightsCache & CatalogCache;
  let hub: ModelServer;

  /** The Node cache plus what the browser cache adds for ORT (the weights file as a Blob). */
  function catalogCache(root: string): NodeWeightsCache & CatalogCache {
    const c = new NodeWeightsCache(root) as NodeWeightsCache & CatalogCache;
    c.weightsBlob = async (model: string) => {
      const manifest = await c.readManifest(model);
      if (!manifest) throw new Error(`${model} is not cached`);
      return new Blob([await readFile(c.filePath(model, manifest.weightsFile))]);
    };
    return c;
  }

  beforeAll(async () => {
    server = await start({ repos: { 'siyan824/reloc3r-224': goldenRepoFiles() } });
    hub = { kind: 'hub', url: server.baseUrl };
  });
  afterAll(() => server.close());
  beforeEach(async () => {
    dir = await mkdtemp(join(tmpdir(), 'reloc3r-model-source-'));
    cache = catalogCache(dir);
    server.clearRequests();
  });
  afterEach(() => rm(dir, { recursive: true, force: true }));

  const dtypes = (r: { index: { tensors: Map<string, { dtype: string }> } }) =>
    new Set([...r.index.tensors.values()].map((t) => t.dtype));

  it('fp32: the downloaded file itself, no copy', async () => {
    const r = await resolveCatalogModel('Reloc3r-224', hub, cache);
    expect(r.fp16Copy).toBeNull();
    expect(dtypes(r)).toEqual(new Set(['F32']));
    expect(r.weightsBytes).toBe(golden().byteLength);
    expect(r.fromCache).toBe(false);
    expect((await cache.list()).map((m) => m.model)).toEqual(['Reloc3r-224']);
  });

  it('fp16: downloads once, converts once with progress, loads the half-size copy; the next load converts nothing and needs no fp32 file', async () => {
    const seen: Fp16Progress[] = [];
    const first = await resolveCatalogModel('Reloc3r-224', hub, cache, {
      weights: 'fp16',
      onConvertProgress: (p) => seen.push(p),
    });
    expect(first.fp16Copy).toEqual({ model: 'Reloc3r-224-fp16', converted: true });
    expect(dtypes(first)).toEqual(new Set(['F16']));
    const expected = await fp16Golden();
    expect(first.weightsBytes).toBe(expected.byteLength);
    expect(first.weightsBytes).toBeLessThan(golden().byteLength * 0.51);
    expect(
      (await readFile(cache.filePath('Reloc3r-224-fp16', 'model.safetensors'))).equals(Buffer.from(expected)),
    ).toBe(true);
    expect(first.label).toBe('Reloc3r-224');
    expect(first.configFrom).toBe('config.json');
    expect(first.fromCache).toBe(false);
    expect(first.downloadedBytes).toBe(golden().byteLength);
    expect(first.notices.join(' ')).toMatch(/converted once to a half-size fp16 copy \(Reloc3r-224-fp16, \d+ MB\)/);
    expect(seen.length).toBeGreaterThan(1);
    expect(seen.at(-1)).toMatchObject({ tensor: null, tensorsDone: 102, tensorsTotal: 102 });
    expect((await cache.list()).map((m) => [m.model, m.complete])).toEqual([
      ['Reloc3r-224', true],
      ['Reloc3r-224-fp16', true],
    ]);

    await cache.remove('Reloc3r-224');
    server.clearRequests();
    const again: Fp16Progress[] = [];
    const second = await resolveCatalogModel('Reloc3r-224', hub, cache, {
      weights: 'fp16',
      onConvertProgress: (p) => again.push(p),
    });
    expect(second.fp16Copy).toEqual({ model: 'Reloc3r-224-fp16', converted: false });
    expect(again).toEqual([]);
    expect(server.requests).toEqual([]);
    expect(second.fromCache).toBe(true);
    expect(second.downloadedBytes).toBe(0);
    expect(second.weightsBytes).toBe(expected.byteLength);
    expect(second.notices).toEqual([]);
  });

  it('q8: converts once into <model>-q8 (int8 block weights, about a quarter of the Linear bytes), then reuses it', async () => {
    const first = await resolveCatalogModel('Reloc3r-224', hub, cache, { weights: 'q8' });
    expect(first.copy).toEqual({ model: 'Reloc3r-224-q8', kind: 'q8', converted: true });
    expect(first.fp16Copy).toBeNull();
    expect(dtypes(first)).toEqual(new Set(['F32', 'I8']));
    expect(first.notices.join(' ')).toMatch(/converted once to an int8 \(q8\) copy \(Reloc3r-224-q8, \d+ MB\)/);
    server.clearRequests();
    const second = await resolveCatalogModel('Reloc3r-224', hub, cache, { weights: 'q8' });
    expect(second.copy).toEqual({ model: 'Reloc3r-224-q8', kind: 'q8', converted: false });
    expect(server.requests).toEqual([]);
  });

  it('a copy made from other source bytes is stale: a re-downloaded fp32 file gets a fresh copy, never the old one', async () => {
    await resolveCatalogModel('Reloc3r-224', hub, cache, { weights: 'fp16' });
    // A re-download of a same-size file without an ETag: different bytes, new manifest time.
    const changed = golden();
    const end = changed.byteLength;
    for (let i = end - 4096; i < end; i += 4) changed[i + 3] ^= 0x01; // flips the low exponent bit of floats at the end
    await writeFile(cache.filePath('Reloc3r-224', 'model.safetensors'), changed);
    const manifest = (await cache.readManifest('Reloc3r-224'))!;
    await cache.writeManifest({ ...manifest, savedAt: new Date(Date.parse(manifest.savedAt) + 1000).toISOString() });
    const fresh = await resolveCatalogModel('Reloc3r-224', hub, cache, { weights: 'fp16' });
    expect(fresh.fp16Copy).toEqual({ model: 'Reloc3r-224-fp16', converted: true });
    expect(fresh.notices.join(' ')).toMatch(
      /previous copy was made from a different Reloc3r-224 file and was replaced/,
    );
    const w = memoryByteWriter();
    await convertCheckpointToFp16(bytesSource(changed), w);
    expect(
      (await readFile(cache.filePath('Reloc3r-224-fp16', 'model.safetensors'))).equals(Buffer.from(w.bytes())),
    ).toBe(true);
    expect((await cache.readManifest('Reloc3r-224-fp16'))!.derivedFrom).toMatchObject({
      model: 'Reloc3r-224',
      size: changed.byteLength,
    });
  });

  it('a copy with no recorded source identity (an older cache) is rebuilt while its source is cached', async () => {
    await resolveCatalogModel('Reloc3r-224', hub, cache, { weights: 'fp16' });
    const old = (await cache.readManifest('Reloc3r-224-fp16'))!;
    delete old.derivedFrom;
    await cache.writeManifest(old);
    const r = await resolveCatalogModel('Reloc3r-224', hub, cache, { weights: 'fp16' });
    expect(r.fp16Copy?.converted).toBe(true);
  });

  it('a cancelled conversion leaves no copy and the fp32 file in place', async () => {
    await resolveCatalogModel('Reloc3r-224', hub, cache);
    const ac = new AbortController();
    await expect(
      resolveCatalogModel('Reloc3r-224', hub, cache, {
        weights: 'fp16',
        signal: ac.signal,
        onConvertProgress: (p) => {
          if (p.tensorsDone === 20) ac.abort(new Error('stop'));
        },
      }),
    ).rejects.toThrow('stop');
    expect(await cache.readManifest('Reloc3r-224-fp16')).toBeNull();
    expect(await cache.readManifest('Reloc3r-224')).not.toBeNull();
  });

  it('resolveForLoad follows the chosen dtype: shader-f16 WebGPU gets the copy, anything else the fp32 file', async () => {
    const gpu = (f16: boolean) => ({
      requestAdapter: async () => ({
        features: new Set(f16 ? ['shader-f16'] : []),
        info: { vendor: 'acme', architecture: 'x' },
      }),
    });
    const spec = { kind: 'catalog' as const, model: 'Reloc3r-224' as const, server: hub };
    const opened: string[] = [];
    const open = async () => {
      opened.push('cache');
      return cache;
    };
    const withF16 = chooseBackend((await probeWebGpu(gpu(true))).capability, 'auto', 'fp16');
    const r16 = await resolveForLoad(spec, withF16.dtype, { cache: open });
    expect(r16.fp16Copy?.model).toBe('Reloc3r-224-fp16');
    expect(dtypes(r16)).toEqual(new Set(['F16']));
    const noF16 = chooseBackend((await probeWebGpu(gpu(false))).capability, 'auto', 'fp16');
    const r32 = await resolveForLoad(spec, noF16.dtype, { cache: open });
    expect(r32.fp16Copy).toBeNull();
    expect(dtypes(r32)).toEqual(new Set(['F32']));
    const local = await resolveForLoad({ kind: 'files', files: [file('model.safetensors', golden())] }, withF16.dtype, {
      cache: open,
    });
    expect(local.notices.join(' ')).toContain("fp16 uses a local file's own weights");
    expect(opened).toEqual(['cache', 'cache']); // a local file never opens the weights cache
  });
});

describe('encoder sessions per backend and weights (encoderPartsFor)', () => {
  const index = (dtype: string) => ({
    format: 'safetensors' as const,
    tensors: new Map([
      ['enc_blocks.0.mlp.fc1.weight', { dtype, shape: [4, 2], byteOffset: 0, byteLength: 8 }],
      ['enc_norm.weight', { dtype: 'F32', shape: [2], byteOffset: 8, byteLength: 8 }],
    ]),
    metadata: {},
    notes: [],
  });
  it('splits the encoder in two on WASM with float weights only, never into more parts than blocks', () => {
    expect(encoderPartsFor('wasm', index('F32'), 24)).toBe(2);
    expect(encoderPartsFor('wasm', index('F16'), 24)).toBe(2);
    expect(encoderPartsFor('wasm', index('I8'), 24)).toBe(1);
    expect(encoderPartsFor('webgpu', index('F32'), 24)).toBe(1);
    expect(encoderPartsFor('wasm', index('F32'), 1)).toBe(1);
  });
});
