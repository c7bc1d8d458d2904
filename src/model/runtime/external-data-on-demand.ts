/**
 * External data that onnxruntime-web reads one initializer at a time while it creates the session, instead of a
 * JS buffer holding the whole part (which lived beside the wasm heap copy until the session existed: the tab's
 * peak, results/footprint-2026-12-16.md run 6). ORT 1.31 passes a Uint8Array through loadFile as it is, mounts it
 * by path, and for each initializer checks `offset + length <= byteLength` and copies `subarray(offset, offset +
 * length)` into its heap synchronously on the calling thread. This Uint8Array has the part's byteLength but no
 * bytes of its own; subarray reads the range at that moment (a synchronous read: FileReaderSync in a worker), and
 * the previous range's buffer is freed first, so at most one tensor is ever staged in JS. With `borrowed` reads
 * (views of one reused scratch buffer, sync-access-source.ts) nothing is freed: ORT copies each range before it
 * asks for the next.
 */
import { freeOwned } from '../../checkpoint/byte-source.ts';

export class OnDemandBytes extends Uint8Array {
  #last: Uint8Array | null = null;
  /** The first read that failed (ORT only reports "failed to load external data"). */
  readError: unknown = null;

  /**
   * `read(offset, length)` returns exactly `length` bytes: a new buffer that only the caller holds, or with
   * `borrowed` a view the reader reuses for its next read.
   */
  constructor(
    size: number,
    private readonly readRange: (offset: number, length: number) => Uint8Array,
    private readonly borrowed = false,
  ) {
    super(0);
    // An own property shadows the prototype's getter: ORT bounds-checks each initializer against it.
    Object.defineProperty(this, 'byteLength', { value: size });
  }

  override subarray(begin = 0, end: number = this.byteLength): Uint8Array<ArrayBuffer> {
    this.release();
    try {
      const bytes = this.readRange(begin, end - begin);
      if (bytes.byteLength !== end - begin)
        throw new Error(`read ${bytes.byteLength} of ${end - begin} bytes at offset ${begin}`);
      this.#last = bytes;
      return bytes as Uint8Array<ArrayBuffer>;
    } catch (e) {
      this.readError ??= e;
      throw e;
    }
  }

  /** Frees the last range read (ORT has copied it). */
  release(): void {
    if (this.#last && !this.borrowed) freeOwned(this.#last);
    this.#last = null;
  }
}
