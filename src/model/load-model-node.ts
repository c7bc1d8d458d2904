/** Node: a Reloc3rModel on onnxruntime-node from a checkpoint file (safetensors or legacy .pth) and its config. */
import { readFile } from 'node:fs/promises';
import { DEFAULT_RELOC3R_CONFIG, parseReloc3rConfig, type Reloc3rConfig } from './config.ts';
import { Reloc3rModel } from './reloc3r-model.ts';
import { ortNodeRuntime } from './runtime/ort-node.ts';
import type { Backend } from './runtime/types.ts';
import type { CheckpointSource } from './checkpoint-source-node.ts';
import { openFileRange } from './weights/cache-node.ts';
import { readWeightIndex, weightIndexAsSafetensorsHeader } from './weights/tensor-index.ts';

export interface LoadNodeModelOptions {
  backend?: Extract<Backend, 'cpu' | 'webgpu'>;
  numThreads?: number;
}

export interface LoadedNodeModel {
  model: Reloc3rModel;
  config: Reloc3rConfig;
  /** Whether the architecture came from config.json or the official defaults. */
  configFrom: 'config.json' | 'defaults';
  sessionCreateMs: number;
}

export async function loadModelNode(source: CheckpointSource, options: LoadNodeModelOptions = {}): Promise<LoadedNodeModel> {
  const config = source.configJson === null ? { ...DEFAULT_RELOC3R_CONFIG } : parseReloc3rConfig(source.configJson);
  const file = await openFileRange(source.weightsPath);
  let header;
  try {
    header = weightIndexAsSafetensorsHeader(await readWeightIndex(file.read, file.size));
  } finally {
    await file.close();
  }
  const weights = new Uint8Array(await readFile(source.weightsPath));
  const t0 = performance.now();
  const model = await Reloc3rModel.create({
    runtime: ortNodeRuntime,
    config,
    header,
    weights,
    backend: options.backend ?? 'cpu',
    numThreads: options.numThreads,
  });
  return {
    model,
    config,
    configFrom: source.configJson === null ? 'defaults' : 'config.json',
    sessionCreateMs: performance.now() - t0,
  };
}
