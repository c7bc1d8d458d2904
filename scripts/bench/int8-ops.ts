/**
 * Where the time of the full-size network goes, fp32 vs int8 (q8), per op type, in onnxruntime-web WASM in Node
 * (the app's kernels): one encoder block (1024 wide, 16 heads) and one decoder block (768 wide, 12 heads, both
 * views) followed by dec_norm + pose head, built by our graph builder from the random full-size checkpoint and its
 * q8 copy, at the real token counts. ORT's profiler gives each node's kernel time (summed per op type, the warm-up
 * run left out); the pair estimate is 2 x 24 encoder blocks + 12 decoder blocks + the head. Each graph also reports
 * the process CPU time per run (min over the runs): with one thread that is the work done, which other jobs on a
 * shared machine do not inflate the way they inflate wall time. Each graph runs in a child process (onnxruntime-web
 * prints the profile to stdout).
 * `reloc3r bench int8-ops [--res 224,512] [--runs 5] [--threads 1] [--out FILE.md]`.
 */
import { spawn } from 'node:child_process';
import { open, writeFile } from 'node:fs/promises';
import { fileURLToPath } from 'node:url';
import { readWeightIndex } from '../../src/checkpoint/read-weight-index.ts';
import { openFileSource } from '../../src/checkpoint/file-source-node.ts';
import { validateCheckpoint } from '../../src/model/checkpoint.ts';
import { DEFAULT_RELOC3R_CONFIG, reloc3rDims } from '../../src/model/config.ts';
import { buildDecoderGraph } from '../../src/model/graph/decoder.ts';
import { buildEncoderGraph } from '../../src/model/graph/encoder.ts';
import { planWeightLayout } from '../../src/model/graph/initializers.ts';
import { ropeTables } from '../../src/model/rope.ts';
import type { Tensor } from '../../src/model/runtime/types.ts';
import { seededRandom } from '../../src/eval/seeded-random.ts';
import { CliError, parseCommandArgs } from '../cli-support.ts';
import { ensureRandomCheckpoint } from './checkpoint.ts';

type Part = 'enc' | 'dec';
type Dtype = 'fp32' | 'q8';
const GRIDS: Record<string, [number, number]> = { '224': [14, 14], '512': [24, 32] };
const RESULT_TAG = '#int8-ops-result ';

interface ChildSpec {
  part: Part;
  dtype: Dtype;
  res: string;
  file: string;
  runs: number;
  threads: number;
}

interface ChildResult {
  /** Kernel ms per run by op type; decoder graphs split into the block and the head (dec_norm + pose head). */
  perOp: Record<'block' | 'head', Record<string, number>>;
  cpuMinMs: number;
  wallMedianMs: number;
}

const median = (a: number[]): number => [...a].sort((p, q) => p - q)[Math.floor(a.length / 2)];

/** Child: build one graph, run it with ORT's profiler on, print the profile (ORT) and one result line. */
async function runChild(spec: ChildSpec): Promise<void> {
  const { createOrtWebRuntime } = await import('../../src/model/runtime/ort-web.ts');
  const config = { ...DEFAULT_RELOC3R_CONFIG };
  const source = await openFileSource(spec.file);
  const index = await readWeightIndex(source, 'model.safetensors');
  const checkpoint = validateCheckpoint(index, config);
  const opts = {
    computeType: 'float32' as const,
    layout: (keys: readonly string[]) => planWeightLayout(checkpoint, keys, 'ranges', 'weights'),
  };
  const built =
    spec.part === 'enc'
      ? buildEncoderGraph(config, checkpoint, opts, { from: 1, to: 2 })
      : buildDecoderGraph({ ...config, decDepth: 1 }, checkpoint, opts);
  const file = await open(spec.file, 'r');
  const externalData = await Promise.all(
    built.layout.parts.map(async (p) => {
      const data = new Uint8Array(p.fileRange[1] - p.fileRange[0]);
      await file.read(data, 0, data.length, p.fileRange[0]);
      return { path: p.path, data };
    }),
  );
  await file.close();
  await source.close();
  const runtime = createOrtWebRuntime({ numThreads: spec.threads });
  const session = await runtime.createSession(built.model, externalData, {
    backend: 'wasm',
    numThreads: spec.threads,
    profiling: true,
  });
  const [rows, cols] = GRIDS[spec.res];
  const n = rows * cols;
  const rand = seededRandom(11);
  const tokens = (width: number) =>
    runtime.float32(
      new Float32Array(n * width).map(() => rand() - 0.5),
      [n, width],
    );
  const dims = reloc3rDims(config);
  const feeds: Record<string, Tensor> = {};
  if (spec.part === 'enc') {
    const r = ropeTables(rows, cols, dims.encHeadDim, config.ropeBase);
    feeds.enc_hidden_in = tokens(config.encEmbedDim);
    feeds.rope_cos = runtime.float32(r.cos, [n, dims.encHeadDim]);
    feeds.rope_sin = runtime.float32(r.sin, [n, dims.encHeadDim]);
  } else {
    const r = ropeTables(rows, cols, dims.decHeadDim, config.ropeBase);
    for (const v of [1, 2]) {
      const t = tokens(config.decEmbedDim);
      feeds[`tokens${v}`] = runtime.float32(t.data as Float32Array, [1, n, config.decEmbedDim]);
      feeds[`rope_cos${v}`] = runtime.float32(r.cos, [n, dims.decHeadDim]);
      feeds[`rope_sin${v}`] = runtime.float32(r.sin, [n, dims.decHeadDim]);
    }
  }
  const cpu: number[] = [];
  const wall: number[] = [];
  for (let i = 0; i <= spec.runs; i++) {
    const c0 = process.cpuUsage();
    const t0 = performance.now();
    await session.run(feeds);
    const c = process.cpuUsage(c0);
    if (i === 0) continue; // warm-up
    wall.push(performance.now() - t0);
    cpu.push((c.user + c.system) / 1000);
  }
  session.endProfiling();
  await session.release();
  process.stdout.write(`${RESULT_TAG}${JSON.stringify({ cpuMinMs: Math.min(...cpu), wallMedianMs: median(wall) })}\n`);
}

interface TraceEvent {
  cat: string;
  name: string;
  ts: number;
  dur: number;
  args?: { op_name?: string };
}

/** Sums the profile's kernel times per op type, per timed run (events after the warm-up run's end). */
function summarise(stdout: string, runs: number): ChildResult {
  const lines = stdout.split('\n').map((l) => l.trim().replace(/,$/, ''));
  const events = lines.filter((l) => l.startsWith('{"cat"')).map((l) => JSON.parse(l) as TraceEvent);
  const resultLine = lines.find((l) => l.startsWith(RESULT_TAG));
  if (!resultLine) throw new Error('the child printed no result');
  const { cpuMinMs, wallMedianMs } = JSON.parse(resultLine.slice(RESULT_TAG.length)) as ChildResult;
  const modelRuns = events.filter((e) => e.name === 'model_run').sort((a, b) => a.ts - b.ts);
  if (modelRuns.length !== runs + 1)
    throw new Error(`expected ${runs + 1} runs in the profile, got ${modelRuns.length}`);
  const warmupEnd = modelRuns[0].ts + modelRuns[0].dur;
  const perOp: ChildResult['perOp'] = { block: {}, head: {} };
  for (const e of events) {
    if (e.cat !== 'Node' || !e.name.endsWith('_kernel_time') || e.ts < warmupEnd || !e.args?.op_name) continue;
    const where = /dec_blocks\.|enc_blocks\./.test(e.name) ? 'block' : 'head';
    perOp[where][e.args.op_name] = (perOp[where][e.args.op_name] ?? 0) + e.dur / 1000 / runs;
  }
  return { perOp, cpuMinMs, wallMedianMs };
}

function runChildProcess(spec: ChildSpec): Promise<ChildResult> {
  const bin = fileURLToPath(new URL('../../bin/reloc3r.mjs', import.meta.url));
  return new Promise((resolve, reject) => {
    const child = spawn(process.execPath, [bin, 'bench', 'int8-ops', '--child', JSON.stringify(spec)], {
      stdio: ['ignore', 'pipe', 'inherit'],
    });
    let out = '';
    child.stdout.setEncoding('utf8').on('data', (d: string) => (out += d));
    child.on('error', reject);
    child.on('close', (code) => {
      if (code !== 0) return reject(new Error(`${spec.part} ${spec.dtype} ${spec.res}: child exited with ${code}`));
      try {
        resolve(summarise(out, spec.runs));
      } catch (e) {
        reject(e instanceof Error ? e : new Error(String(e)));
      }
    });
  });
}

const ms = (v: number | undefined): string => (v === undefined || v < 0.005 ? '' : v.toFixed(v < 10 ? 2 : 1));

/** Markdown for one input size: per op type, block and pair-estimate times, fp32 and int8. */
function report(res: string, r: Record<Part, Record<Dtype, ChildResult>>, encDepth: number, decDepth: number): string {
  const pair = (d: Dtype, op: string) =>
    2 * encDepth * (r.enc[d].perOp.block[op] ?? 0) +
    decDepth * (r.dec[d].perOp.block[op] ?? 0) +
    (r.dec[d].perOp.head[op] ?? 0);
  const ops = new Set<string>();
  for (const p of ['enc', 'dec'] as const)
    for (const d of ['fp32', 'q8'] as const)
      for (const w of ['block', 'head'] as const) Object.keys(r[p][d].perOp[w]).forEach((o) => ops.add(o));
  const sorted = [...ops].sort((a, b) => pair('q8', b) - pair('q8', a));
  const totals = { fp32: 0, q8: 0 };
  for (const op of ops) for (const d of ['fp32', 'q8'] as const) totals[d] += pair(d, op);
  const [rows, cols] = GRIDS[res];
  const lines = [
    `### ${cols * 16}x${rows * 16} (${rows * cols} tokens)`,
    '',
    '| op type | enc block fp32 | enc block int8 | dec block fp32 | dec block int8 | head fp32 | head int8 | pair est. fp32 | pair est. int8 | share of int8 pair |',
    '| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |',
  ];
  for (const op of sorted) {
    lines.push(
      `| ${op} | ${ms(r.enc.fp32.perOp.block[op])} | ${ms(r.enc.q8.perOp.block[op])} | ${ms(r.dec.fp32.perOp.block[op])} | ${ms(r.dec.q8.perOp.block[op])} | ${ms(r.dec.fp32.perOp.head[op])} | ${ms(r.dec.q8.perOp.head[op])} | ${ms(pair('fp32', op))} | ${ms(pair('q8', op))} | ${((100 * pair('q8', op)) / totals.q8).toFixed(1)}% |`,
    );
  }
  const sum = (p: Part, d: Dtype, w: 'block' | 'head') => Object.values(r[p][d].perOp[w]).reduce((a, b) => a + b, 0);
  lines.push(
    `| **all kernels** | ${ms(sum('enc', 'fp32', 'block'))} | ${ms(sum('enc', 'q8', 'block'))} | ${ms(sum('dec', 'fp32', 'block'))} | ${ms(sum('dec', 'q8', 'block'))} | ${ms(sum('dec', 'fp32', 'head'))} | ${ms(sum('dec', 'q8', 'head'))} | ${ms(totals.fp32)} | ${ms(totals.q8)} | int8/fp32 ${(totals.q8 / totals.fp32).toFixed(2)}x |`,
    '',
    `Process CPU time per run (min) / wall (median): encoder block fp32 ${ms(r.enc.fp32.cpuMinMs)} / ${ms(r.enc.fp32.wallMedianMs)} ms, int8 ${ms(r.enc.q8.cpuMinMs)} / ${ms(r.enc.q8.wallMedianMs)} ms (int8/fp32 CPU ${(r.enc.q8.cpuMinMs / r.enc.fp32.cpuMinMs).toFixed(2)}x); decoder block + head fp32 ${ms(r.dec.fp32.cpuMinMs)} / ${ms(r.dec.fp32.wallMedianMs)} ms, int8 ${ms(r.dec.q8.cpuMinMs)} / ${ms(r.dec.q8.wallMedianMs)} ms (${(r.dec.q8.cpuMinMs / r.dec.fp32.cpuMinMs).toFixed(2)}x).`,
    '',
  );
  return lines.join('\n');
}

const positive = (name: string, v: string): number => {
  const n = Number(v);
  if (!Number.isInteger(n) || n < 1) throw new CliError(`--${name} must be a positive integer, got '${v}'`, 2);
  return n;
};

export async function runBenchInt8Ops(argv: string[]): Promise<number> {
  const { values } = parseCommandArgs('bench int8-ops', argv, {
    options: {
      res: { type: 'string', default: '224,512' },
      runs: { type: 'string', default: '5' },
      threads: { type: 'string', default: '1' },
      out: { type: 'string' },
      child: { type: 'string' },
    },
  });
  if (values.child) {
    await runChild(JSON.parse(values.child) as ChildSpec);
    return 0;
  }
  const resList = values.res.split(',');
  for (const r of resList) if (!GRIDS[r]) throw new CliError(`--res takes 224 and/or 512, got '${r}'`, 2);
  const runs = positive('runs', values.runs);
  const threads = positive('threads', values.threads);
  const log = (m: string) => console.error(m);
  const files: Record<Dtype, string> = {
    fp32: (await ensureRandomCheckpoint({ log })).file,
    q8: (await ensureRandomCheckpoint({ dtype: 'Q8', log })).file,
  };
  const sections: string[] = [];
  for (const res of resList) {
    const r = { enc: {}, dec: {} } as Record<Part, Record<Dtype, ChildResult>>;
    for (const part of ['enc', 'dec'] as const) {
      for (const dtype of ['fp32', 'q8'] as const) {
        log(`${part} ${dtype} ${res} ...`);
        r[part][dtype] = await runChildProcess({ part, dtype, res, file: files[dtype], runs, threads });
      }
    }
    sections.push(report(res, r, DEFAULT_RELOC3R_CONFIG.encDepth, DEFAULT_RELOC3R_CONFIG.decDepth));
  }
  const text = [
    `onnxruntime-web WASM in Node, ${threads} thread(s), ${runs} timed runs after a warm-up, kernel ms per run from ORT's profiler (wall time of each node); random full-size weights (${files.fp32}, q8 copy ${files.q8}).`,
    '',
    ...sections,
  ].join('\n');
  console.log(text);
  if (values.out) await writeFile(values.out, `${text}\n`);
  return 0;
}
