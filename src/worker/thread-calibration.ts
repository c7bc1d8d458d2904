/**
 * Page side of the thread calibration: times each candidate WASM thread count in its own throwaway worker
 * (calibration.worker.ts), one after the other, and keeps the result per machine and build (localStorage-like
 * storage, keyed by calibrationKey). Never blocks inference: it runs beside the inference worker.
 */
import type { CalibrationEvent, CalibrationRequest } from './calibration-protocol.ts';
import type { ThreadCalibration, ThreadTiming } from './thread-choice.ts';

export const CALIBRATION_STORAGE_KEY = 'reloc3r.thread-calibration.v1';

export interface CalibrationStorage {
  getItem(key: string): string | null;
  setItem(key: string, value: string): void;
}

export interface CalibrationProgress {
  /** Candidates finished so far, of `total`. */
  done: number;
  total: number;
  message: string;
  /** Timings measured so far. */
  timings: ThreadTiming[];
}

export interface RunCalibrationOptions {
  candidates: readonly number[];
  key: string;
  createWorker: () => Worker;
  onProgress?: (p: CalibrationProgress) => void;
  signal?: AbortSignal;
  warmup?: number;
  runs?: number;
  now?: () => number;
}

export class CalibrationError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'CalibrationError';
  }
}

function measureOne(
  createWorker: () => Worker,
  req: CalibrationRequest,
  onStatus: (message: string) => void,
  signal: AbortSignal | undefined,
): Promise<ThreadTiming> {
  return new Promise((resolve, reject) => {
    const worker = createWorker();
    const finish = (): void => {
      worker.terminate();
      signal?.removeEventListener('abort', onAbort);
    };
    const onAbort = (): void => {
      finish();
      reject(new CalibrationError('calibration cancelled'));
    };
    signal?.addEventListener('abort', onAbort);
    worker.onmessage = (ev: MessageEvent<CalibrationEvent>) => {
      const e = ev.data;
      if (e.type === 'status') onStatus(e.message);
      else if (e.type === 'measured') {
        finish();
        resolve(e.timing);
      } else {
        finish();
        reject(new CalibrationError(`${req.threads} thread${req.threads === 1 ? '' : 's'}: ${e.message}`));
      }
    };
    worker.onerror = (ev: ErrorEvent) => {
      ev.preventDefault();
      finish();
      reject(new CalibrationError(`the calibration worker failed: ${ev.message || 'unknown error'}`));
    };
    worker.postMessage(req);
  });
}

/** Times every candidate (in the order given) and returns the calibration; rejects with CalibrationError. */
export async function runThreadCalibration(o: RunCalibrationOptions): Promise<ThreadCalibration> {
  const now = o.now ?? (() => performance.now());
  const t0 = now();
  const timings: ThreadTiming[] = [];
  const total = o.candidates.length;
  for (const threads of o.candidates) {
    if (o.signal?.aborted) throw new CalibrationError('calibration cancelled');
    const status = (message: string): void => o.onProgress?.({ done: timings.length, total, message, timings });
    status(`${threads} thread${threads === 1 ? '' : 's'}: starting a worker…`);
    const req: CalibrationRequest = { type: 'calibrate', threads, warmup: o.warmup ?? 1, runs: o.runs ?? 3 };
    timings.push(await measureOne(o.createWorker, req, status, o.signal));
  }
  o.onProgress?.({ done: total, total, message: 'calibration done', timings });
  return { key: o.key, timings, costMs: now() - t0, measuredAt: new Date().toISOString() };
}

const isTiming = (v: unknown): v is ThreadTiming => {
  const t = v as Partial<ThreadTiming> | null;
  return (
    !!t &&
    Number.isInteger(t.threads) &&
    Number.isInteger(t.ortThreads) &&
    typeof t.fp32Ms === 'number' &&
    typeof t.q8Ms === 'number'
  );
};

/** The stored calibration for `key`, or null (none, another machine/browser/ORT build, or unreadable). */
export function loadCalibration(storage: CalibrationStorage | null, key: string): ThreadCalibration | null {
  try {
    const v = JSON.parse(storage?.getItem(CALIBRATION_STORAGE_KEY) ?? 'null') as Partial<ThreadCalibration> | null;
    if (!v || v.key !== key || !Array.isArray(v.timings) || !v.timings.length || !v.timings.every(isTiming))
      return null;
    return {
      key,
      timings: v.timings,
      costMs: typeof v.costMs === 'number' ? v.costMs : 0,
      measuredAt: typeof v.measuredAt === 'string' ? v.measuredAt : '',
    };
  } catch {
    return null;
  }
}

export function saveCalibration(storage: CalibrationStorage | null, calibration: ThreadCalibration): void {
  try {
    storage?.setItem(CALIBRATION_STORAGE_KEY, JSON.stringify(calibration));
  } catch {
    /* private mode or quota: it is measured again next time */
  }
}
