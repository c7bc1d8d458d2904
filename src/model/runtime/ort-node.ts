/** OrtRuntime on onnxruntime-node (CPU EP, or its bundled WebGPU EP). Node only. */
import * as ort from 'onnxruntime-node';
import { memorySessionOptions } from './session-memory.ts';
import type {
  Backend,
  ExternalDataEntry,
  InferenceSession,
  PathLoadingRuntime,
  SessionConfig,
  Tensor,
} from './types.ts';

function sessionOptions(
  externalData: readonly ExternalDataEntry[],
  config: SessionConfig,
): InferenceSession.SessionOptions {
  const memory = memorySessionOptions(config.memory);
  return {
    executionProviders: [config.backend === 'webgpu' ? 'webgpu' : 'cpu'],
    ...memory.options,
    ...(config.numThreads ? { intraOpNumThreads: config.numThreads } : {}),
    ...(config.optimizedModelFilePath ? { optimizedModelFilePath: config.optimizedModelFilePath } : {}),
    // Encoder and decoder sessions take turns: spinning pool threads would fight each other (2.2x slower).
    extra: { session: { ...memory.extraSession, intra_op: { allow_spinning: '0' } } },
    externalData: externalData.map(({ path, data }) => {
      if (typeof data === 'string')
        throw new Error('onnxruntime-node needs external data as bytes, not a path/URL string');
      return { path, data };
    }),
  };
}

/**
 * A CPU session on a standalone .onnx file that ORT reads itself, external data resolved beside it (how a native
 * runtime loads `reloc3r export-onnx` output).
 */
export function createNodeSessionFromFile(path: string, numThreads?: number): Promise<InferenceSession> {
  return ort.InferenceSession.create(path, sessionOptions([], { backend: 'cpu', numThreads }));
}

export const ortNodeRuntime: PathLoadingRuntime = {
  name: 'onnxruntime-node',
  backends: ['cpu', 'webgpu'] satisfies Backend[],
  acceptsUrlData: false,
  createSession(model, externalData, config) {
    if (config.backend === 'wasm') throw new Error("onnxruntime-node has no 'wasm' backend (use onnxruntime-web)");
    return ort.InferenceSession.create(model, sessionOptions(externalData, config));
  },
  createSessionFromPath(modelPath, config) {
    if (config.backend === 'wasm') throw new Error("onnxruntime-node has no 'wasm' backend (use onnxruntime-web)");
    return ort.InferenceSession.create(modelPath, sessionOptions([], config));
  },
  float32(data: Float32Array, dims: readonly number[]): Tensor {
    return new ort.Tensor('float32', data, dims);
  },
};
