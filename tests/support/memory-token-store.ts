/** A TokenStore in a Map, for Node tests of the token cache; `failWrites` makes every write throw like a full disk. */
import type { TokenEntryListing, TokenStore } from '../../src/weights/token-store.ts';

export class MemoryTokenStore implements TokenStore {
  readonly location = 'test-memory';
  readonly files = new Map<string, Uint8Array>();
  failWrites: Error | null = null;
  writes = 0;

  read(entry: string, record: string): Promise<Uint8Array | null> {
    return Promise.resolve(this.files.get(`${entry}/${record}`) ?? null);
  }
  write(entry: string, record: string, bytes: Uint8Array): Promise<void> {
    if (this.failWrites) return Promise.reject(this.failWrites);
    this.writes++;
    this.files.set(`${entry}/${record}`, bytes.slice());
    return Promise.resolve();
  }
  writeMeta(entry: string, meta: unknown): Promise<void> {
    if (this.failWrites) return Promise.reject(this.failWrites);
    this.files.set(`${entry}/meta`, new TextEncoder().encode(JSON.stringify(meta)));
    return Promise.resolve();
  }
  prune(entry: string, keep: ReadonlySet<string>): Promise<void> {
    for (const k of [...this.files.keys()]) {
      const [e, r] = k.split('/');
      if (e === entry && r !== 'meta' && !keep.has(r)) this.files.delete(k);
    }
    return Promise.resolve();
  }
  list(): Promise<TokenEntryListing[]> {
    const ids = [...new Set([...this.files.keys()].map((k) => k.split('/')[0]))];
    return Promise.resolve(
      ids.map((id) => {
        const own = [...this.files.entries()].filter(([k]) => k.startsWith(`${id}/`));
        const meta = this.files.get(`${id}/meta`);
        return {
          id,
          meta: meta ? (JSON.parse(new TextDecoder().decode(meta)) as unknown) : null,
          records: own.filter(([k]) => !k.endsWith('/meta')).length,
          bytes: own.reduce((a, [, b]) => a + b.length, 0),
        };
      }),
    );
  }
  remove(entry?: string): Promise<void> {
    for (const k of [...this.files.keys()]) if (entry === undefined || k.startsWith(`${entry}/`)) this.files.delete(k);
    return Promise.resolve();
  }
}
