/**
 * Random access to a file's bytes, whatever holds them: a Node file handle (file-source-node.ts), a Blob (a
 * picked or cached file), bytes in memory, an HTTP server answering range requests. Checkpoint readers ask for
 * the few ranges they need, so a 1.7 GB file is never in memory at once.
 */

export interface ByteSource {
  /** Total size of the file in bytes. */
  readonly size: number;
  /** `length` bytes from `offset`; fewer only at the end of the file. */
  read(offset: number, length: number): Promise<Uint8Array>;
}

/** A source that can also read synchronously (a Blob in a Web Worker, through FileReaderSync). */
export interface SyncByteSource extends ByteSource {
  /** `length` bytes from `offset` in a new buffer that only the caller holds (freeOwned may free it at once). */
  readSync(offset: number, length: number): Uint8Array;
}

export function canReadSync(source: ByteSource): source is SyncByteSource {
  return typeof (source as Partial<SyncByteSource>).readSync === 'function';
}

/** A source holding an open resource (a file handle). */
export interface ClosableByteSource extends ByteSource {
  close(): Promise<void>;
}

export function bytesSource(bytes: Uint8Array): ByteSource {
  return { size: bytes.byteLength, read: async (offset, length) => bytes.subarray(offset, offset + length) };
}

interface FileReaderSyncLike {
  readAsArrayBuffer(blob: Blob): ArrayBuffer;
}

/**
 * A Blob or File (disk-backed in browsers: only the requested slice is read); in a Web Worker it also reads
 * synchronously (FileReaderSync, which only workers have).
 */
export function blobSource(blob: Blob): ByteSource | SyncByteSource {
  const read = async (offset: number, length: number): Promise<Uint8Array> =>
    new Uint8Array(await blob.slice(offset, offset + length).arrayBuffer());
  const base = { size: blob.size, read };
  const Reader = (globalThis as { FileReaderSync?: new () => FileReaderSyncLike }).FileReaderSync;
  if (!Reader) return base;
  const reader = new Reader();
  return {
    ...base,
    readSync: (offset, length) => new Uint8Array(reader.readAsArrayBuffer(blob.slice(offset, offset + length))),
  };
}

/** Reads exactly `length` bytes or throws, naming `what` was being read. */
export async function readExactly(
  source: ByteSource,
  offset: number,
  length: number,
  what: string,
): Promise<Uint8Array> {
  const b = await source.read(offset, length);
  if (b.byteLength !== length) {
    throw new Error(`${what}: read ${b.byteLength} of ${length} bytes at offset ${offset} (truncated file?)`);
  }
  return b;
}

/**
 * `length` bytes from `offset` in a new buffer that only the caller holds (freeOwned may free it at once), read
 * in pieces of at most `pieceBytes` (64 MiB) written straight into it, so a big range is never held twice while
 * it is read; throws if the source has fewer bytes.
 */
export async function readOwned(
  source: ByteSource,
  offset: number,
  length: number,
  what: string,
  pieceBytes = 64 << 20,
): Promise<Uint8Array> {
  const out = new Uint8Array(length);
  for (let done = 0; done < length;) {
    const piece = await readExactly(source, offset + done, Math.min(pieceBytes, length - done), what);
    out.set(piece, done);
    done += piece.byteLength;
  }
  return out;
}

type Transferable = ArrayBuffer & { transfer?: (newLength: number) => ArrayBuffer };

/**
 * Frees a readOwned buffer now instead of at the next garbage collection (detaches it: every view of it reads as
 * empty afterwards). A no-op where ArrayBuffer.prototype.transfer is missing (Node 20), the memory then goes with GC.
 */
export function freeOwned(bytes: Uint8Array): void {
  const buffer = bytes.buffer as Transferable;
  if (buffer instanceof ArrayBuffer && typeof buffer.transfer === 'function') buffer.transfer(0);
}
