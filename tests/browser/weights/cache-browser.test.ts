import { afterAll, beforeEach, describe, expect, inject, it } from 'vitest';
import { openBrowserWeightsCache, type BrowserBackend } from '../../../src/weights/cache-browser.ts';
import { ensureModel, loadCachedModel, type ModelProgress } from '../../../src/weights/ensure-model.ts';
import { WeightsError } from '../../../src/weights/errors.ts';

import { parseReloc3rConfig } from '../../../src/model/config.ts';
import { Reloc3rModel } from '../../../src/model/reloc3r-model.ts';
import { createOrtWebRuntime } from '../../../src/model/runtime/ort-web.ts';
import { GOLDEN_CASES, loadGoldenCase, measureParity, PARITY_TOLERANCE } from '../../support/reloc3r-golden.ts';
import { fetchShared } from '../support/shared.ts';
import type { WorkerReply, WorkerRequest } from './cache-browser.worker.ts';

const endpoint = inject('hfServerUrl');
const CHUNK = 4 * 1024 * 1024;
const MODEL = 'Reloc3r-224';

interface LoggedRequest {
  method: string;
  path: string;
  range: string | null;
  status: number;
  dropped: boolean;
}
const control = {
  reset: () => fetch(`${endpoint}/__control/reset`, { method: 'POST' }),
  faults: (f: unknown[]) => fetch(`${endpoint}/__control/faults`, { method: 'POST', body: JSON.stringify(f) }),
  requests: async (): Promise<LoggedRequest[]> =>
    (await fetch(`${endpoint}/__control/requests`)).json() as Promise<LoggedRequest[]>,
};

const hex = (b: ArrayBuffer): string => [...new Uint8Array(b)].map((x) => x.toString(16).padStart(2, '0')).join('');
// Ground truth from Vite's /@fs route (not from the test server, not from the code under test).
const golden = await fetchShared('golden/reloc3r-small/model.safetensors');
const goldenSha = hex(await crypto.subtle.digest('SHA-256', new Uint8Array(golden)));
const goldenConfigSize = (await fetchShared('golden/reloc3r-small/config.json')).byteLength;

/** Runs one request in a fresh worker; `onProgress` may terminate it (like closing the tab mid-download). */
function inWorker(req: WorkerRequest, onProgress?: (loaded: number, kill: () => void) => void): Promise<WorkerReply> {
  const w = new Worker(new URL('./cache-browser.worker.ts', import.meta.url), { type: 'module' });
  return new Promise((resolve, reject) => {
    w.onerror = (e) => reject(new Error(e.message));
    w.onmessage = (ev: MessageEvent<WorkerReply>) => {
      const m = ev.data;
      if (m.op === 'progress') {
        onProgress?.(m.loaded, () => {
          w.terminate();
          resolve(m);
        });
        return;
      }
      w.terminate();
      resolve(m);
    };
    w.postMessage(req);
  });
}

describe.each(['opfs', 'cache-storage'] as BrowserBackend[])('browser weights cache (%s)', (backend) => {
  const open = () => openBrowserWeightsCache({ backend, chunkBytes: CHUNK });

  beforeEach(async () => {
    await (await open()).remove(MODEL);
    await control.reset();
  });
  afterAll(async () => {
    await (await open()).remove(MODEL);
  });

  it('downloads into the cache with progress; a fresh realm then hits the cache with zero requests', async () => {
    const cache = await open();
    expect(cache.kind).toBe(backend);
    const events: ModelProgress[] = [];
    const m = await ensureModel(MODEL, cache, {
      source: { endpoint },
      progressIntervalMs: 0,
      onProgress: (p) => events.push(p),
    });
    expect(m.fromCache).toBe(false);
    expect(m.index.tensors.size).toBe(102);
    expect(events.at(-1)).toMatchObject({
      done: true,
      loaded: golden.byteLength,
      total: golden.byteLength,
      percent: 100,
    });
    expect((await control.requests()).filter((r) => r.method === 'GET').map((r) => r.path)).toEqual([
      '/siyan824/reloc3r-224/resolve/main/config.json',
      '/siyan824/reloc3r-224/resolve/main/model.safetensors',
    ]);

    await control.reset();
    const hit = await inWorker({ op: 'hit', backend, chunkBytes: CHUNK });
    expect(hit).toMatchObject({
      op: 'hit',
      found: true,
      kind: backend,
      size: golden.byteLength,
      sha256: goldenSha,
      urlScheme: 'blob:',
      tensors: 102,
    });
    expect(await control.requests()).toEqual([]);
    // ensureModel on a cache hit makes no request either (works offline).
    expect((await ensureModel(MODEL, await open(), { source: { endpoint } })).fromCache).toBe(true);
    expect(await control.requests()).toEqual([]);
  });

  it('onnxruntime-web loads the cached weights from the blob: URL (no page-side ArrayBuffer) and gives the golden poses', async () => {
    const m = await ensureModel(MODEL, await open(), { source: { endpoint } });
    const w = await (await open()).weightsForOrt(MODEL);
    expect(w.kind).toBe('url');
    const model = await Reloc3rModel.create({
      runtime: createOrtWebRuntime({ numThreads: 1 }),
      config: parseReloc3rConfig(m.config),
      index: m.index,
      weights: w.kind === 'url' ? w.url : '',
      backend: 'wasm',
      debugOutputs: true,
    });
    w.revoke();
    try {
      const err = await measureParity(
        model,
        await loadGoldenCase(GOLDEN_CASES[0], (p) => fetchShared(`golden/reloc3r-small/${p}`)),
      );
      for (const k of ['rot9', 't', 'pose'] as const) expect(err[k], k).toBeLessThanOrEqual(PARITY_TOLERANCE[k]);
    } finally {
      await model.dispose();
    }
  });

  it('hands the OPFS files behind the cached weights, in order, for access handles (none with Cache Storage)', async () => {
    const cache = await open();
    await ensureModel(MODEL, cache, { source: { endpoint } });
    const handles = await cache.weightsFileHandles(MODEL);
    if (backend === 'cache-storage') {
      expect(handles).toBeNull();
      return;
    }
    expect(handles?.length).toBe(Math.ceil(golden.byteLength / CHUNK));
    const files = await Promise.all((handles ?? []).map((h) => h.getFile()));
    const joined = await new Blob(files).arrayBuffer();
    expect(hex(await crypto.subtle.digest('SHA-256', joined))).toBe(goldenSha);
  });

  it('shows the cached size, and remove() deletes everything', async () => {
    const cache = await open();
    await ensureModel(MODEL, cache, { source: { endpoint } });
    expect(await cache.fileSize(MODEL, 'model.safetensors')).toBe(golden.byteLength);
    const [info] = await cache.list();
    expect(info.model).toBe(MODEL);
    expect(info.complete).toBe(true);
    const manifestSize = new TextEncoder().encode(JSON.stringify(await cache.readManifest(MODEL))).byteLength;
    expect(info.bytes).toBe(golden.byteLength + goldenConfigSize + manifestSize);
    const bytes = await cache.weightsForOrt(MODEL, { preferBytes: true });
    expect(bytes.kind).toBe('bytes');
    expect(bytes.kind === 'bytes' && hex(await crypto.subtle.digest('SHA-256', new Uint8Array(bytes.data)))).toBe(
      goldenSha,
    );

    await cache.remove(MODEL);
    expect(await cache.list()).toEqual([]);
    expect(await loadCachedModel(MODEL, await open())).toBeNull();
    await expect(cache.weightsForOrt(MODEL)).rejects.toBeInstanceOf(WeightsError);
  });

  it('resumes after a dropped connection with a Range request', async () => {
    await control.faults([{ file: 'model.safetensors', dropAfterBytes: 10_000_000, times: 1 }]);
    const m = await ensureModel(MODEL, await open(), { source: { endpoint }, retryDelayMs: 5 });
    expect(m.downloads[0].requests).toBe(2);
    const gets = (await control.requests()).filter((r) => r.method === 'GET' && r.path.endsWith('model.safetensors'));
    expect(gets).toHaveLength(2);
    expect(gets[0].dropped).toBe(true);
    expect(gets[1]).toMatchObject({ status: 206 });
    expect(Number(/^bytes=(\d+)-$/.exec(gets[1].range ?? '')?.[1])).toBeGreaterThan(0);
    // Cross-origin from the page: a single-range Range header is CORS-safelisted, so no preflight (no If-Range).
    expect((await control.requests()).filter((r) => r.method === 'OPTIONS')).toEqual([]);
    const hit = await inWorker({ op: 'hit', backend, chunkBytes: CHUNK });
    expect(hit).toMatchObject({ found: true, sha256: goldenSha });
  });

  it('a download killed mid-way (worker terminated, like a reload) resumes from the last committed chunk', async () => {
    await control.faults([{ file: 'model.safetensors', bytesPerSecond: 15_000_000, times: 1 }]);
    const killed = await inWorker({ op: 'ensure', endpoint, backend, chunkBytes: CHUNK }, (loaded, kill) => {
      if (loaded > 3 * CHUNK + 1_000_000) kill();
    });
    expect(killed.op).toBe('progress');
    await new Promise((r) => setTimeout(r, 300)); // let storage operations already handed to the browser settle
    const partial = (await (await open()).list())[0];
    expect(partial).toMatchObject({ model: MODEL, complete: false });
    expect(partial.bytes).toBeGreaterThanOrEqual(3 * CHUNK);

    await control.reset();
    const done = await inWorker({ op: 'ensure', endpoint, backend, chunkBytes: CHUNK });
    expect(done).toMatchObject({ op: 'ensured', fromCache: false, tensors: 102 });
    const gets = (await control.requests()).filter((r) => r.method === 'GET' && r.path.endsWith('model.safetensors'));
    expect(gets).toHaveLength(1);
    const from = Number(/^bytes=(\d+)-$/.exec(gets[0].range ?? '')?.[1]);
    expect(from).toBe(partial.bytes);
    expect(from % CHUNK).toBe(0); // the uncommitted chunk was lost with the killed realm, the committed ones kept
    expect(done.op === 'ensured' && done.resumedBytes).toBe(from);
    expect(await inWorker({ op: 'hit', backend, chunkBytes: CHUNK })).toMatchObject({ found: true, sha256: goldenSha });
  });

  it('two concurrent loads (two tabs) share one download through the Web Locks API', async () => {
    const [a, b] = await Promise.all([
      ensureModel(MODEL, await open(), { source: { endpoint } }),
      ensureModel(MODEL, await open(), { source: { endpoint } }),
    ]);
    expect([a.fromCache, b.fromCache].sort()).toEqual([false, true]);
    expect(
      (await control.requests()).filter((r) => r.method === 'GET' && r.path.endsWith('model.safetensors')),
    ).toHaveLength(1);
    expect(await inWorker({ op: 'hit', backend, chunkBytes: CHUNK })).toMatchObject({ found: true, sha256: goldenSha });
  });

  it('rejects an HTML page instead of the checkpoint and caches nothing', async () => {
    await control.faults([{ file: 'model.safetensors', notCheckpoint: 'html-as-binary' }]);
    const e = await ensureModel(MODEL, await open(), { source: { endpoint } }).catch((x: unknown) => x);
    expect(e).toBeInstanceOf(WeightsError);
    expect((e as WeightsError).code).toBe('not-checkpoint');
    expect((await (await open()).list()).every((m) => !m.complete)).toBe(true);
    expect(await loadCachedModel(MODEL, await open())).toBeNull();
  });

  it('says "not found at URL" on a 404', async () => {
    await control.faults([
      { file: 'model.safetensors', status: 404 },
      { file: 'Reloc3r-224.pth', status: 404 },
    ]);
    const e = (await ensureModel(MODEL, await open(), { source: { endpoint } }).catch(
      (x: unknown) => x,
    )) as WeightsError;
    expect(e.code).toBe('not-found');
    expect(e.message).toContain(`not found at ${endpoint}/siyan824/reloc3r-224/resolve/main/model.safetensors`);
  });
});
