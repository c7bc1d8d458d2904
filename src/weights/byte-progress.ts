/**
 * Progress of the bytes of one file, the fields every progress line shows: a download, or a one-time derived copy
 * (fp16, int8; bytes of the source read). The public API's `LoadProgress.bytes` is this type.
 */

/** A wait before the next request, announced once a second. */
export interface RetryWait {
  /** Whole seconds left before the next request. */
  inSeconds: number;
  /** Why the last request failed ("HTTP 503", "cannot reach ..."). */
  reason: string;
  /** The request that will be made next (1-based) and the most that will be made. */
  nextAttempt: number;
  maxAttempts: number;
}

/** Byte progress of one file: a download, or the one-time fp16 / int8 conversion (bytes of the fp32 file read). */
export interface ByteProgress {
  file: string;
  /** Bytes of the file that are stored (resumed bytes included). */
  loaded: number;
  /** File size when known (a download: when the server announced it). */
  total: number | null;
  /** 100 * loaded / total, null while the total is unknown. */
  percent: number | null;
  /** Recent speed; 0 until measurable. */
  bytesPerSecond: number;
  /** Seconds left at the recent speed; null while unknown. */
  etaSeconds: number | null;
  /** Bytes kept from an earlier, interrupted download (it resumed). */
  resumedFrom: number;
  /** Download attempt, 1 for the first. */
  attempt: number;
  done: boolean;
  /** Set while waiting to retry a failed request: the countdown to show (src/weights/download.ts). */
  retry?: RetryWait | null;
}

/** The ByteProgress of `file` from a richer progress record (a download's): only these fields, nothing else. */
export function byteProgressOf(p: Omit<ByteProgress, 'file'>, file: string): ByteProgress {
  return {
    file,
    loaded: p.loaded,
    total: p.total,
    percent: p.percent,
    bytesPerSecond: p.bytesPerSecond,
    etaSeconds: p.etaSeconds,
    resumedFrom: p.resumedFrom,
    attempt: p.attempt,
    done: p.done,
    retry: p.retry ?? null,
  };
}
