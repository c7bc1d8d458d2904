/** Options and results of the public API, shared by its browser and Node sides (plain data, OpenCV camera axes). */
import type { Mat4Rows } from '../geometry/mat4.ts';
import type { HeadDisagreement } from '../geometry/pose-summary.ts';
import type { FrameLocalization, LocalizeProgress } from '../pipeline/localized-frame.ts';
import type { ByteProgress } from '../weights/byte-progress.ts';

/** The two released checkpoints (Hugging Face `siyan824/reloc3r-224` and `siyan824/reloc3r-512`). */
export type ModelName = 'Reloc3r-224' | 'Reloc3r-512';

/**
 * Where inference runs. `auto`: WebGPU when a hardware adapter exists, else WASM (browser); onnxruntime-node CPU
 * (Node). `webgpu`: either runtime's WebGPU. `wasm`: onnxruntime-web WASM (browser, or Node). `cpu`:
 * onnxruntime-node's CPU provider (Node only).
 */
export type Device = 'auto' | 'webgpu' | 'wasm' | 'cpu';

/**
 * `fp32` (default): the reference precision. `fp16`: the catalog model's half-size fp16 copy, made once in the
 * cache (browser: only used with WebGPU and `shader-f16`, else fp32 with a `fallbackReason`; Node: weights are
 * stored fp16 and computed in fp32). `q8`: an int8 copy made once in the cache (the Linear weights of the encoder
 * and decoder blocks int8 per output channel, run with int8 matrix products): faster and smaller, approximate
 * (browser: WASM only; with WebGPU it stays fp32 with a `fallbackReason`).
 */
export type Dtype = 'fp32' | 'fp16' | 'q8';

/** Preprocessing of the reference: 224 (short side to 224, centre square) or 512 (long side 512, multiples of 16). */
export type Resolution = 224 | 512;

export type { ByteProgress, RetryWait } from '../weights/byte-progress.ts';

export interface LoadProgress {
  stage: 'download' | 'convert-fp16' | 'convert-q8' | 'read-checkpoint' | 'sessions';
  /** One line for a status area. */
  message: string;
  /** Byte progress for `download`, `convert-fp16` and `convert-q8`. */
  bytes?: ByteProgress;
}

export interface LoadOptionsBase {
  /** Default `auto`. */
  device?: Device;
  /** Default `fp32`. */
  dtype?: Dtype;
  /** Intra-op threads (Node CPU) or WASM threads (browser: > 1 only when cross-origin isolated). */
  threads?: number;
  /**
   * A folder URL holding the catalog model's files (`<baseUrl>/model.safetensors`, `config.json`), for a mirror or
   * self-hosting; default: Hugging Face.
   */
  baseUrl?: string;
  signal?: AbortSignal;
  onProgress?: (progress: LoadProgress) => void;
}

/** What was loaded and where it runs. */
export interface ModelInfo {
  /** The catalog name, URL, path or file name. */
  label: string;
  /** Where inference actually runs. */
  device: 'webgpu' | 'wasm' | 'cpu';
  dtype: Dtype;
  /** Why `device` / `dtype` differ from what was asked for; null when they do not. */
  fallbackReason: string | null;
  /** The architecture came from a config.json or is the official default. */
  configFrom: 'config.json' | 'defaults';
  /** The training resolution (catalog models), which `relativePose` uses by default; null when unknown. */
  trainedResolution: Resolution | null;
  /** Remarks (legacy .pth read, default architecture assumed, ...). */
  notices: string[];
  /** ONNX Runtime session creation, ms. */
  sessionMs: number;
}

export interface RelativePoseOptions {
  /** Default: the model's training resolution, else 512. */
  resolution?: Resolution;
  signal?: AbortSignal;
}

export interface RelativePoseTimingsMs {
  /** Decoding and preprocessing both images. */
  prepare: number;
  encode1: number;
  encode2: number;
  decode: number;
  total: number;
}

export interface RelativePoseResult {
  /**
   * Maps camera-2 coordinates into camera 1 (the reference's "pose2to1", the view-2 head). Row-major 4x4, OpenCV
   * axes; the translation is as the network gives it (its direction is meaningful, its length is not metric).
   */
  T_1from2: Mat4Rows;
  /** Maps camera-1 coordinates into camera 2 (the view-1 head, predicted independently of T_1from2). */
  T_2from1: Mat4Rows;
  /** How far T_1from2 and inv(T_2from1) disagree, in degrees: a free uncertainty signal. */
  headDisagreementDeg: HeadDisagreement;
  /** [H, W] of each network input. */
  inputShape1: [number, number];
  inputShape2: [number, number];
  resolution: Resolution;
  device: ModelInfo['device'];
  dtype: Dtype;
  timingsMs: RelativePoseTimingsMs;
}

export interface LocalizeCallOptions {
  /** Keyframes [A, B] as indices into `frames`, distinct; default first and last. A is the world. */
  keyframes?: readonly [number, number];
  /** Distance A-B in your unit (e.g. metres); default 1 (the reference's unit baseline). */
  baseline?: number;
  /** Add the previously localized frame as a third database view (the reference demo's `seq` mode). */
  sequential?: boolean;
  /** Default: the model's training resolution, else 512. */
  resolution?: Resolution;
  signal?: AbortSignal;
  /** After each frame's result, just before it is yielded: frames done, total, elapsed and estimated time left. */
  onProgress?: (progress: LocalizeProgress) => void;
}

export type { HeadDisagreement, FrameLocalization, LocalizeProgress, Mat4Rows };
