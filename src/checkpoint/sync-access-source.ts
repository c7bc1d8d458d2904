/**
 * A file kept as OPFS chunk files (the weights cache) or one OPFS file, read synchronously through
 * FileSystemSyncAccessHandle into one reused scratch buffer: no per-read ArrayBuffer left for the garbage
 * collector and no Blob round trip through the browser process, unlike FileReaderSync. Workers only; the handles
 * lock their files until `close`, so a caller opens them for a session's creation and closes them right after.
 */
import { blobSource, canReadSync, type ByteSource, type SyncByteSource } from './byte-source.ts';

/** How synchronous reads are served: OPFS access handles, or FileReaderSync over the Blob. */
export type SyncReadPath = 'sync-access-handle' | 'file-reader-sync';

/** A synchronous source whose reads can also be views of one reused buffer. */
export interface ViewByteSource extends SyncByteSource {
  /** `length` bytes from `offset` as a view that the next call overwrites (copy it before then). */
  readSyncView(offset: number, length: number): Uint8Array;
}

export function canReadSyncView(source: ByteSource): source is ViewByteSource {
  return typeof (source as Partial<ViewByteSource>).readSyncView === 'function';
}

/** What this file needs of FileSystemSyncAccessHandle / FileSystemFileHandle (lib.dom lacks them in some setups). */
export interface SyncAccessHandleLike {
  read(buffer: Uint8Array, options: { at: number }): number;
  getSize(): number;
  close(): void;
}
export interface SyncAccessFileLike {
  createSyncAccessHandle(): Promise<SyncAccessHandleLike>;
}

export interface OpenedWeightsSource {
  source: ByteSource;
  path: SyncReadPath;
  /** Why the access handles were not used (path 'file-reader-sync'), or null. */
  fallbackReason: string | null;
  /** Closes the access handles (idempotent); later synchronous reads go through FileReaderSync. */
  close(): void;
}

/**
 * Opens `files` (in order, together making `blob`) for synchronous reads; when a handle cannot be opened (another
 * handle holds the file, no createSyncAccessHandle, sizes that do not add up) it closes those it opened and the
 * source reads `blob` as blobSource does. `scratchBytes`: the largest read expected (the buffer grows if needed).
 */
export async function openSyncAccessSource(
  blob: Blob,
  files: readonly SyncAccessFileLike[] | null,
  scratchBytes = 0,
): Promise<OpenedWeightsSource> {
  const fallback = blobSource(blob);
  const viaBlob = (reason: string): OpenedWeightsSource => ({
    source: fallback,
    path: 'file-reader-sync',
    fallbackReason: reason,
    close: () => undefined,
  });
  if (!files || files.length === 0) return viaBlob('the file is not in OPFS');
  if (!canReadSync(fallback)) return viaBlob('not in a worker');
  const handles: SyncAccessHandleLike[] = [];
  const closeAll = () => handles.splice(0).forEach((h) => h.close());
  try {
    for (const f of files) {
      if (typeof f.createSyncAccessHandle !== 'function') throw new Error('no createSyncAccessHandle here');
      handles.push(await f.createSyncAccessHandle());
    }
  } catch (e) {
    closeAll();
    return viaBlob(`an access handle could not be opened (${e instanceof Error ? e.message : String(e)})`);
  }
  const sizes = handles.map((h) => h.getSize());
  const starts: number[] = [];
  let total = 0;
  for (const size of sizes) {
    starts.push(total);
    total += size;
  }
  if (total !== blob.size) {
    closeAll();
    return viaBlob(`the OPFS files hold ${total} bytes, the file ${blob.size}`);
  }
  let scratch = new Uint8Array(scratchBytes);
  const readSyncView = (offset: number, length: number): Uint8Array => {
    if (handles.length === 0) return fallback.readSync(offset, length);
    const end = Math.min(offset + length, total);
    if (scratch.byteLength < end - offset) scratch = new Uint8Array(end - offset);
    const view = scratch.subarray(0, Math.max(0, end - offset));
    let i = 0;
    for (let pos = offset; pos < end;) {
      while (i + 1 < handles.length && starts[i + 1] <= pos) i++;
      const upTo = Math.min(end, starts[i] + sizes[i]); // a range may span two chunks
      const n = handles[i].read(view.subarray(pos - offset, upTo - offset), { at: pos - starts[i] });
      if (n <= 0) throw new Error(`read 0 bytes at offset ${pos} of ${total} (the OPFS file changed?)`);
      pos += n;
    }
    return view;
  };
  const source: ViewByteSource = {
    size: blob.size,
    read: fallback.read,
    readSync: (offset, length) => readSyncView(offset, length).slice(),
    readSyncView,
  };
  return { source, path: 'sync-access-handle', fallbackReason: null, close: closeAll };
}
