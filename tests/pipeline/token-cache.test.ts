/**
 * The token cache's platform-free part: record bytes round-trip bit for bit and refuse another key, shape or
 * length; entry ids change with every field that changes the tokens; SHA-256 matches the FIPS 180-2 test vector,
 * the streamed weights hash equals hash-wasm's one-shot xxHash128 of the same bytes;
 * a run's cache view counts hits, writes records, treats a bad record as a miss and degrades to memory when the
 * store cannot be written.
 */
import { xxhash128 } from 'hash-wasm';
import { describe, expect, it } from 'vitest';
import {
  contentHash,
  DatabaseTokenCache,
  parseTokenEntryMeta,
  parseTokenRecord,
  serializeTokenRecord,
  streamContentHash,
  tokenEntryId,
  tokenRecordKey,
  TokenRecordError,
  type TokenIdentity,
  type TokenRecord,
} from '../../src/pipeline/token-cache.ts';
import { MemoryTokenStore } from '../support/memory-token-store.ts';

const identity: TokenIdentity = {
  model: 'Reloc3r-224|model.safetensors|1711',
  resolution: 224,
  dtype: 'fp32',
  backend: 'wasm',
};
const HASH_A = 'a'.repeat(64);
const HASH_B = 'b'.repeat(64);

function record(rows = 2, cols = 3, dim = 4): TokenRecord {
  const data = new Float32Array(rows * cols * dim);
  for (let i = 0; i < data.length; i++) data[i] = Math.sin(i * 1.7) * 10 ** ((i % 7) - 3);
  data[0] = -0;
  data[1] = 1.4e-45; // the smallest subnormal
  data[2] = 3.4028234663852886e38;
  return { rows, cols, dim, data };
}
const bitsOf = (a: Float32Array) => Array.from(new Uint32Array(a.buffer, a.byteOffset, a.length));

describe('token record bytes', () => {
  it('round-trip bit for bit, header then 4-byte aligned float32 data', () => {
    const r = record();
    const key = tokenRecordKey(identity, HASH_A);
    const bytes = serializeTokenRecord(key, r);
    expect(new TextDecoder().decode(bytes.subarray(0, 8))).toBe('R3TOKENS');
    expect((bytes.length - r.data.length * 4) % 4).toBe(0);
    const back = parseTokenRecord(bytes, key);
    expect([back.rows, back.cols, back.dim]).toEqual([2, 3, 4]);
    expect(bitsOf(back.data)).toEqual(bitsOf(r.data));
    // Also from an unaligned view into a larger buffer (what a store may hand back).
    const padded = new Uint8Array(bytes.length + 3);
    padded.set(bytes, 3);
    expect(bitsOf(parseTokenRecord(padded.subarray(3), key).data)).toEqual(bitsOf(r.data));
  });

  it('a record of another image, model, resolution, dtype or backend is refused', () => {
    const bytes = serializeTokenRecord(tokenRecordKey(identity, HASH_A), record());
    const others = [
      tokenRecordKey(identity, HASH_B),
      tokenRecordKey({ ...identity, model: 'other' }, HASH_A),
      tokenRecordKey({ ...identity, resolution: 512 }, HASH_A),
      tokenRecordKey({ ...identity, dtype: 'fp16' }, HASH_A),
      tokenRecordKey({ ...identity, backend: 'webgpu' }, HASH_A),
    ];
    for (const key of others) expect(() => parseTokenRecord(bytes, key)).toThrow(/another image or model/);
  });

  it('cut, padded, foreign or mis-shaped bytes are TokenRecordErrors', () => {
    const key = tokenRecordKey(identity, HASH_A);
    const bytes = serializeTokenRecord(key, record());
    expect(() => parseTokenRecord(bytes.subarray(0, bytes.length - 4), key)).toThrow(TokenRecordError);
    const longer = new Uint8Array(bytes.length + 4);
    longer.set(bytes);
    expect(() => parseTokenRecord(longer, key)).toThrow(/expected 96/);
    expect(() => parseTokenRecord(new TextEncoder().encode('PK\u0003\u0004 not tokens'), key)).toThrow(
      /not a token record/,
    );
    expect(() => parseTokenRecord(bytes.subarray(0, 20), key)).toThrow(TokenRecordError);
    expect(() => serializeTokenRecord(key, { ...record(), rows: 5 })).toThrow(/expected 5\*3\*4/);
  });
});

describe('keys and hashes', () => {
  it('entry ids are 32 hex digits, stable, and differ with the database and each identity field', async () => {
    const base = await tokenEntryId('office-db', identity);
    expect(base).toMatch(/^[0-9a-f]{32}$/);
    expect(await tokenEntryId('office-db', { ...identity })).toBe(base);
    const variants = await Promise.all([
      tokenEntryId('other-db', identity),
      tokenEntryId('office-db', { ...identity, model: 'x' }),
      tokenEntryId('office-db', { ...identity, resolution: 512 }),
      tokenEntryId('office-db', { ...identity, dtype: 'q8' }),
      tokenEntryId('office-db', { ...identity, backend: 'webgpu' }),
    ]);
    expect(new Set([base, ...variants]).size).toBe(6);
  });

  it('SHA-256 of "abc" is the FIPS 180-2 vector; a weights stream in pieces hashes as the whole', async () => {
    const abc = new TextEncoder().encode('abc');
    expect(await contentHash(abc)).toBe('ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad');
    const bytes = new Uint8Array(100_000).map((_, i) => (i * 7919) & 255);
    const stream = new ReadableStream<Uint8Array>({
      start(c) {
        c.enqueue(bytes.subarray(0, 1));
        c.enqueue(bytes.subarray(1, 65_537));
        c.enqueue(bytes.subarray(65_537));
        c.close();
      },
    });
    const seen: number[] = [];
    const streamed = await streamContentHash(stream, (n) => seen.push(n));
    expect(streamed).toBe(await xxhash128(bytes));
    expect(streamed).toMatch(/^[0-9a-f]{32}$/);
    expect(streamed).not.toBe(await xxhash128(bytes.subarray(1)));
    expect(seen).toEqual([1, 65_537, 100_000]);
  });

  it('entry metas are checked when read back', () => {
    const meta = { version: 1, database: 'd', modelLabel: 'm', identity, images: 3, updatedAt: 'now' };
    expect(parseTokenEntryMeta(meta)).toEqual(meta);
    expect(parseTokenEntryMeta({ ...meta, version: 2 })).toBeNull();
    expect(parseTokenEntryMeta({ ...meta, identity: { model: 1 } })).toBeNull();
    expect(parseTokenEntryMeta('text')).toBeNull();
  });
});

describe('DatabaseTokenCache', () => {
  it('writes, reads back and counts; a corrupt record is a miss', async () => {
    const store = new MemoryTokenStore();
    const entry = await tokenEntryId('db', identity);
    const first = new DatabaseTokenCache(store, entry, identity);
    expect(await first.load(HASH_A)).toBeNull();
    await first.save(HASH_A, record());
    expect(first.stats).toEqual({ location: 'test-memory', fromCache: 0, stored: 1, warning: null });

    const second = new DatabaseTokenCache(store, entry, identity);
    expect(bitsOf((await second.load(HASH_A))!.data)).toEqual(bitsOf(record().data));
    expect(second.stats.fromCache).toBe(1);
    store.files.set(`${entry}/${HASH_B}`, new Uint8Array([1, 2, 3]));
    expect(await second.load(HASH_B)).toBeNull();
    expect(second.stats.fromCache).toBe(1);
    // The same hash under another identity is not found either.
    expect(await new DatabaseTokenCache(store, entry, { ...identity, dtype: 'fp16' }).load(HASH_A)).toBeNull();

    await second.finish({ version: 1, database: 'db', modelLabel: 'm', identity, images: 1, updatedAt: 'x' }, [HASH_A]);
    expect([...store.files.keys()].sort()).toEqual([`${entry}/${HASH_A}`, `${entry}/meta`]);
  });

  it('a store that cannot be written degrades to memory with a message, once', async () => {
    const store = new MemoryTokenStore();
    store.failWrites = Object.assign(new Error('The quota has been exceeded.'), { name: 'QuotaExceededError' });
    const c = new DatabaseTokenCache(store, 'ab'.repeat(16), identity);
    await c.save(HASH_A, record());
    expect(c.stats.location).toBe('memory');
    expect(c.stats.warning).toMatch(/could not be written .*quota has been exceeded.*kept in memory/);
    store.failWrites = null;
    await c.save(HASH_B, record());
    expect(store.writes).toBe(0);
    expect(await c.load(HASH_A)).toBeNull();
  });

  it('without a store it says why and keeps nothing', async () => {
    const c = new DatabaseTokenCache(null, 'ab'.repeat(16), identity, 'OPFS cannot be written here');
    await c.save(HASH_A, record());
    expect(await c.load(HASH_A)).toBeNull();
    expect(c.stats).toEqual({ location: 'memory', fromCache: 0, stored: 0, warning: 'OPFS cannot be written here' });
  });
});
