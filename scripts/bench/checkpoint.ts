/**
 * The benchmarks' checkpoints: random weights with exactly the official keys and shapes (src/bench/random-checkpoint.ts),
 * generated once into a cache folder and shared by every `reloc3r bench` subcommand:
 *   $RELOC3R_BENCH_DIR (default <os tmpdir>/reloc3r-bench)/random-full-<order>/model.safetensors       fp32, ~1.71 GB
 *   $RELOC3R_BENCH_DIR/random-full-<order>-f16/model.safetensors   the fp32 file through convertFileToFp16, ~0.85 GB
 *   $RELOC3R_BENCH_DIR/random-full-<order>-q8/model.safetensors    the fp32 file through convertCheckpointToQ8, ~0.46 GB
 * A file is reused only when it is exactly what the generator writes (size and header bytes), or for fp16 a
 * complete conversion with the official layout (q8: int8 Linear weights); anything else is written again.
 */
import { existsSync, readFileSync } from 'node:fs';
import { mkdir, open, stat } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { dirname, join } from 'node:path';
import { convertFileToFp16, fileByteWriter } from '../../src/checkpoint/convert-fp16-node.ts';
import { convertCheckpointToQ8 } from '../../src/checkpoint/convert-q8.ts';
import { openFileSource } from '../../src/checkpoint/file-source-node.ts';
import { readWeightIndex } from '../../src/checkpoint/read-weight-index.ts';
import type { WeightIndex } from '../../src/checkpoint/weight-index.ts';
import { validateCheckpoint } from '../../src/model/checkpoint.ts';
import { DEFAULT_RELOC3R_CONFIG } from '../../src/model/config.ts';
import { type RandomCheckpointOrder, randomCheckpointLayout } from '../../src/bench/random-checkpoint.ts';
import { writeRandomCheckpoint } from '../../src/bench/random-checkpoint-node.ts';

export function benchCacheDir(env: Readonly<Record<string, string | undefined>> = process.env): string {
  return env.RELOC3R_BENCH_DIR ?? join(tmpdir(), 'reloc3r-bench');
}

export async function readIndexOfFile(file: string): Promise<WeightIndex> {
  const src = await openFileSource(file);
  try {
    return await readWeightIndex(src);
  } finally {
    await src.close();
  }
}

/** Throws unless the file has exactly the official keys and shapes (and, when given, the official key list file agrees). */
export async function checkOfficialLayout(
  file: string,
  keysFile?: string,
): Promise<{ tensors: number; dtypes: string[]; comparedWith: string | null }> {
  const index = await readIndexOfFile(file);
  try {
    validateCheckpoint(index, { ...DEFAULT_RELOC3R_CONFIG });
  } catch (e) {
    throw new Error(
      `${file} does not have the official keys and shapes (${e instanceof Error ? e.message : String(e)})`,
      { cause: e },
    );
  }
  let comparedWith: string | null = null;
  if (keysFile && existsSync(keysFile)) {
    const official = readFileSync(keysFile, 'utf8')
      .trim()
      .split('\n')
      .map((l) => l.split(' ')[0])
      .sort();
    const got = [...index.tensors.keys()].sort();
    if (official.join('\n') !== got.join('\n')) throw new Error(`${file}: keys differ from ${keysFile}`);
    comparedWith = keysFile;
  }
  return {
    tensors: index.tensors.size,
    dtypes: [...new Set([...index.tensors.values()].map((t) => t.dtype))],
    comparedWith,
  };
}

async function startsWith(file: string, prefix: Uint8Array): Promise<boolean> {
  const fh = await open(file, 'r');
  try {
    const b = new Uint8Array(prefix.byteLength);
    const { bytesRead } = await fh.read(b, 0, b.byteLength, 0);
    return bytesRead === b.byteLength && b.every((x, i) => x === prefix[i]);
  } finally {
    await fh.close();
  }
}

export interface RandomCheckpointRequest {
  /**
   * 'F16': the fp32 file converted by convertFileToFp16 (what a user's fp16 copy is); 'Q8': converted by
   * convertCheckpointToQ8 (what a user's int8 copy is). Default 'F32'.
   */
  dtype?: 'F32' | 'F16' | 'Q8';
  /** Default 'official'. */
  order?: RandomCheckpointOrder;
  /** Default benchCacheDir(). */
  dir?: string;
  log?: (message: string) => void;
}

export interface EnsuredCheckpoint {
  file: string;
  /** How the file was made, for the report. */
  how: string;
  /** Seconds spent writing it in this call (0 when it was reused). */
  madeS: number;
}

/** The random full-size checkpoint of the requested dtype and order, written when missing or not as expected. */
export async function ensureRandomCheckpoint(request: RandomCheckpointRequest = {}): Promise<EnsuredCheckpoint> {
  const order = request.order ?? 'official';
  const dir = request.dir ?? benchCacheDir();
  const log = request.log ?? (() => undefined);
  const config = { ...DEFAULT_RELOC3R_CONFIG };
  const fp32 = join(dir, `random-full-${order}`, 'model.safetensors');
  const layout = randomCheckpointLayout(config, { order });
  const how32 = `random weights, official keys and shapes, ${order} order (src/bench/random-checkpoint.ts)`;
  let madeS = 0;
  const size = (await stat(fp32).catch(() => null))?.size;
  if (size !== layout.size || !(await startsWith(fp32, layout.header))) {
    log(`writing a random full-size checkpoint (${(layout.size / 2 ** 30).toFixed(2)} GiB) to ${fp32} ...`);
    const t0 = performance.now();
    await writeRandomCheckpoint(fp32, config, { order });
    madeS = (performance.now() - t0) / 1000;
  }
  const dtype = request.dtype ?? 'F32';
  if (dtype === 'F32') return { file: fp32, how: how32, madeS };
  const suffix = dtype === 'F16' ? 'f16' : 'q8';
  const copy = join(dir, `random-full-${order}-${suffix}`, 'model.safetensors');
  const how = `${dtype === 'F16' ? 'convertFileToFp16' : 'convertCheckpointToQ8'} of ${fp32} (${how32})`;
  if (existsSync(copy) && madeS === 0) {
    const ok = await checkOfficialLayout(copy).then(
      (l) => (dtype === 'F16' ? l.dtypes.join() === 'F16' : l.dtypes.includes('I8')),
      () => false,
    );
    if (ok) return { file: copy, how, madeS: 0 };
  }
  log(`writing the ${suffix} copy to ${copy} ...`);
  const t0 = performance.now();
  await mkdir(dirname(copy), { recursive: true });
  if (dtype === 'F16') await convertFileToFp16(fp32, copy);
  else {
    const src = await openFileSource(fp32);
    try {
      await convertCheckpointToQ8(src, await fileByteWriter(copy));
    } finally {
      await src.close();
    }
  }
  return { file: copy, how, madeS: (performance.now() - t0) / 1000 };
}
