/**
 * Where database token records live, as bytes: one entry per database (a small JSON meta file plus one record per
 * image, named by the image's content hash). The browser implementation is token-store-browser.ts (OPFS); what a
 * record holds and how entries are keyed is src/pipeline/token-cache.ts.
 */
export interface TokenEntryListing {
  id: string;
  /** The entry's meta JSON as written (null when missing or unreadable). */
  meta: unknown;
  records: number;
  bytes: number;
}

export interface TokenStore {
  /** 'opfs' for the Origin Private File System. */
  readonly location: string;
  read(entry: string, record: string): Promise<Uint8Array | null>;
  write(entry: string, record: string, bytes: Uint8Array): Promise<void>;
  writeMeta(entry: string, meta: unknown): Promise<void>;
  /** Deletes the entry's records whose names are not in `keep`. */
  prune(entry: string, keep: ReadonlySet<string>): Promise<void>;
  list(): Promise<TokenEntryListing[]>;
  /** Deletes one entry, or every entry when `entry` is undefined. */
  remove(entry?: string): Promise<void>;
}

/** Entry and record names become file names: hex digests only. */
export function assertTokenName(name: string, what: string): void {
  if (!/^[0-9a-f]{8,64}$/.test(name)) throw new Error(`invalid token cache ${what} name: ${JSON.stringify(name)}`);
}
