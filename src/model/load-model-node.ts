/**
 * Node: a Reloc3rModel from a checkpoint file (safetensors or legacy .pth) and its config, on onnxruntime-node
 * (default) or another runtime (onnxruntime-web's WASM in Node).
 *
 * onnxruntime-node loads each graph by path beside a link to the checkpoint (runtime/linked-weights-node.ts), so
 * ORT maps the file instead of copying it; where no link can be made, and on other runtimes, each session reads
 * only its own byte ranges of the file.
 */
import { DEFAULT_RELOC3R_CONFIG, parseReloc3rConfig, type Reloc3rConfig } from './config.ts';
import { Reloc3rModel } from './reloc3r-model.ts';
import { LinkUnavailableError, linkedWeightsRuntime, type LinkFs } from './runtime/linked-weights-node.ts';
import type { Backend, OrtRuntime, PathLoadingRuntime } from './runtime/types.ts';
import type { CheckpointSource } from '../weights/checkpoint-source-node.ts';
import type { WeightIndex } from '../checkpoint/weight-index.ts';
import { openFileSource } from '../checkpoint/file-source-node.ts';
import { readWeightIndex } from '../checkpoint/read-weight-index.ts';

/** How the weights reached the sessions: the checkpoint hard-linked beside the graph files, or read by byte ranges. */
export type WeightsVia = 'hard-link' | 'range-reader';

export interface LoadNodeModelOptions {
  /** Default: onnxruntime-node (imported only when used, so it is needed only then). */
  runtime?: OrtRuntime;
  /** Default: the runtime's first backend. */
  backend?: Backend;
  numThreads?: number;
  /** 'link' (default; onnxruntime-node only, else ranges) or 'ranges' (the byte-range reader). */
  weightsBy?: 'link' | 'ranges';
  /** The link calls and temp folder parent of the 'link' path (tests make them fail). */
  link?: { fs?: LinkFs; tmpParent?: string };
}

export interface LoadedNodeModel {
  model: Reloc3rModel;
  config: Reloc3rConfig;
  /** Whether the architecture came from config.json or the official defaults. */
  configFrom: 'config.json' | 'defaults';
  sessionCreateMs: number;
  weightsVia: WeightsVia;
  /** Why the range reader ran although linking was asked for (null otherwise). */
  linkFallbackReason: string | null;
}

const canLoadByPath = (runtime: OrtRuntime): runtime is PathLoadingRuntime =>
  typeof (runtime as Partial<PathLoadingRuntime>).createSessionFromPath === 'function';

interface Built {
  model: Reloc3rModel;
  weightsVia: WeightsVia;
}

async function byLink(
  source: CheckpointSource,
  base: PathLoadingRuntime,
  common: { config: Reloc3rConfig; index: WeightIndex; backend: Backend; numThreads?: number },
  link: LoadNodeModelOptions['link'],
): Promise<Built> {
  const runtime = linkedWeightsRuntime(base, link);
  // The string is the checkpoint's path, linked beside each graph (the probe session built later too).
  const model = await Reloc3rModel.create({ runtime, ...common, weights: source.weightsPath, layout: 'whole-file' });
  return { model, weightsVia: 'hard-link' };
}

async function byRanges(
  source: CheckpointSource,
  runtime: OrtRuntime,
  common: { config: Reloc3rConfig; index: WeightIndex; backend: Backend; numThreads?: number },
): Promise<Built> {
  // Each session reads only its own byte ranges: holding the whole 1.7 GB file as well would double the peak.
  const file = await openFileSource(source.weightsPath);
  try {
    // Sessions built later on demand (the cross-attention probe) open the file again for their own ranges.
    const reopening = {
      size: file.size,
      read: async (offset: number, length: number): Promise<Uint8Array> => {
        const again = await openFileSource(source.weightsPath);
        try {
          return await again.read(offset, length);
        } finally {
          await again.close();
        }
      },
    };
    const model = await Reloc3rModel.create({ runtime, ...common, weights: file, laterWeights: reopening });
    return { model, weightsVia: 'range-reader' };
  } finally {
    await file.close();
  }
}

export async function loadModelNode(
  source: CheckpointSource,
  options: LoadNodeModelOptions = {},
): Promise<LoadedNodeModel> {
  const config = source.configJson === null ? { ...DEFAULT_RELOC3R_CONFIG } : parseReloc3rConfig(source.configJson);
  const index = await readIndexOf(source.weightsPath);
  const runtime = options.runtime ?? (await import('./runtime/ort-node.ts')).ortNodeRuntime;
  const common = { config, index, backend: options.backend ?? runtime.backends[0], numThreads: options.numThreads };
  const t0 = performance.now();
  let built: Built | null = null;
  let linkFallbackReason: string | null = null;
  if ((options.weightsBy ?? 'link') === 'link' && canLoadByPath(runtime)) {
    try {
      built = await byLink(source, runtime, common, options.link);
    } catch (e) {
      if (!(e instanceof LinkUnavailableError)) throw e;
      linkFallbackReason = e.message;
    }
  }
  built ??= await byRanges(source, runtime, common);
  const sessionCreateMs = performance.now() - t0;
  return {
    ...built,
    config,
    configFrom: source.configJson === null ? 'defaults' : 'config.json',
    sessionCreateMs,
    linkFallbackReason,
  };
}

async function readIndexOf(path: string): Promise<WeightIndex> {
  const file = await openFileSource(path);
  try {
    return await readWeightIndex(file, path);
  } finally {
    await file.close();
  }
}
