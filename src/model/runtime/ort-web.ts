/**
 * OrtRuntime on onnxruntime-web: WASM and WebGPU (JSEP) in the browser, WASM in Node (the package's node
 * export condition). WASM threads are a process-wide setting, fixed before the first session.
 */
import * as ort from 'onnxruntime-web';
import { memorySessionOptions } from './session-memory.ts';
import type { Backend, ExternalDataEntry, InferenceSession, OrtRuntime, SessionConfig, Tensor } from './types.ts';

export interface OrtWebOptions {
  /** env.wasm.numThreads (needs crossOriginIsolated for > 1 in a browser). Unset: ORT's default. */
  numThreads?: number;
}

function sessionOptions(
  externalData: readonly ExternalDataEntry[],
  config: SessionConfig,
): InferenceSession.SessionOptions {
  const memory = memorySessionOptions(config.memory);
  const opts: InferenceSession.SessionOptions = {
    executionProviders: [config.backend === 'webgpu' ? 'webgpu' : 'wasm'],
    ...memory.options,
    externalData: externalData.map(({ path, data }) => ({ path, data })),
    extra: { session: memory.extraSession },
  };
  if (config.profiling) opts.enableProfiling = true;
  if (config.backend === 'webgpu') {
    // JSEP's Gemm is a scalar kernel; MatMul+Add->Gemm fusion makes Linear layers ~3x slower (ort-performance §2).
    opts.extra = { ...opts.extra, optimization: { disable_specified_optimizers: 'MatMulAddFusion' } };
  }
  return opts;
}

let threadsFixed: number | undefined;

/**
 * What this ORT instance itself says: its version and, once a session exists, ort.env.wasm.numThreads (ORT resets
 * it to 1 at start-up when WASM multi-threading is unsupported, e.g. without SharedArrayBuffer).
 */
export function ortWebFacts(): { version: string; wasmThreads: number | null } {
  return {
    version: ort.env.versions.web ?? 'unknown',
    wasmThreads: threadsFixed === undefined ? null : (ort.env.wasm.numThreads ?? null),
  };
}

export function createOrtWebRuntime(options: OrtWebOptions = {}): OrtRuntime {
  if (options.numThreads !== undefined) {
    if (threadsFixed !== undefined && threadsFixed !== options.numThreads) {
      throw new Error(`onnxruntime-web threads are already fixed at ${threadsFixed} for this page/process`);
    }
    ort.env.wasm.numThreads = options.numThreads;
  }
  return {
    name: 'onnxruntime-web',
    backends: ['wasm', 'webgpu'] satisfies Backend[],
    acceptsUrlData: true,
    async createSession(model, externalData, config) {
      if (config.backend === 'cpu') throw new Error("onnxruntime-web has no 'cpu' backend (use 'wasm')");
      const session = await ort.InferenceSession.create(model, sessionOptions(externalData, config));
      threadsFixed ??= ort.env.wasm.numThreads ?? 0;
      return session;
    },
    float32(data: Float32Array, dims: readonly number[]): Tensor {
      return new ort.Tensor('float32', data, dims);
    },
  };
}
