/**
 * The `npm run bench` report: one JSON object (BenchReport) and its markdown rendering (renderMarkdown), written
 * side by side as results/bench-<date>.json and .md. Ratios are each backend's median over onnxruntime-node's
 * median for the same stage and input, measured in the same run.
 */
import {
  formatMs,
  formatRatio,
  sizeLabel,
  type BackendBenchRun,
  type BenchStage,
  type PairBenchResult,
} from '../../src/bench/stages.ts';
import type { MachineInfo } from './machine.ts';
import type { ThreadTiming } from '../../src/worker/thread-choice.ts';

/**
 * The int8 kernels alone in Chromium: the app's thread calibration (the Linear layers of one ViT-L block at 196
 * tokens, fp32 Gemm and int8 DynamicQuantizeMatMul timed alternately in one worker; medians of `runs`) per thread
 * count. Their int8/fp32 is the floor of the int8 rows' pair ratio, since everything else runs in fp32 in both.
 */
export interface Int8KernelFloor {
  runs: number;
  timings: ThreadTiming[];
}

export interface VideoBenchRow {
  resolution: string;
  /** 'pair' (each query against both keyframes) or 'seq'. */
  mode: string;
  queriesPerRun: number;
  rounds: number;
  cachedFramesPerSecond: number;
  naiveFramesPerSecond: number;
  speedup: number;
  /** Upper bound of the speed-up from operation counts. */
  ceilingOpCount: number;
  /** From the measured encoder and decoder pass times. */
  ceilingMeasured: number;
  maxPoseDiff: number;
}

export interface BenchReport {
  kind: 'reloc3r-bench';
  version: 1;
  /** YYYY-MM-DD (UTC) */
  date: string;
  createdAt: string;
  command: string;
  machine: MachineInfo;
  model: { description: string; checkpoint: string; bytes: number; layoutCheck: string };
  images: string[];
  options: {
    modes: (224 | 512)[];
    runs: number;
    warmup: number;
    threads: number;
    chromiumThreads: number[];
    backends: string[];
  };
  /** fp32 rows, onnxruntime-node first (its results: all its timed pairs, from every alternation). */
  backends: BackendBenchRun[];
  /**
   * Per backend id: onnxruntime-node's pairs from the rounds it alternated with that backend. Ratios use these
   * (same rounds, same machine load); absent in reports from before alternation.
   */
  pairedBaseline?: Record<string, PairBenchResult[]>;
  /**
   * int8 rows (the checkpoint's q8 copy): each stepped in the same rounds as onnxruntime-node and as the fp32 row it
   * is compared with (absent in reports from before int8 rows).
   */
  int8?: BackendBenchRun[];
  /** Per int8 row id: its fp32 counterpart's pairs from those same rounds. */
  int8Reference?: Record<string, PairBenchResult[]>;
  /** How the int8 file was made. */
  int8Source?: string | null;
  /** The int8 kernels alone in Chromium (absent in reports from before it, or without Chromium rows). */
  int8Kernels?: Int8KernelFloor | null;
  /** fp16 checkpoint loaded with fp32 compute (cast at load): session creation and memory only. */
  fp16: BackendBenchRun[];
  fp16Source: string | null;
  video: VideoBenchRow[];
  /** Failures of whole parts of the run (a backend that did not start, the video bench missing, ...). */
  errors: string[];
  wallSeconds: number;
  /** 1-minute load average when the run ended. */
  loadAverageEnd?: number | null;
}

const STAGE_COLUMNS: [BenchStage, string][] = [
  ['preprocess', 'Preprocess / image'],
  ['encoder', 'Encoder / image'],
  ['decoderHead', 'Decoder + head'],
  ['posesAveraging', 'SVD + motion avg.'],
  ['pair', 'Whole pair'],
];

export const BASELINE_ID = 'node-cpu';

function resultFor(run: BackendBenchRun, mode: number): PairBenchResult | undefined {
  return run.results.find((r) => r.mode === mode);
}

/**
 * Median of `stage` for `run` over onnxruntime-node's median for the same stage and input: node's pairs from the
 * rounds alternated with `run` when the report has them, else all of node's pairs; NaN when either is missing.
 */
export function ratioToNode(
  report: Pick<BenchReport, 'backends' | 'pairedBaseline'>,
  run: BackendBenchRun,
  mode: number,
  stage: BenchStage,
): number {
  const paired = report.pairedBaseline?.[run.id]?.find((r) => r.mode === mode);
  const base = report.backends.find((b) => b.id === BASELINE_ID);
  const a = resultFor(run, mode)?.stages[stage].medianMs;
  const b = paired ? paired.stages[stage].medianMs : base ? resultFor(base, mode)?.stages[stage].medianMs : undefined;
  return a !== undefined && b !== undefined && b > 0 ? a / b : NaN;
}

const mib = (v: number | null): string => (v === null || !Number.isFinite(v) ? '–' : `${v} MiB`);
const memoryKind = (run: BackendBenchRun): string =>
  run.memoryNote.startsWith('Chromium') ? 'tree PSS' : run.memoryNote.includes('VmHWM') ? 'RSS' : '';

function row(cells: string[]): string {
  return `| ${cells.join(' | ')} |`;
}

function stageTable(report: BenchReport, mode: 224 | 512): string[] {
  const runs = report.backends.filter((r) => resultFor(r, mode));
  if (runs.length === 0) return [];
  const shape = resultFor(runs[0], mode)!.inputShape;
  const lines = [
    `### ${sizeLabel(shape)} (W x H; ${mode === 224 ? '224 mode' : '512 mode, landscape'})`,
    '',
    row([
      'Backend',
      'Threads',
      'Session create',
      ...STAGE_COLUMNS.map(([, t]) => t),
      report.pairedBaseline ? 'Pair vs node (same rounds)' : 'Pair vs node',
      'Peak memory',
    ]),
    row(Array(STAGE_COLUMNS.length + 5).fill('---')),
  ];
  for (const run of runs) {
    const r = resultFor(run, mode)!;
    lines.push(
      row([
        run.label,
        run.threads === null ? 'default' : String(run.threads),
        formatMs(run.sessionCreateMs),
        ...STAGE_COLUMNS.map(([s]) => formatMs(r.stages[s].medianMs)),
        run.id === BASELINE_ID ? '1.00x' : formatRatio(ratioToNode(report, run, mode, 'pair')),
        `${mib(run.peakMemoryMb)} ${memoryKind(run)}`.trim(),
      ]),
    );
  }
  return [...lines, ''];
}

function ratioTable(report: BenchReport): string[] {
  const stages: BenchStage[] = ['preprocess', 'encoder', 'decoderHead', 'posesAveraging', 'pair'];
  const lines = [
    row(['Backend', 'Input', 'Preprocess', 'Encoder', 'Decoder + head', 'SVD + motion avg.', 'Whole pair']),
    row(Array(7).fill('---')),
  ];
  let any = false;
  for (const mode of report.options.modes) {
    for (const run of report.backends) {
      const r = resultFor(run, mode);
      if (!r || run.id === BASELINE_ID) continue;
      any = true;
      lines.push(
        row([run.label, sizeLabel(r.inputShape), ...stages.map((s) => formatRatio(ratioToNode(report, run, mode, s)))]),
      );
    }
  }
  return any ? [...lines, ''] : [];
}

/** The fp32 row an int8 row is compared with: onnxruntime-node's for its int8 row, else the same id without -q8. */
export function int8Counterpart(
  report: Pick<BenchReport, 'backends'>,
  run: BackendBenchRun,
): BackendBenchRun | undefined {
  const id = run.id === `${BASELINE_ID}-q8` ? BASELINE_ID : run.id.replace(/-q8$/, '');
  return report.backends.find((b) => b.id === id);
}

/** Median whole pair of an int8 row over its fp32 counterpart's median from the same rounds; NaN when missing. */
export function int8Ratio(
  report: Pick<BenchReport, 'int8Reference'>,
  run: BackendBenchRun,
  mode: number,
  stage: BenchStage = 'pair',
): number {
  const a = resultFor(run, mode)?.stages[stage].medianMs;
  const b = report.int8Reference?.[run.id]?.find((r) => r.mode === mode)?.stages[stage].medianMs;
  return a !== undefined && b !== undefined && b > 0 ? a / b : NaN;
}

/** Issue 15's target for int8 in Chromium WASM: the pair in at most half the fp32 time. */
export const INT8_CHROMIUM_TARGET = 0.5;

function int8Table(report: BenchReport): string[] {
  const rows = report.int8 ?? [];
  if (rows.length === 0) return [];
  const lines = [
    '### int8 weights (q8 copy) vs fp32',
    '',
    `The int8 file (${report.int8Source ?? 'unknown source'}): encoder and decoder Linear weights int8 per output channel (com.microsoft DynamicQuantizeMatMul), the rest fp32. Each int8 backend ran in the same alternating rounds as its fp32 counterpart and onnxruntime-node; "int8 / fp32" uses the fp32 pairs of those rounds. Target for Chromium WASM: <= ${INT8_CHROMIUM_TARGET.toFixed(2)}x.`,
    '',
    row([
      'Backend',
      'Input',
      'Pair int8',
      'Pair fp32 (same rounds)',
      'int8 / fp32',
      'int8 vs node fp32',
      'Session create int8 / fp32',
      'Peak memory int8 / fp32',
    ]),
    row(Array(8).fill('---')),
  ];
  for (const mode of report.options.modes) {
    for (const run of rows) {
      const r = resultFor(run, mode);
      if (!r) continue;
      const fp32 = int8Counterpart(report, run);
      const ref = report.int8Reference?.[run.id]?.find((x) => x.mode === mode);
      const ratio = int8Ratio(report, run, mode);
      const target =
        run.runtime === 'onnxruntime-web' && Number.isFinite(ratio)
          ? ` (${ratio <= INT8_CHROMIUM_TARGET ? 'meets' : 'misses'} <= ${INT8_CHROMIUM_TARGET.toFixed(2)}x)`
          : '';
      lines.push(
        row([
          run.label,
          sizeLabel(r.inputShape),
          formatMs(r.stages.pair.medianMs),
          ref ? formatMs(ref.stages.pair.medianMs) : '–',
          `${formatRatio(ratio)}${target}`,
          formatRatio(ratioToNode(report, run, mode, 'pair')),
          `${formatMs(run.sessionCreateMs)} / ${fp32 ? formatMs(fp32.sessionCreateMs) : '–'}`,
          `${mib(run.peakMemoryMb)} / ${fp32 ? mib(fp32.peakMemoryMb) : '–'} ${memoryKind(run)}`.trim(),
        ]),
      );
    }
  }
  return [...lines, '', ...int8KernelLines(report.int8Kernels)];
}

function int8KernelLines(floor: Int8KernelFloor | null | undefined): string[] {
  if (!floor || floor.timings.length === 0) return [];
  return [
    `The int8 kernels alone in Chromium WASM (the app's thread calibration: the four Linear layers of one ViT-L block + GELU at 196 tokens, fp32 Gemm vs int8 DynamicQuantizeMatMul timed alternately in one worker, median of ${floor.runs}): no graph change that keeps attention, LayerNorm and the pose head in fp32 can bring the pair's ratio below this.`,
    '',
    row(['Threads', 'fp32 block', 'int8 block', 'int8 / fp32']),
    row(Array(4).fill('---')),
    ...floor.timings.map((t) =>
      row([String(t.threads), formatMs(t.fp32Ms), formatMs(t.q8Ms), formatRatio(t.q8Ms / t.fp32Ms)]),
    ),
    '',
  ];
}

function fp16Table(report: BenchReport): string[] {
  if (report.fp16.length === 0) return [];
  const lines = [
    '### fp16 checkpoint, upcast to fp32 at load',
    '',
    `The fp16 file (${report.fp16Source ?? 'unknown source'}) loaded with fp32 compute: ORT folds the Cast at session creation, so run times equal the fp32 rows; what changes is the file size, the load time and the peak memory.`,
    '',
    row([
      'Backend',
      'Session create (fp16 file)',
      'Peak memory (fp16 file)',
      'Session create (fp32 file)',
      'Peak memory (fp32 file)',
    ]),
    row(Array(5).fill('---')),
  ];
  for (const run of report.fp16) {
    const fp32 = report.backends.find((b) => b.id === run.id.replace(/-f16$/, ''));
    lines.push(
      row([
        run.label,
        run.error ? `failed: ${run.error}` : formatMs(run.sessionCreateMs),
        `${mib(run.peakMemoryMb)} ${memoryKind(run)}`.trim(),
        fp32 ? formatMs(fp32.sessionCreateMs) : '–',
        fp32 ? `${mib(fp32.peakMemoryMb)} ${memoryKind(fp32)}`.trim() : '–',
      ]),
    );
  }
  return [
    ...lines,
    '',
    'Peak memory of the fp32 rows includes the timed runs; the fp16 rows only create the sessions.',
    '',
  ];
}

function videoTable(report: BenchReport): string[] {
  if (report.video.length === 0) return [];
  const lines = [
    '### Video localization, onnxruntime-node CPU (`reloc3r bench localize`)',
    '',
    'Query frames per second against two keyframes: with the keyframe token cache (each frame encoded once) and naive (two full pairs per frame, keyframes re-encoded).',
    '',
    row([
      'Input',
      'Mode',
      'Query frames x rounds',
      'With token cache',
      'Naive',
      'Speed-up',
      'Ceiling (op count / measured passes)',
    ]),
    row(Array(7).fill('---')),
  ];
  for (const v of report.video) {
    lines.push(
      row([
        v.resolution,
        v.mode,
        `${v.queriesPerRun} x ${v.rounds}`,
        `${v.cachedFramesPerSecond.toFixed(3)} frames/s`,
        `${v.naiveFramesPerSecond.toFixed(3)} frames/s`,
        formatRatio(v.speedup),
        `${formatRatio(v.ceilingOpCount)} / ${formatRatio(v.ceilingMeasured)}`,
      ]),
    );
  }
  return [...lines, ''];
}

export function machineLine(m: MachineInfo): string {
  return [
    `${m.cpu} (${m.logicalCores} logical cores)`,
    `${m.ramGiB} GiB RAM`,
    m.os,
    `Node ${m.node}`,
    m.chromium ?? 'no Chromium',
    `onnxruntime-node ${m.onnxruntimeNode}`,
    `onnxruntime-web ${m.onnxruntimeWeb}`,
  ].join(', ');
}

/** The stage tables, ratios, int8, fp16 and video rows (no title); `short` keeps only the stage, int8 and video tables (for the README). */
export function renderTables(report: BenchReport, options: { short?: boolean } = {}): string {
  const lines: string[] = [];
  for (const mode of report.options.modes) lines.push(...stageTable(report, mode));
  const ratios = options.short ? [] : ratioTable(report);
  if (ratios.length) {
    lines.push(
      `### Ratio to onnxruntime-node (median / median${report.pairedBaseline ? ' of the same alternating rounds' : ', same run'})`,
      '',
      ...ratios,
    );
  }
  lines.push(...int8Table(report));
  if (!options.short) lines.push(...fp16Table(report));
  lines.push(...videoTable(report));
  return lines.join('\n');
}

export function renderMarkdown(report: BenchReport): string {
  const m = report.machine;
  const failed = report.backends.filter((b) => b.error).map((b) => `${b.label}: ${b.error}`);
  return [
    `# Reloc3r benchmark, ${report.date}`,
    '',
    `- Machine: ${machineLine(m)}. Load average (1 min) at the start: ${m.loadAverage ?? 'unknown'}, at the end: ${report.loadAverageEnd ?? 'unknown'} (other jobs shared the cores).`,
    `- Command: \`${report.command}\` (${Math.round(report.wallSeconds / 60)} min).`,
    `- Model: ${report.model.description}; \`${report.model.checkpoint}\` (${(report.model.bytes / 1e9).toFixed(2)} GB; ${report.model.layoutCheck}).`,
    `- Images: ${report.images.join(', ')} (640x480 JPEG), decoded and preprocessed in every run.`,
    `- Medians over ${report.options.runs} timed run(s) after ${report.options.warmup} warm-up run(s), all in this one invocation. ` +
      (report.pairedBaseline
        ? 'onnxruntime-node stays loaded; every other backend ran alternately with it, pair by pair (order swapped each round), and its ratio uses the onnxruntime-node pairs of those same rounds, so load from other jobs hits both sides alike. The onnxruntime-node row is the median of all its pairs.'
        : 'Backends ran one after the other.'),
    "- Stages: preprocess = decode + resize/crop/normalise of one image; encoder = one image; decoder + head = both decoder streams and both pose heads; SVD + motion avg. = both heads' 3x3 SVDs and one two-view motion averaging; whole pair = two preprocesses, two encodes, the decode and the poses.",
    "- Memory: RSS = the process's peak resident set (VmHWM), one process per Node backend (onnxruntime-node maps the weights file: its pages count in RSS); tree PSS = peak summed PSS of all Chromium processes (browser, renderer, GPU, utility), which includes an idle page's share (see the JSON).",
    '',
    renderTables(report),
    ...(failed.length || report.errors.length
      ? ['### Problems in this run', '', ...[...failed, ...report.errors].map((e) => `- ${e}`), '']
      : []),
  ].join('\n');
}
