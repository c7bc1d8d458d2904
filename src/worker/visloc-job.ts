/**
 * The worker side of a `visloc` request: src/pipeline/visloc.ts with the network engine on the loaded model,
 * each database / query File decoded and preprocessed here (injected `prepare`), every query's result posted as
 * soon as it is ready (`visloc-query`), then the summary for `visloc-done`.
 *
 * Token cache: the encoded database of the last request is kept (VislocCache) for the same database key, model
 * and resolution, including the images a cancelled run had already encoded; anything else frees it. Memory:
 * tokens are N x dec_dim float32 per image, 196 x 768 x 4 B = 0.57 MiB at 224 and 768 x 768 x 4 B = 2.25 MiB
 * at 512x384 for the official model.
 *
 * Persistent token cache (`deps.tokens`, src/pipeline/token-cache.ts; OPFS in the app): every database image is
 * hashed (SHA-256 of its file), looked up under the entry of this database name and model identity, resolution,
 * dtype and backend, and only the misses are decoded and encoded; their tokens are written back, and records of
 * images no longer in the database are dropped at the end of a run. A store that cannot be written degrades to
 * the worker's memory with a warning in the summary.
 */
import type { PreprocessedImage } from '../image/preprocess.ts';
import type { Reloc3rModel } from '../model/reloc3r-model.ts';
import { networkVislocEngine, type NetworkView } from '../pipeline/visloc-network.ts';
import {
  contentHash,
  DatabaseTokenCache,
  tokenEntryId,
  type TokenEntryMeta,
  type TokenIdentity,
} from '../pipeline/token-cache.ts';
import type { TokenStore } from '../weights/token-store.ts';
import {
  createEncodedDatabase,
  localizeQueries,
  releaseDatabase,
  type EncodedDatabase,
  type VislocEngine,
} from '../pipeline/visloc.ts';
import type { JobContext } from './job-queue.ts';
import { errorMessage } from '../common/error-message.ts';
import type { DtypePreference, Resolution, RunBackend, VislocRequest, VislocSummary, WorkerEvent } from './protocol.ts';

export interface VislocJobDeps {
  model: Reloc3rModel;
  backend: RunBackend;
  dtype: DtypePreference;
  label: string;
  post: (event: WorkerEvent) => void;
  prepare: (file: File, name: string, resolution: Resolution) => Promise<PreprocessedImage>;
  cache: VislocCache;
  /** The persistent token cache; absent: memory only (the worker's VislocCache). */
  tokens?: PersistentTokens;
}

export interface PersistentTokens {
  /** null: none here (`unavailableReason` says why). */
  store: TokenStore | null;
  unavailableReason: string | null;
  /** The loaded model's weights identity (catalog file size/ETag, or a local file's xxHash128). */
  modelIdentity(): Promise<string>;
  /** SHA-256 of an image file's bytes. */
  hashImage(file: File): Promise<string>;
}

/** SHA-256 of a File's bytes (the worker's `hashImage`). */
export async function hashFile(file: File): Promise<string> {
  return contentHash(new Uint8Array(await file.arrayBuffer()));
}

interface Held {
  key: string;
  model: Reloc3rModel;
  encoded: EncodedDatabase<NetworkView>;
}

/** The one encoded database the worker keeps between requests. */
export class VislocCache {
  private held: Held | null = null;

  /** The kept database for this key and model, or a new empty one (the old one is freed). */
  take(key: string, model: Reloc3rModel, make: () => EncodedDatabase<NetworkView>): EncodedDatabase<NetworkView> {
    if (this.held && this.held.key === key && this.held.model === model) return this.held.encoded;
    this.clear();
    this.held = { key, model, encoded: make() };
    return this.held.encoded;
  }

  clear(): void {
    if (this.held) {
      const { model, encoded } = this.held;
      releaseDatabase(
        networkVislocEngine(model, () => Promise.reject(new Error('released'))),
        encoded,
      );
    }
    this.held = null;
  }
}

export async function runVislocJob(req: VislocRequest, ctx: JobContext, deps: VislocJobDeps): Promise<VislocSummary> {
  const id = req.requestId;
  const t0 = performance.now();
  // Images are named `db:i` / `q:i` for the engine; the Files of this request back them.
  const files = new Map<string, File>();
  req.database.forEach((d, i) => files.set(`db:${i}`, d.file));
  req.queries.forEach((q, i) => files.set(`q:${i}`, q.file));
  const encoded = deps.cache.take(`${req.databaseKey}|${req.resolution}`, deps.model, () =>
    createEncodedDatabase<NetworkView>(
      req.database.map((d, i) => ({ name: d.name, file: `db:${i}`, camToWorld: d.camToWorld })),
    ),
  );
  const tokenCache = deps.tokens ? await openTokenCache(req, ctx, deps, deps.tokens) : null;
  let encodedNow = 0;
  const msBefore = encoded.encodeMs;
  const engine: VislocEngine<NetworkView> = networkVislocEngine(
    deps.model,
    async (im) => {
      ctx.checkpoint();
      const file = files.get(im.file);
      if (!file) throw new Error(`no file for ${im.name}`);
      if (im.file.startsWith('db:')) encodedNow++;
      return deps.prepare(file, im.name, req.resolution);
    },
    deps.label,
    tokenCache
      ? {
          load: (im) => tokenCache.cache.load(tokenCache.hashes[Number(im.file.slice(3))]),
          save: (im, record) => tokenCache.cache.save(tokenCache.hashes[Number(im.file.slice(3))], record),
        }
      : undefined,
  );
  const queries = req.queries.map((q, i) => ({ name: q.name, file: `q:${i}` }));
  deps.post({ type: 'progress', requestId: id, stage: 'visloc', message: 'Encoding the database…' });
  const run = localizeQueries(engine, encoded, queries, {
    retrieval: req.retrieval,
    robust: req.robust,
    signal: ctx.signal,
    onDatabase: (p) =>
      deps.post({
        type: 'progress',
        requestId: id,
        stage: 'visloc',
        message: `Encoding database image ${p.done} of ${p.total}…`,
      }),
  });
  let done = 0;
  try {
    for await (const result of run) {
      done++;
      deps.post({ type: 'visloc-query', requestId: id, result, done, total: queries.length });
      ctx.checkpoint();
    }
  } finally {
    // Also after a cancel: what was encoded is kept, and the entry's meta says what it belongs to.
    if (tokenCache) await tokenCache.cache.finish(tokenCache.meta(), tokenCache.hashes);
  }
  const stats = tokenCache?.cache.stats;
  return {
    queries: queries.length,
    databaseImages: req.database.length,
    databaseEncoded: encodedNow,
    tokenCache: stats
      ? {
          location: stats.location,
          fromCache: stats.fromCache,
          stored: stats.stored,
          bytes: stats.location === 'memory' ? 0 : await entryBytes(deps.tokens?.store ?? null, tokenCache.cache.entry),
          warning: stats.warning,
        }
      : null,
    databaseEncodeMs: encoded.encodeMs - msBefore,
    resolution: req.resolution,
    backend: deps.backend,
    dtype: deps.dtype,
    model: deps.label,
    elapsedMs: performance.now() - t0,
  };
}

async function openTokenCache(
  req: VislocRequest,
  ctx: JobContext,
  deps: VislocJobDeps,
  tokens: PersistentTokens,
): Promise<{ cache: DatabaseTokenCache; hashes: string[]; meta: () => TokenEntryMeta }> {
  const id = req.requestId;
  deps.post({
    type: 'progress',
    requestId: id,
    stage: 'visloc',
    message: 'Identifying the model for the token cache…',
  });
  let model: string | null = null;
  let unavailable = tokens.unavailableReason;
  try {
    model = await tokens.modelIdentity();
  } catch (e) {
    unavailable = `the model could not be identified for the token cache (${errorMessage(e)}), so its tokens are kept in memory only`;
  }
  ctx.checkpoint();
  const identity: TokenIdentity = {
    model: model ?? 'unidentified',
    resolution: req.resolution,
    dtype: deps.dtype,
    backend: deps.backend,
  };
  const hashes: string[] = [];
  for (const [i, d] of req.database.entries()) {
    ctx.checkpoint();
    if (i % 16 === 0)
      deps.post({
        type: 'progress',
        requestId: id,
        stage: 'visloc',
        message: `Hashing database image ${i + 1} of ${req.database.length} (token cache)…`,
      });
    hashes.push(await tokens.hashImage(d.file));
  }
  const entry = await tokenEntryId(req.databaseName, identity);
  const cache = new DatabaseTokenCache(model === null ? null : tokens.store, entry, identity, unavailable);
  const meta = (): TokenEntryMeta => ({
    version: 1,
    database: req.databaseName,
    modelLabel: deps.label,
    identity,
    images: req.database.length,
    updatedAt: new Date().toISOString(),
  });
  return { cache, hashes, meta };
}

async function entryBytes(store: TokenStore | null, entry: string): Promise<number> {
  if (!store) return 0;
  try {
    return (await store.list()).find((e) => e.id === entry)?.bytes ?? 0;
  } catch {
    return 0;
  }
}
