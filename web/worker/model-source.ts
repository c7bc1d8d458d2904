/**
 * Turns a model choice into what Reloc3rModel.create needs, without ever holding the weights in one big
 * ArrayBuffer: the architecture (config.json or the official defaults), the tensor index (read with small range
 * reads) and a `blob:` URL of the weights file that ORT fetches itself.
 * - catalog: ensureModel (cache hit = no request; else resumable download with progress) + the cache's blob URL;
 * - files: a local model.safetensors or legacy .pth the user opened, with an optional config.json beside it.
 * Worker-safe (no DOM).
 */
import { DEFAULT_RELOC3R_CONFIG, parseReloc3rConfig, type Reloc3rConfig } from '../../src/model/config.ts';
import type { BrowserWeightsCache } from '../../src/model/weights/cache-browser.ts';
import { MODEL_CATALOG, modelBaseUrl, type ModelId, type ModelSource } from '../../src/model/weights/catalog.ts';
import { ensureModel, type ModelProgress } from '../../src/model/weights/ensure-model.ts';
import { readWeightIndex, type WeightIndex } from '../../src/model/weights/tensor-index.ts';
import type { ModelServer } from './protocol.ts';

export interface ResolvedCheckpoint {
  label: string;
  source: 'catalog' | 'files';
  model: ModelId | null;
  config: Reloc3rConfig;
  configFrom: 'config.json' | 'defaults';
  index: WeightIndex;
  /** A URL ORT can fetch (blob:); call revoke() once the sessions exist. */
  weightsUrl: string;
  revoke(): void;
  weightsBytes: number;
  fromCache: boolean;
  origin: string;
  imageSize: 224 | 512 | null;
  notices: string[];
  downloadedBytes: number;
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
}

export async function resolveCatalogModel(
  model: ModelId,
  server: ModelServer,
  cache: BrowserWeightsCache,
  options: CatalogOptions = {},
): Promise<ResolvedCheckpoint> {
  const source = modelSourceOf(server);
  const ensured = await ensureModel(model, cache, { source, signal: options.signal, onProgress: options.onProgress, progressIntervalMs: 150 });
  const { config, configFrom } = configFromJson(ensured.config);
  const weights = await cache.weightsForOrt(model);
  const notices = ensured.notice ? [ensured.notice] : [];
  if (configFrom === 'defaults') notices.push('the repo has no config.json: the official Reloc3r architecture is assumed');
  return {
    label: model,
    source: 'catalog',
    model,
    config,
    configFrom,
    index: ensured.index,
    weightsUrl: weights.kind === 'url' ? weights.url : URL.createObjectURL(new Blob([weights.data as Uint8Array<ArrayBuffer>])),
    revoke: weights.revoke,
    weightsBytes: weights.size,
    fromCache: ensured.fromCache,
    origin: ensured.manifest.source || modelBaseUrl(model, source),
    imageSize: MODEL_CATALOG[model].imageSize,
    notices,
    downloadedBytes: ensured.downloads.reduce((s, d) => s + d.size, 0),
  };
}

const WEIGHT_EXTENSIONS = ['.safetensors', '.pth', '.pt', '.bin', '.ckpt'];

/** Picks the checkpoint and the optional config.json out of what the user opened. */
export function pickCheckpointFiles(files: readonly File[]): { weights: File; config: File | null } {
  if (files.length === 0) throw new ModelSourceError('no file was opened');
  const lower = (f: File) => f.name.toLowerCase();
  const configs = files.filter((f) => lower(f).endsWith('.json'));
  const weights = files.filter((f) => !lower(f).endsWith('.json'));
  if (weights.length === 0) {
    throw new ModelSourceError('only a config.json was opened: open the checkpoint (model.safetensors or a .pth) together with it');
  }
  if (weights.length > 1) {
    const known = weights.filter((f) => WEIGHT_EXTENSIONS.some((e) => lower(f).endsWith(e)));
    if (known.length !== 1) {
      throw new ModelSourceError(`open one checkpoint file (plus an optional config.json), not ${weights.length}: ${weights.map((f) => f.name).join(', ')}`);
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
    throw new ModelSourceError(`${file.name} is not valid JSON (${e instanceof Error ? e.message : String(e)})`);
  }
}

export async function resolveLocalFiles(files: readonly File[]): Promise<ResolvedCheckpoint> {
  const picked = pickCheckpointFiles(files);
  const file = picked.weights;
  let index: WeightIndex;
  try {
    index = await readWeightIndex(async (offset, length) => new Uint8Array(await file.slice(offset, offset + length).arrayBuffer()), file.size);
  } catch (e) {
    throw new ModelSourceError(
      `${file.name} is not a Reloc3r checkpoint (expected model.safetensors or a torch .pth): ${e instanceof Error ? e.message : String(e)}`,
    );
  }
  const { config, configFrom } = configFromJson(picked.config ? await readConfigFile(picked.config) : null);
  const notices = [...index.notes];
  if (configFrom === 'defaults') notices.push('no config.json was opened: the official Reloc3r architecture is assumed');
  const url = URL.createObjectURL(file);
  return {
    label: file.name,
    source: 'files',
    model: null,
    config,
    configFrom,
    index,
    weightsUrl: url,
    revoke: () => URL.revokeObjectURL(url),
    weightsBytes: file.size,
    fromCache: false,
    origin: [file.name, picked.config?.name].filter(Boolean).join(' + '),
    imageSize: null,
    notices,
    downloadedBytes: 0,
  };
}
