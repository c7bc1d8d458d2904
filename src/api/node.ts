/**
 * The public API in Node: everything in-process, on onnxruntime-node (CPU or its WebGPU) or onnxruntime-web's
 * WASM. Images are decoded with sharp (libjpeg-turbo like PIL) and preprocessed exactly like the reference.
 * onnxruntime-node and sharp are optional peer dependencies, imported only when used.
 */
import { byteProgressOf } from '../weights/byte-progress.ts';
import { resolveCheckpointNode, type CheckpointSource } from '../weights/checkpoint-source-node.ts';
import { fp16CopyOf, q8CopyOf } from '../weights/fp16-copy-node.ts';
import { NodeWeightsCache } from '../weights/cache-node.ts';
import { isModelId, MODEL_CATALOG } from '../weights/catalog.ts';
import { loadModelNode } from '../model/load-model-node.ts';
import type { Reloc3rModel } from '../model/reloc3r-model.ts';
import type { OrtRuntime } from '../model/runtime/types.ts';
import { preprocessImage, type DecodedPixels, type PreprocessedImage } from '../image/preprocess.ts';
import { estimateRelativePose } from '../pipeline/relative-pose.ts';
import { localizeSequence } from '../pipeline/localize.ts';
import type { FrameLocalization } from '../pipeline/localized-frame.ts';
import { Reloc3rError, toReloc3rError } from './errors.ts';
import { checkLive, checkLoadOptions, checkResolution, relativePoseResult, throwIfAborted } from './options.ts';
import type { Fp16Progress } from '../checkpoint/convert-fp16.ts';
import type { Q8Progress } from '../checkpoint/convert-q8.ts';
import type {
  LoadOptionsBase,
  LoadProgress,
  LocalizeCallOptions,
  ModelInfo,
  ModelName,
  RelativePoseOptions,
  RelativePoseResult,
  Resolution,
} from './types.ts';

/** A model in Node: a catalog name, an http(s) URL, or a path to a model.safetensors / .pth file or its folder. */
export type NodeModelSpec = ModelName | string | URL;

/** Decoded pixels: RGB or RGBA, row-major, 8 bits per channel (e.g. from your own decoder or a canvas). */
export interface RawImage {
  data: Uint8Array | Uint8ClampedArray;
  width: number;
  height: number;
  /** Default 4 (RGBA, like ImageData). */
  channels?: 3 | 4;
}

/** An image in Node: a file path, encoded bytes (a Buffer of a JPEG, PNG, WebP, GIF), or decoded pixels. */
export type NodeImageInput = string | URL | Uint8Array | RawImage;

/** A localized frame plus the size of its decoded image (e.g. for COLMAP intrinsics). */
export interface NodeFrameLocalization extends FrameLocalization {
  /** [width, height] of the decoded image, before preprocessing. */
  imageSize: [number, number];
}

/** What was loaded, with the runtime details Node reports. */
export interface NodeModelInfo extends ModelInfo {
  runtime: 'onnxruntime-node' | 'onnxruntime-web';
  /** Stored dtypes of the checkpoint's tensors (F16/BF16 are cast to the compute type in the graph). */
  weightDtypes: string[];
  computeType: 'float32' | 'float16';
  /**
   * How onnxruntime-node got the weights: 'hard-link' (the graphs loaded by path beside a hard link to the file,
   * which ORT maps: about half the peak memory) or 'range-reader' (each session's byte ranges copied in).
   */
  weightsVia: 'hard-link' | 'range-reader';
}

export interface NodeLoadOptions extends LoadOptionsBase {
  /** Where the weights cache lives; default `~/.cache/reloc3r` (or `$RELOC3R_CACHE_DIR`). */
  cacheDir?: string;
}

function pathOf(spec: string | URL): string {
  if (spec instanceof URL) return spec.protocol === 'file:' ? decodeURIComponent(spec.pathname) : spec.href;
  return spec;
}

function rawPixels(image: RawImage, index: number): DecodedPixels {
  const channels = image.channels ?? 4;
  const { width, height, data } = image;
  const ok =
    Number.isInteger(width) &&
    Number.isInteger(height) &&
    width > 0 &&
    height > 0 &&
    (channels === 3 || channels === 4) &&
    data.length === width * height * channels;
  if (!ok)
    throw new Reloc3rError(
      'invalid-argument',
      `image ${index + 1}: raw pixels need width*height*channels = ${width}*${height}*${channels} values, got ${data.length}`,
    );
  return { data, width, height, channels };
}

async function decodeInput(input: NodeImageInput, index: number): Promise<DecodedPixels> {
  const decode = await import('../image/decode-node.ts');
  if (typeof input === 'string' || input instanceof URL) return decode.decodeImageFile(pathOf(input));
  if (input instanceof Uint8Array) return decode.decodeImageBytes(input, `image ${index + 1}`);
  if (typeof input === 'object' && input !== null && 'data' in input) return rawPixels(input, index);
  throw new Reloc3rError(
    'invalid-argument',
    `image ${index + 1}: expected a file path, a Buffer/Uint8Array of an encoded image, or {data, width, height}`,
  );
}

async function prepare(input: NodeImageInput, index: number, resolution: Resolution): Promise<PreprocessedImage> {
  return preprocessImage(await decodeInput(input, index), resolution);
}

const COPY_TEXT = { fp16: 'a half-size fp16 copy', q8: 'an int8 (q8) copy' } as const;

function convertProgress(kind: 'fp16' | 'q8', p: Fp16Progress | Q8Progress, elapsedMs: number): LoadProgress {
  const done = p.tensor === null;
  const rate = elapsedMs > 0 ? (p.bytesRead / elapsedMs) * 1000 : 0;
  return {
    stage: kind === 'fp16' ? 'convert-fp16' : 'convert-q8',
    message: done
      ? `${kind} copy written: ${p.tensorsDone} tensors, ${(p.bytesWritten / 1e6).toFixed(1)} MB`
      : `Converting the weights to ${COPY_TEXT[kind]} (once): tensor ${p.tensorsDone + 1} of ${p.tensorsTotal}`,
    bytes: {
      file: 'model.safetensors',
      loaded: p.bytesRead,
      total: p.totalBytes,
      percent: p.totalBytes > 0 ? (100 * p.bytesRead) / p.totalBytes : null,
      bytesPerSecond: rate,
      etaSeconds: rate > 0 ? (p.totalBytes - p.bytesRead) / rate : null,
      resumedFrom: 0,
      attempt: 1,
      done,
    },
  };
}

async function runtimeFor(device: 'cpu' | 'webgpu' | 'wasm', threads: number | undefined): Promise<OrtRuntime> {
  if (device === 'wasm')
    return (await import('../model/runtime/ort-web.ts')).createOrtWebRuntime({ numThreads: threads });
  return (await import('../model/runtime/ort-node.ts')).ortNodeRuntime;
}

export class Reloc3r {
  private disposed = false;

  private constructor(
    private readonly model: Reloc3rModel,
    /** What was loaded and where it runs. */
    readonly info: NodeModelInfo,
  ) {}

  /**
   * Loads a model: downloads a catalog model once into the cache (resumable, with progress), reads a config.json
   * beside the weights when there is one, and creates the ONNX Runtime sessions.
   * @throws {@link Reloc3rError} `invalid-argument`, `model-load`, `download`, `aborted`.
   */
  static async load(model: NodeModelSpec, options: NodeLoadOptions = {}): Promise<Reloc3r> {
    const { device, dtype, threads } = checkLoadOptions(options);
    if (!(typeof model === 'string' || model instanceof URL) || String(model).length === 0)
      throw new Reloc3rError(
        'invalid-argument',
        "model must be 'Reloc3r-224', 'Reloc3r-512', a URL or a path to a model.safetensors (or its folder)",
      );
    const spec = pathOf(model);
    const run = device === 'auto' ? 'cpu' : device;
    const progress = options.onProgress;
    try {
      throwIfAborted(options.signal);
      const cache = new NodeWeightsCache(options.cacheDir);
      const env = options.baseUrl ? { ...process.env, RELOC3R_BASE_URL: options.baseUrl } : process.env;
      let source: CheckpointSource = await resolveCheckpointNode(spec, {
        cache,
        env,
        signal: options.signal,
        onProgress:
          progress &&
          ((p) =>
            progress({
              stage: 'download',
              message: `Downloading ${p.file}`,
              bytes: byteProgressOf(p, p.file),
            })),
      });
      if (dtype !== 'fp32') {
        const convertStart = performance.now();
        const copyOptions = {
          cache,
          onProgress:
            progress &&
            ((p: Fp16Progress | Q8Progress) => progress(convertProgress(dtype, p, performance.now() - convertStart))),
        };
        source = await (dtype === 'fp16' ? fp16CopyOf(source, copyOptions) : q8CopyOf(source, copyOptions));
      }
      throwIfAborted(options.signal);
      progress?.({ stage: 'sessions', message: `Creating ONNX Runtime sessions (${run})` });
      const loaded = await loadModelNode(source, {
        runtime: await runtimeFor(run, threads),
        backend: run,
        numThreads: threads,
      });
      const info: NodeModelInfo = {
        label: source.label,
        runtime: loaded.model.info.runtime,
        weightDtypes: [...loaded.model.info.weightDtypes],
        computeType: loaded.model.info.computeType,
        device: run,
        dtype,
        fallbackReason: null,
        configFrom: loaded.configFrom,
        trainedResolution: isModelId(spec) ? MODEL_CATALOG[spec].imageSize : null,
        weightsVia: loaded.weightsVia,
        notices: [
          ...(source.notice ? [source.notice] : []),
          ...(loaded.linkFallbackReason
            ? [`weights read by byte ranges (more memory) because ${loaded.linkFallbackReason}`]
            : []),
        ],
        sessionMs: loaded.sessionCreateMs,
      };
      if (options.signal?.aborted) {
        await loaded.model.dispose();
        throwIfAborted(options.signal);
      }
      return new Reloc3r(loaded.model, info);
    } catch (e) {
      throw toReloc3rError(e, 'model-load');
    }
  }

  /**
   * The relative pose of camera 2 with respect to camera 1 from two images.
   * @throws {@link Reloc3rError} an image code (with `imageIndex`), `invalid-argument`, `inference`, `aborted`,
   * `disposed`.
   */
  async relativePose(
    image1: NodeImageInput,
    image2: NodeImageInput,
    options: RelativePoseOptions = {},
  ): Promise<RelativePoseResult> {
    checkLive(this.disposed);
    const resolution = checkResolution(options.resolution, this.info.trainedResolution);
    const t0 = performance.now();
    const pre: PreprocessedImage[] = [];
    for (const [i, input] of [image1, image2].entries()) {
      try {
        pre.push(await prepare(input, i, resolution));
      } catch (e) {
        throw toReloc3rError(e, 'invalid-argument', { imageIndex: i as 0 | 1 });
      }
    }
    const t1 = performance.now();
    try {
      throwIfAborted(options.signal);
      const r = await estimateRelativePose(this.model, pre[0], pre[1], () => throwIfAborted(options.signal));
      return relativePoseResult(
        r,
        { resolution, device: this.info.device, dtype: this.info.dtype },
        { prepare: t1 - t0, ...r.timingsMs, total: performance.now() - t0 },
      );
    } catch (e) {
      throw toReloc3rError(e, this.disposed ? 'disposed' : 'inference');
    }
  }

  /**
   * Localizes every frame against two keyframes (the reference video demo): yields keyframe A (the world), then B,
   * then every other frame in index order as soon as it is ready. Frames are decoded one at a time. Breaking out of
   * the loop stops the work.
   * @throws {@link Reloc3rError} `localize-input`, an image code (with `framePosition`), `inference`, `aborted`,
   * `disposed`.
   */
  async *localize(
    frames: readonly NodeImageInput[],
    options: LocalizeCallOptions = {},
  ): AsyncGenerator<NodeFrameLocalization, void, void> {
    checkLive(this.disposed);
    if (!Array.isArray(frames))
      throw new Reloc3rError('invalid-argument', 'frames must be an array of images (paths, Buffers or pixels)');
    const resolution = checkResolution(options.resolution, this.info.trainedResolution);
    let position: number | undefined;
    const sizes = new Map<number, [number, number]>();
    const source = {
      count: frames.length,
      name: (i: number) => {
        const f = frames[i];
        return typeof f === 'string' ? f : f instanceof URL ? f.href : `frame ${i}`;
      },
      getFrame: async (i: number) => {
        position = i;
        const pixels = await decodeInput(frames[i], i);
        sizes.set(i, [pixels.width, pixels.height]);
        const frame = preprocessImage(pixels, resolution);
        position = undefined;
        return frame;
      },
    };
    try {
      const run = localizeSequence(this.model, source, {
        keyframes: options.keyframes,
        baseline: options.baseline,
        sequential: options.sequential,
        signal: options.signal,
        onProgress: options.onProgress,
      });
      for await (const frame of run) yield { ...frame, imageSize: sizes.get(frame.index) ?? [0, 0] };
    } catch (e) {
      throw toReloc3rError(e, this.disposed ? 'disposed' : 'inference', { framePosition: position });
    }
  }

  /** Releases the ONNX Runtime sessions (waits for a call in progress). Later calls fail with `disposed`. */
  async dispose(): Promise<void> {
    if (this.disposed) return;
    this.disposed = true;
    await this.model.dispose();
  }
}
