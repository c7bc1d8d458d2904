/// <reference lib="webworker" />
/**
 * Benchmark worker: runs one BenchJob (one backend configuration over the requested resolutions) with the app's
 * own code path (browser decoder, preprocessImage, Reloc3rModel on onnxruntime-web, the pose maths), and reports
 * a BackendBenchRun. Started fresh for each configuration and terminated afterwards by the page.
 */
import { benchPair, type BackendBenchRun, type PairBenchResult } from '../../src/bench/stages.ts';
import { decodeImageBlob } from '../../src/image/decode-browser.ts';
import { Reloc3rModel } from '../../src/model/reloc3r-model.ts';
import { blobSource, type ByteSource, type SyncByteSource } from '../../src/checkpoint/byte-source.ts';
import { readWeightIndex } from '../../src/checkpoint/read-weight-index.ts';
import type { WeightIndex } from '../../src/checkpoint/weight-index.ts';
import type { BenchJob, BenchStartTrace, BenchWeights, BenchWorkerEvent, BenchWorkerRequest } from './protocol.ts';
import { SessionStartTrace } from '../../src/bench/session-start.ts';
import type { OrtRuntime } from '../../src/model/runtime/types.ts';
import { errorMessage } from '../../src/common/error-message.ts';
import { encoderPartsFor, openWeightsSource, ortBuildFor, weightsSource } from '../../src/worker/model-source.ts';
import type { OpenedWeightsSource } from '../../src/checkpoint/sync-access-source.ts';
import { probeWasmMemories, type WasmHeapProbe } from './memory-probe.ts';

const scope = self as unknown as DedicatedWorkerGlobalScope;
const post = (e: BenchWorkerEvent): void => scope.postMessage(e);

/** A URL read with Range requests; readSync (synchronous XHR, allowed in workers) lets ORT read it per tensor. */
function sourceOf(weights: BenchWeights, size: number): ByteSource | SyncByteSource {
  if (weights.kind === 'blob') return blobSource(weights.blob);
  const { url } = weights;
  const range = (offset: number, length: number) => `bytes=${offset}-${offset + length - 1}`;
  // A server that ignores Range sends the whole file: take the slice.
  const slice = (bytes: Uint8Array, status: number, offset: number, length: number) =>
    status === 206 ? bytes : bytes.slice(offset, offset + length);
  return {
    size,
    read: async (offset, length) => {
      const res = await fetch(url, { headers: { Range: range(offset, length) } });
      if (!res.ok) throw new Error(`weights: HTTP ${res.status} for ${url}`);
      return slice(new Uint8Array(await res.arrayBuffer()), res.status, offset, length);
    },
    readSync: (offset, length) => {
      const xhr = new XMLHttpRequest();
      xhr.open('GET', url, false);
      xhr.setRequestHeader('Range', range(offset, length));
      xhr.responseType = 'arraybuffer';
      xhr.send();
      if (xhr.status !== 200 && xhr.status !== 206) throw new Error(`weights: HTTP ${xhr.status} for ${url}`);
      return slice(new Uint8Array(xhr.response as ArrayBuffer), xhr.status, offset, length);
    },
  };
}

/** The source without its synchronous read: each session's ranges are then staged in JS buffers first. */
const staged = (source: ByteSource): ByteSource => ({
  size: source.size,
  read: (o, l) => source.read(o, l),
});

async function indexOf(weights: BenchWeights, size: number): Promise<WeightIndex> {
  return readWeightIndex(sourceOf(weights, size));
}

/** Keeps every console line from now on with its time (ORT's log; nothing is printed, which would slow it). */
function captureConsole(): Array<[number, string]> {
  const lines: Array<[number, string]> = [];
  for (const k of ['log', 'info', 'warn', 'error', 'debug'] as const)
    console[k] = (...args: unknown[]) => void lines.push([performance.now(), args.map(String).join(' ')]);
  return lines;
}

/** The ORT build a configuration runs on, imported lazily so its pthread workers never run this file's top level. */
async function ortRuntime(build: 'cpu' | 'default', threads: number, verbose: boolean): Promise<OrtRuntime> {
  const options = { numThreads: threads, ...(verbose ? { logLevel: 'verbose' as const } : {}) };
  return build === 'cpu'
    ? (await import('../../src/model/runtime/ort-web-cpu.ts')).createOrtWebCpuRuntime(options)
    : (await import('../../src/model/runtime/ort-web.ts')).createOrtWebRuntime(options);
}

/** The OPFS file behind a File the page copied there (models.ts opfsCopyOf: `reloc3r-bench/<name>`), or null. */
async function benchOpfsHandle(blob: Blob): Promise<FileSystemFileHandle[] | null> {
  if (!(blob instanceof File)) return null;
  try {
    const dir = await (await navigator.storage.getDirectory()).getDirectoryHandle('reloc3r-bench');
    const handle = await dir.getFileHandle(blob.name);
    return (await handle.getFile()).size === blob.size ? [handle] : null;
  } catch {
    return null;
  }
}

async function runJob(job: BenchJob): Promise<void> {
  const { config, model: m } = job;
  const partial: BackendBenchRun = {
    id: config.id,
    label: config.label,
    runtime: 'onnxruntime-web',
    backend: config.backend,
    computeType: config.computeType,
    weightDtypes: [],
    threads: config.threads,
    sessionCreateMs: NaN,
    peakMemoryMb: null,
    memoryNote: 'not measured in the worker',
    results: [],
  };
  let model: Reloc3rModel | null = null;
  let opened: OpenedWeightsSource | null = null;
  const wholeFile = config.loading === 'url-whole-file';
  const url = m.weights.kind === 'url' ? m.weights.url : URL.createObjectURL(m.weights.blob);
  try {
    // The app's path: byte ranges of the file for each session (a Blob's slices, or Range requests for a URL:
    // headless contexts give OPFS too little quota to hold a copy of the file as the app's cache does).
    post({ type: 'status', message: `${config.label}: reading the tensor index` });
    const index = await indexOf(m.weights, m.weightsBytes);
    if (!wholeFile && m.weights.kind === 'blob' && config.weightsReading === 'sync-access-handle')
      opened = await openWeightsSource(m.weights.blob, await benchOpfsHandle(m.weights.blob), index);
    const appSource = wholeFile
      ? null
      : opened
        ? opened.source
        : m.weights.kind === 'blob'
          ? weightsSource(m.weights.blob)
          : sourceOf(m.weights, m.weightsBytes);
    const ranges = appSource && config.weightsReading === 'staged' ? staged(appSource) : appSource;
    if (config.memoryProbe) probe = probeWasmMemories();
    const ortBuild = config.ortBuild ?? ortBuildFor(config.backend);
    const ortLog = config.trace === 'ort-log' ? captureConsole() : null;
    const runtime = probed(await ortRuntime(ortBuild, config.threads, ortLog !== null));
    post({ type: 'status', message: `${config.label}: creating the sessions` });
    const trace = config.trace ? new SessionStartTrace() : null;
    const t0 = performance.now();
    if (config.prepare !== false) runtime.prepare?.(config.backend);
    const weights = ranges ? (trace ? trace.source(ranges) : ranges) : null;
    model = await Reloc3rModel.create({
      runtime: trace ? trace.runtime(runtime) : runtime,
      config: m.config,
      index,
      ...(weights ? { weights } : { weights: url, layout: 'whole-file' }),
      backend: config.backend,
      computeType: config.computeType,
      sessionMemory: config.sessionMemory,
      // The URL path gives ORT the whole file per session: it stays one encoder session, as it was measured.
      encoderParts: config.encoderParts ?? (wholeFile ? 1 : encoderPartsFor(config.backend, index, m.config.encDepth)),
    });
    partial.sessionCreateMs = performance.now() - t0;
    opened?.close();
    partial.weightDtypes = model.info.weightDtypes;
    const startTrace: BenchStartTrace | undefined = trace
      ? {
          summary: trace.summary(),
          ortBuild,
          weightsRead: opened ? opened.path : null,
          weightsReadFallback: opened?.fallbackReason ?? null,
          ortLog: (ortLog ?? []).map(([t, text]) => `${(t - trace.t0).toFixed(1)} ${text}`),
        }
      : undefined;
    post({ type: 'created', sessionCreateMs: partial.sessionCreateMs, startTrace });
    if (m.weights.kind === 'blob') URL.revokeObjectURL(url);
    if (job.stepwise) {
      stepModel = { model, job, run: partial };
      return;
    }
    for (const mode of job.modes) {
      const result: PairBenchResult = await benchPair({
        model,
        mode,
        runs: job.runs,
        warmup: job.warmup,
        decode: (i) => decodeImageBlob(job.images[i]),
        onProgress: (progress) => post({ type: 'progress', mode, progress }),
      });
      partial.results.push(result);
      post({ type: 'partial', run: partial });
    }
    // The sessions stay alive: the page measures memory now, then terminates this worker.
    post({ type: 'done', run: partial });
  } catch (e) {
    post({ type: 'error', message: `${config.label}: ${errorMessage(e)}`, run: partial });
    await model?.dispose();
  } finally {
    opened?.close();
    if (m.weights.kind === 'blob') URL.revokeObjectURL(url);
  }
}

let probe: WasmHeapProbe | null = null;

/** '[bench] probe: ...' status lines, which the footprint driver answers with a per-process memory snapshot. */
function probeMark(what: string): void {
  if (probe) post({ type: 'status', message: `probe: ${what}; wasm heap ${probe.heapMb()} MiB` });
}

/** The runtime, reporting the wasm heap after each session it creates (when probing). */
function probed(runtime: OrtRuntime): OrtRuntime {
  if (!probe) return runtime;
  let sessions = 0;
  return {
    ...runtime,
    async createSession(model, externalData, config) {
      const session = await runtime.createSession(model, externalData, config);
      probeMark(`session ${++sessions} created`);
      return session;
    },
  };
}

/** Stepwise jobs keep their model here between 'pair' requests. */
let stepModel: { model: Reloc3rModel; job: BenchJob; run: BackendBenchRun } | null = null;

async function stepPair(mode: 224 | 512): Promise<void> {
  if (!stepModel) return post({ type: 'error', message: 'pair requested before the sessions exist', run: null });
  const { model, job, run } = stepModel;
  try {
    const r = await benchPair({ model, mode, runs: 1, warmup: 0, decode: (i) => decodeImageBlob(job.images[i]) });
    probeMark(`pair ${mode} done`);
    post({ type: 'pair-done', timings: r.runs[0], finite: r.finite });
  } catch (e) {
    post({ type: 'error', message: `${run.label}: ${errorMessage(e)}`, run });
  }
}

scope.onmessage = (ev: MessageEvent<BenchWorkerRequest>) => {
  const req = ev.data;
  if (req.type === 'run') void runJob(req.job);
  else if (req.type === 'pair') void stepPair(req.mode);
  // The sessions stay alive: the page measures memory, then terminates this worker.
  else if (req.type === 'finish' && stepModel) post({ type: 'done', run: stepModel.run });
};
scope.addEventListener('unhandledrejection', (ev) =>
  post({ type: 'error', message: errorMessage(ev.reason), run: null }),
);
