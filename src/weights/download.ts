/**
 * Resumable, fetch-based download of one large file into a persistent target (OPFS / Cache Storage in the
 * browser, a `.part` file in Node). Works with the fetch of browsers and Node 20; no DOM.
 *
 * - Progress: bytes, total, %, speed (sliding window), ETA.
 * - Resume: bytes kept by the target from an earlier attempt (same session or a previous page load / process) are
 *   continued with `Range: bytes=N-` (+ `If-Range` with a strong ETag or Last-Modified). A 200 instead of 206, a
 *   changed ETag or an unexpected Content-Range restarts from zero.
 * - Bounded retries with exponential backoff (a failure after progress resets the count) of what can succeed on
 *   a later try: network errors, 5xx, and 429 with Retry-After (honoured). Never another 4xx: a refused URL fails
 *   at once. Each wait is announced as a countdown (`retry` in the progress events, once a second).
 * - AbortSignal cancels; the partial bytes stay for a later resume.
 * - Errors are WeightsError with a code: not-found, http, not-checkpoint, size-mismatch, network, aborted, storage.
 */
import type { ByteProgress, RetryWait } from './byte-progress.ts';
import type { PrefixCheck } from './content-check.ts';
import { isAbortError, WeightsError } from './errors.ts';
import { errorMessage } from '../common/error-message.ts';

/** A download's progress: the ByteProgress fields (without the file name, which the caller knows) and its URL. */
export interface DownloadProgress extends Omit<ByteProgress, 'file' | 'retry'> {
  url: string;
  /** loaded / total in 0..1, null while the total is unknown. */
  fraction: number | null;
  /** Set while waiting to retry after a failed request: the countdown to show. */
  retry: RetryWait | null;
}

/** What is remembered about a partial download, persisted next to its bytes. */
export interface PartialState {
  url: string;
  etag: string | null;
  lastModified: string | null;
  total: number | null;
}

export interface DownloadWriter {
  write(chunk: Uint8Array): Promise<void>;
  /** Flushes and keeps everything written so far (also called after a failure, to keep a resumable partial). */
  close(): Promise<void>;
}

/** Where a download goes. Implemented by the Node and browser caches. */
export interface DownloadTarget {
  /** Bytes kept from an earlier attempt with the state saved for them, or null when there are none. */
  loadPartial(): Promise<{ bytes: number; state: PartialState } | null>;
  /** Opens for writing at byte `offset` (0 drops what was kept); `state` is saved with the partial. */
  openWriter(offset: number, state: PartialState): Promise<DownloadWriter>;
  /** Every byte is in: turn the partial into the complete file. */
  complete(size: number, state: PartialState): Promise<void>;
  /** Drops kept bytes (after a content error, so a bad file is not resumed). */
  discardPartial(): Promise<void>;
  /**
   * Optional: called once the size is known, with the bytes still to be stored; rejects (WeightsError 'storage')
   * when they will not fit, before anything is written.
   */
  ensureSpace?(bytes: number): Promise<void>;
}

export type FetchLike = (input: string, init?: RequestInit) => Promise<Response>;

export interface DownloadOptions {
  signal?: AbortSignal;
  onProgress?: (p: DownloadProgress) => void;
  /** Minimum time between progress events (the first and the last are always sent). Default 200 ms. */
  progressIntervalMs?: number;
  /** Validates the first bytes (see content-check.ts); nothing is stored before it accepts. */
  check?: PrefixCheck;
  /** Fail with size-mismatch when the server announces another size. */
  expectedSize?: number;
  /** Consecutive failed requests (without progress) tolerated before giving up. Default 6. */
  maxRetries?: number;
  /** First backoff delay, doubled per consecutive failure. Default 1000 ms. */
  retryDelayMs?: number;
  maxRetryDelayMs?: number;
  /**
   * Send If-Range on resume. Default: yes, except for a cross-origin URL in a browser, where If-Range (not a
   * CORS-safelisted header) would add a preflight that a CDN may refuse; a single `Range: bytes=N-` is safelisted.
   * The ETag and size of a 206 are compared with the stored ones in any case.
   */
  ifRange?: boolean;
  headers?: Record<string, string>;
  fetch?: FetchLike;
}

export interface DownloadResult {
  url: string;
  size: number;
  etag: string | null;
  /** HTTP requests made for this file. */
  requests: number;
  /** Bytes that came from earlier attempts rather than this call's first request. */
  resumedBytes: number;
  /** Times the download had to start again from byte 0 (server ignored Range, file changed). */
  restarts: number;
}

/** 5xx may pass on a later try; a 4xx will not, except 429 when the server says when (Retry-After). */
function isRetryableStatus(res: Response): boolean {
  return (res.status >= 500 && res.status <= 599) || (res.status === 429 && res.headers.has('retry-after'));
}
const SPEED_WINDOW_MS = 4000;

class Retryable extends Error {
  constructor(
    message: string,
    readonly retryAfterMs: number | null = null,
    options?: { cause?: unknown },
  ) {
    super(message, options);
  }
}

function abortError(url: string, signal?: AbortSignal): WeightsError {
  const reason = signal?.reason instanceof Error ? `: ${signal.reason.message}` : '';
  return new WeightsError('aborted', `download of ${url} cancelled${reason}`, url);
}

/** Sleeps `ms`, calling `tick(secondsLeft)` at the start and once a second. */
async function countdown(
  ms: number,
  signal: AbortSignal | undefined,
  url: string,
  tick: (secondsLeft: number) => void,
): Promise<void> {
  const end = performance.now() + ms;
  let shown = Infinity;
  for (;;) {
    const left = end - performance.now();
    if (left <= 0) return;
    const seconds = Math.ceil(left / 1000);
    if (seconds < shown) tick((shown = seconds)); // a timer firing a little early must not repeat a second
    await sleep(left - (seconds - 1) * 1000, signal, url); // to the next whole second left
  }
}

function sleep(ms: number, signal: AbortSignal | undefined, url: string): Promise<void> {
  return new Promise((resolve, reject) => {
    if (signal?.aborted) return reject(abortError(url, signal));
    const onAbort = (): void => {
      clearTimeout(timer);
      reject(abortError(url, signal));
    };
    const timer = setTimeout(() => {
      signal?.removeEventListener('abort', onAbort);
      resolve();
    }, ms);
    signal?.addEventListener('abort', onAbort, { once: true });
  });
}

function parseContentRange(v: string | null): { start: number; end: number; total: number | null } | null {
  const m = v ? /^bytes\s+(\d+)-(\d+)\/(\d+|\*)$/i.exec(v.trim()) : null;
  if (!m) return null;
  return { start: Number(m[1]), end: Number(m[2]), total: m[3] === '*' ? null : Number(m[3]) };
}

function retryAfterMs(res: Response): number | null {
  const v = res.headers.get('retry-after');
  if (!v) return null;
  const s = Number(v);
  if (Number.isFinite(s)) return Math.max(0, s * 1000);
  const t = Date.parse(v);
  return Number.isFinite(t) ? Math.max(0, t - Date.now()) : null;
}

/** A browser that knows it has no network (navigator.onLine false); Node has no such signal. */
const isOffline = (): boolean => (globalThis as { navigator?: { onLine?: boolean } }).navigator?.onLine === false;

function isCrossOriginInBrowser(url: string): boolean {
  const origin = (globalThis as { location?: { origin?: string } }).location?.origin;
  if (!origin || origin === 'null') return false;
  try {
    return new URL(url, origin).origin !== origin;
  } catch {
    return false;
  }
}

const isStrongEtag = (e: string | null): e is string => !!e && !e.startsWith('W/');

/** Speed over a sliding window, and the progress event. */
class ProgressMeter {
  private samples: Array<{ t: number; loaded: number }> = [];
  private lastEmit = -Infinity;
  private last = { loaded: 0, total: null as number | null, resumedFrom: 0 };
  constructor(
    private readonly url: string,
    private readonly onProgress: ((p: DownloadProgress) => void) | undefined,
    private readonly intervalMs: number,
  ) {}

  /** Restart speed measurement (new request). */
  reset(): void {
    this.samples = [];
  }

  update(
    loaded: number,
    total: number | null,
    resumedFrom: number,
    attempt: number,
    done: boolean,
    force = false,
    retry: RetryWait | null = null,
  ): void {
    this.last = { loaded, total, resumedFrom };
    const now = performance.now();
    this.samples.push({ t: now, loaded });
    while (this.samples.length > 2 && now - this.samples[1].t > SPEED_WINDOW_MS) this.samples.shift();
    if (!this.onProgress || (!force && !done && now - this.lastEmit < this.intervalMs)) return;
    this.lastEmit = now;
    const first = this.samples[0];
    const dt = (now - first.t) / 1000;
    const bytesPerSecond = dt > 0.05 ? Math.max(0, (loaded - first.loaded) / dt) : 0;
    const fraction = total ? Math.min(1, loaded / total) : total === 0 ? 1 : null;
    const etaSeconds = done
      ? 0
      : total !== null && bytesPerSecond > 0
        ? Math.max(0, total - loaded) / bytesPerSecond
        : null;
    this.onProgress({
      url: this.url,
      loaded,
      total,
      fraction,
      percent: fraction === null ? null : fraction * 100,
      bytesPerSecond,
      etaSeconds,
      resumedFrom,
      attempt,
      done,
      retry,
    });
  }

  /** Announces a wait before request `retry.nextAttempt`, with the last known byte counts. */
  retrying(retry: RetryWait): void {
    const { loaded, total, resumedFrom } = this.last;
    this.reset();
    this.update(loaded, total, resumedFrom, retry.nextAttempt - 1, false, true, retry);
  }
}

/** Downloads `url` into `target`, resuming what the target kept. Resolves once the target holds the whole file. */
export async function downloadToTarget(
  url: string,
  target: DownloadTarget,
  options: DownloadOptions = {},
): Promise<DownloadResult> {
  const fetchFn: FetchLike = options.fetch ?? ((i, init) => fetch(i, init));
  const { signal, check, expectedSize } = options;
  const maxRetries = options.maxRetries ?? 6;
  const baseDelay = options.retryDelayMs ?? 1000;
  const maxDelay = options.maxRetryDelayMs ?? 30_000;
  const meter = new ProgressMeter(url, options.onProgress, options.progressIntervalMs ?? 200);
  let requests = 0;
  let restarts = 0;
  let failures = 0;
  let firstOffset: number | null = null;

  const storage = async <T>(what: string, op: () => Promise<T>): Promise<T> => {
    try {
      return await op();
    } catch (e) {
      if (e instanceof WeightsError || isAbortError(e)) throw e;
      throw new WeightsError('storage', `cannot ${what} for ${url}: ${errorMessage(e)}`, url, undefined, { cause: e });
    }
  };

  for (;;) {
    if (signal?.aborted) throw abortError(url, signal);
    if (restarts > maxRetries + 2) {
      throw new WeightsError(
        'network',
        `download of ${url} keeps restarting from zero (the server does not resume consistently)`,
        url,
      );
    }
    const kept = await storage('read the partial download', () => target.loadPartial());
    let offset = kept && kept.state.url === url ? kept.bytes : 0;
    if (kept && offset === 0 && kept.bytes > 0)
      await storage('drop the partial download', () => target.discardPartial());
    const prev: PartialState | null = offset > 0 && kept ? kept.state : null;
    if (prev && prev.total !== null && offset === prev.total) {
      await storage('finish the download', () => target.complete(offset, prev));
      meter.update(offset, prev.total, offset, requests, true, true);
      return { url, size: offset, etag: prev.etag, requests, resumedBytes: offset, restarts };
    }
    if (prev && prev.total !== null && offset > prev.total) {
      await storage('drop the partial download', () => target.discardPartial());
      offset = 0;
    }
    firstOffset ??= offset;

    const headers = new Headers(options.headers);
    if (offset > 0 && prev) {
      headers.set('Range', `bytes=${offset}-`);
      const validator = isStrongEtag(prev.etag) ? prev.etag : prev.lastModified;
      if ((options.ifRange ?? !isCrossOriginInBrowser(url)) && validator) headers.set('If-Range', validator);
    }
    requests++;
    meter.reset();
    let wrote = 0;
    try {
      let res: Response;
      try {
        res = await fetchFn(url, { headers, signal, cache: 'no-store', redirect: 'follow' });
      } catch (e) {
        if (signal?.aborted || isAbortError(e)) throw abortError(url, signal);
        if (isOffline())
          throw new WeightsError('network', `cannot download ${url}: this device is offline`, url, undefined, {
            cause: e,
          });
        throw new Retryable(`cannot reach ${url}: ${errorMessage(e)}`, null, { cause: e });
      }
      if (res.status === 404 || res.status === 410) {
        await res.body?.cancel().catch(() => undefined);
        throw new WeightsError('not-found', `not found at ${url} (HTTP ${res.status})`, url, res.status);
      }
      if (res.status === 416 && offset > 0) {
        // Our partial is not a prefix of what the server has now: start again.
        await res.body?.cancel().catch(() => undefined);
        await storage('drop the partial download', () => target.discardPartial());
        restarts++;
        continue;
      }
      if (isRetryableStatus(res)) {
        await res.body?.cancel().catch(() => undefined);
        throw new Retryable(`HTTP ${res.status} from ${url}`, retryAfterMs(res));
      }
      if (res.status !== 200 && res.status !== 206) {
        await res.body?.cancel().catch(() => undefined);
        const hint =
          res.status === 401 || res.status === 403 ? ' (access denied: a gated/private repo or a wrong mirror?)' : '';
        throw new WeightsError('http', `HTTP ${res.status} for ${url}${hint}`, url, res.status);
      }
      const etag = res.headers.get('etag');
      const lastModified = res.headers.get('last-modified');
      let start = 0;
      let total: number | null = null;
      if (res.status === 206) {
        let cr = parseContentRange(res.headers.get('content-range'));
        if (!cr && prev?.total != null) {
          // Content-Range not readable (not in Access-Control-Expose-Headers): accept when the length fits.
          const len = Number(res.headers.get('content-length') ?? NaN);
          if (len === prev.total - offset) cr = { start: offset, end: prev.total - 1, total: prev.total };
        }
        const changed = prev !== null && prev.etag !== null && etag !== null && prev.etag !== etag;
        if (
          !cr ||
          cr.start !== offset ||
          changed ||
          (prev?.total != null && cr.total !== null && cr.total !== prev.total)
        ) {
          await res.body?.cancel().catch(() => undefined);
          await storage('drop the partial download', () => target.discardPartial());
          restarts++;
          continue;
        }
        start = cr.start;
        total = cr.total;
      } else {
        if (offset > 0) restarts++; // 200 instead of 206: the server sends the whole file; take it from byte 0.
        const encoded = (res.headers.get('content-encoding') ?? 'identity') !== 'identity';
        const len = res.headers.get('content-length');
        total = len !== null && !encoded && /^\d+$/.test(len) ? Number(len) : null;
      }
      if (check) {
        const type = (res.headers.get('content-type') ?? '').toLowerCase();
        if (type.startsWith('text/html')) {
          await res.body?.cancel().catch(() => undefined);
          await storage('drop the partial download', () => target.discardPartial());
          throw new WeightsError(
            'not-checkpoint',
            `${url} sent an HTML page (Content-Type ${type}), not a checkpoint`,
            url,
            res.status,
          );
        }
      }
      if (total !== null && expectedSize !== undefined && total !== expectedSize) {
        await res.body?.cancel().catch(() => undefined);
        throw new WeightsError('size-mismatch', `${url} has ${total} bytes, expected ${expectedSize}`, url, res.status);
      }
      if (total !== null && target.ensureSpace) {
        const t = target;
        const need = total - start;
        await storage('check the free space', () => t.ensureSpace!(need)).catch(async (e: unknown) => {
          await res.body?.cancel().catch(() => undefined);
          throw e;
        });
      }
      const state: PartialState = { url, etag, lastModified, total };
      if (!res.body) throw new Retryable(`empty response body from ${url}`);
      const reader = res.body.getReader();
      let loaded = start;
      let writer: DownloadWriter | null = null;
      // Bytes held back until the prefix check accepts them (only for a download that starts at 0).
      let pending: Uint8Array[] | null = check && start === 0 ? [] : null;
      let pendingBytes = 0;
      let need = 0;
      const joinPending = (): Uint8Array => {
        const all = new Uint8Array(pendingBytes);
        let p = 0;
        for (const c of pending ?? []) {
          all.set(c, p);
          p += c.byteLength;
        }
        return all;
      };
      const flushPending = async (): Promise<void> => {
        const all = joinPending();
        pending = null;
        writer = await storage('write to the cache', () => target.openWriter(0, state));
        if (all.byteLength) await storage('write to the cache', () => writer!.write(all));
        wrote += all.byteLength;
      };
      meter.update(loaded, total, start, requests, false, true);
      try {
        if (!pending) writer = await storage('write to the cache', () => target.openWriter(start, state));
        for (;;) {
          let chunk: ReadableStreamReadResult<Uint8Array>;
          try {
            chunk = await reader.read();
          } catch (e) {
            if (signal?.aborted || isAbortError(e)) throw abortError(url, signal);
            throw new Retryable(`connection to ${url} broke after ${loaded} bytes: ${errorMessage(e)}`, null, {
              cause: e,
            });
          }
          if (chunk.done) break;
          const value = chunk.value;
          if (total !== null && loaded + value.byteLength > total) {
            throw new WeightsError('size-mismatch', `${url} sent more than the ${total} bytes it announced`, url);
          }
          loaded += value.byteLength;
          if (pending && check) {
            pending.push(value);
            pendingBytes += value.byteLength;
            if (pendingBytes >= need) {
              const verdict = check(joinPending(), total, url);
              if (verdict === true) await flushPending();
              else need = verdict;
            }
          } else {
            const w: DownloadWriter = writer!;
            await storage('write to the cache', () => w.write(value));
            wrote += value.byteLength;
          }
          meter.update(loaded, total, start, requests, false);
        }
        if (pending && check) {
          // The whole body arrived before the check could decide: decide on the complete file.
          const verdict = check(joinPending(), loaded, url);
          if (verdict !== true)
            throw new WeightsError('not-checkpoint', `${url} is too short to be a checkpoint (${loaded} bytes)`, url);
          await flushPending();
        }
      } catch (e) {
        await reader.cancel().catch(() => undefined);
        throw e;
      } finally {
        const w = writer as DownloadWriter | null;
        if (w) await storage('write to the cache', () => w.close());
      }
      if (total !== null && loaded < total) {
        throw new Retryable(`connection to ${url} ended after ${loaded} of ${total} bytes`);
      }
      await storage('finish the download', () => target.complete(loaded, { ...state, total: loaded }));
      meter.update(loaded, loaded, start, requests, true, true);
      return { url, size: loaded, etag, requests, resumedBytes: firstOffset, restarts };
    } catch (e) {
      if (e instanceof WeightsError) {
        if (e.code === 'not-checkpoint' || e.code === 'size-mismatch') {
          await target.discardPartial().catch(() => undefined);
        }
        throw e;
      }
      if (!(e instanceof Retryable)) throw e;
      failures = wrote > 0 ? 1 : failures + 1;
      if (failures > maxRetries) {
        throw new WeightsError(
          'network',
          `download of ${url} failed after ${requests} attempts: ${e.message}`,
          url,
          undefined,
          { cause: e },
        );
      }
      const backoff = Math.min(maxDelay, baseDelay * 2 ** (failures - 1));
      const wait = e.retryAfterMs !== null ? Math.min(maxDelay, Math.max(backoff, e.retryAfterMs)) : backoff;
      const retry = { reason: e.message, nextAttempt: requests + 1, maxAttempts: requests + 1 + maxRetries - failures };
      await countdown(wait, signal, url, (inSeconds) => meter.retrying({ ...retry, inSeconds }));
    }
  }
}

/**
 * Fetches a small optional file (config.json) into memory, with the same retry policy.
 * Resolves to null on 404/410.
 */
export async function fetchOptionalFile(
  url: string,
  options: Pick<DownloadOptions, 'signal' | 'fetch' | 'maxRetries' | 'retryDelayMs' | 'headers'> = {},
): Promise<Uint8Array | null> {
  const fetchFn: FetchLike = options.fetch ?? ((i, init) => fetch(i, init));
  const maxRetries = options.maxRetries ?? 6;
  for (let attempt = 0; ; attempt++) {
    if (options.signal?.aborted) throw abortError(url, options.signal);
    let retry: string;
    try {
      const res = await fetchFn(url, { signal: options.signal, cache: 'no-store', headers: options.headers });
      if (res.status === 404 || res.status === 410) {
        await res.body?.cancel().catch(() => undefined);
        return null;
      }
      if (res.ok) return new Uint8Array(await res.arrayBuffer());
      await res.body?.cancel().catch(() => undefined);
      if (!isRetryableStatus(res)) throw new WeightsError('http', `HTTP ${res.status} for ${url}`, url, res.status);
      retry = `HTTP ${res.status}`;
    } catch (e) {
      if (e instanceof WeightsError) throw e;
      if (options.signal?.aborted || isAbortError(e)) throw abortError(url, options.signal);
      if (isOffline())
        throw new WeightsError('network', `cannot fetch ${url}: this device is offline`, url, undefined, { cause: e });
      retry = errorMessage(e);
    }
    if (attempt >= maxRetries) throw new WeightsError('network', `cannot fetch ${url}: ${retry}`, url);
    await sleep((options.retryDelayMs ?? 1000) * 2 ** attempt, options.signal, url);
  }
}

/** Whether a file exists at `url` (HEAD, or a 1-byte ranged GET where HEAD is refused). */
export async function urlExists(
  url: string,
  options: Pick<DownloadOptions, 'signal' | 'fetch' | 'headers'> = {},
): Promise<boolean> {
  const fetchFn: FetchLike = options.fetch ?? ((i, init) => fetch(i, init));
  try {
    let res = await fetchFn(url, {
      method: 'HEAD',
      signal: options.signal,
      cache: 'no-store',
      headers: options.headers,
    });
    if (res.status === 405 || res.status === 501) {
      const headers = new Headers(options.headers);
      headers.set('Range', 'bytes=0-0');
      res = await fetchFn(url, { signal: options.signal, cache: 'no-store', headers });
      await res.body?.cancel().catch(() => undefined);
    }
    return res.ok;
  } catch (e) {
    if (options.signal?.aborted || isAbortError(e)) throw abortError(url, options.signal);
    return false;
  }
}
