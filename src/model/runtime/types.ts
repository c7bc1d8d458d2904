/**
 * One interface over onnxruntime-node and onnxruntime-web, so the model code runs unchanged in Node and
 * in the browser. Implementations: ort-node.ts (onnxruntime-node) and ort-web.ts (onnxruntime-web:
 * WASM/WebGPU in the browser, WASM in Node). Types come from onnxruntime-common, which both share.
 */
import type { InferenceSession, Tensor } from 'onnxruntime-common';

export type { InferenceSession, Tensor };

/** 'cpu': onnxruntime-node CPU EP. 'wasm': onnxruntime-web WASM. 'webgpu': either runtime's WebGPU EP. */
export type Backend = 'cpu' | 'wasm' | 'webgpu';

/** An external data file for a session: `path` equals the initializers' `location`. */
export interface ExternalDataEntry {
  path: string;
  /** The bytes, or (onnxruntime-web only) a URL that ORT fetches itself. */
  data: Uint8Array | string;
}

/** ORT session options that trade memory against time; unset fields keep ORT's defaults. */
export interface SessionMemoryOptions {
  /** Pre-pack constant MatMul/Gemm weights (MLAS: a packed copy is made of each). ORT default: true. */
  prepacking?: boolean;
  /** ORT's CPU arena allocator. Unset: off in onnxruntime-web (it passes `!!undefined`), on in onnxruntime-node. */
  cpuArena?: boolean;
  /** Memory pattern planning (activation buffers planned from the first run). Unset: as cpuArena. */
  memPattern?: boolean;
  /** Graph optimisation level. Default here: 'all'. */
  optimization?: 'disabled' | 'basic' | 'extended' | 'all';
}

export interface SessionConfig {
  backend: Backend;
  memory?: SessionMemoryOptions;
  /** Intra-op threads (onnxruntime-node); onnxruntime-web uses the runtime-wide setting from its factory. */
  numThreads?: number;
  /** Save ORT's optimized graph here (onnxruntime-node only; debugging). */
  optimizedModelFilePath?: string;
  /**
   * ORT's per-node profiler (onnxruntime-web only; measurement). In Node, onnxruntime-web prints the trace events
   * to stdout, one JSON object a line, when `session.endProfiling()` is called.
   */
  profiling?: boolean;
}

export interface OrtRuntime {
  readonly name: 'onnxruntime-node' | 'onnxruntime-web';
  /** Backends this runtime can be asked for (availability is only known when a session is created). */
  readonly backends: readonly Backend[];
  /** Whether externalData may be given as a URL string. */
  readonly acceptsUrlData: boolean;
  /**
   * Whether it reads Uint8Array external data through `subarray`, one initializer at a time, while creating the
   * session (onnxruntime-web), so an OnDemandBytes (external-data-on-demand.ts) can stand for the bytes.
   */
  readonly readsExternalDataOnDemand?: boolean;
  createSession(
    model: Uint8Array,
    externalData: readonly ExternalDataEntry[],
    config: SessionConfig,
  ): Promise<InferenceSession>;
  /**
   * Starts the runtime in the background (onnxruntime-web: its WASM and thread pool, otherwise done inside the
   * first session's creation), so that it overlaps with building graphs and reading weights. Optional.
   */
  prepare?(backend: Backend): void;
  /** A float32 CPU tensor of this runtime (tensors of another ORT build are not accepted by run()). */
  float32(data: Float32Array, dims: readonly number[]): Tensor;
}

/** A runtime that also loads a graph file by path, resolving (and mapping) its external data beside it. */
export interface PathLoadingRuntime extends OrtRuntime {
  createSessionFromPath(modelPath: string, config: SessionConfig): Promise<InferenceSession>;
}
