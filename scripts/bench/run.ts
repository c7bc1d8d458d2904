/**
 * `npm run bench` (= `reloc3r bench`): the full-size architecture, side by side in one invocation, on
 * onnxruntime-node CPU, onnxruntime-web WASM in Node and Chromium WASM (threads, cross-origin isolated), at 224x224
 * and 512x384; stage medians, ratios to onnxruntime-node, peak memory and session-create time; fp16-checkpoint
 * load figures; video frames/s with and without the keyframe token cache (`reloc3r bench localize`). Writes
 * results/bench-<date>.md and .json. Backends run one after the other (never in parallel), each Node one in its
 * own process.
 */
import { spawn } from 'node:child_process';
import { mkdirSync, readFileSync, statSync, writeFileSync } from 'node:fs';
import { cpus } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { parseArgs } from 'node:util';
import {
  summarizeRuns,
  type BackendBenchRun,
  type PairBenchResult,
  type PairRunTimings,
} from '../../src/bench/stages.ts';
import type { BenchConfig } from '../../web/bench/protocol.ts';
import { CliError } from '../cli-support.ts';
import { startChromiumHost, type ChromiumHost } from './chromium.ts';
import { fp16CopyOf, q8CopyOf } from '../../src/weights/fp16-copy-node.ts';
import { checkOfficialLayout, ensureRandomCheckpoint } from './checkpoint.ts';
import { machineInfo, withSamplingPaused } from './machine.ts';
import { startNodeBackend, type SteppedBackend } from './stepped.ts';
import { BENCH_USAGE } from './usage.ts';
import {
  BASELINE_ID,
  renderMarkdown,
  renderTables,
  machineLine,
  type BenchReport,
  type Int8KernelFloor,
  type VideoBenchRow,
} from './report.ts';
import { errorMessage } from '../../src/common/error-message.ts';

const repoRoot = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const sharedDir = resolve(repoRoot, '../shared');
const log = (s: string): void => void process.stderr.write(`${s}\n`);

interface Options {
  modes: (224 | 512)[];
  backends: string[];
  runs: number;
  warmup: number;
  threads: number;
  chromiumThreads: number[];
  fp16: boolean;
  /** int8 (q8) rows: onnxruntime-node and Chromium WASM on the checkpoint's int8 copy. */
  int8: boolean;
  /** Only the int8 rows and the fp32 rows they are compared with. */
  int8Only: boolean;
  video: boolean;
  videoQueries: number;
  videoRounds: number;
  quick: boolean;
  checkpoint: string | undefined;
  out: string;
  write: boolean;
  updateReadme: boolean;
  json: boolean;
  /** Re-render this saved JSON report instead of running. */
  render: string | undefined;
}

const positiveInt = (name: string, v: string, min = 1): number => {
  const n = Number(v);
  if (!Number.isInteger(n) || n < min) throw new CliError(`--${name} must be an integer >= ${min}, got '${v}'`, 2);
  return n;
};

export function parseBenchArgs(argv: string[], cores = cpus().length): Options {
  let values;
  try {
    ({ values } = parseArgs({
      args: argv,
      options: {
        res: { type: 'string' },
        backends: { type: 'string', default: 'node,wasm,chromium' },
        runs: { type: 'string' },
        warmup: { type: 'string', default: '1' },
        threads: { type: 'string' },
        'chromium-threads': { type: 'string' },
        'no-fp16': { type: 'boolean', default: false },
        'no-int8': { type: 'boolean', default: false },
        'int8-only': { type: 'boolean', default: false },
        'no-video': { type: 'boolean', default: false },
        'video-queries': { type: 'string' },
        'video-rounds': { type: 'string' },
        quick: { type: 'boolean', default: false },
        checkpoint: { type: 'string' },
        out: { type: 'string', default: join(repoRoot, 'results') },
        'no-write': { type: 'boolean', default: false },
        'update-readme': { type: 'boolean', default: false },
        json: { type: 'boolean', default: false },
        render: { type: 'string' },
      },
    }));
  } catch (e) {
    throw new CliError(`${errorMessage(e)} (see reloc3r bench --help)`, 2);
  }
  const quick = values.quick;
  const modes = (values.res ?? (quick ? '224' : '224,512')).split(',').map((r) => {
    if (r !== '224' && r !== '512') throw new CliError(`--res takes 224 and/or 512, got '${r}'`, 2);
    return Number(r) as 224 | 512;
  });
  const backends = values.backends.split(',').map((b) => b.trim());
  for (const b of backends)
    if (!['node', 'wasm', 'chromium'].includes(b))
      throw new CliError(`unknown backend '${b}' (node, wasm, chromium)`, 2);
  const appThreads = Math.max(1, Math.min(4, Math.ceil(cores / 2)));
  const chromiumThreads = values['chromium-threads']
    ? values['chromium-threads'].split(',').map((t) => positiveInt('chromium-threads', t))
    : [...new Set([cores, appThreads])];
  return {
    modes: [...new Set(modes)],
    backends,
    runs: positiveInt('runs', values.runs ?? (quick ? '1' : '3')),
    warmup: positiveInt('warmup', values.warmup, 0),
    threads: values.threads ? positiveInt('threads', values.threads) : cores,
    chromiumThreads,
    fp16: !values['no-fp16'] && !quick,
    int8: !values['no-int8'] || values['int8-only'],
    int8Only: values['int8-only'],
    video: !values['no-video'],
    videoQueries: positiveInt('video-queries', values['video-queries'] ?? (quick ? '2' : '3')),
    videoRounds: positiveInt('video-rounds', values['video-rounds'] ?? (quick ? '1' : '2')),
    quick,
    checkpoint: values.checkpoint,
    out: resolve(values.out),
    write: !values['no-write'],
    updateReadme: values['update-readme'],
    json: values.json,
    render: values.render,
  };
}

/** Runs a script (tsx) in a child process; its stderr is forwarded line by line, its stdout parsed as one JSON object. */
function runJsonChild<T>(script: string, args: string[], label: string): Promise<T> {
  return new Promise((resolvePromise, reject) => {
    const child = spawn(process.execPath, ['--import', 'tsx', join(repoRoot, script), ...args], {
      cwd: repoRoot,
      stdio: ['ignore', 'pipe', 'pipe'],
    });
    let out = '';
    let err = '';
    child.stdout.on('data', (d: Buffer) => (out += d.toString()));
    child.stderr.on('data', (d: Buffer) => {
      err += d.toString();
      const lines = err.split('\n');
      err = lines.pop() ?? '';
      for (const l of lines) if (l.trim()) log(`  ${label}: ${l}`);
    });
    child.on('error', reject);
    child.on('close', (code) => {
      if (err.trim()) log(`  ${label}: ${err}`);
      const last = out.trim().split('\n').pop() ?? '';
      if (code !== 0) return reject(new Error(`${label} exited with ${code}`));
      try {
        resolvePromise(JSON.parse(last) as T);
      } catch {
        reject(new Error(`${label} printed no JSON result`));
      }
    });
  });
}

/** One backend's pair timings per input size, warm-up runs apart. */
export class Samples {
  private readonly timedRuns = new Map<number, PairRunTimings[]>();
  private readonly warmRuns = new Map<number, PairRunTimings[]>();
  finite = true;

  add(mode: number, r: { timings: PairRunTimings; finite: boolean }, warmup: boolean): void {
    const m = warmup ? this.warmRuns : this.timedRuns;
    m.set(mode, [...(m.get(mode) ?? []), r.timings]);
    this.finite &&= r.finite;
  }

  timed(mode: number): PairRunTimings[] {
    return this.timedRuns.get(mode) ?? [];
  }

  results(modes: readonly (224 | 512)[], warmup: number): PairBenchResult[] {
    return modes
      .filter((m) => this.timed(m).length > 0)
      .map((mode) => {
        const runs = this.timed(mode);
        return {
          mode,
          inputShape: runs[0].inputShape,
          warmup,
          runs,
          warmupRuns: this.warmRuns.get(mode) ?? [],
          stages: summarizeRuns(runs),
          finite: this.finite,
        };
      });
  }
}

/** The int8 copy of the benchmark checkpoint: the random one's (made once in the bench folder) or a q8CopyOf. */
async function int8Checkpoint(checkpoint: string, o: Options): Promise<{ file: string; how: string }> {
  if (!o.checkpoint) return ensureRandomCheckpoint({ dtype: 'Q8', log });
  const source = { weightsPath: checkpoint, configJson: null, label: checkpoint, notice: null };
  return { file: (await q8CopyOf(source)).weightsPath, how: `int8 copy of ${checkpoint} (q8CopyOf)` };
}

/** One pair on a backend, with memory sampling paused meanwhile (it would take CPU from the timed run). */
const timedPair = (b: SteppedBackend, mode: 224 | 512): ReturnType<SteppedBackend['pair']> =>
  withSamplingPaused(() => b.pair(mode));

const IMAGES = ['tum-fr3-long-office-1341847980.722988.jpg', 'tum-fr3-long-office-1341847982.730674.jpg'];

interface LocalizeJson {
  resolution: string;
  mode: string;
  queriesPerRun: number;
  rounds: number;
  cached: { framesPerSecond: number };
  naive: { framesPerSecond: number };
  speedup: number;
  ceiling: { opCount: number; fromMeasuredPasses: number };
  maxPoseDiffCachedVsNaive: number;
}

async function videoRow(checkpoint: string, mode: 224 | 512, o: Options): Promise<VideoBenchRow> {
  const r = await runJsonChild<LocalizeJson>(
    'bin/reloc3r.mjs',
    [
      'bench',
      'localize',
      '--json',
      '--checkpoint',
      checkpoint,
      '--res',
      String(mode),
      '--queries',
      String(o.videoQueries),
      '--rounds',
      String(o.videoRounds),
      '--threads',
      String(o.threads),
    ],
    `video-${mode}`,
  );
  // bench localize writes HxW; the tables write WxH.
  const [h, w] = r.resolution.split('x');
  return {
    resolution: `${w}x${h}`,
    mode: r.mode,
    queriesPerRun: r.queriesPerRun,
    rounds: r.rounds,
    cachedFramesPerSecond: r.cached.framesPerSecond,
    naiveFramesPerSecond: r.naive.framesPerSecond,
    speedup: r.speedup,
    ceilingOpCount: r.ceiling.opCount,
    ceilingMeasured: r.ceiling.fromMeasuredPasses,
    maxPoseDiff: r.maxPoseDiffCachedVsNaive,
  };
}

const README_START = '<!-- bench:start -->';
const README_END = '<!-- bench:end -->';

/** Replaces the README's marked benchmark section (or appends one) with this run's tables and machine. */
export function readmeSection(report: BenchReport, resultsFile: string): string {
  return [
    README_START,
    `Latest run (${report.date}, \`${report.command}\`; per-stage ratios, fp16 load figures and JSON in [${resultsFile}](${resultsFile})) on ${machineLine(report.machine)}; ` +
      `full-size architecture with random weights, medians of ${report.options.runs} runs. Timings on this shared 2-core VM are noisy (other jobs ran); each "vs node" ratio comes from rounds that alternated that backend with onnxruntime-node.`,
    '',
    renderTables(report, { short: true }).replace(/^### /gm, '#### '),
    README_END,
  ].join('\n');
}

export async function runBench(argv: string[]): Promise<number> {
  if (argv.includes('--help') || argv.includes('-h')) {
    process.stdout.write(`${BENCH_USAGE}\n`);
    return 0;
  }
  const o = parseBenchArgs(argv);
  if (o.render) {
    const report = JSON.parse(readFileSync(o.render, 'utf8')) as BenchReport;
    if (report.kind !== 'reloc3r-bench') throw new CliError(`${o.render} is not a reloc3r bench report`);
    return writeReport(report, o, resolve(o.render).replace(/\.json$/, ''));
  }
  const t0 = performance.now();
  const machine = machineInfo(repoRoot);
  log(`machine: ${machineLine(machine)}; load average ${machine.loadAverage}`);
  const checkpoint = o.checkpoint ? resolve(o.checkpoint) : (await ensureRandomCheckpoint({ log })).file;
  const layout = await checkOfficialLayout(checkpoint, join(sharedDir, 'golden', 'keys-reloc3r-full.txt'));
  const layoutCheck = `${layout.tensors} tensors, ${layout.dtypes.join('/')}, keys and shapes = the official architecture${layout.comparedWith ? ' and keys-reloc3r-full.txt' : ''}`;
  log(`checkpoint: ${checkpoint} (${layoutCheck})`);
  const errors: string[] = [];
  const attempt = async <T>(what: string, fn: () => Promise<T>): Promise<T | null> => {
    try {
      return await fn();
    } catch (e) {
      const msg = `${what}: ${errorMessage(e)}`;
      log(msg);
      errors.push(msg);
      return null;
    }
  };
  const description =
    'full-size Reloc3r architecture (ViT-L/16 encoder, 24 blocks; ViT-B decoder, 12 blocks; pose head), ' +
    (o.checkpoint ? 'the given checkpoint' : 'random fp32 weights with the official key layout');
  const images = IMAGES.map((f) => join(repoRoot, 'public/examples', f));
  const nodeOpts = { repoRoot, images, threads: o.threads, log };
  const weightFiles = new Map([['fp32.safetensors', checkpoint]]);
  let host: ChromiumHost | null = null;
  const chromiumHost = async (): Promise<ChromiumHost> =>
    (host ??= await startChromiumHost(repoRoot, weightFiles, log));
  const chromiumConfig = (threads: number): BenchConfig => ({
    id: `chromium-wasm-${threads}t`,
    label: `Chromium WASM, ${threads} thread${threads > 1 ? 's' : ''}`,
    backend: 'wasm',
    computeType: 'float32',
    threads,
    // The app's read of its OPFS cache: access handles into one reused buffer.
    weightsReading: 'sync-access-handle',
  });
  const openChromium = async (config: BenchConfig, weights: string): Promise<SteppedBackend> => {
    // Weights from an OPFS File, as the app reads its cache (Range requests would measure the bench's HTTP reads).
    const b = await (await chromiumHost()).open({ config, weights, modelLabel: description, weightsFrom: 'opfs' });
    machine.chromium = `Chromium ${b.browserVersion}`;
    return b;
  };
  // Each contender is one or more backends held open together and stepped round-robin with onnxruntime-node, so
  // that the load of a shared machine hits every side of each ratio alike. An int8 member's reference is the fp32
  // backend it names, from the same rounds ('node-cpu': onnxruntime-node itself).
  interface Member {
    id: string;
    label: string;
    open: () => Promise<SteppedBackend>;
    int8Of?: string;
  }
  const contenders: { label: string; members: Member[] }[] = [];
  const q8File = o.int8 ? await attempt('int8 checkpoint', () => int8Checkpoint(checkpoint, o)) : null;
  if (q8File) weightFiles.set('q8.safetensors', q8File.file);
  if (o.backends.includes('wasm') && !o.int8Only) {
    contenders.push({
      label: 'onnxruntime-web WASM (Node)',
      members: [
        {
          id: 'node-wasm',
          label: 'onnxruntime-web WASM (Node)',
          open: () =>
            startNodeBackend({
              ...nodeOpts,
              which: 'web',
              checkpoint,
              id: 'node-wasm',
              label: 'onnxruntime-web WASM (Node)',
            }),
        },
      ],
    });
  }
  if (o.backends.includes('chromium')) {
    o.chromiumThreads.forEach((t, i) => {
      const c = chromiumConfig(t);
      const members: Member[] = [{ id: c.id, label: c.label, open: () => openChromium(c, 'fp32.safetensors') }];
      // int8 beside the first thread count's fp32 row: both pages open, stepped in the same rounds.
      if (i === 0 && q8File) {
        const q = { ...c, id: `${c.id}-q8`, label: `${c.label}, int8` };
        members.push({ id: q.id, label: q.label, open: () => openChromium(q, 'q8.safetensors'), int8Of: c.id });
      }
      if (i === 0 || !o.int8Only) contenders.push({ label: members.map((m) => m.label).join(' + '), members });
    });
  }
  if (o.backends.includes('node') && q8File) {
    const label = 'onnxruntime-node CPU, int8';
    contenders.push({
      label,
      members: [
        {
          id: 'node-cpu-q8',
          label,
          int8Of: BASELINE_ID,
          open: () =>
            startNodeBackend({ ...nodeOpts, which: 'node', checkpoint: q8File.file, id: 'node-cpu-q8', label }),
        },
      ],
    });
  }

  const backends: BackendBenchRun[] = [];
  const int8: BackendBenchRun[] = [];
  const pairedBaseline: Record<string, PairBenchResult[]> = {};
  const int8Reference: Record<string, PairBenchResult[]> = {};
  const base = o.backends.includes('node')
    ? await attempt('onnxruntime-node CPU', () =>
        startNodeBackend({ ...nodeOpts, which: 'node', checkpoint, id: BASELINE_ID, label: 'onnxruntime-node CPU' }),
      )
    : null;
  const baseSamples = new Samples();
  if (base) {
    log('== onnxruntime-node CPU: warm-up');
    for (const mode of o.modes)
      for (let w = 0; w < o.warmup; w++) baseSamples.add(mode, await timedPair(base, mode), true);
  }
  const rounds = contenders.length === 0 && base ? [{ label: 'onnxruntime-node CPU', members: [] }] : contenders;
  for (const c of rounds) {
    log(base && c.members.length ? `== ${c.label}, alternating with onnxruntime-node CPU` : `== ${c.label}`);
    const opened: { member: Member; backend: SteppedBackend; samples: Samples }[] = [];
    for (const member of c.members) {
      const x = await attempt(member.label, member.open);
      if (!x) continue;
      log(`  ${x.id}: sessions created in ${(x.sessionCreateMs / 1000).toFixed(1)} s`);
      opened.push({ member, backend: x, samples: new Samples() });
    }
    if (c.members.length && !opened.length) continue;
    const theirs = new Samples();
    let failure: string | undefined;
    try {
      for (const mode of o.modes) {
        for (const { backend: x, samples } of opened)
          for (let w = 0; w < o.warmup; w++) samples.add(mode, await timedPair(x, mode), true);
        const sides = [null, ...opened];
        for (let k = 0; k < o.runs; k++) {
          // Round-robin, starting one later each round (two sides: the order swaps every round).
          const order = sides.map((_, i) => sides[(i + k) % sides.length]);
          for (const side of order) {
            const b = side ? side.backend : base;
            if (!b) continue;
            const r = await timedPair(b, mode);
            (side ? side.samples : theirs).add(mode, r, false);
            log(`  ${b.id} ${mode}: round ${k + 1}/${o.runs}: pair ${(r.timings.pairMs / 1000).toFixed(2)} s`);
          }
        }
      }
    } catch (e) {
      failure = errorMessage(e);
      log(`${c.label}: ${failure}`);
    }
    for (const mode of o.modes)
      for (const t of theirs.timed(mode)) baseSamples.add(mode, { timings: t, finite: theirs.finite }, false);
    for (const { member, backend: x, samples } of opened) {
      const end = failure ? (x.kill(), null) : await attempt(`${member.label} (finish)`, () => x.finish());
      const row: BackendBenchRun = {
        id: x.id,
        label: x.label,
        runtime: x.runtime,
        backend: x.backend,
        computeType: 'float32',
        weightDtypes: end?.weightDtypes ?? x.weightDtypes,
        threads: x.threads,
        sessionCreateMs: x.sessionCreateMs,
        peakMemoryMb: end?.peakMemoryMb ?? null,
        memoryNote: end?.memoryNote ?? 'not measured',
        results: samples.results(o.modes, o.warmup),
        ...(failure ? { error: failure } : {}),
      };
      (member.int8Of ? int8 : backends).push(row);
      if (base) pairedBaseline[x.id] = theirs.results(o.modes, 0);
      if (member.int8Of) {
        const ref = member.int8Of === BASELINE_ID ? theirs : opened.find((m) => m.member.id === member.int8Of)?.samples;
        if (ref) int8Reference[x.id] = ref.results(o.modes, 0);
      }
    }
  }
  if (base) {
    const end = await attempt('onnxruntime-node CPU (finish)', () => base.finish());
    backends.unshift({
      id: base.id,
      label: base.label,
      runtime: base.runtime,
      backend: base.backend,
      computeType: 'float32',
      weightDtypes: base.weightDtypes,
      threads: base.threads,
      sessionCreateMs: base.sessionCreateMs,
      peakMemoryMb: end?.peakMemoryMb ?? null,
      memoryNote: end?.memoryNote ?? 'not measured',
      results: baseSamples.results(o.modes, o.warmup),
    });
  }

  // fp16 checkpoint with fp32 compute (cast folded at load): session creation and memory, one backend at a time.
  const fp16: BackendBenchRun[] = [];
  let fp16Source: string | null = null;
  if (o.fp16 && !o.int8Only) {
    log('== fp16 checkpoint, upcast at load');
    const made = await attempt('fp16 checkpoint', async () => {
      if (!o.checkpoint) return ensureRandomCheckpoint({ dtype: 'F16', log });
      const source = { weightsPath: checkpoint, configJson: null, label: checkpoint, notice: null };
      return { file: (await fp16CopyOf(source)).weightsPath, how: `fp16 copy of ${checkpoint} (fp16CopyOf)` };
    });
    if (made) {
      fp16Source = made.how;
      weightFiles.set('fp16.safetensors', made.file);
      const openers: { label: string; open: () => Promise<SteppedBackend> }[] = [];
      if (o.backends.includes('node'))
        openers.push({
          label: 'onnxruntime-node CPU',
          open: () =>
            startNodeBackend({
              ...nodeOpts,
              which: 'node',
              checkpoint: made.file,
              id: 'node-cpu-f16',
              label: 'onnxruntime-node CPU',
            }),
        });
      if (o.backends.includes('wasm'))
        openers.push({
          label: 'onnxruntime-web WASM (Node)',
          open: () =>
            startNodeBackend({
              ...nodeOpts,
              which: 'web',
              checkpoint: made.file,
              id: 'node-wasm-f16',
              label: 'onnxruntime-web WASM (Node)',
            }),
        });
      if (o.backends.includes('chromium')) {
        const c = chromiumConfig(o.chromiumThreads[0]);
        openers.push({ label: c.label, open: () => openChromium({ ...c, id: `${c.id}-f16` }, 'fp16.safetensors') });
      }
      for (const op of openers) {
        const b = await attempt(`fp16 ${op.label}`, op.open);
        const end = b ? await attempt(`fp16 ${op.label} (finish)`, () => b.finish()) : null;
        if (b && end) {
          fp16.push({
            id: b.id,
            label: b.label,
            runtime: b.runtime,
            backend: b.backend,
            computeType: 'float32',
            weightDtypes: end.weightDtypes ?? b.weightDtypes,
            threads: b.threads,
            sessionCreateMs: b.sessionCreateMs,
            peakMemoryMb: end.peakMemoryMb,
            memoryNote: end.memoryNote,
            results: [],
          });
        }
      }
    }
  }
  // What the int8 kernels alone gain in Chromium (no attention, LayerNorm or head): the floor of the int8 rows' ratio.
  let int8Kernels: Int8KernelFloor | null = null;
  if (q8File && o.backends.includes('chromium')) {
    log("== int8 kernels alone: the app's thread calibration in Chromium");
    const threads = [...new Set([1, ...o.chromiumThreads])].sort((a, b) => a - b);
    const runs = Math.max(7, 2 * o.runs + 1);
    const timings = await attempt('int8 kernel calibration', async () =>
      (await chromiumHost()).calibrate(threads, runs),
    );
    if (timings) int8Kernels = { runs, timings };
  }
  await (host as ChromiumHost | null)?.close();

  const video: VideoBenchRow[] = [];
  if (o.video && !o.int8Only) {
    for (const mode of o.modes) {
      log(`== video localization ${mode}, onnxruntime-node CPU`);
      const r = await attempt(`video ${mode}`, () => videoRow(checkpoint, mode, o));
      if (r) video.push(r);
    }
  }
  const date = new Date().toISOString().slice(0, 10);
  const report: BenchReport = {
    kind: 'reloc3r-bench',
    version: 1,
    date,
    createdAt: new Date().toISOString(),
    command: `npm run bench${argv.length ? ` -- ${argv.join(' ')}` : ''}`,
    machine,
    model: { description, checkpoint, bytes: statSync(checkpoint).size, layoutCheck },
    images: IMAGES.map((f) => `public/examples/${f}`),
    options: {
      modes: o.modes,
      runs: o.runs,
      warmup: o.warmup,
      threads: o.threads,
      chromiumThreads: o.chromiumThreads,
      backends: o.backends,
    },
    backends,
    pairedBaseline,
    int8,
    int8Reference,
    int8Source: q8File?.how ?? null,
    int8Kernels,
    fp16,
    fp16Source,
    video,
    errors,
    wallSeconds: (performance.now() - t0) / 1000,
    loadAverageEnd: machineInfo(repoRoot).loadAverage,
  };
  return writeReport(report, o, join(o.out, `bench-${date}${o.quick ? '-quick' : ''}`));
}

function writeReport(report: BenchReport, o: Options, base: string): number {
  const markdown = renderMarkdown(report);
  if (o.write) {
    mkdirSync(dirname(base), { recursive: true });
    if (!o.render) writeFileSync(`${base}.json`, `${JSON.stringify(report, null, 1)}\n`);
    writeFileSync(`${base}.md`, `${markdown}\n`);
    log(`wrote ${base}.md${o.render ? '' : ` and ${base}.json`}`);
    if (o.updateReadme) {
      const readme = join(repoRoot, 'README.md');
      const text = readFileSync(readme, 'utf8');
      const rel = `${base.slice(repoRoot.length + 1)}.md`;
      const section = readmeSection(report, rel);
      const a = text.indexOf(README_START);
      const b = text.indexOf(README_END);
      const next =
        a >= 0 && b > a
          ? text.slice(0, a) + section + text.slice(b + README_END.length)
          : `${text.trimEnd()}\n\n## Benchmark\n\n${section}\n`;
      writeFileSync(readme, next);
      log('updated the README benchmark section');
    }
  }
  process.stdout.write(o.json ? `${JSON.stringify(report)}\n` : `${markdown}\n`);
  return report.backends.length > 0 && report.backends.every((b) => !b.error) && report.errors.length === 0 ? 0 : 1;
}
