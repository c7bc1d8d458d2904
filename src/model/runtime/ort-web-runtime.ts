/**
 * OrtRuntime over one onnxruntime-web build, given as its module object: ort-web.ts is the default build (WASM +
 * WebGPU through JSEP), ort-web-cpu.ts the CPU-only build. A runtime is one build, because a session only takes
 * tensors made by its own build. WASM threads are a per-build setting, fixed before that build's first session.
 */
import type * as OrtWebModule from 'onnxruntime-web';
import { ElemType, OnnxGraphBuilder } from '../graph/onnx-builder.ts';
import { memorySessionOptions } from './session-memory.ts';
import type { Backend, ExternalDataEntry, InferenceSession, OrtRuntime, SessionConfig, Tensor } from './types.ts';

type OrtWeb = typeof OrtWebModule;

export interface OrtWebOptions {
  /** env.wasm.numThreads (needs crossOriginIsolated for > 1 in a browser). Unset: ORT's default. */
  numThreads?: number;
  /**
   * ORT's own log level (env.logLevel and each session's logSeverityLevel); 'verbose' prints every step of
   * session creation to the console. Unset: ORT's default ('warning').
   */
  logLevel?: 'verbose' | 'info' | 'warning' | 'error';
}

const SEVERITY = { verbose: 0, info: 1, warning: 2, error: 3 } as const;

function sessionOptions(
  externalData: readonly ExternalDataEntry[],
  config: SessionConfig,
  logLevel: OrtWebOptions['logLevel'],
): InferenceSession.SessionOptions {
  const memory = memorySessionOptions(config.memory);
  const opts: InferenceSession.SessionOptions = {
    executionProviders: [config.backend === 'webgpu' ? 'webgpu' : 'wasm'],
    ...memory.options,
    externalData: externalData.map(({ path, data }) => ({ path, data })),
    extra: { session: memory.extraSession },
  };
  if (config.profiling) opts.enableProfiling = true;
  if (logLevel) {
    opts.logSeverityLevel = SEVERITY[logLevel];
    opts.logVerbosityLevel = logLevel === 'verbose' ? 1 : 0;
  }
  if (config.backend === 'webgpu') {
    // JSEP's Gemm is a scalar kernel; MatMul+Add->Gemm fusion makes Linear layers ~3x slower (ort-performance §2).
    opts.extra = { ...opts.extra, optimization: { disable_specified_optimizers: 'MatMulAddFusion' } };
  }
  return opts;
}

/** A one-node graph: creating its session starts ORT (WASM download, compile, thread pool). */
function identityGraph(): Uint8Array {
  const g = new OnnxGraphBuilder('warm-up');
  g.output(g.input('x', ElemType.FLOAT, [1]), 'y', ElemType.FLOAT, [1]);
  return g.toModelBytes();
}

export interface OrtWebBuild {
  create(options?: OrtWebOptions): OrtRuntime;
  /**
   * What this build itself says: its version and, once a session exists, ort.env.wasm.numThreads (ORT resets it
   * to 1 at start-up when WASM multi-threading is unsupported, e.g. without SharedArrayBuffer).
   */
  facts(): { version: string; wasmThreads: number | null };
}

export function ortWebBuild(ort: OrtWeb, backends: readonly Backend[]): OrtWebBuild {
  let threadsFixed: number | undefined;
  return {
    facts: () => ({
      version: ort.env.versions.web ?? 'unknown',
      wasmThreads: threadsFixed === undefined ? null : (ort.env.wasm.numThreads ?? null),
    }),
    create(options = {}) {
      if (options.numThreads !== undefined) {
        if (threadsFixed !== undefined && threadsFixed !== options.numThreads) {
          throw new Error(`onnxruntime-web threads are already fixed at ${threadsFixed} for this page/process`);
        }
        ort.env.wasm.numThreads = options.numThreads;
      }
      if (options.logLevel) ort.env.logLevel = options.logLevel;
      // Sessions are created one at a time: ORT unmounts all external data when any creation ends.
      let queue: Promise<unknown> = Promise.resolve();
      const serial = <T>(job: () => Promise<T>): Promise<T> => {
        const next = queue.then(job);
        queue = next.catch(() => undefined);
        return next;
      };
      const create = async (
        model: Uint8Array,
        externalData: readonly ExternalDataEntry[],
        config: SessionConfig,
      ): Promise<InferenceSession> => {
        const session = await ort.InferenceSession.create(
          model,
          sessionOptions(externalData, config, options.logLevel),
        );
        threadsFixed ??= ort.env.wasm.numThreads ?? 0;
        return session;
      };
      return {
        name: 'onnxruntime-web',
        backends,
        acceptsUrlData: true,
        readsExternalDataOnDemand: true,
        prepare(backend: Backend) {
          if (threadsFixed !== undefined || !backends.includes(backend)) return;
          // A failure here shows again, with its message, on the first real session.
          void serial(() => create(identityGraph(), [], { backend }).then((s) => s.release())).catch(() => undefined);
        },
        async createSession(model, externalData, config) {
          if (!backends.includes(config.backend))
            throw new Error(
              config.backend === 'cpu'
                ? "onnxruntime-web has no 'cpu' backend (use 'wasm')"
                : `this onnxruntime-web build has no '${config.backend}' backend (${backends.join(', ')})`,
            );
          return serial(() => create(model, externalData, config));
        },
        float32(data: Float32Array, dims: readonly number[]): Tensor {
          return new ort.Tensor('float32', data, dims);
        },
      };
    },
  };
}
