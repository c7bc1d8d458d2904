/**
 * The worker's visloc job (web/worker/visloc-job.ts) in Node with the small golden model on onnxruntime-node:
 * results stream one per query and equal the pipeline run directly on the same images; the encoded database is
 * kept for the next request with the same key and model (nothing re-encoded, same poses), including what a
 * cancelled run had encoded; another key starts afresh. With a persistent token store, a fresh worker cache (a
 * reload) re-encodes nothing and gives bit-identical poses; a changed image re-encodes that one image only.
 */
import { readdirSync, readFileSync } from 'node:fs';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { maxAbsDiff } from '../../src/geometry/mat4.ts';
import { decodeImageFile } from '../../src/image/decode-node.ts';
import { preprocessImage } from '../../src/image/preprocess.ts';
import type { Reloc3rModel } from '../../src/model/reloc3r-model.ts';
import { ortNodeRuntime } from '../../src/model/runtime/ort-node.ts';
import { networkVislocEngine } from '../../src/pipeline/visloc-network.ts';
import {
  createEncodedDatabase,
  localizeQueries,
  releaseDatabase,
  type LocalizedQuery,
} from '../../src/pipeline/visloc.ts';
import { JobQueue } from '../../src/worker/job-queue.ts';
import type { VislocRequest, WorkerEvent } from '../../src/worker/protocol.ts';
import { runVislocJob, VislocCache, type VislocJobDeps } from '../../src/worker/visloc-job.ts';
import { contentHash } from '../../src/pipeline/token-cache.ts';
import { MemoryTokenStore } from '../support/memory-token-store.ts';
import { dataDir } from '../support/paths.ts';
import { camToWorldOf, loadGt } from '../support/real-gt.ts';
import { buildModel, smallModelFiles } from '../support/small-model.ts';

const dir = join(dataDir, 'tum_fr3_long_office', 'rgb_1hz');
const names = readdirSync(dir)
  .filter((n) => n.endsWith('.png'))
  .sort();
const gt = loadGt('tum_fr3_long_office');
const pose = (n: string) => camToWorldOf(gt.views.find((v) => v.image === `rgb_1hz/${n}`) as never);
/** A File named by the frame's path (the Node stand-in decodes from the path). */
const fileFor = (n: string): File => new File([new Uint8Array(1)], join(dir, n));
const dbNames = [0, 3, 6, 9, 12].map((i) => names[i]);
const queryNames = [2, 7].map((i) => names[i]);
let model: Reloc3rModel;

function request(id: number, key = 'db-1'): VislocRequest {
  return {
    type: 'visloc',
    requestId: id,
    database: dbNames.map((n) => ({ name: n, file: fileFor(n), camToWorld: pose(n) })),
    databaseKey: key,
    databaseName: 'office',
    queries: queryNames.map((n) => ({ name: n, file: fileFor(n) })),
    retrieval: { kind: 'tokens', top: 2 },
    robust: false,
    resolution: 224,
  };
}

function deps(cache: VislocCache, events: WorkerEvent[], counter: { prepared: number }): VislocJobDeps {
  return {
    model,
    backend: 'wasm',
    dtype: 'fp32',
    label: 'small',
    post: (e) => events.push(e),
    prepare: async (file) => {
      counter.prepared++;
      return preprocessImage(await decodeImageFile(file.name), 224);
    },
    cache,
  };
}

beforeAll(async () => {
  const { config, bytes } = await smallModelFiles();
  model = await buildModel(ortNodeRuntime, bytes, config, { debugOutputs: false });
});
afterAll(async () => model?.dispose());

describe('runVislocJob', () => {
  it('streams one result per query, equal to the pipeline; a second request re-encodes no database image', async () => {
    const engine = networkVislocEngine(model, async (im) => preprocessImage(await decodeImageFile(im.file), 224));
    const db = createEncodedDatabase(dbNames.map((n) => ({ name: n, file: join(dir, n), camToWorld: pose(n) })));
    const direct: LocalizedQuery[] = [];
    for await (const r of localizeQueries(
      engine,
      db,
      queryNames.map((n) => ({ name: n, file: join(dir, n) })),
      { retrieval: { kind: 'tokens', top: 2 } },
    ))
      direct.push(r);
    releaseDatabase(engine, db);

    const cache = new VislocCache();
    const queue = new JobQueue();
    const events: WorkerEvent[] = [];
    const count = { prepared: 0 };
    const first = await queue.add(1, (ctx) => runVislocJob(request(1), ctx, deps(cache, events, count))).outcome;
    expect(first.status).toBe('done');
    if (first.status !== 'done') return;
    expect(first.value).toMatchObject({ queries: 2, databaseImages: 5, databaseEncoded: 5 });
    const results = events.flatMap((e) => (e.type === 'visloc-query' ? [e.result] : []));
    expect(results.map((r) => r.name)).toEqual(queryNames);
    results.forEach((r, i) => {
      expect(r.retrieved.map((x) => x.name)).toEqual(direct[i].retrieved.map((x) => x.name));
      expect(maxAbsDiff(r.camToWorld, direct[i].camToWorld)).toBeLessThan(1e-12);
    });
    expect(count.prepared).toBe(7);

    const again: WorkerEvent[] = [];
    const second = await queue.add(2, (ctx) => runVislocJob(request(2), ctx, deps(cache, again, count))).outcome;
    expect(second.status === 'done' && second.value.databaseEncoded).toBe(0);
    expect(count.prepared).toBe(9); // only the two queries
    const results2 = again.flatMap((e) => (e.type === 'visloc-query' ? [e.result] : []));
    results2.forEach((r, i) => expect(maxAbsDiff(r.camToWorld, results[i].camToWorld)).toBe(0));

    const other = await queue.add(3, (ctx) => runVislocJob(request(3, 'db-2'), ctx, deps(cache, [], count))).outcome;
    expect(other.status === 'done' && other.value.databaseEncoded).toBe(5);
    cache.clear();
  });

  it('a cancel mid-database ends the job as cancelled; the next request keeps what was encoded', async () => {
    const cache = new VislocCache();
    const queue = new JobQueue();
    const events: WorkerEvent[] = [];
    const count = { prepared: 0 };
    const d = deps(cache, events, count);
    const { outcome } = queue.add(5, (ctx) =>
      runVislocJob(request(5), ctx, {
        ...d,
        post: (e) => {
          events.push(e);
          if (e.type === 'progress' && e.message.startsWith('Encoding database image 2 ')) queue.cancel(5);
        },
      }),
    );
    expect(await outcome).toEqual({ status: 'cancelled', wasRunning: true });
    expect(events.some((e) => e.type === 'visloc-query')).toBe(false);
    const next = await queue.add(6, (ctx) => runVislocJob(request(6), ctx, deps(cache, [], count))).outcome;
    expect(next.status === 'done' && next.value.databaseEncoded).toBe(3);
    cache.clear();
  });
});

describe('runVislocJob with a persistent token store', () => {
  const withStore = (d: VislocJobDeps, store: MemoryTokenStore): VislocJobDeps => ({
    ...d,
    tokens: {
      store,
      unavailableReason: null,
      modelIdentity: () => Promise.resolve('small-golden'),
      hashImage: (file) => contentHash(readFileSync(file.name)),
    },
  });
  const posesOf = (events: WorkerEvent[]) => events.flatMap((e) => (e.type === 'visloc-query' ? [e.result] : []));

  it('a fresh worker cache reads every database image back: 0 encodes, bit-identical poses; a changed image re-encodes one', async () => {
    const store = new MemoryTokenStore();
    const queue = new JobQueue();
    const count = { prepared: 0 };
    const firstEvents: WorkerEvent[] = [];
    const first = await queue.add(1, (ctx) =>
      runVislocJob(request(1), ctx, withStore(deps(new VislocCache(), firstEvents, count), store)),
    ).outcome;
    expect(first.status === 'done' && first.value.databaseEncoded).toBe(5);
    expect(first.status === 'done' && first.value.tokenCache).toMatchObject({ fromCache: 0, stored: 5, warning: null });
    // 5 records of [196 tokens x dec_dim] float32 plus their headers and the meta file.
    const bytes = first.status === 'done' ? (first.value.tokenCache?.bytes ?? 0) : 0;
    expect(bytes).toBeGreaterThan(5 * 196 * model.config.decEmbedDim * 4);

    const reload = new VislocCache();
    const againEvents: WorkerEvent[] = [];
    const before = count.prepared;
    const again = await queue.add(2, (ctx) =>
      runVislocJob(request(2), ctx, withStore(deps(reload, againEvents, count), store)),
    ).outcome;
    expect(again.status === 'done' && again.value.databaseEncoded).toBe(0);
    expect(again.status === 'done' && again.value.tokenCache).toMatchObject({ fromCache: 5, stored: 0, bytes });
    expect(count.prepared - before).toBe(2); // the two queries only
    const a = posesOf(firstEvents);
    posesOf(againEvents).forEach((r, i) => {
      expect(r.retrieved).toEqual(a[i].retrieved);
      expect(r.camToWorld).toEqual(a[i].camToWorld);
      expect(r.T_dbFromQuery).toEqual(a[i].T_dbFromQuery);
    });
    reload.clear();

    // Database image 2 now holds another frame's bytes (same name): only it is encoded again.
    const changed = request(3, 'db-1-changed');
    changed.database[2] = { ...changed.database[2], file: fileFor(names[7]) };
    const third = await queue.add(3, (ctx) =>
      runVislocJob(changed, ctx, withStore(deps(new VislocCache(), [], count), store)),
    ).outcome;
    expect(third.status === 'done' && third.value.databaseEncoded).toBe(1);
    expect(third.status === 'done' && third.value.tokenCache).toMatchObject({ fromCache: 4, stored: 1 });
    // The replaced image's record is dropped: one entry, 5 records.
    expect((await store.list()).map((e) => e.records)).toEqual([5]);
  });

  it('a store that cannot be written: the run completes from memory and says why', async () => {
    const store = new MemoryTokenStore();
    store.failWrites = new Error('storage full');
    const done = await new JobQueue().add(1, (ctx) =>
      runVislocJob(request(1), ctx, withStore(deps(new VislocCache(), [], { prepared: 0 }), store)),
    ).outcome;
    expect(done.status).toBe('done');
    if (done.status !== 'done') return;
    expect(done.value.databaseEncoded).toBe(5);
    expect(done.value.tokenCache).toMatchObject({ location: 'memory', stored: 0, bytes: 0 });
    expect(done.value.tokenCache?.warning).toMatch(/storage full.*kept in memory/);
  });

  it('a model that cannot be identified: memory only, with the reason, and nothing read or written', async () => {
    const store = new MemoryTokenStore();
    const d = withStore(deps(new VislocCache(), [], { prepared: 0 }), store);
    const done = await new JobQueue().add(1, (ctx) =>
      runVislocJob(request(1), ctx, {
        ...d,
        tokens: { ...d.tokens!, modelIdentity: () => Promise.reject(new Error('blob gone')) },
      }),
    ).outcome;
    expect(done.status === 'done' && done.value.tokenCache).toMatchObject({ location: 'memory', fromCache: 0 });
    expect(done.status === 'done' && done.value.tokenCache?.warning).toMatch(
      /could not be identified for the token cache \(blob gone\)/,
    );
    expect(store.files.size).toBe(0);
  });
});
