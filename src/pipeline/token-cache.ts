/**
 * The persistent database token cache, platform-free part (the store is src/weights/token-store.ts; the browser's
 * is OPFS). A database image's encoder tokens depend on its bytes, the model's weights and architecture, the
 * resolution, and the backend and dtype that ran the encoder, so a record is found by exactly those: the entry
 * (one per database name and model identity, resolution, dtype, backend) and, inside it, the SHA-256 of the image
 * file. Each record repeats its full key in its header, and a record whose key, shape or length does not match is
 * a miss (re-encoded and overwritten), never a wrong answer.
 *
 * Record bytes: "R3TOKENS" | u32 version (1) | u32 header length H | H bytes of JSON {key, rows, cols, dim} |
 * zero padding to a multiple of 4 | rows*cols*dim float32, little-endian.
 */
import { errorMessage } from '../common/error-message.ts';
import type { TokenStore } from '../weights/token-store.ts';

/** What, besides the image, changes the tokens. */
export interface TokenIdentity {
  /** The weights' identity: a catalog model with its file's size/ETag, or a local file's xxHash128 (and its config). */
  model: string;
  resolution: number;
  dtype: string;
  backend: string;
}

/** One image's encoder output: [rows*cols, dim] float32. */
export interface TokenRecord {
  rows: number;
  cols: number;
  dim: number;
  data: Float32Array;
}

/** The meta file of one entry: what Settings lists. */
export interface TokenEntryMeta {
  version: 1;
  database: string;
  /** The model as the user knows it (catalog id or file name). */
  modelLabel: string;
  identity: TokenIdentity;
  /** Database images at the last write. */
  images: number;
  updatedAt: string;
}

const MAGIC = 'R3TOKENS';
const VERSION = 1;

export class TokenRecordError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'TokenRecordError';
  }
}

const hex = (digest: ArrayBuffer): string =>
  Array.from(new Uint8Array(digest), (b) => b.toString(16).padStart(2, '0')).join('');

/** SHA-256 of some bytes (SubtleCrypto: in every browser, worker and Node 20), lower-case hex. */
export async function contentHash(bytes: Uint8Array | string): Promise<string> {
  const data = typeof bytes === 'string' ? new TextEncoder().encode(bytes) : bytes;
  return hex(await crypto.subtle.digest('SHA-256', data as Uint8Array<ArrayBuffer>));
}

/**
 * xxHash128 of a stream's bytes (a weights file of any size, read chunk by chunk), lower-case hex. Not SHA-256: it
 * only has to tell files apart, and on the shared 2-core VM hash-wasm's xxHash128 ran at 968 MiB/s against
 * SHA-256's 114 MiB/s, i.e. about 2 s instead of 15 s for the 1.7 GB checkpoint. Loaded on first use (its own chunk).
 */
export async function streamContentHash(
  stream: ReadableStream<Uint8Array>,
  onBytes?: (bytes: number) => void,
): Promise<string> {
  const { createXXHash128 } = await import('hash-wasm');
  const hasher = await createXXHash128();
  hasher.init();
  const reader = stream.getReader();
  let bytes = 0;
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    hasher.update(value);
    bytes += value.byteLength;
    onBytes?.(bytes);
  }
  return hasher.digest('hex');
}

/** The key a record carries: the identity and the image's content hash. */
export function tokenRecordKey(identity: TokenIdentity, imageHash: string): string {
  return JSON.stringify([VERSION, identity.model, identity.resolution, identity.dtype, identity.backend, imageHash]);
}

/** The entry (folder) of one database under one identity: 32 hex digits. */
export async function tokenEntryId(database: string, identity: TokenIdentity): Promise<string> {
  const full = await contentHash(
    JSON.stringify([VERSION, database, identity.model, identity.resolution, identity.dtype, identity.backend]),
  );
  return full.slice(0, 32);
}

export function serializeTokenRecord(key: string, record: TokenRecord): Uint8Array {
  const { rows, cols, dim, data } = record;
  if (data.length !== rows * cols * dim)
    throw new TokenRecordError(`tokens hold ${data.length} values, expected ${rows}*${cols}*${dim}`);
  const header = new TextEncoder().encode(JSON.stringify({ key, rows, cols, dim }));
  const start = Math.ceil((16 + header.length) / 4) * 4;
  const out = new Uint8Array(start + data.length * 4);
  const view = new DataView(out.buffer);
  out.set(new TextEncoder().encode(MAGIC), 0);
  view.setUint32(8, VERSION, true);
  view.setUint32(12, header.length, true);
  out.set(header, 16);
  const values = new Float32Array(out.buffer, start, data.length);
  if (LITTLE_ENDIAN) values.set(data);
  else data.forEach((v, i) => view.setFloat32(start + 4 * i, v, true));
  return out;
}

const LITTLE_ENDIAN = new Uint8Array(new Uint16Array([1]).buffer)[0] === 1;

/** Reads a record; throws TokenRecordError when it is not one, or not the one `expectedKey` names. */
export function parseTokenRecord(bytes: Uint8Array, expectedKey: string): TokenRecord {
  if (bytes.length < 16 || new TextDecoder().decode(bytes.subarray(0, 8)) !== MAGIC)
    throw new TokenRecordError('not a token record');
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const version = view.getUint32(8, true);
  if (version !== VERSION) throw new TokenRecordError(`token record version ${version}, expected ${VERSION}`);
  const headerLength = view.getUint32(12, true);
  if (16 + headerLength > bytes.length) throw new TokenRecordError('token record header is cut off');
  let header: { key?: unknown; rows?: unknown; cols?: unknown; dim?: unknown };
  try {
    header = JSON.parse(new TextDecoder().decode(bytes.subarray(16, 16 + headerLength))) as typeof header;
  } catch {
    throw new TokenRecordError('token record header is not JSON');
  }
  const { key, rows, cols, dim } = header;
  if (key !== expectedKey) throw new TokenRecordError('token record is of another image or model');
  const positive = (n: unknown): n is number => typeof n === 'number' && Number.isInteger(n) && n > 0;
  if (!positive(rows) || !positive(cols) || !positive(dim)) throw new TokenRecordError('token record shape is invalid');
  const start = Math.ceil((16 + headerLength) / 4) * 4;
  const count = rows * cols * dim;
  if (bytes.length !== start + count * 4)
    throw new TokenRecordError(`token record holds ${bytes.length - start} data bytes, expected ${count * 4}`);
  const data = new Float32Array(count);
  if (LITTLE_ENDIAN) new Uint8Array(data.buffer).set(bytes.subarray(start));
  else for (let i = 0; i < count; i++) data[i] = view.getFloat32(start + 4 * i, true);
  return { rows, cols, dim, data };
}

export interface DatabaseTokenCacheStats {
  /** 'opfs', or 'memory' when nothing is persisted (no store, or it failed). */
  location: string;
  /** Database images whose tokens came from the store. */
  fromCache: number;
  /** Records written by this run. */
  stored: number;
  /** Why the store is not (or no longer) used, for the user; null when all is well. */
  warning: string | null;
}

/**
 * One run's view of the store for one database: looks records up by image hash and writes new ones. A store that
 * fails to write (storage full, removed) is dropped for the rest of the run: the tokens stay in memory, nothing
 * is lost, and `stats.warning` says why.
 */
export class DatabaseTokenCache {
  private store: TokenStore | null;
  readonly stats: DatabaseTokenCacheStats;

  constructor(
    store: TokenStore | null,
    readonly entry: string,
    readonly identity: TokenIdentity,
    unavailableReason: string | null = null,
  ) {
    this.store = store;
    this.stats = {
      location: store?.location ?? 'memory',
      fromCache: 0,
      stored: 0,
      warning: store ? null : unavailableReason,
    };
  }

  async load(imageHash: string): Promise<TokenRecord | null> {
    if (!this.store) return null;
    let bytes: Uint8Array | null;
    try {
      bytes = await this.store.read(this.entry, imageHash);
    } catch {
      return null;
    }
    if (!bytes) return null;
    try {
      const record = parseTokenRecord(bytes, tokenRecordKey(this.identity, imageHash));
      this.stats.fromCache++;
      return record;
    } catch (e) {
      if (e instanceof TokenRecordError) return null;
      throw e;
    }
  }

  async save(imageHash: string, record: TokenRecord): Promise<void> {
    if (!this.store) return;
    try {
      await this.store.write(
        this.entry,
        imageHash,
        serializeTokenRecord(tokenRecordKey(this.identity, imageHash), record),
      );
      this.stats.stored++;
    } catch (e) {
      this.fail(e);
    }
  }

  /** Writes the entry's meta and drops records of images no longer in the database. */
  async finish(meta: TokenEntryMeta, imageHashes: readonly string[]): Promise<void> {
    if (!this.store) return;
    try {
      await this.store.writeMeta(this.entry, meta);
      await this.store.prune(this.entry, new Set(imageHashes));
    } catch (e) {
      this.fail(e);
    }
  }

  private fail(e: unknown): void {
    const where = this.store?.location === 'opfs' ? 'the Origin Private File System' : (this.store?.location ?? '');
    this.store = null;
    this.stats.location = 'memory';
    this.stats.warning = `the token cache could not be written to ${where} (${errorMessage(e)}); this database's tokens are kept in memory for this session only. Free space under Settings → Token caches.`;
  }
}

/** An entry's meta as read back from a store, or null when it is not one. */
export function parseTokenEntryMeta(value: unknown): TokenEntryMeta | null {
  if (!value || typeof value !== 'object') return null;
  const m = value as Partial<TokenEntryMeta>;
  const id = m.identity as Partial<TokenIdentity> | undefined;
  if (m.version !== 1 || typeof m.database !== 'string' || typeof m.modelLabel !== 'string') return null;
  if (!id || typeof id.model !== 'string' || typeof id.resolution !== 'number') return null;
  if (typeof id.dtype !== 'string' || typeof id.backend !== 'string') return null;
  return m as TokenEntryMeta;
}
