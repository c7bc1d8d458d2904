/**
 * Turns a model choice into what Reloc3rModel.create needs, without ever holding the weights in one big
 * ArrayBuffer: the architecture (config.json or the official defaults), the tensor index (read with small range
 * reads) and the weights file as a Blob (disk-backed: the cache's OPFS file or the File the user opened), from
 * which each session reads only its own byte ranges (`weightsSource`).
 * - catalog: ensureModel (cache hit = no request; else resumable download with progress) + the cache's blob URL;
 *   with fp16 weights, the cache's half-size `<model>-fp16` copy instead, converted once from the cached fp32 file
 *   (downloaded first if needed) when it is missing, so ORT never holds fp32 weights plus their fp16 casts;
 * - files: a local model.safetensors or legacy .pth the user opened, with an optional config.json beside it; it is
 *   used in its own dtype (with fp16 compute an fp32 file is cast at load, which a notice says);
 * - url: a checkpoint at a URL (and its optional config.json), fetched into Blobs (not cached), then as files.
 * Worker-safe (no DOM).
 */
import type { Fp16Progress } from '../checkpoint/convert-fp16.ts';
import type { Q8Progress } from '../checkpoint/convert-q8.ts';
import { DEFAULT_RELOC3R_CONFIG, parseReloc3rConfig, type Reloc3rConfig } from '../model/config.ts';
import type { WeightsCache } from '../weights/cache.ts';
import { MODEL_CATALOG, modelBaseUrl, type ModelId, type ModelSource } from '../weights/catalog.ts';
import { ensureModel, loadCachedEntry, type CachedEntry, type ModelProgress } from '../weights/ensure-model.ts';
import { WeightsError } from '../weights/errors.ts';
import { cacheFp16Copy, cacheQ8Copy, copyId, type CopyKind, isCopyOfCurrentSource } from '../weights/fp16-cache.ts';
import { blobSource, type ByteSource } from '../checkpoint/byte-source.ts';
import {
  openSyncAccessSource,
  type OpenedWeightsSource,
  type SyncAccessFileLike,
} from '../checkpoint/sync-access-source.ts';
import { readWeightIndex } from '../checkpoint/read-weight-index.ts';
import type { WeightIndex } from '../checkpoint/weight-index.ts';

/** Progress of a one-time fp16 or q8 conversion. */
export type ConvertProgress = Fp16Progress | Q8Progress;
import type { DownloadInfo, ModelServer, ModelSourceSpec } from './protocol.ts';
import { errorMessage } from '../common/error-message.ts';

/** Which weights a load asks for: the checkpoint as it is, or (catalog models) the cache's fp16 or int8 copy. */
export type WeightsChoice = 'fp32' | 'fp16' | 'q8';

export interface ResolvedCheckpoint {
  label: string;
  source: 'catalog' | 'files';
  model: ModelId | null;
  config: Reloc3rConfig;
  configFrom: 'config.json' | 'defaults';
  index: WeightIndex;
  /** The weights file; Reloc3rModel reads each session's ranges from it (weightsSource). */
  weights: Blob;
  /** The OPFS files holding `weights` in order (the cache's chunks), for synchronous access handles; or null. */
  weightsHandles: FileSystemFileHandle[] | null;
  weightsBytes: number;
  fromCache: boolean;
  origin: string;
  imageSize: 224 | 512 | null;
  notices: string[];
  downloadedBytes: number;
  /** The cache's fp16 copy that holds the weights (`converted`: made by this load), or null. */
  fp16Copy: { model: string; converted: boolean } | null;
  /** The cache's derived copy (fp16 or q8) that holds the weights, or null. */
  copy: { model: string; kind: CopyKind; converted: boolean } | null;
}

export class ModelSourceError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'ModelSourceError';
  }
}

export function modelSourceOf(server: ModelServer): ModelSource {
  const url = server.url.trim();
  if (!url) return {};
  return server.kind === 'folder' ? { baseUrl: url } : { endpoint: url };
}

function configFromJson(json: unknown): { config: Reloc3rConfig; configFrom: 'config.json' | 'defaults' } {
  return json === null || json === undefined
    ? { config: { ...DEFAULT_RELOC3R_CONFIG }, configFrom: 'defaults' }
    : { config: parseReloc3rConfig(json), configFrom: 'config.json' };
}

export interface CatalogOptions {
  signal?: AbortSignal;
  onProgress?: (p: ModelProgress) => void;
  /**
   * 'fp16' / 'q8': the cache's `<model>-fp16` / `<model>-q8` copy, converted once when missing or made from
   * another source file; default 'fp32' (the file as downloaded).
   */
  weights?: WeightsChoice;
  /** Progress of that one-time conversion. */
  onConvertProgress?: (p: ConvertProgress) => void;
}

/** What the catalog path needs of the weights cache (the app's BrowserWeightsCache; tests may pass another). */
export interface CatalogCache extends WeightsCache {
  /** The cached weights file of `model` (disk-backed where the cache allows). */
  weightsBlob(model: string): Promise<Blob>;
  /** The OPFS files that hold weightsBlob's bytes, in order, or null (not OPFS). */
  weightsFileHandles?(model: string): Promise<FileSystemFileHandle[] | null>;
}

/** A Blob read by byte ranges (synchronously too in a worker, through FileReaderSync). */
export function weightsSource(weights: Blob): ByteSource {
  return blobSource(weights);
}

/**
 * What the app's worker and the bench page give Reloc3rModel.create as `weights`: the file read by byte ranges.
 * In the worker it also reads synchronously, so onnxruntime-web reads each tensor itself as it creates a session
 * (OnDemandBytes) and no session's weights are ever staged whole in JS memory: with the OPFS files behind the Blob
 * (`handles`) through access handles into one scratch buffer sized for the largest tensor, else FileReaderSync.
 * The caller closes it once the sessions exist (and on errors): the handles lock the files; later reads (the
 * probe session) then go through FileReaderSync.
 */
export async function openWeightsSource(
  weights: Blob,
  handles: readonly SyncAccessFileLike[] | null,
  index: WeightIndex,
): Promise<OpenedWeightsSource> {
  const largest = Math.max(0, ...[...index.tensors.values()].map((t) => t.byteLength));
  return openSyncAccessSource(weights, handles, largest);
}

/**
 * Sessions the encoder is split into. WASM with float weights: 2. With each session's weights staged in JS, one
 * fp32 encoder session held its 1.2 GB twice (split: 0.4 GB less, run 5); read on demand, one session still
 * peaked 0.6 GB higher than two (3104 vs 2497 MiB, results/footprint-2026-12-16.md run 6), with no slower pair.
 * int8 (q8) weights: one session (split, the peak did not drop). WebGPU: not measured, one session. Never more
 * parts than the encoder has blocks.
 */
export function encoderPartsFor(backend: 'wasm' | 'webgpu', index: WeightIndex, encDepth: number): number {
  const int8 = [...index.tensors.values()].some((t) => t.dtype === 'I8');
  return Math.min(backend === 'wasm' && !int8 ? 2 : 1, encDepth);
}

/** The onnxruntime-web build a backend's sessions run on: 'cpu' = onnxruntime-web/wasm, 'default' = with JSEP. */
export type OrtBuild = 'cpu' | 'default';

/**
 * WASM sessions run on the CPU-only build: in Chromium its plain WASM creates the full-size fp32 sessions 20-25 %
 * faster than the default build's JSEP WASM (more under load), pairs as fast, outputs bit-identical
 * (results/session-start-2026-12-16.md); WebGPU needs JSEP.
 */
export function ortBuildFor(backend: 'wasm' | 'webgpu'): OrtBuild {
  return backend === 'wasm' ? 'cpu' : 'default';
}

interface CatalogEntry {
  /** Cache id of the entry whose weights are loaded. */
  id: string;
  entry: CachedEntry;
  fromCache: boolean;
  downloadedBytes: number;
  notices: string[];
  fp16Copy: ResolvedCheckpoint['fp16Copy'];
  copy: ResolvedCheckpoint['copy'];
}

async function ensureCatalogEntry(
  model: ModelId,
  source: ModelSource,
  cache: CatalogCache,
  options: CatalogOptions,
): Promise<CatalogEntry> {
  const ensure = async () => {
    const ensured = await ensureModel(model, cache, {
      source,
      signal: options.signal,
      onProgress: options.onProgress,
      progressIntervalMs: 150,
    });
    return { ensured, downloadedBytes: ensured.downloads.reduce((s, d) => s + d.size, 0) };
  };
  const kind = options.weights ?? 'fp32';
  if (kind === 'fp32') {
    const { ensured, downloadedBytes } = await ensure();
    return {
      id: model,
      entry: ensured,
      fromCache: ensured.fromCache,
      downloadedBytes,
      notices: ensured.notice ? [ensured.notice] : [],
      fp16Copy: null,
      copy: null,
    };
  }
  const id = copyId(model, kind);
  const sourceManifest = await cache.readManifest(model);
  const usable = async (): Promise<CachedEntry | null> => {
    const hit = await loadCachedEntry(id, cache);
    // Without its source in the cache a complete copy is all there is; with it, the copy must be of those bytes.
    if (!hit) return null;
    const source = await cache.readManifest(model);
    return !source || isCopyOfCurrentSource(hit.manifest, source) ? hit : null;
  };
  const hit = sourceManifest ? await usable() : await loadCachedEntry(id, cache);
  const copyOf = (converted: boolean) => ({ model: id, kind, converted });
  if (hit)
    return {
      id,
      entry: hit,
      fromCache: true,
      downloadedBytes: 0,
      notices: [],
      fp16Copy: kind === 'fp16' ? { model: id, converted: false } : null,
      copy: copyOf(false),
    };
  const stale = (await cache.readManifest(id)) !== null;
  const { ensured, downloadedBytes } = await ensure();
  const make = async (): Promise<{ entry: CachedEntry; converted: boolean }> => {
    const again = await usable(); // another tab may have made it meanwhile
    if (again) return { entry: again, converted: false };
    const copyOptions = { targetModel: id, signal: options.signal };
    if (kind === 'fp16') await cacheFp16Copy(cache, model, { ...copyOptions, onProgress: options.onConvertProgress });
    else await cacheQ8Copy(cache, model, { ...copyOptions, onProgress: options.onConvertProgress });
    const made = await loadCachedEntry(id, cache);
    if (!made)
      throw new WeightsError(
        'storage',
        `the ${kind} copy ${id} could not be read back from the cache after the conversion`,
      );
    return { entry: made, converted: true };
  };
  const { entry, converted } = cache.withLock ? await cache.withLock(id, make, options.signal) : await make();
  const notices = ensured.notice ? [ensured.notice] : [];
  if (converted) {
    const mb = (entry.manifest.files.find((f) => f.name === entry.manifest.weightsFile)?.size ?? 0) / 1e6;
    const what = kind === 'fp16' ? 'a half-size fp16 copy' : 'an int8 (q8) copy';
    notices.push(
      `${model} was converted once to ${what} (${id}, ${mb.toFixed(0)} MB) in the weights cache; ${kind} loads use it from now on` +
        (stale ? ` (the previous copy was made from a different ${model} file and was replaced)` : ''),
    );
  }
  return {
    id,
    entry,
    fromCache: ensured.fromCache,
    downloadedBytes,
    notices,
    fp16Copy: kind === 'fp16' ? { model: id, converted } : null,
    copy: copyOf(converted),
  };
}

export async function resolveCatalogModel(
  model: ModelId,
  server: ModelServer,
  cache: CatalogCache,
  options: CatalogOptions = {},
): Promise<ResolvedCheckpoint> {
  const source = modelSourceOf(server);
  const got = await ensureCatalogEntry(model, source, cache, options);
  const { config, configFrom } = configFromJson(got.entry.config);
  const weights = await cache.weightsBlob(got.id);
  const weightsHandles = (await cache.weightsFileHandles?.(got.id)) ?? null;
  const notices = [...got.notices];
  if (configFrom === 'defaults')
    notices.push('the repo has no config.json: the official Reloc3r architecture is assumed');
  return {
    label: model,
    source: 'catalog',
    model,
    config,
    configFrom,
    index: got.entry.index,
    weights,
    weightsHandles,
    weightsBytes: weights.size,
    fromCache: got.fromCache,
    origin: got.entry.manifest.source || modelBaseUrl(model, source),
    imageSize: MODEL_CATALOG[model].imageSize,
    notices,
    downloadedBytes: got.downloadedBytes,
    fp16Copy: got.fp16Copy,
    copy: got.copy,
  };
}

/** An fp16 conversion's progress as the byte progress the model card shows (mean rate since the start). */
export function fp16ProgressInfo(p: ConvertProgress, elapsedMs: number): DownloadInfo {
  const rate = elapsedMs > 0 ? (p.bytesRead * 1000) / elapsedMs : 0;
  const left = Math.max(0, p.totalBytes - p.bytesRead);
  return {
    file: 'model.safetensors',
    loaded: p.bytesRead,
    total: p.totalBytes,
    percent: p.totalBytes > 0 ? Math.min(100, (100 * p.bytesRead) / p.totalBytes) : null,
    bytesPerSecond: rate,
    etaSeconds: p.tensor === null ? 0 : rate > 0 ? left / rate : null,
    resumedFrom: 0,
    attempt: 1,
    done: p.tensor === null,
  };
}

/**
 * The notice for fp16 compute on a local file whose float weights are not all F16 (they are cast when the
 * sessions are created), or null.
 */
export function localFp16Notice(fileName: string, index: WeightIndex): string | null {
  const floats = [
    ...new Set(
      [...index.tensors.values()].map((t) => t.dtype).filter((d) => d === 'F32' || d === 'BF16' || d === 'F16'),
    ),
  ].sort();
  if (floats.every((d) => d === 'F16')) return null;
  return (
    `fp16 uses a local file's own weights: ${fileName} holds ${floats.join(' + ')} tensors, cast to fp16 when the sessions ` +
    'are created (more memory than an fp16 file); for half the size open an fp16 file (reloc3r convert-fp16 IN OUT) ' +
    'or load Reloc3r-224/512, whose fp16 copy is made once in the weights cache'
  );
}

const WEIGHT_EXTENSIONS = ['.safetensors', '.pth', '.pt', '.bin', '.ckpt'];

/** Picks the checkpoint and the optional config.json out of what the user opened. */
export function pickCheckpointFiles(files: readonly File[]): { weights: File; config: File | null } {
  if (files.length === 0) throw new ModelSourceError('no file was opened');
  const lower = (f: File) => f.name.toLowerCase();
  const configs = files.filter((f) => lower(f).endsWith('.json'));
  const weights = files.filter((f) => !lower(f).endsWith('.json'));
  if (weights.length === 0) {
    throw new ModelSourceError(
      'only a config.json was opened: open the checkpoint (model.safetensors or a .pth) together with it',
    );
  }
  if (weights.length > 1) {
    const known = weights.filter((f) => WEIGHT_EXTENSIONS.some((e) => lower(f).endsWith(e)));
    if (known.length !== 1) {
      throw new ModelSourceError(
        `open one checkpoint file (plus an optional config.json), not ${weights.length}: ${weights.map((f) => f.name).join(', ')}`,
      );
    }
    return { weights: known[0], config: configs[0] ?? null };
  }
  if (configs.length > 1) throw new ModelSourceError('open at most one config.json');
  return { weights: weights[0], config: configs[0] ?? null };
}

async function readConfigFile(file: File): Promise<unknown> {
  try {
    return JSON.parse(await file.text()) as unknown;
  } catch (e) {
    throw new ModelSourceError(`${file.name} is not valid JSON (${errorMessage(e)})`);
  }
}

export async function resolveLocalFiles(
  files: readonly File[],
  options: { weights?: WeightsChoice } = {},
): Promise<ResolvedCheckpoint> {
  const picked = pickCheckpointFiles(files);
  const file = picked.weights;
  let index: WeightIndex;
  try {
    index = await readWeightIndex(blobSource(file), file.name);
  } catch (e) {
    throw new ModelSourceError(errorMessage(e));
  }
  const { config, configFrom } = configFromJson(picked.config ? await readConfigFile(picked.config) : null);
  const notices = [...index.notes];
  if (configFrom === 'defaults')
    notices.push('no config.json was opened: the official Reloc3r architecture is assumed');
  const fp16Notice = options.weights === 'fp16' ? localFp16Notice(file.name, index) : null;
  if (fp16Notice) notices.push(fp16Notice);
  if (options.weights === 'q8' && !index.tensors.has('enc_blocks.0.mlp.fc1.weight_scale'))
    notices.push(
      `int8 uses a local file's own weights: ${file.name} is not an int8 (q8) file, so it runs in its own precision; ` +
        'Reloc3r-224/512 get an int8 copy made once in the weights cache',
    );
  return {
    label: file.name,
    source: 'files',
    model: null,
    config,
    configFrom,
    index,
    weights: file,
    weightsHandles: null,
    weightsBytes: file.size,
    fromCache: false,
    origin: [file.name, picked.config?.name].filter(Boolean).join(' + '),
    imageSize: null,
    notices,
    downloadedBytes: 0,
    fp16Copy: null,
    copy: null,
  };
}

export interface LoadSourceOptions extends Omit<CatalogOptions, 'weights'> {
  /** Opened only for catalog models. */
  cache: () => Promise<CatalogCache>;
}

/**
 * What a `load-model` request resolves to, for the dtype chosen by chooseBackend: 'fp16' loads a catalog model's
 * fp16 copy (made once), and a local file as it is (with a notice when its weights are not F16).
 */
export async function resolveForLoad(
  source: ModelSourceSpec,
  dtype: WeightsChoice,
  options: LoadSourceOptions,
): Promise<ResolvedCheckpoint> {
  const { cache, ...catalog } = options;
  if (source.kind === 'catalog')
    return resolveCatalogModel(source.model, source.server, await cache(), { ...catalog, weights: dtype });
  if (source.kind === 'url') {
    const files = await fetchCheckpointFiles(source.url, source.configUrl, catalog.signal);
    return { ...(await resolveLocalFiles(files, { weights: dtype })), label: source.url, origin: source.url };
  }
  return resolveLocalFiles(source.files, { weights: dtype });
}

function fileNameOf(url: string, fallback: string): string {
  const last = decodeURIComponent(new URL(url, self.location.href).pathname.split('/').pop() ?? '');
  return last || fallback;
}

/** The checkpoint at `url` and, when `configUrl` answers 200, its config.json, as Files (a 404 config = none). */
export async function fetchCheckpointFiles(
  url: string,
  configUrl: string | null,
  signal?: AbortSignal,
): Promise<File[]> {
  const get = async (u: string): Promise<Response> => {
    try {
      return await fetch(u, { signal });
    } catch (e) {
      if (signal?.aborted) throw e;
      throw new WeightsError('network', `could not fetch ${u}: ${errorMessage(e)}`);
    }
  };
  const weights = await get(url);
  if (!weights.ok)
    throw new WeightsError(
      weights.status === 404 || weights.status === 410 ? 'not-found' : 'http',
      `${url} answered HTTP ${weights.status}`,
      url,
      weights.status,
    );
  const files = [new File([await weights.blob()], fileNameOf(url, 'model.safetensors'))];
  if (configUrl) {
    const config = await get(configUrl);
    if (config.ok) files.push(new File([await config.blob()], 'config.json'));
    else if (config.status !== 404)
      throw new WeightsError('http', `${configUrl} answered HTTP ${config.status}`, configUrl, config.status);
  }
  return files;
}
