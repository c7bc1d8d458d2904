/**
 * The typed message protocol between the page and the inference worker (both sides import this file).
 *
 * Page -> worker (`WorkerRequest`): every request but `cancel` carries a `requestId` chosen by the page; the
 * worker's replies and progress events for it carry the same id.
 *   load-model     get a model (cached / downloaded catalog model, or local checkpoint files) and create the sessions
 *   inspect-image  check and measure one image file; answers `image-info` (with a preview bitmap) or `error`
 *   run            both images (files or bitmaps) -> decode, preprocess, encoder x2, decoder -> `result`
 *   cross-attention  the decoder's cross-attention maps of the last pair run (its kept encoder outputs, the probe
 *                  graph only) -> `cross-attention` (q1/q2 transferred) or `error`
 *   cancel         a queued job is dropped, a running one stops at its next checkpoint; either way `cancelled`
 *   wasm-threads   the thread count for ORT, if it has not started yet (no answer)
 *   cache-info     what the weights cache holds -> `cache`
 *   cache-remove   delete one model from the cache -> `cache`
 *   token-cache-info / token-cache-clear   the persistent database token caches (list; clear one or all) -> `token-caches`
 *   localize       a frame sequence against two keyframes (src/pipeline/localize.ts) -> `localized-frame` per frame as
 *                  it is ready, then `localize-done`. The worker pulls the frames one at a time: it posts
 *                  `frame-request` and the page answers `frame-data` (an image File, or decoded video pixels as an
 *                  ImageBitmap) or `frame-error`, both under the localize request's id (they are answers, not requests)
 *
 * Worker -> page (`WorkerEvent`): `ready` (once, with the platform's capabilities), `queued`, `progress`,
 * `model-loaded`, `model-unloaded`, `image-info`, `result`, `cross-attention`, `cancelled`, `cache`, `error`, and for localize
 * `frame-request`, `localized-frame`, `localize-done`. Jobs that touch ORT (load-model, run, cross-attention, localize) run
 * one at a time in arrival order; inspect-image and the cache requests answer at once.
 *
 * Everything here is structured-clonable plain data (File and ImageBitmap included; bitmaps are transferred).
 */
import type { ByteProgress } from '../weights/byte-progress.ts';
import type { SyncReadPath } from '../checkpoint/sync-access-source.ts';
import type { Mat4Rows } from '../geometry/mat4.ts';
import type { ImageErrorCode } from '../image/image-errors.ts';
import type { FrameLocalization } from '../pipeline/localize.ts';
import type { LocalizedQuery } from '../pipeline/visloc.ts';
import type { ModelId } from '../weights/catalog.ts';

export type BackendPreference = 'auto' | 'webgpu' | 'wasm';
/** fp32 (reference), fp16 (WebGPU with shader-f16), q8 (int8 Linear weights, WASM). */
export type DtypePreference = 'fp32' | 'fp16' | 'q8';
export type RunBackend = 'webgpu' | 'wasm';
export type Resolution = 224 | 512;

/** Where the weights come from: an HF-style endpoint (`<endpoint>/<repo>/resolve/main/`) or a plain folder URL. */
export interface ModelServer {
  kind: 'hub' | 'folder';
  url: string;
}

/**
 * catalog: a named model through the weights cache; files: a checkpoint (+ optional config.json) the user opened;
 * url: a checkpoint at a URL, fetched by the worker (not cached), with an optional config.json URL beside it.
 */
export type ModelSourceSpec =
  | { kind: 'catalog'; model: ModelId; server: ModelServer }
  | { kind: 'files'; files: File[] }
  | { kind: 'url'; url: string; configUrl: string | null };

export interface WebGpuCapability {
  available: boolean;
  /** Why WebGPU is not used by 'auto' (no navigator.gpu, no adapter, a software adapter); null when it is. */
  reason: string | null;
  /** An adapter exists (it may still be a software fallback). */
  hasAdapter: boolean;
  isFallbackAdapter: boolean;
  shaderF16: boolean;
  /** "vendor architecture" of the adapter, e.g. "google swiftshader". */
  adapterName: string | null;
}

export interface Capabilities {
  webgpu: WebGpuCapability;
  crossOriginIsolated: boolean;
  /** WASM threads ORT will use (1 unless cross-origin isolated). */
  wasmThreads: number;
  hardwareConcurrency: number;
}

/**
 * A cancel flag the page sets with `Atomics.store(flag, 0, 1)` (a SharedArrayBuffer, so the worker sees it even
 * while it is busy in a synchronous WASM pass and cannot read messages). Absent when not cross-origin isolated;
 * the `cancel` message is sent in any case.
 */
export type CancelFlag = Int32Array;

export interface LoadModelRequest {
  type: 'load-model';
  requestId: number;
  cancelFlag?: CancelFlag;
  source: ModelSourceSpec;
  backend: BackendPreference;
  dtype: DtypePreference;
  /** WASM threads; only the first load of a worker sets them (ORT fixes them per worker). Default: backend-select.ts. */
  wasmThreads?: number;
  /** Why the page asked for these threads and this precision (shown with the loaded model): echoed in `why`. */
  why?: ChoiceReasons;
}

export interface ChoiceReasons {
  /** e.g. "measured: 1 → 180 ms, 2 → 95 ms", "set in Settings", "rule: calibration still running". */
  threads?: string;
  /** e.g. "fp32 (reference) by default: ...", "set in Settings". */
  dtype?: string;
}

/**
 * The WASM threads for this worker's ORT, with the reason, when they are known only after a load was sent (the
 * calibration ended while the model downloads). Applied only while ORT has not started; no answer.
 */
export interface WasmThreadsRequest {
  type: 'wasm-threads';
  requestId: number;
  threads: number;
  why: string;
}

export interface InspectImageRequest {
  type: 'inspect-image';
  requestId: number;
  file: File;
  /** Long side of the preview bitmap sent back (thumbnail). */
  previewSize: number;
}

export interface RunRequest {
  type: 'run';
  requestId: number;
  cancelFlag?: CancelFlag;
  images: [ImagePayload, ImagePayload];
  resolution: Resolution;
  /**
   * With an int8 (q8) model loaded: also run the pair on the fp32 weights of the same model (loaded for this, then
   * the q8 model again) and return the differences in `fp32Comparison`.
   */
  compareWithFp32?: boolean;
}

/**
 * The decoder's cross-attention of one finished pair, from the encoder outputs the worker kept from that run (only
 * the probe graph runs; the pose is not recomputed). Answered by `cross-attention` or an `error` (code
 * 'stale-result' once a newer pair ran or the model changed: run the pair again).
 */
export interface CrossAttentionRequest {
  type: 'cross-attention';
  requestId: number;
  /** PairResultData.runId of the pair. */
  runId: number;
  /** Decoder block numbers (0-based). */
  blocks: number[];
}

export interface LocalizeRequest {
  type: 'localize';
  requestId: number;
  cancelFlag?: CancelFlag;
  /** One display name per frame, in sequence order (frame i is asked for as position i). */
  frameNames: string[];
  /** Keyframes A and B as positions in frameNames (distinct). */
  keyframes: [number, number];
  /** Distance A-B in metres; absent: unit baseline. */
  baseline?: number;
  /** Add the previously localized query as a third database view (the reference demo's seq mode). */
  sequential: boolean;
  resolution: Resolution;
}

/** Visual localization of query photos against a posed database (web/map, worker side visloc-job.ts). */
export interface VislocRequest {
  type: 'visloc';
  requestId: number;
  cancelFlag?: CancelFlag;
  /** The database images with their known camToWorld (OpenCV axes, the database's world). */
  database: { name: string; file: File; camToWorld: Mat4Rows }[];
  /**
   * Identifies the database's content (names, sizes, modification times): the worker keeps the encoded tokens
   * of the last database per key, model and resolution, so a second run (or one after a cancel) re-encodes nothing.
   */
  databaseKey: string;
  /** The database's name (its folder): with the model identity, resolution, dtype and backend it names the entry of the persistent token cache. */
  databaseName: string;
  queries: { name: string; file: File }[];
  /** Built-in retrieval (top K by the token-mean descriptor) or every database image. */
  retrieval: { kind: 'tokens'; top: number } | { kind: 'all' };
  robust: boolean;
  resolution: Resolution;
}

export type LocalizedQueryData = LocalizedQuery;

export interface VislocSummary {
  queries: number;
  databaseImages: number;
  /** Database images encoded by this run (0 when every token came from the worker's memory or the token cache). */
  databaseEncoded: number;
  databaseEncodeMs: number;
  /** The persistent token cache of this run (null when the worker has none). */
  tokenCache: VislocTokenCacheSummary | null;
  resolution: Resolution;
  backend: RunBackend;
  dtype: DtypePreference;
  model: string;
  elapsedMs: number;
}

export interface VislocTokenCacheSummary {
  /** 'opfs', or 'memory' when nothing is persisted (OPFS unavailable, or a write failed). */
  location: string;
  /** Database images whose tokens were read from the token cache. */
  fromCache: number;
  /** Records written by this run. */
  stored: number;
  /** Bytes of this database's entry in the token cache after the run. */
  bytes: number;
  /** Why tokens are (now) kept in memory only; null when all is well. */
  warning: string | null;
}

/** One entry of the persistent token cache: one database under one model, resolution, dtype and backend. */
export interface TokenCacheEntryInfo {
  id: string;
  database: string;
  model: string;
  resolution: number;
  dtype: string;
  backend: string;
  images: number;
  bytes: number;
  updatedAt: string | null;
}

/**
 * One image handed to the worker: an encoded image file (decoded there) or decoded pixels as an ImageBitmap (a video
 * frame at display size, an <img>, ImageData); `name` labels a bitmap in messages.
 */
export type ImagePayload = { kind: 'file'; file: File } | { kind: 'bitmap'; image: ImageBitmap; name?: string };

/** One frame of a localize run. */
export type LocalizeFramePayload = ImagePayload;

/** The page's answer to `frame-request` (requestId = the localize request's). */
export interface FrameDataMessage {
  type: 'frame-data';
  requestId: number;
  position: number;
  /** An ImageBitmap is transferred (the worker closes it). */
  frame: LocalizeFramePayload;
}

export interface FrameErrorMessage {
  type: 'frame-error';
  requestId: number;
  position: number;
  /** A user-facing sentence (e.g. the video decoder failed on this frame). */
  message: string;
}

export type WorkerRequest =
  | LoadModelRequest
  | InspectImageRequest
  | RunRequest
  | CrossAttentionRequest
  | LocalizeRequest
  | VislocRequest
  | FrameDataMessage
  | FrameErrorMessage
  | { type: 'cancel'; requestId: number }
  | WasmThreadsRequest
  | { type: 'cache-info'; requestId: number }
  | { type: 'cache-remove'; requestId: number; model: string }
  | { type: 'token-cache-info'; requestId: number }
  /** Deletes one token cache entry, or all of them without `id`; answered by `token-caches`. */
  | { type: 'token-cache-clear'; requestId: number; id?: string };

export type ProgressStage =
  | 'download'
  /** The one-time conversion of a cached model to its half-size fp16 copy (`download` holds its byte progress). */
  | 'convert-fp16'
  /** The same for the int8 (q8) copy. */
  | 'convert-q8'
  | 'read-checkpoint'
  | 'sessions'
  | 'decode-images'
  | 'preprocess'
  | 'encode-1'
  | 'encode-2'
  | 'decode'
  | 'localize'
  | 'visloc';

/** Byte progress of a `download` stage, or of a `convert-fp16` / `convert-q8` stage (bytes of the fp32 file read so far). */
export type DownloadInfo = ByteProgress;

export interface WorkerProgressEvent {
  type: 'progress';
  requestId: number;
  stage: ProgressStage;
  /** Human-readable line for the status area. */
  message: string;
  download?: DownloadInfo;
}

export interface LoadedModelInfo {
  /** "Reloc3r-224", or the local file name. */
  label: string;
  source: 'catalog' | 'files';
  model: ModelId | null;
  backend: RunBackend;
  dtype: DtypePreference;
  /** Why the backend/dtype differ from what was asked for ('auto' counts as asking for WebGPU), or null. */
  fallbackReason: string | null;
  /** The WASM threads the worker asked ORT for. */
  wasmThreads: number;
  /**
   * What ORT itself reported after creating the sessions (ort.env.wasm.numThreads; it falls back to 1 without
   * SharedArrayBuffer), or null if it said nothing. This is what ran.
   */
  ortWasmThreads?: number | null;
  /** SharedArrayBuffer exists in the worker (cross-origin isolated), which ORT's threads need. */
  sharedArrayBuffer?: boolean;
  /** The page's reasons from the load request. */
  why?: ChoiceReasons;
  /** Nothing was downloaded (catalog models only). */
  fromCache: boolean;
  /** Where the files came from (catalog) or the file names (local). */
  origin: string;
  weightsFormat: 'safetensors' | 'pth';
  weightsBytes: number;
  configFrom: 'config.json' | 'defaults';
  /** The training resolution when known (catalog), else null. */
  imageSize: 224 | 512 | null;
  /** Remarks for the user (legacy .pth used, default architecture assumed, ...). */
  notices: string[];
  sessionMs: number;
  /** How the sessions read the weights: OPFS access handles (the cache's files) or FileReaderSync over a Blob. */
  weightsRead?: SyncReadPath;
  /** Bytes downloaded by this load (0 on a cache hit). */
  downloadedBytes: number;
  /** Cache id of the half-size fp16 copy whose weights are loaded (fp16 catalog loads), when one is used. */
  fp16Copy?: string;
  /** Cache id of the int8 copy whose weights are loaded (q8 catalog loads), when one is used. */
  q8Copy?: string;
}

export interface PairTimings {
  decodeImages: number;
  preprocess: number;
  encode1: number;
  encode2: number;
  decode: number;
  total: number;
}

/** q8 vs fp32 on the same pair: angles between the two estimates of each head's transform, degrees. */
export interface Fp32Comparison {
  T_1from2: { rotationDeg: number; translationDeg: number };
  T_2from1: { rotationDeg: number; translationDeg: number };
  /** Network time of the pair (encoders + decoder) in each precision. */
  q8NetworkMs: number;
  fp32NetworkMs: number;
}

/** One pair's network output as plain data (what the numbers panel and the export read). */
export interface PairResultData {
  /** The run request's id: names this result in a `cross-attention` request. */
  runId: number;
  T_1from2: Mat4Rows;
  T_2from1: Mat4Rows;
  /** The raw head outputs (9D rotation row-major, translation) the transforms came from, for Explain. */
  heads: { view1: RawHeadData; view2: RawHeadData };
  /** [H, W] of each network input. */
  inputShape1: [number, number];
  inputShape2: [number, number];
  resolution: Resolution;
  backend: RunBackend;
  dtype: DtypePreference;
  model: string;
  images: [RunImageInfo, RunImageInfo];
  timingsMs: PairTimings;
  /** Present when the run was asked to compare an int8 (q8) model with its fp32 weights. */
  fp32Comparison?: Fp32Comparison;
  /** What the cross-attention probe needs: decoder depth and heads, patch size, the default block. */
  decoder: { blocks: number; heads: number; patchSize: number; defaultProbeBlock: number };
}

/**
 * Cross-attention probabilities of the asked blocks (after softmax): q1 is [blocks, heads, N1, N2] (view-1 patches
 * over view-2 patches), q2 [blocks, heads, N2, N1]; patches in row-major order of each view's token grid.
 */
export interface CrossAttentionData {
  runId: number;
  blocks: number[];
  heads: number;
  grid1: { rows: number; cols: number };
  grid2: { rows: number; cols: number };
  q1: Float32Array;
  q2: Float32Array;
}

export interface RawHeadData {
  rot9: number[];
  t: number[];
}

export interface RunImageInfo {
  name: string;
  width: number;
  height: number;
}

/** A localized frame is plain data already: camToWorld (OpenCV axes, world = keyframe A), flags, raw heads, timings. */
export type { FrameLocalization };

export interface LocalizeProgressData {
  /** Frames with a result so far (keyframes included). */
  done: number;
  total: number;
  elapsedMs: number;
  /** Mean query time so far times the queries left; null before the first query. */
  etaMs: number | null;
}

export interface LocalizeSummary {
  frames: number;
  keyframes: [number, number];
  sequential: boolean;
  /** Metres, or null for the unit baseline. */
  baseline: number | null;
  resolution: Resolution;
  backend: RunBackend;
  dtype: DtypePreference;
  model: string;
  /** [H, W] of the network input of each frame, in sequence order. */
  inputShapes: Array<[number, number]>;
  /** From the job's start to the last frame. */
  elapsedMs: number;
}

export type ErrorCode =
  /** The image input errors, as src/image/image-errors.ts defines them (one list for both platforms). */
  | ImageErrorCode
  | 'no-model'
  | 'model-load'
  | 'frame-input'
  | 'localize-input'
  | 'download'
  | 'inference'
  | 'stale-result'
  | 'cache'
  | 'internal';

export interface WorkerErrorEvent {
  type: 'error';
  /** null for errors not tied to a request (an uncaught exception in the worker). */
  requestId: number | null;
  code: ErrorCode;
  message: string;
  /** Which image of a run the error is about (0 or 1), when it is about one. */
  imageIndex?: 0 | 1;
  /** Which frame of a localize run the error is about (its position), when it is about one. */
  framePosition?: number;
}

export interface CacheEntryInfo {
  model: string;
  bytes: number;
  complete: boolean;
}

export type WorkerEvent =
  | { type: 'ready'; capabilities: Capabilities }
  | { type: 'queued'; requestId: number; position: number }
  | WorkerProgressEvent
  | { type: 'model-loaded'; requestId: number; info: LoadedModelInfo }
  /** The worker no longer holds a model (a failed or cancelled load released the previous one). */
  | { type: 'model-unloaded'; requestId: number }
  | {
      type: 'image-info';
      requestId: number;
      name: string;
      width: number;
      height: number;
      format: string;
      preview: ImageBitmap;
    }
  | { type: 'result'; requestId: number; result: PairResultData; previews: [ImageBitmap, ImageBitmap] }
  /** q1 and q2 are transferred. */
  | { type: 'cross-attention'; requestId: number; maps: CrossAttentionData }
  /** A localize run needs frame `position`: answer with `frame-data` or `frame-error`. */
  | { type: 'frame-request'; requestId: number; position: number }
  | { type: 'localized-frame'; requestId: number; frame: FrameLocalization; progress: LocalizeProgressData }
  | { type: 'localize-done'; requestId: number; summary: LocalizeSummary }
  | { type: 'visloc-query'; requestId: number; result: LocalizedQueryData; done: number; total: number }
  | { type: 'visloc-done'; requestId: number; summary: VislocSummary }
  | { type: 'cancelled'; requestId: number; wasRunning: boolean }
  | {
      type: 'cache';
      requestId: number;
      kind: string;
      entries: CacheEntryInfo[];
      usage: number | null;
      quota: number | null;
    }
  | {
      type: 'token-caches';
      requestId: number;
      /** 'opfs', or 'memory' when the token cache cannot persist here (`reason` says why). */
      location: string;
      reason: string | null;
      entries: TokenCacheEntryInfo[];
    }
  | WorkerErrorEvent;

export type WorkerEventType = WorkerEvent['type'];
