/**
 * The OPFS token store in Chromium: records and meta written through one opening are read back bit for bit by a
 * second (what a reload sees), listed with their sizes, pruned to the images still in the database, and removed
 * per entry or all at once; names that are not hex digests are refused before touching storage.
 */
import { afterAll, describe, expect, it } from 'vitest';
import {
  DatabaseTokenCache,
  parseTokenEntryMeta,
  tokenEntryId,
  type TokenIdentity,
} from '../../../src/pipeline/token-cache.ts';
import { openBrowserTokenStore } from '../../../src/weights/token-store-browser.ts';

const FOLDER = `reloc3r-tokens-test-${Date.now()}`;
const identity: TokenIdentity = { model: 'test-model', resolution: 224, dtype: 'fp32', backend: 'wasm' };
const hash = (c: string) => c.repeat(64);

function tokens(seed: number, rows = 14, cols = 14, dim = 8) {
  const data = new Float32Array(rows * cols * dim);
  for (let i = 0; i < data.length; i++) data[i] = Math.fround(Math.cos(i * 0.37 + seed) * 3.5e-3 * (i % 11));
  return { rows, cols, dim, data };
}
const bits = (a: Float32Array) => Array.from(new Uint32Array(a.buffer, a.byteOffset, a.length));

afterAll(async () => {
  await (await navigator.storage.getDirectory()).removeEntry(FOLDER, { recursive: true }).catch(() => undefined);
});

describe('OPFS token store', () => {
  it('is OPFS in Chromium; what one opening writes, another reads back bit for bit and lists with its size', async () => {
    const first = await openBrowserTokenStore(FOLDER);
    expect(first.store?.location).toBe('opfs');
    expect(first.unavailableReason).toBeNull();
    const entry = await tokenEntryId('db-one', identity);
    const writer = new DatabaseTokenCache(first.store, entry, identity);
    await writer.save(hash('a'), tokens(1));
    await writer.save(hash('b'), tokens(2));
    const meta = { version: 1 as const, database: 'db-one', modelLabel: 'small', identity, images: 2, updatedAt: 't' };
    await writer.finish(meta, [hash('a'), hash('b')]);
    expect(writer.stats).toEqual({ location: 'opfs', fromCache: 0, stored: 2, warning: null });

    const second = await openBrowserTokenStore(FOLDER);
    const reader = new DatabaseTokenCache(second.store, entry, identity);
    expect(bits((await reader.load(hash('a')))!.data)).toEqual(bits(tokens(1).data));
    expect(bits((await reader.load(hash('b')))!.data)).toEqual(bits(tokens(2).data));
    expect(await reader.load(hash('c'))).toBeNull();
    expect(reader.stats.fromCache).toBe(2);

    const [listed] = await second.store!.list();
    expect(listed.id).toBe(entry);
    expect(listed.records).toBe(2);
    expect(parseTokenEntryMeta(listed.meta)).toEqual(meta);
    // Two records of 14*14*8 float32 plus their headers, and the meta file.
    const record = (await second.store!.read(entry, hash('a')))!.length;
    expect(record).toBeGreaterThan(14 * 14 * 8 * 4);
    expect(listed.bytes).toBe(2 * record + new TextEncoder().encode(JSON.stringify(meta)).length);
  });

  it('prune keeps only the listed images; remove drops one entry or all', async () => {
    const { store } = await openBrowserTokenStore(FOLDER);
    const one = await tokenEntryId('db-one', identity);
    const two = await tokenEntryId('db-two', identity);
    await new DatabaseTokenCache(store, two, identity).save(hash('d'), tokens(4));
    await store!.prune(one, new Set([hash('b')]));
    expect(await store!.read(one, hash('a'))).toBeNull();
    expect(await store!.read(one, hash('b'))).not.toBeNull();
    expect((await store!.list()).map((e) => [e.id, e.records]).sort()).toEqual(
      [
        [one, 1],
        [two, 1],
      ].sort(),
    );
    await store!.remove(two);
    expect((await store!.list()).map((e) => e.id)).toEqual([one]);
    await store!.remove();
    expect(await store!.list()).toEqual([]);
  });

  it('refuses entry and record names that are not hex digests', async () => {
    const { store } = await openBrowserTokenStore(FOLDER);
    await expect(store!.read('../reloc3r-weights', hash('a'))).rejects.toThrow(/invalid token cache entry name/);
    await expect(store!.write(hash('a').slice(0, 32), 'x/y', new Uint8Array(1))).rejects.toThrow(
      /invalid token cache record name/,
    );
  });
});
