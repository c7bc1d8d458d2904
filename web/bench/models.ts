/**
 * The models the benchmark page can measure, so anyone can run it without downloading 1.7 GB:
 * - random-small: random weights for the small golden architecture (enc 128 x 2 blocks, dec 96 x 2, full-size
 *   pose head), 37 MB, generated in the page in well under a second;
 * - random-full: random weights with the official architecture and key layout (1.7 GB fp32), generated in the
 *   page (a few seconds; the Blob is disk-backed in Chromium). Same operations, hence the same speed, as the real model;
 * - cached: a catalog model (Reloc3r-224 / Reloc3r-512) already in this app's weights cache (never downloaded here);
 * - url: a checkpoint URL given in the page address (`?weights=URL[&config=URL]`; what `npm run bench` uses);
 * - opfs: a checkpoint URL copied once into this origin's OPFS (reused while its size matches), then read as the
 *   app reads its cached file: a File of OPFS (needs a profile with disk quota; `bench footprint` opfs variants).
 */
import { DEFAULT_RELOC3R_CONFIG, parseReloc3rConfig, type Reloc3rConfig } from '../../src/model/config.ts';
import { randomCheckpointChunks, randomCheckpointLayout } from '../../src/bench/random-checkpoint.ts';
import { openBrowserWeightsCache } from '../../src/weights/cache-browser.ts';
import { isModelId, type ModelId } from '../../src/weights/catalog.ts';
import type { BenchModel } from './protocol.ts';

/** The small golden architecture (../shared/golden/reloc3r-small/config.json). */
export const SMALL_CONFIG: Readonly<Reloc3rConfig> = Object.freeze({
  ...DEFAULT_RELOC3R_CONFIG,
  encEmbedDim: 128,
  encDepth: 2,
  encNumHeads: 4,
  decEmbedDim: 96,
  decDepth: 2,
  decNumHeads: 4,
});

/** The weights a bench page run uses: random ones (small or full size), a cached catalog model, or a URL. */
export type BenchModelChoice =
  | { kind: 'random-small' }
  | { kind: 'random-full' }
  | { kind: 'cached'; model: ModelId }
  | { kind: 'url'; url: string; configUrl: string | null; config?: Reloc3rConfig; label?: string }
  | { kind: 'opfs'; url: string; label?: string };

export function randomModelBytes(kind: 'random-small' | 'random-full'): number {
  return randomCheckpointLayout(kind === 'random-small' ? SMALL_CONFIG : DEFAULT_RELOC3R_CONFIG).size;
}

/** Random weights as a Blob, one tensor at a time with a pause between, so the page stays responsive. */
export async function randomWeightsBlob(
  config: Reloc3rConfig,
  onProgress?: (done: number, total: number) => void,
): Promise<Blob> {
  const total = randomCheckpointLayout(config).size;
  const parts: Blob[] = [];
  let done = 0;
  let lastPause = performance.now();
  for (const chunk of randomCheckpointChunks(config)) {
    parts.push(new Blob([chunk as Uint8Array<ArrayBuffer>]));
    done += chunk.byteLength;
    if (performance.now() - lastPause > 50) {
      onProgress?.(done, total);
      await new Promise((r) => setTimeout(r, 0));
      lastPause = performance.now();
    }
  }
  onProgress?.(total, total);
  return new Blob(parts, { type: 'application/octet-stream' });
}

/** Catalog models whose weights are completely in this app's cache. */
export async function cachedModels(): Promise<ModelId[]> {
  try {
    const cache = await openBrowserWeightsCache();
    return (await cache.list()).filter((m) => m.complete && isModelId(m.model)).map((m) => m.model as ModelId);
  } catch {
    return [];
  }
}

async function configFromUrl(url: string | null): Promise<Reloc3rConfig> {
  if (!url) return { ...DEFAULT_RELOC3R_CONFIG };
  const res = await fetch(url);
  if (!res.ok) throw new Error(`config: HTTP ${res.status} for ${url}`);
  return parseReloc3rConfig(await res.json());
}

async function sizeOfUrl(url: string): Promise<number> {
  const res = await fetch(url, { headers: { Range: 'bytes=0-0' } });
  const range = res.headers.get('Content-Range');
  await res.body?.cancel();
  const total = range ? Number(/\/(\d+)$/.exec(range)?.[1]) : Number(res.headers.get('Content-Length'));
  if (!(total > 0)) throw new Error(`weights: ${url} gave no size (Content-Range / Content-Length)`);
  return total;
}

/** The file at `url` as a File of this origin's OPFS (`reloc3r-bench/<name>`), copied there once (streamed). */
async function opfsCopyOf(url: string, onProgress?: (message: string) => void): Promise<File> {
  const size = await sizeOfUrl(url);
  const root = await navigator.storage.getDirectory();
  const dir = await root.getDirectoryHandle('reloc3r-bench', { create: true });
  const name = decodeURIComponent(new URL(url, location.href).pathname.split('/').pop() || 'weights');
  const handle = await dir.getFileHandle(name, { create: true });
  const have = await handle.getFile();
  if (have.size === size) return have;
  const res = await fetch(url);
  if (!res.ok || !res.body) throw new Error(`weights: HTTP ${res.status} for ${url}`);
  const t0 = performance.now();
  onProgress?.(`Copying ${name} (${(size / 1e6).toFixed(0)} MB) into OPFS once`);
  await res.body.pipeTo(await handle.createWritable({ keepExistingData: false }));
  onProgress?.(`Copied into OPFS in ${((performance.now() - t0) / 1000).toFixed(1)} s`);
  const got = await handle.getFile();
  if (got.size !== size) throw new Error(`OPFS copy of ${name}: ${got.size} of ${size} bytes (storage full?)`);
  return got;
}

/** Resolves a choice into what the worker needs. */
export async function prepareModel(
  choice: BenchModelChoice,
  onProgress?: (message: string) => void,
): Promise<BenchModel> {
  switch (choice.kind) {
    case 'random-small':
    case 'random-full': {
      const small = choice.kind === 'random-small';
      const config = { ...(small ? SMALL_CONFIG : DEFAULT_RELOC3R_CONFIG) };
      const t0 = performance.now();
      const blob = await randomWeightsBlob(config, (done, total) =>
        onProgress?.(
          `Generating random weights: ${Math.round((100 * done) / total)} % of ${(total / 1e6).toFixed(0)} MB`,
        ),
      );
      onProgress?.(`Random weights generated in ${((performance.now() - t0) / 1000).toFixed(1)} s`);
      return {
        label: small
          ? 'random weights, small golden architecture (enc 128x2, dec 96x2)'
          : 'random weights, full-size official architecture (ViT-L enc, ViT-B dec)',
        source: choice.kind,
        config,
        weights: { kind: 'blob', blob },
        weightsBytes: blob.size,
      };
    }
    case 'cached': {
      const cache = await openBrowserWeightsCache();
      const manifest = await cache.readManifest(choice.model);
      if (!manifest) throw new Error(`${choice.model} is not in this app's cache`);
      const blob = await cache.getFile(choice.model, manifest.weightsFile);
      if (!blob) throw new Error(`the cached ${manifest.weightsFile} of ${choice.model} is incomplete`);
      const configBytes = manifest.configFile ? await cache.readSmallFile(choice.model, manifest.configFile) : null;
      const config = configBytes
        ? parseReloc3rConfig(JSON.parse(new TextDecoder().decode(configBytes)))
        : { ...DEFAULT_RELOC3R_CONFIG };
      return {
        label: `${choice.model} (real weights, from the cache)`,
        source: `cached:${choice.model}`,
        config,
        weights: { kind: 'blob', blob },
        weightsBytes: blob.size,
      };
    }
    case 'opfs': {
      const file = await opfsCopyOf(choice.url, onProgress);
      return {
        label: choice.label ?? `checkpoint copied into OPFS from ${choice.url}`,
        source: 'opfs',
        config: { ...DEFAULT_RELOC3R_CONFIG },
        weights: { kind: 'blob', blob: file },
        weightsBytes: file.size,
      };
    }
    case 'url': {
      const [config, size] = await Promise.all([
        choice.config ? { ...choice.config } : configFromUrl(choice.configUrl),
        sizeOfUrl(choice.url),
      ]);
      return {
        label: choice.label ?? `checkpoint at ${choice.url}`,
        source: 'url',
        config,
        weights: { kind: 'url', url: choice.url },
        weightsBytes: size,
      };
    }
  }
}
