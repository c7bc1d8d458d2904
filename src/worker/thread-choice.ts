/**
 * Which WASM thread count and which default precision to use, decided from a calibration (timings of a ViT-L
 * block's Linear layers per thread count, fp32 and int8: calibration.worker.ts) and, until one exists, from a
 * rule. Pure: every input is plain data, so the rules are tested with fabricated timings.
 */
import type { DtypePreference } from './protocol.ts';

/** Thread counts a calibration tries: powers of two up to the cores, at most this many. */
export const MAX_CALIBRATED_THREADS = 8;
/** A larger thread count must be this much faster than a smaller one to be chosen (noise, and the page's share). */
export const THREAD_GAIN_NEEDED = 0.1;

/** One candidate's timings: median ms of one pass of the calibration block. */
export interface ThreadTiming {
  threads: number;
  fp32Ms: number;
  q8Ms: number;
  /** What ORT itself said after creating the sessions (ort.env.wasm.numThreads): equals `threads` when it worked. */
  ortThreads: number;
}

export interface ThreadCalibration {
  /** calibrationKey() of the machine and build it was measured on. */
  key: string;
  timings: ThreadTiming[];
  /** Wall time of the whole calibration (workers, ORT start-up, graph building, timing). */
  costMs: number;
  /** ISO date. */
  measuredAt: string;
}

/** Cores, isolation (threads or not), browser and ORT build: a calibration holds only for the same four. */
export function calibrationKey(
  cores: number,
  crossOriginIsolated: boolean,
  userAgent: string,
  ortVersion: string,
): string {
  return `${cores}|${crossOriginIsolated ? 'isolated' : 'not isolated'}|${ortVersion}|${userAgent}`;
}

/** 1, 2, 4, ... up to the logical cores (and MAX_CALIBRATED_THREADS); only 1 without cross-origin isolation. */
export function threadCandidates(crossOriginIsolated: boolean, cores: number | undefined): number[] {
  const top = crossOriginIsolated ? Math.min(MAX_CALIBRATED_THREADS, Math.max(1, Math.floor(cores || 1))) : 1;
  const out: number[] = [];
  for (let n = 1; n <= top; n *= 2) out.push(n);
  if (out[out.length - 1] !== top) out.push(top);
  return out;
}

/**
 * The thread count for `dtype`: the fewest threads whose time is within THREAD_GAIN_NEEDED of the fastest
 * candidate (a count ORT did not honour is ignored). null when nothing usable was measured.
 */
export function chooseThreads(timings: readonly ThreadTiming[], dtype: 'fp32' | 'q8'): number | null {
  const usable = timings
    .filter((t) => t.ortThreads === t.threads && Number.isFinite(dtype === 'q8' ? t.q8Ms : t.fp32Ms))
    .sort((a, b) => a.threads - b.threads);
  if (!usable.length) return null;
  const ms = (t: ThreadTiming): number => (dtype === 'q8' ? t.q8Ms : t.fp32Ms);
  const best = Math.min(...usable.map(ms));
  return usable.find((t) => ms(t) <= best * (1 + THREAD_GAIN_NEEDED))!.threads;
}

/** fp32 time over int8 time at the given thread count, or null. */
export function q8SpeedUp(timings: readonly ThreadTiming[], threads: number): number | null {
  const t = timings.find((x) => x.threads === threads);
  return t && t.q8Ms > 0 && Number.isFinite(t.fp32Ms) ? t.fp32Ms / t.q8Ms : null;
}

/**
 * Passes of the calibration block (the four Linear layers of one ViT-L encoder block at 196 tokens) that a
 * full-size 224 pair costs: 2 images x 24 encoder blocks, plus 2 views x 12 decoder blocks whose Linear weights
 * (768-wide: qkv, proj, cross q/k/v/proj, fc1, fc2 = 16 x 768^2) are 0.75x a ViT-L block's (12 x 1024^2).
 */
export const BLOCKS_PER_224_PAIR = 2 * 24 + 2 * 12 * ((16 * 768 * 768) / (12 * 1024 * 1024));

/** fp32 tab-tree peak of a full-size WASM run (results/bench-2026-12-13.md: 5.6 GB): below 8 GiB it may not fit. */
export const FP32_NEEDS_DEVICE_MEMORY_GIB = 8;
/** int8 becomes the WASM default when an fp32 224 pair would take longer than this and int8 is clearly faster. */
export const SLOW_FP32_PAIR_MS = 30_000;
export const Q8_SPEEDUP_NEEDED = 1.5;

export interface DtypeEvidence {
  /** navigator.deviceMemory (GiB, capped at 8 by browsers), or null where the browser does not say. */
  deviceMemoryGiB: number | null;
  /** From the calibration at the thread count that will run, or null before one exists. */
  fp32BlockMs: number | null;
  q8BlockMs: number | null;
}

/**
 * The default precision on WASM and why (README "Default precision on WASM" has the evidence):
 *   - int8 where the device reports less than 8 GiB: the fp32 weights alone are 1.71 GB and the tab peaked at 5.6 GB;
 *   - int8 where the calibration predicts an fp32 224 pair slower than 30 s and int8 at least 1.5x faster;
 *   - fp32 (the reference) otherwise: int8 moves the pose by 0.4-4.2 degrees (scripts/q8-deviation.ts).
 */
export function defaultWasmDtype(e: DtypeEvidence): { dtype: Extract<DtypePreference, 'fp32' | 'q8'>; reason: string } {
  if (e.deviceMemoryGiB !== null && e.deviceMemoryGiB < FP32_NEEDS_DEVICE_MEMORY_GIB)
    return {
      dtype: 'q8',
      reason: `int8 by default: this device reports ${e.deviceMemoryGiB} GiB of memory and an fp32 run needs about 5.6 GB`,
    };
  if (e.fp32BlockMs !== null && e.q8BlockMs !== null && e.q8BlockMs > 0) {
    const pairMs = e.fp32BlockMs * BLOCKS_PER_224_PAIR;
    const gain = e.fp32BlockMs / e.q8BlockMs;
    const pairS = (pairMs / 1000).toFixed(0);
    if (pairMs > SLOW_FP32_PAIR_MS && gain >= Q8_SPEEDUP_NEEDED)
      return {
        dtype: 'q8',
        reason: `int8 by default: measured, an fp32 224 pair would take about ${pairS} s here and int8 is ${gain.toFixed(1)}x faster`,
      };
    return {
      dtype: 'fp32',
      reason: `fp32 (reference) by default: measured, an fp32 224 pair takes about ${pairS} s here (int8 ${gain.toFixed(1)}x faster, but it moves the pose by up to a few degrees)`,
    };
  }
  return { dtype: 'fp32', reason: 'fp32 (reference) by default: no calibration yet' };
}
