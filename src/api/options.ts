/** Checks of the public API's arguments, shared by both sides: a bad one is an `invalid-argument` error at once. */
import { headDisagreementDeg } from '../geometry/pose-summary.ts';
import { Reloc3rError } from './errors.ts';
import type { Device, Dtype, LoadOptionsBase, ModelInfo, RelativePoseResult, Resolution } from './types.ts';

const DEVICES: readonly Device[] = ['auto', 'webgpu', 'wasm', 'cpu'];

export function checkDevice(device: unknown, allowed: readonly Device[] = DEVICES): Device {
  if (device === undefined) return 'auto';
  if (typeof device === 'string' && (allowed as readonly string[]).includes(device)) return device as Device;
  throw new Reloc3rError(
    'invalid-argument',
    `device must be one of ${allowed.map((d) => `'${d}'`).join(', ')}, got ${JSON.stringify(device)}`,
  );
}

export function checkDtype(dtype: unknown): Dtype {
  if (dtype === undefined) return 'fp32';
  if (dtype === 'fp32' || dtype === 'fp16' || dtype === 'q8') return dtype;
  throw new Reloc3rError('invalid-argument', `dtype must be 'fp32', 'fp16' or 'q8', got ${JSON.stringify(dtype)}`);
}

export function checkThreads(threads: unknown): number | undefined {
  if (threads === undefined) return undefined;
  if (typeof threads === 'number' && Number.isInteger(threads) && threads > 0) return threads;
  throw new Reloc3rError('invalid-argument', `threads must be a positive integer, got ${JSON.stringify(threads)}`);
}

/** device, dtype and threads of `load`'s options, checked (the defaults filled in). */
export function checkLoadOptions(
  options: Pick<LoadOptionsBase, 'device' | 'dtype' | 'threads'>,
  allowedDevices: readonly Device[] = DEVICES,
): { device: Device; dtype: Dtype; threads: number | undefined } {
  return {
    device: checkDevice(options.device, allowedDevices),
    dtype: checkDtype(options.dtype),
    threads: checkThreads(options.threads),
  };
}

/** Throws `disposed` for a call on a disposed model. */
export function checkLive(disposed: boolean): void {
  if (disposed) throw new Reloc3rError('disposed', 'this Reloc3r model was disposed');
}

export function checkResolution(resolution: unknown, fallback: Resolution | null): Resolution {
  if (resolution === undefined) return fallback ?? 512;
  if (resolution === 224 || resolution === 512) return resolution;
  throw new Reloc3rError('invalid-argument', `resolution must be 224 or 512, got ${JSON.stringify(resolution)}`);
}

/** Throws `aborted` when the signal has fired. */
export function throwIfAborted(signal: AbortSignal | undefined): void {
  if (signal?.aborted) throw new Reloc3rError('aborted', 'the operation was aborted', { cause: signal.reason });
}

/** What a pipeline or worker pair result gives, for relativePoseResult. */
export type PairHeads = Pick<RelativePoseResult, 'T_1from2' | 'T_2from1' | 'inputShape1' | 'inputShape2'>;

/** relativePose's result: both heads plus their disagreement, shapes, and what ran it. */
export function relativePoseResult(
  heads: PairHeads,
  ran: { resolution: Resolution; device: ModelInfo['device']; dtype: Dtype },
  timingsMs: RelativePoseResult['timingsMs'],
): RelativePoseResult {
  const { T_1from2, T_2from1, inputShape1, inputShape2 } = heads;
  return {
    T_1from2,
    T_2from1,
    headDisagreementDeg: headDisagreementDeg(T_1from2, T_2from1),
    inputShape1,
    inputShape2,
    resolution: ran.resolution,
    device: ran.device,
    dtype: ran.dtype,
    timingsMs,
  };
}
