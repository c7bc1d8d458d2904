/**
 * The public API in the browser: each loaded model lives in its own inference worker (src/worker, the app's own
 * worker and protocol), so the page never freezes; results come back as plain data.
 */
import { isModelId } from '../weights/catalog.ts';
import type { FrameLocalization } from '../pipeline/localized-frame.ts';
import type { LoadedModelInfo, ModelSourceSpec, WorkerEvent } from '../worker/protocol.ts';
import { imagePayload } from './browser-images.ts';
import type { BrowserImageInput } from './browser-input.ts';
import { WorkerChannel } from './browser-channel.ts';
import { Reloc3rError, toReloc3rError } from './errors.ts';
import { errorMessage } from '../common/error-message.ts';
import { checkLive, checkLoadOptions, checkResolution, relativePoseResult, throwIfAborted } from './options.ts';
import type {
  Device,
  LoadOptionsBase,
  LoadProgress,
  LocalizeCallOptions,
  ModelInfo,
  ModelName,
  RelativePoseOptions,
  RelativePoseResult,
} from './types.ts';

export type { BrowserImageInput };

/**
 * A model in the browser: a catalog name (downloaded once, cached in OPFS), the URL of a model.safetensors (or of
 * its folder, ending in `/`; a config.json beside it is used when the server has one; fetched each load, not
 * cached), or local files: the checkpoint (model.safetensors or a legacy .pth) alone or with its config.json.
 */
export type BrowserModelSpec = ModelName | string | URL | Blob | readonly Blob[];

export interface BrowserLoadOptions extends Omit<LoadOptionsBase, 'device'> {
  /** Default `auto` (WebGPU with a hardware adapter, else WASM); `cpu` is Node only. */
  device?: Exclude<Device, 'cpu'>;
  /** The architecture (a config.json's contents) for a checkpoint given as a Blob or URL without one beside it. */
  config?: Record<string, unknown>;
  /**
   * Makes the inference worker. Default: the package's own worker module (`new Worker(new URL(...))`, which Vite,
   * webpack 5 and Parcel bundle by themselves). Pass your own when your bundler needs it.
   */
  createWorker?: () => Worker;
}

function defaultWorker(): Worker {
  return new Worker(new URL('../worker/inference.worker.ts', import.meta.url), {
    type: 'module',
    name: 'reloc3r-inference',
  });
}

function asFile(blob: Blob, name: string): File {
  return blob instanceof File ? blob : new File([blob], name, { type: blob.type });
}

function sourceSpec(model: BrowserModelSpec, options: BrowserLoadOptions): ModelSourceSpec {
  const configFile = options.config
    ? [new File([JSON.stringify(options.config)], 'config.json', { type: 'application/json' })]
    : [];
  if (typeof model === 'string' && isModelId(model))
    return { kind: 'catalog', model, server: { kind: 'folder', url: options.baseUrl ?? '' } };
  if (typeof model === 'string' || model instanceof URL) {
    let url: URL;
    try {
      url = new URL(model, globalThis.location?.href);
    } catch {
      throw new Reloc3rError(
        'invalid-argument',
        `model must be 'Reloc3r-224', 'Reloc3r-512', a URL or checkpoint files, got ${JSON.stringify(String(model))}`,
      );
    }
    if (url.pathname.endsWith('/')) url = new URL('model.safetensors', url);
    if (configFile.length) throw new Reloc3rError('invalid-argument', 'options.config is for Blob/File checkpoints');
    return { kind: 'url', url: url.href, configUrl: new URL('config.json', url).href };
  }
  if (model instanceof Blob) return { kind: 'files', files: [asFile(model, 'model.safetensors'), ...configFile] };
  if (Array.isArray(model) && model.length > 0 && model.every((b) => b instanceof Blob))
    return {
      kind: 'files',
      files: [...model.map((b, i) => asFile(b, i === 0 ? 'model.safetensors' : 'config.json')), ...configFile],
    };
  throw new Reloc3rError('invalid-argument', "model must be 'Reloc3r-224', 'Reloc3r-512', a URL, a File/Blob or files");
}

function loadProgress(event: Extract<WorkerEvent, { type: 'progress' }>): LoadProgress | null {
  const stage = event.stage;
  if (
    stage !== 'download' &&
    stage !== 'convert-fp16' &&
    stage !== 'convert-q8' &&
    stage !== 'read-checkpoint' &&
    stage !== 'sessions'
  )
    return null;
  return { stage, message: event.message, ...(event.download ? { bytes: { ...event.download } } : {}) };
}

function modelInfo(info: LoadedModelInfo): ModelInfo {
  return {
    label: info.label,
    device: info.backend,
    dtype: info.dtype,
    fallbackReason: info.fallbackReason,
    configFrom: info.configFrom,
    trainedResolution: info.imageSize,
    notices: info.notices,
    sessionMs: info.sessionMs,
  };
}

/** Ends a call on an AbortSignal: cancels the worker request (its 'cancelled' answer rejects the call). */
function onAbort(signal: AbortSignal | undefined, cancel: () => void): () => void {
  if (!signal) return () => undefined;
  if (signal.aborted) {
    cancel();
    return () => undefined;
  }
  signal.addEventListener('abort', cancel, { once: true });
  return () => signal.removeEventListener('abort', cancel);
}

export class Reloc3r {
  private disposed = false;

  private constructor(
    private readonly channel: WorkerChannel,
    /** What was loaded and where it runs. */
    readonly info: ModelInfo,
  ) {}

  /**
   * Starts an inference worker and loads a model into it: a catalog model is downloaded once (resumable, with
   * progress) into the browser's OPFS cache; then the ONNX Runtime sessions are created (WebGPU with a hardware
   * adapter under `device: 'auto'`, else WASM; `info.fallbackReason` says why when it differs from the request).
   * @throws {@link Reloc3rError} `invalid-argument`, `model-load`, `download`, `aborted`, `worker`.
   */
  static async load(model: BrowserModelSpec, options: BrowserLoadOptions = {}): Promise<Reloc3r> {
    const { device, dtype, threads } = checkLoadOptions(options, ['auto', 'webgpu', 'wasm']);
    const source = sourceSpec(model, options);
    throwIfAborted(options.signal);
    const channel = new WorkerChannel(options.createWorker ?? defaultWorker);
    let unlisten = (): void => undefined;
    try {
      const info = await new Promise<LoadedModelInfo>((resolve, reject) => {
        const id = channel.send(
          {
            type: 'load-model',
            source,
            backend: device === 'cpu' ? 'wasm' : device,
            dtype,
            ...(threads === undefined ? {} : { wasmThreads: threads }),
          },
          {
            onEvent: (event) => {
              if (event.type === 'progress') {
                const p = loadProgress(event);
                if (p) options.onProgress?.(p);
              } else if (event.type === 'model-loaded') {
                channel.finish(id);
                resolve(event.info);
              }
            },
            fail: reject,
          },
        );
        unlisten = onAbort(options.signal, () => channel.cancel(id));
      });
      return new Reloc3r(channel, modelInfo(info));
    } catch (e) {
      channel.close(new Reloc3rError('disposed', 'the model failed to load'));
      throw toReloc3rError(e, 'model-load');
    } finally {
      unlisten();
    }
  }

  /**
   * The relative pose of camera 2 with respect to camera 1 from two images (decoded and preprocessed in the
   * worker exactly like the reference).
   * @throws {@link Reloc3rError} an image code (with `imageIndex`), `invalid-argument`, `inference`, `aborted`,
   * `disposed`, `worker`.
   */
  async relativePose(
    image1: BrowserImageInput,
    image2: BrowserImageInput,
    options: RelativePoseOptions = {},
  ): Promise<RelativePoseResult> {
    checkLive(this.disposed);
    const resolution = checkResolution(options.resolution, this.info.trainedResolution);
    throwIfAborted(options.signal);
    const first = await imagePayload(image1, 'image 1').catch((e: unknown) => {
      throw toReloc3rError(e, 'invalid-argument', { imageIndex: 0 });
    });
    const second = await imagePayload(image2, 'image 2').catch((e: unknown) => {
      if (first.payload.kind === 'bitmap') first.payload.image.close();
      throw toReloc3rError(e, 'invalid-argument', { imageIndex: 1 });
    });
    const t0 = performance.now();
    let unlisten = (): void => undefined;
    try {
      const result = await new Promise<Extract<WorkerEvent, { type: 'result' }>>((resolve, reject) => {
        const id = this.channel.send(
          { type: 'run', images: [first.payload, second.payload], resolution },
          {
            onEvent: (event) => {
              if (event.type !== 'result') return;
              this.channel.finish(id);
              resolve(event);
            },
            fail: reject,
          },
          [...first.transfer, ...second.transfer],
        );
        unlisten = onAbort(options.signal, () => this.channel.cancel(id));
      });
      for (const preview of result.previews) preview.close();
      const r = result.result;
      const t = r.timingsMs;
      return relativePoseResult(
        r,
        { resolution, device: r.backend, dtype: r.dtype },
        {
          prepare: t.decodeImages + t.preprocess,
          encode1: t.encode1,
          encode2: t.encode2,
          decode: t.decode,
          total: performance.now() - t0,
        },
      );
    } finally {
      unlisten();
    }
  }

  /**
   * Localizes every frame against two keyframes (the reference video demo): yields keyframe A (the world), then B,
   * then every other frame in index order as soon as it is ready. The worker asks for the frames one at a time.
   * Breaking out of the loop cancels the rest.
   * @throws {@link Reloc3rError} `localize-input`, an image code or `frame-input` (with `framePosition`),
   * `inference`, `aborted`, `disposed`, `worker`.
   */
  async *localize(
    frames: readonly BrowserImageInput[],
    options: LocalizeCallOptions = {},
  ): AsyncGenerator<FrameLocalization, void, void> {
    checkLive(this.disposed);
    if (!Array.isArray(frames)) throw new Reloc3rError('invalid-argument', 'frames must be an array of images');
    const resolution = checkResolution(options.resolution, this.info.trainedResolution);
    throwIfAborted(options.signal);
    const ready: FrameLocalization[] = [];
    let finished = false;
    let failure: Reloc3rError | null = null;
    let wake: (() => void) | null = null;
    const notify = (): void => {
      wake?.();
      wake = null;
    };
    const names = frames.map((f, i) => (f instanceof File ? f.name : `frame ${i}`));
    const id = this.channel.send(
      {
        type: 'localize',
        frameNames: names,
        keyframes: options.keyframes ? [options.keyframes[0], options.keyframes[1]] : [0, frames.length - 1],
        ...(options.baseline === undefined ? {} : { baseline: options.baseline }),
        sequential: options.sequential ?? false,
        resolution,
      },
      {
        onEvent: (event) => {
          if (event.type === 'frame-request') {
            const position = event.position;
            imagePayload(frames[position], names[position]).then(
              ({ payload, transfer }) =>
                this.channel.answerFrame({ type: 'frame-data', requestId: id, position, frame: payload }, transfer),
              (e: unknown) =>
                this.channel.answerFrame({
                  type: 'frame-error',
                  requestId: id,
                  position,
                  message: errorMessage(e),
                }),
            );
          } else if (event.type === 'localized-frame') {
            options.onProgress?.({ ...event.progress, frame: event.frame });
            ready.push(event.frame);
            notify();
          } else if (event.type === 'localize-done') {
            this.channel.finish(id);
            finished = true;
            notify();
          }
        },
        fail: (error) => {
          failure = error;
          finished = true;
          notify();
        },
      },
    );
    const unlisten = onAbort(options.signal, () => this.channel.cancel(id));
    try {
      for (;;) {
        while (ready.length) yield ready.shift() as FrameLocalization;
        if (failure) throw failure;
        if (finished) return;
        await new Promise<void>((resolve) => (wake = resolve));
      }
    } finally {
      unlisten();
      if (!finished) this.channel.cancel(id);
    }
  }

  /** Stops the worker, which frees the model. Later calls fail with `disposed`; pending ones fail with it too. */
  dispose(): Promise<void> {
    if (!this.disposed) {
      this.disposed = true;
      this.channel.close(new Reloc3rError('disposed', 'this Reloc3r model was disposed'));
    }
    return Promise.resolve();
  }
}
