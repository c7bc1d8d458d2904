/**
 * Runs a benchmark plan in the page: the model is prepared once (random weights generated, cache read, or a URL),
 * then each backend configuration runs in a fresh worker, which is terminated after its memory is read. Produces
 * the report the page shows and exports (BenchPageReport), and reports progress as it goes.
 */
import type { BackendBenchRun, PairBenchProgress, PairRunTimings } from '../../src/bench/stages.ts';
import type { Reloc3rConfig } from '../../src/model/config.ts';
import type { AdapterInfo } from './adapter-info.ts';
import { EXAMPLE_PAIR, fetchExamplePair } from '../pair/example-pair.ts';
import { prepareModel, type BenchModelChoice } from './models.ts';
import type {
  BenchConfig,
  BenchJob,
  BenchModel,
  BenchStartTrace,
  BenchWorkerEvent,
  BenchWorkerRequest,
} from './protocol.ts';

export const REPORT_KIND = 'reloc3r-bench-page';

export interface BenchPlan {
  model: BenchModelChoice;
  configs: BenchConfig[];
  modes: (224 | 512)[];
  runs: number;
  warmup: number;
  /** The encoded pair; default: the app's example TUM pair. */
  images?: [Blob, Blob];
  imageLabel?: string;
}

export interface BenchEnvironment {
  userAgent: string;
  crossOriginIsolated: boolean;
  hardwareConcurrency: number;
  deviceMemoryGiB: number | null;
  adapter: AdapterInfo;
}

export interface BenchPageReport {
  kind: typeof REPORT_KIND;
  version: 1;
  createdAt: string;
  environment: BenchEnvironment;
  model: { label: string; source: string; config: Reloc3rConfig; weightsBytes: number; prepareMs: number };
  images: string;
  plan: { modes: (224 | 512)[]; runs: number; warmup: number; configs: BenchConfig[] };
  runs: BackendBenchRun[];
  /** Set when the whole plan stopped early (cancelled or the model could not be prepared). */
  error: string | null;
}

export type RunnerEvent =
  | { type: 'status'; message: string }
  | { type: 'progress'; config: BenchConfig; mode: 224 | 512; progress: PairBenchProgress }
  /** A configuration's results so far (some resolutions done). */
  | { type: 'partial'; run: BackendBenchRun }
  | { type: 'run'; run: BackendBenchRun; report: BenchPageReport };

interface PerformanceWithMemory {
  measureUserAgentSpecificMemory?: () => Promise<{ bytes: number }>;
}

/** JS + WASM memory of this page and its workers (Chromium, cross-origin isolated only); null when unavailable or slow. */
export async function measurePageMemoryMb(timeoutMs = 20_000): Promise<number | null> {
  const perf = performance as unknown as PerformanceWithMemory;
  if (!crossOriginIsolated || typeof perf.measureUserAgentSpecificMemory !== 'function') return null;
  const timeout = new Promise<null>((r) => setTimeout(() => r(null), timeoutMs));
  try {
    const m = await Promise.race([perf.measureUserAgentSpecificMemory(), timeout]);
    return m ? Math.round(m.bytes / 2 ** 20) : null;
  } catch {
    return null;
  }
}

export class BenchCancelled extends Error {
  constructor() {
    super('cancelled');
    this.name = 'BenchCancelled';
  }
}

export interface RunnerOptions {
  environment: BenchEnvironment;
  onEvent?: (e: RunnerEvent) => void;
  /** Aborting terminates the running worker at once. */
  signal?: AbortSignal;
  /** Worker factory (default: the bench worker). */
  createWorker?: () => Worker;
}

const defaultWorker = (): Worker =>
  new Worker(new URL('./bench.worker.ts', import.meta.url), { type: 'module', name: 'reloc3r-bench' });

function runInWorker(
  model: BenchModel,
  config: BenchConfig,
  plan: BenchPlan,
  images: [Blob, Blob],
  options: RunnerOptions,
): Promise<BackendBenchRun> {
  return new Promise((resolve, reject) => {
    const worker = (options.createWorker ?? defaultWorker)();
    const finish = (fn: () => void): void => {
      options.signal?.removeEventListener('abort', onAbort);
      worker.terminate();
      fn();
    };
    const onAbort = (): void => finish(() => reject(new BenchCancelled()));
    options.signal?.addEventListener('abort', onAbort, { once: true });
    worker.onerror = (ev) => {
      ev.preventDefault();
      finish(() =>
        reject(new Error(`${config.label}: the benchmark worker failed: ${ev.message || 'could not load its script'}`)),
      );
    };
    // Memory is read while the sessions exist: requested once they are created, it resolves with a later GC
    // (Chromium may take ~20 s), usually during the runs; at the end it is awaited for at most 3 s more.
    let memory: Promise<number | null> = Promise.resolve(null);
    worker.onmessage = (ev: MessageEvent<BenchWorkerEvent>) => {
      const e = ev.data;
      if (e.type === 'status') options.onEvent?.({ type: 'status', message: e.message });
      else if (e.type === 'created') {
        memory = measurePageMemoryMb(120_000);
        options.onEvent?.({
          type: 'status',
          message: `${config.label}: sessions created in ${(e.sessionCreateMs / 1000).toFixed(1)} s`,
        });
      } else if (e.type === 'progress')
        options.onEvent?.({ type: 'progress', config, mode: e.mode, progress: e.progress });
      else if (e.type === 'partial') options.onEvent?.({ type: 'partial', run: e.run });
      else if (e.type === 'done') {
        options.onEvent?.({ type: 'status', message: `${config.label}: reading memory` });
        void Promise.race([memory, new Promise<null>((r) => setTimeout(() => r(null), 3000))]).then((mb) => {
          const run: BackendBenchRun = {
            ...e.run,
            peakMemoryMb: mb,
            memoryNote:
              mb === null
                ? 'not measured (measureUserAgentSpecificMemory unavailable or not ready)'
                : 'page + worker JS/WASM memory, one snapshot while the sessions exist (measureUserAgentSpecificMemory; GPU buffers not included)',
          };
          finish(() => resolve(run));
        });
      } else if (e.type === 'error') {
        finish(() => (e.run ? resolve({ ...e.run, error: e.message }) : reject(new Error(e.message))));
      }
    };
    worker.postMessage({
      type: 'run',
      job: { model, config, modes: plan.modes, runs: plan.runs, warmup: plan.warmup, images },
    });
  });
}

/** A backend configuration held open in its worker, one pair per call (for drivers that interleave backends). */
export interface StepSession {
  readonly config: BenchConfig;
  readonly sessionCreateMs: number;
  /** Where the creation's time went (configurations with `trace`). */
  readonly startTrace: BenchStartTrace | null;
  readonly weightDtypes: string[];
  pair(mode: 224 | 512): Promise<{ timings: PairRunTimings; finite: boolean }>;
  /** Reads memory (a snapshot requested when the sessions were created), then terminates the worker. */
  finish(): Promise<BackendBenchRun>;
  /** Terminates the worker at once. */
  close(): void;
}

export function openStepSession(
  model: BenchModel,
  config: BenchConfig,
  images: [Blob, Blob],
  options: Pick<RunnerOptions, 'onEvent' | 'createWorker'> = {},
): Promise<StepSession> {
  const worker = (options.createWorker ?? defaultWorker)();
  let pending: { resolve: (e: BenchWorkerEvent) => void; reject: (e: Error) => void } | null = null;
  const request = (msg: BenchWorkerRequest): Promise<BenchWorkerEvent> =>
    new Promise((resolve, reject) => {
      if (pending) return reject(new Error(`${config.label}: one request at a time`));
      pending = { resolve, reject };
      worker.postMessage(msg);
    });
  const settle = (fn: (p: NonNullable<typeof pending>) => void): void => {
    const p = pending;
    pending = null;
    if (p) fn(p);
  };
  let memory: Promise<number | null> = Promise.resolve(null);
  worker.onerror = (ev) => {
    ev.preventDefault();
    settle((p) =>
      p.reject(new Error(`${config.label}: the benchmark worker failed: ${ev.message || 'could not load its script'}`)),
    );
  };
  worker.onmessage = (ev: MessageEvent<BenchWorkerEvent>) => {
    const e = ev.data;
    if (e.type === 'status') options.onEvent?.({ type: 'status', message: e.message });
    else if (e.type === 'created') {
      memory = measurePageMemoryMb(120_000);
      settle((p) => p.resolve(e));
    } else if (e.type === 'pair-done' || e.type === 'done') settle((p) => p.resolve(e));
    else if (e.type === 'error') settle((p) => p.reject(new Error(e.message)));
  };
  const job: BenchJob = { model, config, modes: [], runs: 1, warmup: 0, images, stepwise: true };
  return request({ type: 'run', job }).then(
    (created) => {
      if (created.type !== 'created') throw new Error(`${config.label}: unexpected ${created.type}`);
      let weightDtypes: string[] = [];
      return {
        config,
        sessionCreateMs: created.sessionCreateMs,
        startTrace: created.startTrace ?? null,
        get weightDtypes() {
          return weightDtypes;
        },
        async pair(mode) {
          const e = await request({ type: 'pair', mode });
          if (e.type !== 'pair-done') throw new Error(`${config.label}: unexpected ${e.type}`);
          return { timings: e.timings, finite: e.finite };
        },
        async finish() {
          const e = await request({ type: 'finish' });
          if (e.type !== 'done') throw new Error(`${config.label}: unexpected ${e.type}`);
          weightDtypes = e.run.weightDtypes;
          const mb = await Promise.race([memory, new Promise<null>((r) => setTimeout(() => r(null), 3000))]);
          worker.terminate();
          return {
            ...e.run,
            peakMemoryMb: mb,
            memoryNote:
              mb === null
                ? 'not measured (measureUserAgentSpecificMemory unavailable or not ready)'
                : 'page + worker JS/WASM memory snapshot (measureUserAgentSpecificMemory)',
          };
        },
        close() {
          worker.terminate();
        },
      };
    },
    (err: unknown) => {
      worker.terminate();
      throw err;
    },
  );
}

/** Runs every configuration of the plan in turn; a configuration that fails is recorded with its error and the rest still run. */
export async function runPlan(plan: BenchPlan, options: RunnerOptions): Promise<BenchPageReport> {
  const emit = (e: RunnerEvent): void => options.onEvent?.(e);
  const images = plan.images ?? (await fetchExamplePair());
  const t0 = performance.now();
  const model = await prepareModel(plan.model, (message) => emit({ type: 'status', message }));
  const report: BenchPageReport = {
    kind: REPORT_KIND,
    version: 1,
    createdAt: new Date().toISOString(),
    environment: options.environment,
    model: {
      label: model.label,
      source: model.source,
      config: model.config,
      weightsBytes: model.weightsBytes,
      prepareMs: performance.now() - t0,
    },
    images: plan.imageLabel ?? `example TUM pair (${EXAMPLE_PAIR.join(', ')})`,
    plan: { modes: plan.modes, runs: plan.runs, warmup: plan.warmup, configs: plan.configs },
    runs: [],
    error: null,
  };
  for (const config of plan.configs) {
    if (options.signal?.aborted) throw new BenchCancelled();
    emit({ type: 'status', message: `${config.label}: starting` });
    const run = await runInWorker(model, config, plan, images, options);
    report.runs.push(run);
    emit({ type: 'run', run, report });
  }
  return report;
}
