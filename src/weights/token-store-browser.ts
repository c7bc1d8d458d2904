/**
 * The database token store in the browser: the OPFS folder `reloc3r-tokens` (beside the weights cache's
 * `reloc3r-weights`), one sub-folder per entry with `meta.json` and one `<image sha256>.tok` record per image.
 * Worker-safe (no DOM). Where OPFS cannot be written, openBrowserTokenStore says why and the caller keeps tokens
 * in memory only.
 */
import { openOpfs, type BlobStore } from './cache-browser.ts';
import { assertTokenName, type TokenEntryListing, type TokenStore } from './token-store.ts';

export const TOKEN_STORE_FOLDER = 'reloc3r-tokens';
const META = 'meta.json';
const RECORD = '.tok';

class OpfsTokenStore implements TokenStore {
  readonly location = 'opfs';
  constructor(private readonly blobs: BlobStore) {}

  async read(entry: string, record: string): Promise<Uint8Array | null> {
    assertTokenName(entry, 'entry');
    assertTokenName(record, 'record');
    const blob = await this.blobs.get(`${entry}/${record}${RECORD}`);
    return blob ? new Uint8Array(await blob.arrayBuffer()) : null;
  }

  async write(entry: string, record: string, bytes: Uint8Array): Promise<void> {
    assertTokenName(entry, 'entry');
    assertTokenName(record, 'record');
    await this.put(`${entry}/${record}${RECORD}`, bytes);
  }

  async writeMeta(entry: string, meta: unknown): Promise<void> {
    assertTokenName(entry, 'entry');
    await this.put(`${entry}/${META}`, new TextEncoder().encode(JSON.stringify(meta)));
  }

  /** A failed write (storage full) is aborted, so no partial record is left behind. */
  private async put(path: string, bytes: Uint8Array): Promise<void> {
    const sink = await this.blobs.create(path);
    try {
      await sink.write(bytes);
      await sink.close();
    } catch (e) {
      await sink.abort().catch(() => undefined);
      await this.blobs.remove(path);
      throw e;
    }
  }

  async prune(entry: string, keep: ReadonlySet<string>): Promise<void> {
    assertTokenName(entry, 'entry');
    for (const path of await this.blobs.list(entry)) {
      const name = path.slice(entry.length + 1);
      if (name.endsWith(RECORD) && !keep.has(name.slice(0, -RECORD.length))) await this.blobs.remove(path);
    }
  }

  async list(): Promise<TokenEntryListing[]> {
    const paths = await this.blobs.list('');
    const entries = [...new Set(paths.map((p) => p.split('/')[0]))].filter((e) => /^[0-9a-f]{8,64}$/.test(e)).sort();
    const out: TokenEntryListing[] = [];
    for (const id of entries) {
      let records = 0;
      let bytes = 0;
      let meta: unknown = null;
      for (const p of paths) {
        if (!p.startsWith(`${id}/`)) continue;
        const blob = await this.blobs.get(p);
        bytes += blob?.size ?? 0;
        if (p.endsWith(RECORD)) records++;
        else if (p === `${id}/${META}` && blob) {
          try {
            meta = JSON.parse(await blob.text()) as unknown;
          } catch {
            meta = null;
          }
        }
      }
      out.push({ id, meta, records, bytes });
    }
    return out;
  }

  async remove(entry?: string): Promise<void> {
    if (entry !== undefined) {
      assertTokenName(entry, 'entry');
      await this.blobs.remove(entry);
      return;
    }
    const paths = await this.blobs.list('');
    for (const top of new Set(paths.map((p) => p.split('/')[0]))) await this.blobs.remove(top);
  }
}

/** The OPFS token store, or the reason there is none (then tokens stay in memory). */
export async function openBrowserTokenStore(
  folder = TOKEN_STORE_FOLDER,
): Promise<{ store: TokenStore | null; unavailableReason: string | null }> {
  const blobs = await openOpfs(folder);
  if (blobs) return { store: new OpfsTokenStore(blobs), unavailableReason: null };
  return {
    store: null,
    unavailableReason:
      'the Origin Private File System cannot be written here (a private window?), so database tokens are kept in memory only and a reload encodes them again',
  };
}
