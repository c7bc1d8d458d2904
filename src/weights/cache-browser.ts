/**
 * Browser weights cache, usable in a window or a worker (no DOM): the Origin Private File System when it can be
 * written (streams to disk, fine for GB files), else Cache Storage. A file is kept as numbered chunks
 * (`chunkBytes`, default 64 MiB): each chunk is committed when full, so a download interrupted by a reload resumes
 * from the last committed chunk, and a complete file is a `Blob` made of the chunk files (disk-backed; never one
 * big ArrayBuffer). ORT gets it as a `blob:` URL (or bytes when under 2 GB and asked for).
 */
import {
  assertSafeName,
  MANIFEST_FILE,
  parseManifest,
  type CachedModelInfo,
  type ModelManifest,
  type WeightsCache,
} from './cache.ts';
import type { DownloadTarget, DownloadWriter, PartialState } from './download.ts';
import { WeightsError } from './errors.ts';
import { blobSource, type ClosableByteSource } from '../checkpoint/byte-source.ts';

export type BrowserBackend = 'opfs' | 'cache-storage';

export interface BrowserCacheOptions {
  /** Default 'auto': OPFS when writable, else Cache Storage. */
  backend?: 'auto' | BrowserBackend;
  /** OPFS folder / Cache Storage name (default 'reloc3r-weights'). */
  name?: string;
  /** Bytes per committed chunk (default 64 MiB): at most this much is lost when a page reloads mid-download. */
  chunkBytes?: number;
}

/** What ORT's `externalData[].data` takes: a URL string (any size) or bytes (under 2 GB). */
export type OrtWeightsData =
  | { kind: 'url'; url: string; size: number; revoke(): void }
  | { kind: 'bytes'; data: Uint8Array; size: number; revoke(): void };

/** Largest ArrayBuffer Chrome allocates (toolchain.md §4.4). */
export const MAX_ARRAY_BUFFER_BYTES = 0x7fe00000;

/** A flat store of blobs addressed by '/'-separated paths. */
export interface BlobSink {
  write(b: Uint8Array): Promise<void>;
  close(): Promise<void>;
  abort(): Promise<void>;
}
export interface BlobStore {
  create(path: string): Promise<BlobSink>;
  get(path: string): Promise<Blob | null>;
  /** Every path under `prefix` ('' for all). */
  list(prefix: string): Promise<string[]>;
  /** Deletes `prefix` and everything under it. */
  remove(prefix: string): Promise<void>;
}

export const putBytes = async (store: BlobStore, path: string, bytes: Uint8Array): Promise<void> => {
  const sink = await store.create(path);
  await sink.write(bytes);
  await sink.close();
};

export class OpfsStore implements BlobStore {
  constructor(private readonly root: FileSystemDirectoryHandle) {}

  private async dir(parts: string[], create: boolean): Promise<FileSystemDirectoryHandle | null> {
    let d = this.root;
    for (const p of parts) {
      try {
        d = await d.getDirectoryHandle(p, { create });
      } catch {
        return null;
      }
    }
    return d;
  }

  async create(path: string): Promise<BlobSink> {
    const parts = path.split('/');
    const d = await this.dir(parts.slice(0, -1), true);
    if (!d) throw new Error(`cannot create folder for ${path}`);
    const fh = await d.getFileHandle(parts[parts.length - 1], { create: true });
    const w = await fh.createWritable({ keepExistingData: false });
    return { write: (b) => w.write(b as Uint8Array<ArrayBuffer>), close: () => w.close(), abort: () => w.abort() };
  }

  /** The file handle at `path` (for synchronous access handles), or null. */
  async fileHandle(path: string): Promise<FileSystemFileHandle | null> {
    const parts = path.split('/');
    const d = await this.dir(parts.slice(0, -1), false);
    try {
      return d ? await d.getFileHandle(parts[parts.length - 1]) : null;
    } catch {
      return null;
    }
  }

  async get(path: string): Promise<Blob | null> {
    const parts = path.split('/');
    const d = await this.dir(parts.slice(0, -1), false);
    try {
      return d ? await (await d.getFileHandle(parts[parts.length - 1])).getFile() : null;
    } catch {
      return null;
    }
  }

  async list(prefix: string): Promise<string[]> {
    const out: string[] = [];
    const walk = async (d: FileSystemDirectoryHandle, at: string): Promise<void> => {
      for await (const [name, h] of d.entries()) {
        const p = at ? `${at}/${name}` : name;
        if (h.kind === 'directory') await walk(h as FileSystemDirectoryHandle, p);
        else out.push(p);
      }
    };
    const parts = prefix ? prefix.split('/') : [];
    const d = await this.dir(parts, false);
    if (d) await walk(d, prefix);
    return out;
  }

  async remove(prefix: string): Promise<void> {
    const parts = prefix.split('/');
    const d = await this.dir(parts.slice(0, -1), false);
    await d?.removeEntry(parts[parts.length - 1], { recursive: true }).catch(() => undefined);
  }
}

class CacheStorageStore implements BlobStore {
  private static readonly BASE = 'https://reloc3r-weights.invalid/';
  constructor(private readonly cache: Cache) {}
  private url(path: string): string {
    return CacheStorageStore.BASE + path;
  }

  async create(path: string): Promise<BlobSink> {
    // The body streams into the cache entry, which appears only once the stream closes.
    const ts = new TransformStream<Uint8Array, Uint8Array>();
    const put = this.cache.put(
      this.url(path),
      new Response(ts.readable as ReadableStream<Uint8Array<ArrayBuffer>>, {
        headers: { 'Content-Type': 'application/octet-stream' },
      }),
    );
    put.catch(() => undefined);
    const w = ts.writable.getWriter();
    return {
      write: async (b) => {
        await w.ready;
        await w.write(b);
      },
      close: async () => {
        await w.close();
        await put;
      },
      abort: async () => {
        await w.abort().catch(() => undefined);
      },
    };
  }

  async get(path: string): Promise<Blob | null> {
    const r = await this.cache.match(this.url(path));
    return r ? r.blob() : null;
  }

  async list(prefix: string): Promise<string[]> {
    const base = CacheStorageStore.BASE;
    return (await this.cache.keys())
      .map((r) => r.url)
      .filter((u) => u.startsWith(base + prefix))
      .map((u) => decodeURI(u.slice(base.length)));
  }

  async remove(prefix: string): Promise<void> {
    for (const p of await this.list(prefix)) {
      if (p === prefix || p.startsWith(`${prefix}/`)) await this.cache.delete(this.url(p));
    }
  }
}

/** Saved next to a file's chunks: the download's validators plus the committed chunk sizes. */
interface FileState extends PartialState {
  chunks: number[];
  complete: boolean;
}

const chunkPath = (model: string, file: string, i: number): string => `${model}/${file}/c${String(i).padStart(6, '0')}`;
const statePath = (model: string, file: string): string => `${model}/${file}.state.json`;
const sum = (xs: number[]): number => xs.reduce((a, b) => a + b, 0);

class BrowserTarget implements DownloadTarget {
  constructor(
    private readonly cache: BrowserWeightsCache,
    private readonly model: string,
    private readonly file: string,
  ) {}

  async loadPartial(): Promise<{ bytes: number; state: PartialState } | null> {
    const s = await this.cache.readState(this.model, this.file);
    if (!s || s.complete) return null;
    return { bytes: sum(s.chunks), state: { url: s.url, etag: s.etag, lastModified: s.lastModified, total: s.total } };
  }

  async openWriter(offset: number, partial: PartialState): Promise<DownloadWriter> {
    const store = this.cache.store;
    let state: FileState;
    const old = await this.cache.readState(this.model, this.file);
    if (offset === 0 || !old || sum(old.chunks) !== offset) {
      if (offset !== 0)
        throw new Error(`cannot resume at ${offset}: the cache holds ${old ? sum(old.chunks) : 0} bytes`);
      await store.remove(`${this.model}/${this.file}`);
      state = { ...partial, chunks: [], complete: false };
    } else {
      state = { ...old, ...partial, chunks: [...old.chunks], complete: false };
    }
    await this.cache.writeState(this.model, this.file, state);
    const chunkBytes = this.cache.chunkBytes;
    let sink: BlobSink | null = null;
    let inChunk = 0;
    const commit = async (): Promise<void> => {
      if (!sink) return;
      const s = sink;
      sink = null;
      if (inChunk === 0) {
        await s.abort();
        return;
      }
      await s.close();
      state.chunks.push(inChunk);
      inChunk = 0;
      await this.cache.writeState(this.model, this.file, state);
    };
    return {
      write: async (b) => {
        let at = 0;
        while (at < b.byteLength) {
          sink ??= await store.create(chunkPath(this.model, this.file, state.chunks.length));
          const n = Math.min(b.byteLength - at, chunkBytes - inChunk);
          await sink.write(b.subarray(at, at + n));
          inChunk += n;
          at += n;
          if (inChunk >= chunkBytes) await commit();
        }
      },
      close: commit,
    };
  }

  async complete(size: number): Promise<void> {
    const s = await this.cache.readState(this.model, this.file);
    if (!s || sum(s.chunks) !== size)
      throw new Error(`the cache holds ${s ? sum(s.chunks) : 0} bytes, expected ${size}`);
    await this.cache.writeState(this.model, this.file, { ...s, total: size, complete: true });
  }

  async ensureSpace(bytes: number): Promise<void> {
    const e = await BrowserWeightsCache.estimate();
    if (e && e.quota > 0 && e.quota - e.usage < bytes) {
      const mb = (n: number): string => (n / 1e6).toFixed(0);
      throw new WeightsError(
        'storage',
        `not enough browser storage for ${this.file}: ${mb(bytes)} MB needed, ${mb(e.quota - e.usage)} MB available to this site`,
      );
    }
  }

  async discardPartial(): Promise<void> {
    const s = await this.cache.readState(this.model, this.file);
    if (s?.complete) return;
    await this.cache.store.remove(`${this.model}/${this.file}`);
    await this.cache.store.remove(statePath(this.model, this.file));
  }
}

export class BrowserWeightsCache implements WeightsCache {
  constructor(
    readonly kind: BrowserBackend,
    /** @internal */ readonly store: BlobStore,
    readonly chunkBytes: number,
  ) {}

  /** @internal */
  async readState(model: string, file: string): Promise<FileState | null> {
    const b = await this.store.get(statePath(model, file));
    if (!b) return null;
    try {
      const s = JSON.parse(await b.text()) as FileState;
      return Array.isArray(s.chunks) ? s : null;
    } catch {
      return null;
    }
  }

  /** @internal */
  async writeState(model: string, file: string, state: FileState): Promise<void> {
    await putBytes(this.store, statePath(model, file), new TextEncoder().encode(JSON.stringify(state)));
  }

  async readManifest(model: string): Promise<ModelManifest | null> {
    assertSafeName(model, 'model');
    const b = await this.store.get(`${model}/${MANIFEST_FILE}`);
    return b ? parseManifest(await b.text()) : null;
  }

  async writeManifest(manifest: ModelManifest): Promise<void> {
    assertSafeName(manifest.model, 'model');
    await putBytes(
      this.store,
      `${manifest.model}/${MANIFEST_FILE}`,
      new TextEncoder().encode(JSON.stringify(manifest)),
    );
  }

  /** A complete cached file as one Blob (disk-backed chunks), or null. */
  async getFile(model: string, file: string): Promise<Blob | null> {
    assertSafeName(model, 'model');
    assertSafeName(file, 'file');
    const s = await this.readState(model, file);
    if (s?.complete) {
      const parts: Blob[] = [];
      for (let i = 0; i < s.chunks.length; i++) {
        const c = await this.store.get(chunkPath(model, file, i));
        if (!c || c.size !== s.chunks[i]) return null;
        parts.push(c);
      }
      return new Blob(parts, { type: 'application/octet-stream' });
    }
    return this.store.get(`${model}/${file}`); // small files are stored whole
  }

  async fileSize(model: string, file: string): Promise<number | null> {
    return (await this.getFile(model, file))?.size ?? null;
  }

  target(model: string, file: string): DownloadTarget {
    assertSafeName(model, 'model');
    assertSafeName(file, 'file');
    return new BrowserTarget(this, model, file);
  }

  async readSmallFile(model: string, file: string): Promise<Uint8Array | null> {
    const b = await this.getFile(model, file);
    return b ? new Uint8Array(await b.arrayBuffer()) : null;
  }

  async writeSmallFile(model: string, file: string, bytes: Uint8Array): Promise<void> {
    assertSafeName(model, 'model');
    assertSafeName(file, 'file');
    await putBytes(this.store, `${model}/${file}`, bytes);
  }

  async openRange(model: string, file: string): Promise<ClosableByteSource> {
    const blob = await this.getFile(model, file);
    if (!blob) throw new WeightsError('storage', `${file} of ${model} is not in the cache`);
    return { ...blobSource(blob), close: async () => undefined };
  }

  /** The cached weights file of `model` (an OPFS File: disk-backed, slices are read on demand). */
  async weightsBlob(model: string): Promise<Blob> {
    const manifest = await this.readManifest(model);
    if (!manifest) throw new WeightsError('storage', `${model} is not in the cache`);
    const blob = await this.getFile(model, manifest.weightsFile);
    if (!blob)
      throw new WeightsError(
        'storage',
        `the cached ${manifest.weightsFile} of ${model} is incomplete; remove it and download again`,
      );
    return blob;
  }

  /**
   * The OPFS file handles of the cached weights file of `model`, in order (its chunks, or the one file), which
   * together hold weightsBlob's bytes; null with the Cache Storage backend or when a chunk is missing.
   */
  async weightsFileHandles(model: string): Promise<FileSystemFileHandle[] | null> {
    if (!(this.store instanceof OpfsStore)) return null;
    const manifest = await this.readManifest(model);
    if (!manifest) return null;
    const file = manifest.weightsFile;
    const s = await this.readState(model, file);
    const paths = s?.complete ? s.chunks.map((_, i) => chunkPath(model, file, i)) : [`${model}/${file}`];
    const handles: FileSystemFileHandle[] = [];
    for (const p of paths) {
      const h = await this.store.fileHandle(p);
      if (!h) return null;
      handles.push(h);
    }
    return handles;
  }

  /**
   * The weights file for ORT's `externalData` (`{ path: <location in the graph>, data }`): by default a `blob:` URL,
   * which ORT fetches itself (no page-side ArrayBuffer, so no 2 GB limit); with `preferBytes`, a Uint8Array when
   * the file is under `MAX_ARRAY_BUFFER_BYTES`. Call `revoke()` once the session is created.
   */
  async weightsForOrt(model: string, options: { preferBytes?: boolean } = {}): Promise<OrtWeightsData> {
    const blob = await this.weightsBlob(model);
    if (options.preferBytes && blob.size < MAX_ARRAY_BUFFER_BYTES) {
      return {
        kind: 'bytes',
        data: new Uint8Array(await blob.arrayBuffer()),
        size: blob.size,
        revoke: () => undefined,
      };
    }
    const url = URL.createObjectURL(blob);
    return { kind: 'url', url, size: blob.size, revoke: () => URL.revokeObjectURL(url) };
  }

  async remove(model: string): Promise<void> {
    assertSafeName(model, 'model');
    await this.store.remove(model);
  }

  async list(): Promise<CachedModelInfo[]> {
    const paths = await this.store.list('');
    const models = [...new Set(paths.map((p) => p.split('/')[0]))].sort();
    const out: CachedModelInfo[] = [];
    for (const model of models) {
      let bytes = 0;
      for (const p of paths) {
        if (!p.startsWith(`${model}/`)) continue;
        const rest = p.slice(model.length + 1);
        if (rest.endsWith('.state.json')) {
          const s = await this.readState(model, rest.slice(0, -'.state.json'.length));
          bytes += s ? sum(s.chunks) : 0;
        } else if (!rest.includes('/')) {
          bytes += (await this.store.get(p))?.size ?? 0;
        }
      }
      const manifest = await this.readManifest(model);
      out.push({ model, bytes, complete: manifest !== null, manifest });
    }
    return out;
  }

  /** Exclusive per-model lock across tabs and workers of this origin (Web Locks API; a no-op where absent). */
  async withLock<T>(model: string, fn: () => Promise<T>, signal?: AbortSignal): Promise<T> {
    const locks = typeof navigator !== 'undefined' ? navigator.locks : undefined;
    if (!locks) return fn();
    return locks.request(`reloc3r-weights:${model}`, { mode: 'exclusive', signal }, () => fn()) as Promise<T>;
  }

  /** Asks the browser not to evict the cache under storage pressure (may be refused silently). */
  static async requestPersistence(): Promise<boolean> {
    return (await navigator.storage?.persist?.()) ?? false;
  }

  /** Usage and quota of this origin's storage, in bytes. */
  static async estimate(): Promise<{ usage: number; quota: number } | null> {
    const e = await navigator.storage?.estimate?.();
    return e ? { usage: e.usage ?? 0, quota: e.quota ?? 0 } : null;
  }
}

/** The OPFS folder `name` as a BlobStore, or null where OPFS cannot be written. */
export async function openOpfs(name: string): Promise<OpfsStore | null> {
  try {
    if (typeof navigator === 'undefined' || !navigator.storage?.getDirectory) return null;
    const root = await (await navigator.storage.getDirectory()).getDirectoryHandle(name, { create: true });
    // Some browsers expose OPFS without createWritable (it is then only writable from workers): probe it.
    const probe = await root.getFileHandle('.probe', { create: true });
    if (typeof probe.createWritable !== 'function') return null;
    const w = await probe.createWritable();
    await w.close();
    await root.removeEntry('.probe');
    return new OpfsStore(root);
  } catch {
    return null;
  }
}

/** Opens the persistent browser cache (OPFS, else Cache Storage). */
export async function openBrowserWeightsCache(options: BrowserCacheOptions = {}): Promise<BrowserWeightsCache> {
  const name = options.name ?? 'reloc3r-weights';
  const chunkBytes = options.chunkBytes ?? 64 * 1024 * 1024;
  const want = options.backend ?? 'auto';
  if (want !== 'cache-storage') {
    const opfs = await openOpfs(name);
    if (opfs) return new BrowserWeightsCache('opfs', opfs, chunkBytes);
    if (want === 'opfs') throw new WeightsError('storage', 'the Origin Private File System is not writable here');
  }
  if (typeof caches !== 'undefined') {
    return new BrowserWeightsCache('cache-storage', new CacheStorageStore(await caches.open(name)), chunkBytes);
  }
  throw new WeightsError(
    'storage',
    'no persistent storage for the weights here (OPFS and Cache Storage are unavailable; a private window?)',
  );
}
