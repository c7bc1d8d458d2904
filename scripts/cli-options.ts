/**
 * Options that several commands share (--model, --res, --threads, --dtype, --runtime, --keyframes): one parseArgs definition, one
 * parse rule with one error wording, and one help text each, so that `pose`, `localize` and `eval` cannot drift.
 */
import type { PreprocessMode } from '../src/image/preprocess.ts';
import type { OrtRuntime } from '../src/model/runtime/types.ts';
import type { Dtype } from '../src/node.ts';
import { CliError } from './cli-support.ts';

/** parseArgs definitions: spread into a command's `options`. */
export const MODEL_OPTION = { model: { type: 'string' } } as const;
export const RES_OPTION = { res: { type: 'string', default: '512' } } as const;
export const THREADS_OPTION = { threads: { type: 'string' } } as const;
export const DTYPE_OPTION = { dtype: { type: 'string', default: 'fp32' } } as const;
export const RUNTIME_OPTION = { runtime: { type: 'string', default: 'node' } } as const;

export const MODEL_HELP =
  'a model.safetensors (or legacy .pth) file, a folder holding one, an http(s) URL, or Reloc3r-224 or Reloc3r-512 ' +
  '(downloaded once from Hugging Face into ~/.cache/reloc3r; set RELOC3R_BASE_URL or HF_ENDPOINT for a mirror). ' +
  'A config.json beside the weights gives the architecture; without one the official defaults are used.';
export const RES_HELP = 'preprocessing: 512 (default; long side 512, sides multiples of 16) or 224 (centre square)';
export const THREADS_HELP = 'onnxruntime intra-op threads (default: all cores)';
export const DTYPE_HELP =
  'fp32 (default; the reference precision), fp16 (half-size copy, upcast at load: same speed) or q8 (int8 Linear ' +
  'weights in the encoder and decoder blocks, per output channel: faster and smaller, approximate). Copies are ' +
  'converted once into the weights cache.';
export const RUNTIME_HELP =
  "node (default: onnxruntime-node's CPU provider) or web (onnxruntime-web's WASM in Node: the same kernels as " +
  'the app in a browser on WASM, several times slower)';
export const KEYFRAMES_HELP = "two 0-based indices, or 'first' / 'last'";

/**
 * One help row: `flag` padded to `width` columns after a two-space indent, then `text` word-wrapped to 110
 * columns with continuation lines under the text's first column.
 */
export function helpRow(flag: string, width: number, text: string): string {
  const indent = ' '.repeat(2 + width);
  const lines: string[] = [];
  let line = `  ${flag.padEnd(width)}`;
  let empty = true;
  for (const word of text.split(' ')) {
    if (!empty && line.length + 1 + word.length > 110) {
      lines.push(line);
      line = indent;
      empty = true;
    }
    line += empty ? word : ` ${word}`;
    empty = false;
  }
  lines.push(line);
  return lines.join('\n');
}

/** --model is required for the commands that run the network. */
export function requireModel(value: string | undefined): string {
  if (!value) throw new CliError('--model is required (a model.safetensors path, a URL, or Reloc3r-512)', 2);
  return value;
}

export function parseRes(value: string): PreprocessMode {
  if (value === '224' || value === '512') return Number(value) as PreprocessMode;
  throw new CliError(`--res must be 224 or 512, got '${value}'`, 2);
}

/** A whole number > 0 (`flag` names the option in the message); undefined stays undefined. */
export function parsePositiveInt(value: string | undefined, flag: string): number | undefined {
  if (value === undefined) return undefined;
  const n = Number(value);
  if (value.trim() === '' || !Number.isInteger(n) || n <= 0)
    throw new CliError(`${flag} must be a positive integer, got '${value}'`, 2);
  return n;
}

export function parseThreads(value: string | undefined): number | undefined {
  return parsePositiveInt(value, '--threads');
}

/** --dtype: the public API's load dtype. */
export function parseDtype(value: string | undefined): Dtype {
  const v = value ?? 'fp32';
  if (v !== 'fp32' && v !== 'fp16' && v !== 'q8') throw new CliError(`--dtype must be fp32, fp16 or q8, got '${v}'`, 2);
  return v;
}

/** --runtime: which ONNX Runtime runs the network in this process. */
export type CliRuntime = 'node' | 'web';

export function parseRuntime(value: string | undefined): CliRuntime {
  const v = value ?? 'node';
  if (v !== 'node' && v !== 'web') throw new CliError(`--runtime must be node or web, got '${v}'`, 2);
  return v;
}

/** The public API's device for a --runtime: onnxruntime-node's CPU provider, or onnxruntime-web's WASM. */
export function deviceForRuntime(runtime: CliRuntime): 'cpu' | 'wasm' {
  return runtime === 'web' ? 'wasm' : 'cpu';
}

/** The OrtRuntime for a --runtime (imported only when chosen, so each runtime package is needed only then). */
export async function ortRuntimeFor(runtime: CliRuntime, threads: number | undefined): Promise<OrtRuntime> {
  if (runtime === 'web')
    return (await import('../src/model/runtime/ort-web.ts')).createOrtWebRuntime({ numThreads: threads });
  return (await import('../src/model/runtime/ort-node.ts')).ortNodeRuntime;
}

/** One side of --keyframes: a 0-based index, or the first / last of however many there turn out to be. */
export type KeyframeRef = number | 'first' | 'last';

/** `I,J` with each side a 0-based index, 'first' or 'last' (spaces around either side allowed). */
export function parseKeyframesOption(value: string): [KeyframeRef, KeyframeRef] {
  const parts = value.split(',').map((s) => s.trim());
  if (parts.length !== 2)
    throw new CliError(`--keyframes must be two 0-based indices I,J (or first,last), got '${value}'`, 2);
  const ref = (s: string): KeyframeRef => {
    if (s === 'first' || s === 'last') return s;
    if (!/^\d+$/.test(s)) throw new CliError(`--keyframes: '${s}' is not a 0-based index, 'first' or 'last'`, 2);
    return Number(s);
  };
  return [ref(parts[0]), ref(parts[1])];
}

/** Indices of the two keyframes among `count` frames or views; the range and order checks are the caller's. */
export function resolveKeyframeRefs(refs: readonly [KeyframeRef, KeyframeRef], count: number): [number, number] {
  const index = (r: KeyframeRef): number => (r === 'first' ? 0 : r === 'last' ? count - 1 : r);
  return [index(refs[0]), index(refs[1])];
}
