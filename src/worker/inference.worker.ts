/// <reference lib="webworker" />
/**
 * The inference worker: every ORT call, download, image decode and preprocessing of the app happens here, so the
 * page never freezes. Speaks the protocol in protocol.ts. Model loads, pair runs and localize runs go through one
 * JobQueue (ORT rejects overlapping runs); image inspection, cache queries and the page's frame answers (for a
 * localize run, see localize-job.ts) are handled at once. Every failure becomes an `error`
 * message, uncaught ones included: the worker never dies silently.
 */
import { byteProgressOf } from '../weights/byte-progress.ts';
import type { SyncReadPath } from '../checkpoint/sync-access-source.ts';
import { CheckpointError } from '../model/checkpoint.ts';
import { ConfigError } from '../model/config.ts';
import { ImageDecodeError } from '../image/image-errors.ts';
import { LocalizeInputError } from '../pipeline/localize.ts';
import type { DecodedPixels, PreprocessedImage } from '../image/preprocess.ts';
import { estimateRelativePose } from '../pipeline/relative-pose.ts';
import { defaultProbeBlock } from '../model/graph/cross-attention-probe.ts';
import { Reloc3rModel, type EncodedImage } from '../model/reloc3r-model.ts';
import type { OrtRuntime } from '../model/runtime/types.ts';
import { BrowserWeightsCache, openBrowserWeightsCache } from '../weights/cache-browser.ts';
import { WeightsError } from '../weights/errors.ts';

import { chooseBackend, probeWebGpu, wasmThreadCount, type GpuLike } from './backend-select.ts';
import { decodeForRun, inspectImage, networkInputBitmap, preprocessForRun } from './images.ts';
import { JobCancelled, JobQueue, type JobContext, type JobOutcome } from './job-queue.ts';
import { FrameRequests, LocalizeFrameError, runLocalizeJob } from './localize-job.ts';
import { hashFile, runVislocJob, VislocCache } from './visloc-job.ts';
import { parseTokenEntryMeta, streamContentHash } from '../pipeline/token-cache.ts';
import { openBrowserTokenStore } from '../weights/token-store-browser.ts';
import { VislocInputError } from '../pipeline/visloc.ts';
import {
  fp16ProgressInfo,
  ModelSourceError,
  resolveForLoad,
  encoderPartsFor,
  openWeightsSource,
  weightsSource,
  ortBuildFor,
  type OrtBuild,
  type ResolvedCheckpoint,
} from './model-source.ts';
import { poseDifferenceDeg } from '../geometry/pose-summary.ts';
import type {
  Capabilities,
  CrossAttentionData,
  CrossAttentionRequest,
  DownloadInfo,
  ErrorCode,
  DtypePreference,
  LoadedModelInfo,
  LoadModelRequest,
  ImagePayload,
  LocalizeRequest,
  LocalizeSummary,
  PairResultData,
  ProgressStage,
  Resolution,
  RunBackend,
  RunRequest,
  TokenCacheEntryInfo,
  VislocRequest,
  VislocSummary,
  WorkerEvent,
  WorkerRequest,
} from './protocol.ts';
import { errorMessage } from '../common/error-message.ts';

const scope = self as unknown as DedicatedWorkerGlobalScope;

function post(event: WorkerEvent, transfer: Transferable[] = []): void {
  scope.postMessage(event, transfer);
}

let threads = wasmThreadCount(scope.crossOriginIsolated, navigator.hardwareConcurrency);
let capabilitiesPromise: Promise<Capabilities> | null = null;
function capabilities(): Promise<Capabilities> {
  capabilitiesPromise ??= probeWebGpu((navigator as { gpu?: GpuLike }).gpu).then(({ capability }) => ({
    webgpu: capability,
    crossOriginIsolated: scope.crossOriginIsolated,
    wasmThreads: threads,
    hardwareConcurrency: navigator.hardwareConcurrency || 1,
  }));
  return capabilitiesPromise;
}

/** One ORT build per backend (ortBuildFor): a session takes only its own build's tensors. */
const runtimes = new Map<OrtBuild, Promise<{ runtime: OrtRuntime; facts: () => { wasmThreads: number | null } }>>();
let ortFacts: (() => { wasmThreads: number | null }) | null = null;
/** ORT is imported lazily: its own chunk, which its pthread workers import without running this file. */
function runtime(backend: RunBackend): Promise<OrtRuntime> {
  const build = ortBuildFor(backend);
  let got = runtimes.get(build);
  if (!got) {
    got = (
      build === 'cpu'
        ? import('../model/runtime/ort-web-cpu.ts').then((m) => ({
            runtime: m.createOrtWebCpuRuntime({ numThreads: threads }),
            facts: m.ortWebCpuFacts,
          }))
        : import('../model/runtime/ort-web.ts').then((m) => ({
            runtime: m.createOrtWebRuntime({ numThreads: threads }),
            facts: m.ortWebFacts,
          }))
    ).catch((e: unknown) => {
      runtimes.delete(build);
      throw e;
    });
    runtimes.set(build, got);
  }
  return got.then((r) => {
    ortFacts = r.facts;
    return r.runtime;
  });
}

/** Why `threads` (from the page), shown with the loaded model. */
let threadsWhy: string | undefined;
/** Sets the threads ORT will start with; no effect once it has started (it fixes them per instance). */
function setThreads(n: number, why: string | undefined): void {
  if (runtimes.size > 0) return;
  threads = scope.crossOriginIsolated ? Math.max(1, Math.floor(n)) : 1;
  threadsWhy = why;
}

let cachePromise: Promise<BrowserWeightsCache> | null = null;
function cache(): Promise<BrowserWeightsCache> {
  cachePromise ??= openBrowserWeightsCache().catch((e: unknown) => {
    cachePromise = null;
    throw e;
  });
  return cachePromise;
}

interface LoadedModel {
  model: Reloc3rModel;
  info: LoadedModelInfo;
  /** The request that loaded it (to load the same model in another precision). */
  request: LoadModelRequest;
  /** The weights file the sessions were read from (for the token cache's identity of a local or URL checkpoint). */
  weights: Blob;
  /** The weights' identity for the token cache, computed on first use. */
  identity: Promise<string> | null;
}
let current: LoadedModel | null = null;
/** The encoder outputs of the last pair run, for `cross-attention`; dropped when a new pair runs or the model changes. */
let lastPair: { runId: number; model: Reloc3rModel; encoded: [EncodedImage, EncodedImage] } | null = null;
const queue = new JobQueue();

class UserError extends Error {
  constructor(
    readonly code: ErrorCode,
    message: string,
  ) {
    super(message);
  }
}

function progress(requestId: number, stage: ProgressStage, message: string, download?: DownloadInfo): void {
  post({ type: 'progress', requestId, stage, message, download });
}

const fmtMB = (b: number): string => `${(b / 1e6).toFixed(1)} MB`;

async function createModel(
  resolved: ResolvedCheckpoint,
  backend: RunBackend,
  dtype: DtypePreference,
): Promise<{ model: Reloc3rModel; weightsRead: SyncReadPath }> {
  const rt = await runtime(backend);
  rt.prepare?.(backend);
  const opened = await openWeightsSource(resolved.weights, resolved.weightsHandles, resolved.index);
  try {
    const model = await Reloc3rModel.create({
      runtime: rt,
      config: resolved.config,
      index: resolved.index,
      weights: opened.source,
      // The probe session built later reads its ranges from the same Blob, which lives as long as the model.
      laterWeights: weightsSource(resolved.weights),
      backend,
      computeType: dtype === 'fp16' ? 'float16' : 'float32',
      encoderParts: encoderPartsFor(backend, resolved.index, resolved.config.encDepth),
    });
    return { model, weightsRead: opened.path };
  } finally {
    opened.close();
  }
}

async function loadModel(req: LoadModelRequest, ctx: JobContext): Promise<LoadedModelInfo> {
  // ORT fixes its WASM threads when it is first imported; > 1 needs cross-origin isolation.
  if (req.wasmThreads !== undefined) setThreads(req.wasmThreads, req.why?.threads);
  const caps = await capabilities();
  const choice = chooseBackend(caps.webgpu, req.backend, req.dtype);
  const id = req.requestId;
  const label = req.source.kind === 'catalog' ? req.source.model : 'the checkpoint';
  if (req.source.kind === 'catalog')
    progress(
      id,
      'download',
      `Looking for ${label}${choice.dtype === 'fp32' ? '' : ` (${choice.dtype} copy)`} in the cache…`,
    );
  else progress(id, 'read-checkpoint', 'Reading the checkpoint header…');
  let convertStart: number | null = null;
  let lastConvertPost = 0;
  // choice.dtype 'fp16' (WebGPU with shader-f16 only) loads the cache's half-size fp16 copy of a catalog model.
  const resolved: ResolvedCheckpoint = await resolveForLoad(req.source, choice.dtype, {
    cache,
    signal: ctx.signal,
    onConvertProgress: (p) => {
      const now = performance.now();
      convertStart ??= now;
      if (p.tensor !== null && now - lastConvertPost < 150 && p.tensorsDone > 0) return;
      lastConvertPost = now;
      progress(
        id,
        choice.dtype === 'q8' ? 'convert-q8' : 'convert-fp16',
        choice.dtype === 'q8'
          ? `Converting ${label} to an int8 copy (once; later int8 loads use it)…`
          : `Converting ${label} to a half-size fp16 copy (once; later fp16 loads use it)…`,
        fp16ProgressInfo(p, now - convertStart),
      );
    },
    onProgress: (p) => {
      const info: DownloadInfo = byteProgressOf(p, p.file);
      const resumed = p.resumedFrom > 0 ? ` (resumed at ${fmtMB(p.resumedFrom)})` : '';
      const retry = p.retry
        ? `: ${p.retry.reason}; retrying in ${p.retry.inSeconds} s (attempt ${p.retry.nextAttempt} of ${p.retry.maxAttempts})`
        : '';
      progress(id, 'download', `Downloading ${p.model} ${p.file}${resumed}${retry}`, info);
    },
  });
  try {
    ctx.checkpoint();
    lastPair = null;
    if (current) {
      // Free the old sessions before building new ones (two 1.7 GB models may not fit).
      const old = current;
      current = null;
      vislocCache.clear();
      await old.model.dispose();
      post({ type: 'model-unloaded', requestId: id });
    }
    const t0 = performance.now();
    let { backend, dtype } = choice;
    let reason = choice.reason;
    progress(id, 'sessions', `Creating ONNX Runtime sessions (${backend === 'webgpu' ? 'WebGPU' : 'WASM'}, ${dtype})…`);
    let model: Reloc3rModel;
    let weightsRead: SyncReadPath;
    try {
      ({ model, weightsRead } = await createModel(resolved, backend, dtype));
    } catch (e) {
      if (backend !== 'webgpu' || e instanceof CheckpointError || e instanceof ConfigError) throw e;
      const upcast = resolved.fp16Copy
        ? `; fp32 compute on the weights of the fp16 copy ${resolved.fp16Copy.model}`
        : '';
      const why = `WASM because creating the WebGPU session failed (${errorMessage(e).split('\n')[0]})${upcast}`;
      reason = reason ? `${reason}; ${why}` : why;
      backend = 'wasm';
      dtype = 'fp32';
      progress(id, 'sessions', 'WebGPU failed; creating ONNX Runtime sessions on WASM…');
      ({ model, weightsRead } = await createModel(resolved, backend, dtype));
    }
    if (ctx.signal.aborted) {
      await model.dispose();
      throw new JobCancelled();
    }
    const info: LoadedModelInfo = {
      label: resolved.label,
      source: resolved.source,
      model: resolved.model,
      backend,
      dtype,
      fallbackReason: reason,
      wasmThreads: threads,
      ortWasmThreads: ortFacts?.().wasmThreads ?? null,
      sharedArrayBuffer: typeof SharedArrayBuffer === 'function' && scope.crossOriginIsolated,
      ...(req.why ? { why: { ...req.why, ...(threadsWhy ? { threads: threadsWhy } : {}) } } : {}),
      fromCache: resolved.fromCache,
      origin: resolved.origin,
      weightsFormat: resolved.index.format,
      weightsBytes: resolved.weightsBytes,
      configFrom: resolved.configFrom,
      imageSize: resolved.imageSize,
      notices: resolved.notices,
      sessionMs: performance.now() - t0,
      weightsRead,
      downloadedBytes: resolved.downloadedBytes,
      ...(resolved.fp16Copy ? { fp16Copy: resolved.fp16Copy.model } : {}),
      ...(resolved.copy?.kind === 'q8' ? { q8Copy: resolved.copy.model } : {}),
    };
    current = { model, info, request: req, weights: resolved.weights, identity: null };
    return info;
  } catch (e) {
    if (e instanceof CheckpointError && resolved.configFrom === 'defaults') {
      throw new UserError(
        'model-load',
        `${errorMessage(e)} (is this a non-default architecture? open its config.json together with the checkpoint)`,
      );
    }
    throw e;
  }
}

function tagImage(e: unknown, index: 0 | 1): unknown {
  if (e instanceof ImageDecodeError) return Object.assign(e, { imageIndex: index });
  return e;
}

function payloadName(payload: ImagePayload, index: number): string {
  return payload.kind === 'file' ? payload.file.name : (payload.name ?? `image ${index + 1}`);
}

/** Decoded RGBA of one image: a file through the browser decoder, a bitmap through a 2D canvas. */
async function decodePayload(payload: ImagePayload): Promise<DecodedPixels> {
  return payload.kind === 'file' ? decodeForRun(payload.file) : bitmapPixels(payload.image);
}

async function runPair(
  req: RunRequest,
  ctx: JobContext,
): Promise<{ result: PairResultData; previews: [ImageBitmap, ImageBitmap] }> {
  const loaded = current;
  if (!loaded) {
    for (const p of req.images) if (p.kind === 'bitmap') p.image.close();
    throw new UserError('no-model', 'no model is loaded: load Reloc3r-224/512 or open a checkpoint first');
  }
  const id = req.requestId;
  lastPair = null;
  const names = req.images.map(payloadName) as [string, string];
  const t0 = performance.now();
  progress(id, 'decode-images', 'Decoding the images…');
  const decoded = await Promise.all(
    req.images.map((p, i) => decodePayload(p).catch((e: unknown) => Promise.reject(tagImage(e, i as 0 | 1)))),
  );
  const t1 = performance.now();
  ctx.checkpoint();
  progress(id, 'preprocess', `Preprocessing (${req.resolution} mode)…`);
  const pre = decoded.map((d, i) => {
    try {
      return preprocessForRun(d, names[i], req.resolution);
    } catch (e) {
      throw tagImage(e, i as 0 | 1);
    }
  });
  const t2 = performance.now();
  ctx.checkpoint();
  progress(id, 'encode-1', 'Encoding image 1…');
  let passes = 0;
  const r = await estimateRelativePose(loaded.model, pre[0], pre[1], () => {
    ctx.checkpoint();
    passes++;
    if (passes === 1) progress(id, 'encode-2', 'Encoding image 2…');
    else progress(id, 'decode', 'Decoding the pair (cross-attention + pose heads)…');
  });
  ctx.checkpoint();
  const previews = (await Promise.all(pre.map((p) => networkInputBitmap(p)))) as [ImageBitmap, ImageBitmap];
  const t3 = performance.now();
  const config = loaded.model.config;
  const result: PairResultData = {
    runId: id,
    T_1from2: r.T_1from2,
    T_2from1: r.T_2from1,
    heads: {
      view1: { rot9: Array.from(r.raw.view1.rot9), t: Array.from(r.raw.view1.t) },
      view2: { rot9: Array.from(r.raw.view2.rot9), t: Array.from(r.raw.view2.t) },
    },
    inputShape1: r.inputShape1,
    inputShape2: r.inputShape2,
    resolution: req.resolution,
    backend: loaded.info.backend,
    dtype: loaded.info.dtype,
    model: loaded.info.label,
    images: [
      { name: names[0], width: decoded[0].width, height: decoded[0].height },
      { name: names[1], width: decoded[1].width, height: decoded[1].height },
    ],
    timingsMs: {
      decodeImages: t1 - t0,
      preprocess: t2 - t1,
      encode1: r.timingsMs.encode1,
      encode2: r.timingsMs.encode2,
      decode: r.timingsMs.decode,
      total: t3 - t0,
    },
    decoder: {
      blocks: config.decDepth,
      heads: config.decNumHeads,
      patchSize: config.patchSize,
      defaultProbeBlock: defaultProbeBlock(config),
    },
  };
  lastPair = { runId: id, model: loaded.model, encoded: r.encoded };
  return { result, previews };
}

/**
 * The pair on the loaded int8 (q8) model, then on the fp32 weights of the same model (the q8 sessions are released
 * first: both at once may not fit), then the q8 model is loaded again. Sessions are created twice, so this is slow.
 */
async function comparePair(
  req: RunRequest,
  ctx: JobContext,
): Promise<{ result: PairResultData; previews: [ImageBitmap, ImageBitmap] }> {
  const loaded = current;
  if (!loaded) throw new UserError('no-model', 'no model is loaded: load Reloc3r-224/512 or open a checkpoint first');
  if (loaded.info.dtype !== 'q8')
    throw new UserError('inference', `the loaded model runs in ${loaded.info.dtype}: compare needs an int8 model`);
  const id = req.requestId;
  const q8 = await runPair(req, ctx);
  q8.previews.forEach((b) => b.close());
  const q8Request = loaded.request;
  let fp32: Awaited<ReturnType<typeof runPair>>;
  try {
    progress(id, 'sessions', 'Loading the fp32 weights of the same model for the comparison…');
    await loadModel({ ...q8Request, requestId: id, dtype: 'fp32', backend: 'wasm' }, ctx);
    fp32 = await runPair(req, ctx);
  } finally {
    // Back to the model the user chose, whatever happened (a cancel stops here too: the page is told it is unloaded).
    progress(id, 'sessions', 'Loading the int8 model again…');
    const info = await loadModel({ ...q8Request, requestId: id }, ctx);
    post({ type: 'model-loaded', requestId: id, info });
  }
  const network = (r: PairResultData) => r.timingsMs.encode1 + r.timingsMs.encode2 + r.timingsMs.decode;
  const result: PairResultData = {
    ...q8.result,
    fp32Comparison: {
      T_1from2: poseDifferenceDeg(fp32.result.T_1from2, q8.result.T_1from2),
      T_2from1: poseDifferenceDeg(fp32.result.T_2from1, q8.result.T_2from1),
      q8NetworkMs: network(q8.result),
      fp32NetworkMs: network(fp32.result),
    },
  };
  return { result, previews: fp32.previews };
}

async function crossAttention(req: CrossAttentionRequest, ctx: JobContext): Promise<CrossAttentionData> {
  const pair = lastPair;
  if (!pair || pair.runId !== req.runId || current?.model !== pair.model) {
    throw new UserError(
      'stale-result',
      'the network outputs of this pair are no longer kept (a newer pair ran or the model changed): run the pair again to probe it',
    );
  }
  progress(req.requestId, 'decode', `Computing the cross-attention of block ${req.blocks.join(', ')}…`);
  const maps = await pair.model.crossAttention(pair.encoded[0], pair.encoded[1], req.blocks);
  ctx.checkpoint();
  return { runId: req.runId, ...maps };
}

const frameRequests = new FrameRequests((event) => post(event));

/** A video frame from the page (display size, RGBA via a 2D canvas: exact for opaque pixels); closes the bitmap. */
function bitmapPixels(image: ImageBitmap): { data: Uint8ClampedArray; width: number; height: number; channels: 4 } {
  try {
    const { width, height } = image;
    const canvas = new OffscreenCanvas(width, height);
    const context = canvas.getContext('2d', { willReadFrequently: true });
    if (!context) throw new Error('no 2D canvas context in the worker');
    context.drawImage(image, 0, 0);
    return { data: context.getImageData(0, 0, width, height).data, width, height, channels: 4 };
  } finally {
    image.close();
  }
}

async function prepareFrame(payload: ImagePayload, name: string, resolution: Resolution): Promise<PreprocessedImage> {
  return preprocessForRun(await decodePayload(payload), name, resolution);
}

async function runLocalize(req: LocalizeRequest, ctx: JobContext): Promise<LocalizeSummary> {
  const loaded = current;
  if (!loaded) throw new UserError('no-model', 'no model is loaded: load Reloc3r-224/512 or open a checkpoint first');
  return runLocalizeJob(req, ctx, {
    model: loaded.model,
    backend: loaded.info.backend,
    dtype: loaded.info.dtype,
    label: loaded.info.label,
    frames: frameRequests,
    post: (event) => post(event),
    prepare: prepareFrame,
  });
}

const vislocCache = new VislocCache();

async function runVisloc(req: VislocRequest, ctx: JobContext): Promise<VislocSummary> {
  const loaded = current;
  if (!loaded) throw new UserError('no-model', 'no model is loaded: load Reloc3r-224/512 or open a checkpoint first');
  return runVislocJob(req, ctx, {
    model: loaded.model,
    backend: loaded.info.backend,
    dtype: loaded.info.dtype,
    label: loaded.info.label,
    post: (event) => post(event),
    prepare: async (file, name, resolution) => preprocessForRun(await decodeForRun(file), name, resolution),
    cache: vislocCache,
    tokens: {
      ...(await tokenStore()),
      modelIdentity: () =>
        (loaded.identity ??= modelIdentity(loaded, req.requestId).catch((e: unknown) => {
          loaded.identity = null; // the next run tries again
          throw e;
        })),
      hashImage: hashFile,
    },
  });
}

let tokenStorePromise: ReturnType<typeof openBrowserTokenStore> | null = null;
function tokenStore(): ReturnType<typeof openBrowserTokenStore> {
  tokenStorePromise ??= openBrowserTokenStore();
  return tokenStorePromise;
}

/**
 * What the token cache keys the weights by: a catalog model by its cached file (size, ETag, download time) and the
 * copy in use; a local or URL checkpoint by the xxHash128 of the bytes ORT loaded (read once per load). Both with the
 * architecture.
 */
async function modelIdentity(loaded: LoadedModel, requestId: number): Promise<string> {
  const architecture = JSON.stringify(loaded.model.config);
  const source = loaded.request.source;
  if (source.kind === 'catalog') {
    const manifest = await (await cache()).readManifest(source.model);
    const file = manifest?.files.find((f) => f.name === manifest.weightsFile);
    if (manifest && file) {
      const copy = loaded.info.fp16Copy ?? loaded.info.q8Copy ?? 'as downloaded';
      return JSON.stringify([source.model, file.name, file.size, file.etag, manifest.savedAt, copy, architecture]);
    }
  }
  const total = loaded.info.weightsBytes;
  let last = 0;
  const digest = await streamContentHash(loaded.weights.stream(), (bytes) => {
    if (bytes - last < 64 * 1024 * 1024) return;
    last = bytes;
    progress(
      requestId,
      'visloc',
      `Identifying ${loaded.info.label} for the token cache (hashing, once per model load): ${fmtMB(bytes)} of ${fmtMB(total)}…`,
    );
  });
  return JSON.stringify(['xxh128', digest, total, architecture]);
}

async function tokenCacheReport(requestId: number): Promise<void> {
  const opened = await tokenStore();
  const entries: TokenCacheEntryInfo[] = [];
  for (const e of opened.store ? await opened.store.list() : []) {
    const meta = parseTokenEntryMeta(e.meta);
    entries.push({
      id: e.id,
      database: meta?.database ?? '(unknown database)',
      model: meta?.modelLabel ?? '(unknown model)',
      resolution: meta?.identity.resolution ?? 0,
      dtype: meta?.identity.dtype ?? '',
      backend: meta?.identity.backend ?? '',
      images: e.records,
      bytes: e.bytes,
      updatedAt: meta?.updatedAt ?? null,
    });
  }
  post({
    type: 'token-caches',
    requestId,
    location: opened.store ? opened.store.location : 'memory',
    reason: opened.unavailableReason,
    entries,
  });
}

function errorCodeOf(e: unknown, fallback: ErrorCode): ErrorCode {
  if (e instanceof UserError) return e.code;
  if (e instanceof LocalizeFrameError) return e.code;
  if (e instanceof LocalizeInputError || e instanceof VislocInputError) return 'localize-input';
  if (e instanceof ImageDecodeError) return e.code;
  if (e instanceof WeightsError) return 'download';
  if (e instanceof ModelSourceError || e instanceof ConfigError || e instanceof CheckpointError) return 'model-load';
  return fallback;
}

function postError(requestId: number | null, e: unknown, fallback: ErrorCode): void {
  const imageIndex =
    e instanceof ImageDecodeError ? (e as ImageDecodeError & { imageIndex?: 0 | 1 }).imageIndex : undefined;
  let message = errorMessage(e);
  if (e instanceof WeightsError && e.code === 'storage') message = `weights cache: ${message}`;
  const framePosition = e instanceof LocalizeFrameError ? e.position : undefined;
  post({ type: 'error', requestId, code: errorCodeOf(e, fallback), message, imageIndex, framePosition });
}

function settle<T>(
  requestId: number,
  position: number,
  outcome: Promise<JobOutcome<T>>,
  onDone: (v: T) => void,
  fallback: ErrorCode,
): void {
  if (position > 0) post({ type: 'queued', requestId, position });
  void outcome.then((o) => {
    if (o.status === 'done') onDone(o.value);
    else if (o.status === 'cancelled') post({ type: 'cancelled', requestId, wasRunning: o.wasRunning });
    else postError(requestId, o.error, fallback);
  });
}

async function cacheReport(requestId: number): Promise<void> {
  const c = await cache();
  const entries = (await c.list()).map((m) => ({ model: m.model, bytes: m.bytes, complete: m.complete }));
  const estimate = await BrowserWeightsCache.estimate().catch(() => null);
  post({
    type: 'cache',
    requestId,
    kind: c.kind,
    entries,
    usage: estimate?.usage ?? null,
    quota: estimate?.quota ?? null,
  });
}

function flagProbe(flag: Int32Array | undefined): (() => boolean) | undefined {
  return flag ? () => Atomics.load(flag, 0) !== 0 : undefined;
}

async function handle(req: WorkerRequest): Promise<void> {
  switch (req.type) {
    case 'load-model': {
      const { position, outcome } = queue.add(req.requestId, (ctx) => loadModel(req, ctx), {
        cancelled: flagProbe(req.cancelFlag),
      });
      settle(
        req.requestId,
        position,
        outcome,
        (info) => post({ type: 'model-loaded', requestId: req.requestId, info }),
        'model-load',
      );
      return;
    }
    case 'run': {
      const job = req.compareWithFp32 ? comparePair : runPair;
      const { position, outcome } = queue.add(req.requestId, (ctx) => job(req, ctx), {
        cancelled: flagProbe(req.cancelFlag),
      });
      settle(
        req.requestId,
        position,
        outcome,
        ({ result, previews }) => post({ type: 'result', requestId: req.requestId, result, previews }, previews),
        'inference',
      );
      return;
    }
    case 'cross-attention': {
      const { position, outcome } = queue.add(req.requestId, (ctx) => crossAttention(req, ctx));
      settle(
        req.requestId,
        position,
        outcome,
        (maps) => post({ type: 'cross-attention', requestId: req.requestId, maps }, [maps.q1.buffer, maps.q2.buffer]),
        'inference',
      );
      return;
    }
    case 'localize': {
      const { position, outcome } = queue.add(req.requestId, (ctx) => runLocalize(req, ctx), {
        cancelled: flagProbe(req.cancelFlag),
      });
      settle(
        req.requestId,
        position,
        outcome,
        (summary) => post({ type: 'localize-done', requestId: req.requestId, summary }),
        'inference',
      );
      return;
    }
    case 'visloc': {
      const { position, outcome } = queue.add(req.requestId, (ctx) => runVisloc(req, ctx), {
        cancelled: flagProbe(req.cancelFlag),
      });
      settle(
        req.requestId,
        position,
        outcome,
        (summary) => post({ type: 'visloc-done', requestId: req.requestId, summary }),
        'inference',
      );
      return;
    }
    case 'frame-data':
    case 'frame-error':
      frameRequests.answer(req);
      return;
    case 'cancel':
      queue.cancel(req.requestId);
      return;
    case 'wasm-threads':
      setThreads(req.threads, req.why);
      return;
    case 'inspect-image': {
      try {
        const r = await inspectImage(req.file, req.previewSize);
        post(
          {
            type: 'image-info',
            requestId: req.requestId,
            name: req.file.name,
            width: r.width,
            height: r.height,
            format: r.format,
            preview: r.preview,
          },
          [r.preview],
        );
      } catch (e) {
        postError(req.requestId, e, 'corrupt');
      }
      return;
    }
    case 'cache-info':
      try {
        await cacheReport(req.requestId);
      } catch (e) {
        postError(req.requestId, e, 'cache');
      }
      return;
    case 'token-cache-info':
      try {
        await tokenCacheReport(req.requestId);
      } catch (e) {
        postError(req.requestId, e, 'cache');
      }
      return;
    case 'token-cache-clear': {
      // Queued like a run: the worker's memory copy of the database goes too (so the next run really encodes
      // again), which must not happen under a running localization.
      const { position, outcome } = queue.add(req.requestId, async () => {
        await (await tokenStore()).store?.remove(req.id);
        vislocCache.clear();
      });
      settle(
        req.requestId,
        position,
        outcome,
        () => void tokenCacheReport(req.requestId).catch((e: unknown) => postError(req.requestId, e, 'cache')),
        'cache',
      );
      return;
    }
    case 'cache-remove':
      try {
        await (await cache()).remove(req.model);
        await cacheReport(req.requestId);
      } catch (e) {
        postError(req.requestId, e, 'cache');
      }
      return;
  }
}

function startWorker(): void {
  scope.onmessage = (ev: MessageEvent<WorkerRequest>) => {
    const req = ev.data;
    handle(req).catch((e: unknown) => postError('requestId' in req ? req.requestId : null, e, 'internal'));
  };
  scope.onmessageerror = () =>
    post({ type: 'error', requestId: null, code: 'internal', message: 'a message to the worker could not be read' });
  scope.addEventListener('error', (ev: ErrorEvent) => {
    post({ type: 'error', requestId: null, code: 'internal', message: `worker error: ${ev.message}` });
  });
  scope.addEventListener('unhandledrejection', (ev: PromiseRejectionEvent) => {
    post({ type: 'error', requestId: null, code: 'internal', message: `worker error: ${errorMessage(ev.reason)}` });
  });
  void capabilities().then((c) => post({ type: 'ready', capabilities: c }));
}

// ORT's WASM thread pool starts workers ("em-pthread") from ORT's own chunk, which imports shared bundler helpers
// from this chunk, so this file also runs in each of them: only the real inference worker may start.
if (!scope.name.startsWith('em-pthread')) startWorker();
