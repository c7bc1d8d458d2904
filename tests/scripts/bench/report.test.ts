import { describe, expect, it } from 'vitest';
import {
  summarizeRuns,
  type BackendBenchRun,
  type PairBenchResult,
  type PairRunTimings,
} from '../../../src/bench/stages.ts';
import type { MachineInfo } from '../../../scripts/bench/machine.ts';
import {
  int8Counterpart,
  int8Ratio,
  ratioToNode,
  renderMarkdown,
  renderTables,
  type BenchReport,
} from '../../../scripts/bench/report.ts';
import { parseBenchArgs, readmeSection, Samples } from '../../../scripts/bench/run.ts';

/** A result whose every run has the given stage times (so every median is that time). */
function result(
  mode: 224 | 512,
  ms: { pre: number; enc: number; dec: number; avg: number; pair: number },
): PairBenchResult {
  const run: PairRunTimings = {
    decodeMs: [ms.pre / 2, ms.pre / 2],
    resizeMs: [ms.pre / 2, ms.pre / 2],
    encoderMs: [ms.enc, ms.enc],
    decoderHeadMs: ms.dec,
    posesAveragingMs: ms.avg,
    pairMs: ms.pair,
    inputShape: mode === 224 ? [224, 224] : [384, 512],
  };
  const runs = [run, run, run];
  return {
    mode,
    inputShape: run.inputShape,
    warmup: 1,
    runs,
    warmupRuns: [run],
    stages: summarizeRuns(runs),
    finite: true,
  };
}

function backend(id: string, label: string, factor: number, extra: Partial<BackendBenchRun> = {}): BackendBenchRun {
  return {
    id,
    label,
    runtime: id === 'node-cpu' ? 'onnxruntime-node' : 'onnxruntime-web',
    backend: id === 'node-cpu' ? 'cpu' : 'wasm',
    computeType: 'float32',
    weightDtypes: ['F32'],
    threads: 2,
    sessionCreateMs: 4000 * factor,
    peakMemoryMb: 2500,
    memoryNote: 'process peak RSS (VmHWM)',
    results: [
      result(224, { pre: 30, enc: 1000 * factor, dec: 800 * factor, avg: 0.2, pair: 2900 * factor }),
      result(512, { pre: 40, enc: 4000 * factor, dec: 3000 * factor, avg: 0.2, pair: 11100 * factor }),
    ],
    ...extra,
  };
}

const machine: MachineInfo = {
  cpu: 'Test CPU',
  logicalCores: 2,
  ramGiB: 24,
  os: 'Debian',
  node: 'v20',
  onnxruntimeNode: '1.31.1',
  onnxruntimeWeb: '1.31.1',
  chromium: 'Chromium 156',
  loadAverage: 1.5,
};

const report: BenchReport = {
  kind: 'reloc3r-bench',
  version: 1,
  date: '2026-12-13',
  createdAt: '2026-12-13T00:00:00Z',
  command: 'npm run bench',
  machine,
  model: { description: 'full-size', checkpoint: '/tmp/x.safetensors', bytes: 1.706e9, layoutCheck: '606 tensors' },
  images: ['a.jpg', 'b.jpg'],
  options: {
    modes: [224, 512],
    runs: 3,
    warmup: 1,
    threads: 2,
    chromiumThreads: [2, 1],
    backends: ['node', 'wasm', 'chromium'],
  },
  backends: [
    backend('node-cpu', 'onnxruntime-node CPU', 1),
    backend('node-wasm', 'onnxruntime-web WASM (Node)', 4),
    backend('chromium-wasm-1t', 'Chromium WASM, 1 thread', 5, {
      memoryNote: 'Chromium process tree peak PSS (idle 900 MiB)',
      peakMemoryMb: 4600,
    }),
  ],
  fp16: [
    backend('node-cpu-f16', 'onnxruntime-node CPU', 1, { results: [], sessionCreateMs: 3000, peakMemoryMb: 1900 }),
  ],
  fp16Source: 'reloc3r convert-fp16',
  video: [
    {
      resolution: '224x224',
      mode: 'pair',
      queriesPerRun: 3,
      rounds: 2,
      cachedFramesPerSecond: 0.4,
      naiveFramesPerSecond: 0.2,
      speedup: 2,
      ceilingOpCount: 2.4,
      ceilingMeasured: 2.2,
      maxPoseDiff: 0,
    },
  ],
  errors: [],
  wallSeconds: 1200,
};

describe('ratioToNode', () => {
  it("uses onnxruntime-node's pairs from the rounds alternated with that backend when the report has them", () => {
    const wasm = report.backends[1];
    // node ran 2x slower while alternating with WASM (a busier machine): the paired ratio halves.
    const paired = { [wasm.id]: [result(224, { pre: 30, enc: 2000, dec: 1600, avg: 0.2, pair: 5800 })] };
    expect(ratioToNode({ ...report, pairedBaseline: paired }, wasm, 224, 'pair')).toBeCloseTo(2, 12);
    expect(ratioToNode({ ...report, pairedBaseline: paired }, wasm, 224, 'encoder')).toBeCloseTo(2, 12);
    // No paired pairs for 512: all of node's pairs.
    expect(ratioToNode({ ...report, pairedBaseline: paired }, wasm, 512, 'pair')).toBeCloseTo(4, 12);
    expect(renderMarkdown({ ...report, pairedBaseline: paired })).toContain('Pair vs node (same rounds)');
  });

  it('is the backend median over the onnxruntime-node median for the same stage and input', () => {
    const wasm = report.backends[1];
    expect(ratioToNode(report, wasm, 224, 'encoder')).toBeCloseTo(4, 12);
    expect(ratioToNode(report, wasm, 512, 'pair')).toBeCloseTo(4, 12);
    expect(ratioToNode(report, report.backends[2], 224, 'decoderHead')).toBeCloseTo(5, 12);
    expect(ratioToNode(report, wasm, 224, 'preprocess')).toBeCloseTo(1, 12);
    expect(ratioToNode({ backends: [wasm] }, wasm, 224, 'pair')).toBeNaN();
  });
});

describe('renderMarkdown', () => {
  const md = renderMarkdown(report);
  it('names the machine, the command and the model', () => {
    expect(md).toContain('# Reloc3r benchmark, 2026-12-13');
    expect(md).toContain(
      'Test CPU (2 logical cores), 24 GiB RAM, Debian, Node v20, Chromium 156, onnxruntime-node 1.31.1, onnxruntime-web 1.31.1',
    );
    expect(md).toContain('`npm run bench`');
    expect(md).toContain('606 tensors');
  });

  it("has one stage table per input size with each backend's pair ratio to onnxruntime-node", () => {
    expect(md).toContain('### 224x224');
    expect(md).toContain('### 512x384 (W x H; 512 mode, landscape)');
    const rows224 = md
      .split('### 224x224')[1]
      .split('###')[0]
      .split('\n')
      .filter((l) => l.startsWith('| ') && !l.startsWith('| Backend') && !l.startsWith('| ---'));
    expect(rows224).toEqual([
      '| onnxruntime-node CPU | 2 | 4000 ms | 30.0 ms | 1000 ms | 800 ms | 0.200 ms | 2900 ms | 1.00x | 2500 MiB RSS |',
      '| onnxruntime-web WASM (Node) | 2 | 16.0 s | 30.0 ms | 4000 ms | 3200 ms | 0.200 ms | 11.6 s | 4.00x | 2500 MiB RSS |',
      '| Chromium WASM, 1 thread | 2 | 20.0 s | 30.0 ms | 5000 ms | 4000 ms | 0.200 ms | 14.5 s | 5.00x | 4600 MiB tree PSS |',
    ]);
  });

  it('has the per-stage ratio table, the fp16 rows next to their fp32 rows, and the video rows', () => {
    expect(md).toContain('| Chromium WASM, 1 thread | 512x384 | 1.00x | 5.00x | 5.00x | 1.00x | 5.00x |');
    expect(md).toContain('| onnxruntime-node CPU | 3000 ms | 1900 MiB RSS | 4000 ms | 2500 MiB RSS |');
    expect(md).toContain('| 224x224 | pair | 3 x 2 | 0.400 frames/s | 0.200 frames/s | 2.00x | 2.40x / 2.20x |');
    expect(md).not.toMatch(/NaN|undefined/);
  });

  it('lists failures', () => {
    const broken = renderMarkdown({
      ...report,
      errors: ['Chromium WASM: no browser'],
      backends: [...report.backends, { ...report.backends[1], id: 'x', error: 'boom' }],
    });
    expect(broken).toContain('### Problems in this run');
    expect(broken).toContain('- Chromium WASM: no browser');
    expect(broken).toContain('boom');
  });
});

describe('Samples', () => {
  it('keeps timed and warm-up pairs per size and summarises the timed ones', () => {
    const t = (pairMs: number, shape: [number, number]): PairRunTimings => ({
      decodeMs: [1, 1],
      resizeMs: [1, 1],
      encoderMs: [pairMs / 4, pairMs / 4],
      decoderHeadMs: 1,
      posesAveragingMs: 0.1,
      pairMs,
      inputShape: shape,
    });
    const s = new Samples();
    s.add(224, { timings: t(100, [224, 224]), finite: true }, true);
    for (const ms of [30, 10, 20]) s.add(224, { timings: t(ms, [224, 224]), finite: true }, false);
    s.add(512, { timings: t(400, [384, 512]), finite: false }, false);
    const [r224, r512] = s.results([224, 512], 1);
    expect(r224).toMatchObject({ mode: 224, inputShape: [224, 224], warmup: 1, finite: false });
    expect(r224.runs.map((r) => r.pairMs)).toEqual([30, 10, 20]);
    expect(r224.warmupRuns.map((r) => r.pairMs)).toEqual([100]);
    expect(r224.stages.pair).toEqual({ medianMs: 20, minMs: 10, maxMs: 30, samples: 3 });
    expect(r512.stages.pair.samples).toBe(1);
    expect(s.results([224], 0)).toHaveLength(1);
    expect(new Samples().results([224, 512], 0)).toEqual([]);
  });
});

describe('int8 rows', () => {
  // Chromium int8 ran 3x faster than Chromium fp32 did in the same rounds (fp32 there: factor 6, busier than its
  // own row's factor 5); onnxruntime-node int8 at 0.6x of the node fp32 pairs of its rounds.
  const chromiumQ8 = backend('chromium-wasm-1t-q8', 'Chromium WASM, 1 thread, int8', 2, {
    weightDtypes: ['F32', 'I8'],
    sessionCreateMs: 9000,
    peakMemoryMb: 1400,
    memoryNote: 'Chromium process tree peak PSS',
  });
  const nodeQ8 = backend('node-cpu-q8', 'onnxruntime-node CPU, int8', 0.6, {
    runtime: 'onnxruntime-node',
    backend: 'cpu',
    peakMemoryMb: 650,
  });
  const withInt8: BenchReport = {
    ...report,
    int8: [chromiumQ8, nodeQ8],
    int8Reference: {
      'chromium-wasm-1t-q8': [backend('x', 'x', 6).results[0]],
      'node-cpu-q8': [backend('x', 'x', 1).results[0], backend('x', 'x', 1).results[1]],
    },
    int8Source: 'convertCheckpointToQ8 of the random checkpoint',
  };

  it('compares each int8 row with the fp32 pairs of its own rounds and finds its fp32 row', () => {
    expect(int8Ratio(withInt8, chromiumQ8, 224)).toBeCloseTo(1 / 3, 12);
    expect(int8Ratio(withInt8, chromiumQ8, 512)).toBeNaN();
    expect(int8Ratio(withInt8, nodeQ8, 512)).toBeCloseTo(0.6, 12);
    expect(int8Counterpart(withInt8, chromiumQ8)?.id).toBe('chromium-wasm-1t');
    expect(int8Counterpart(withInt8, nodeQ8)?.id).toBe('node-cpu');
  });

  it('renders a table with the ratio, the Chromium target, session creation and memory beside fp32', () => {
    const md = renderMarkdown(withInt8);
    expect(md).toContain('### int8 weights (q8 copy) vs fp32');
    expect(md).toContain(
      '| Chromium WASM, 1 thread, int8 | 224x224 | 5800 ms | 17.4 s | 0.33x (meets <= 0.50x) | 2.00x | 9000 ms / 20.0 s | 1400 MiB / 4600 MiB tree PSS |',
    );
    expect(md).toContain(
      '| onnxruntime-node CPU, int8 | 512x384 | 6660 ms | 11.1 s | 0.60x | 0.60x | 2400 ms / 4000 ms | 650 MiB / 2500 MiB RSS |',
    );
    expect(readmeSection(withInt8, 'results/x.md')).toContain('#### int8 weights (q8 copy) vs fp32');
    expect(md).not.toMatch(/NaN|undefined/);
    expect(renderMarkdown(report)).not.toContain('int8');
    expect(md).not.toContain('The int8 kernels alone');
  });

  it('adds the int8 kernels alone (the calibration block per thread count) as the floor of the pair ratio', () => {
    const md = renderMarkdown({
      ...withInt8,
      int8Kernels: {
        runs: 7,
        timings: [
          { threads: 1, fp32Ms: 250, q8Ms: 150, ortThreads: 1 },
          { threads: 2, fp32Ms: 300, q8Ms: 171, ortThreads: 2 },
        ],
      },
    });
    expect(md).toContain('The int8 kernels alone in Chromium WASM');
    expect(md).toContain('median of 7');
    expect(md).toContain('| 1 | 250 ms | 150 ms | 0.60x |');
    expect(md).toContain('| 2 | 300 ms | 171 ms | 0.57x |');
    expect(renderMarkdown({ ...withInt8, int8Kernels: null })).not.toContain('The int8 kernels alone');
  });
});

describe('readmeSection', () => {
  it('is delimited by markers and embeds the tables one heading level down', () => {
    const s = readmeSection(report, 'results/bench-2026-12-13.md');
    expect(s).toMatch(/^<!-- bench:start -->/);
    expect(s).toMatch(/<!-- bench:end -->$/);
    expect(s).toContain('[results/bench-2026-12-13.md](results/bench-2026-12-13.md)');
    expect(s).toContain('#### 224x224');
    expect(s).toContain('#### Video localization');
    expect(s).not.toContain('Ratio to onnxruntime-node');
    expect(s).not.toContain('fp16 checkpoint');
    expect(s).toContain(
      renderTables(report)
        .split('\n')
        .find((l) => l.startsWith('| onnxruntime-node CPU | 2 |')),
    );
  });
});

describe('parseBenchArgs', () => {
  it("defaults: both sizes, all backends, 3 runs after 1 warm-up, threads = cores, Chromium at cores and the app's choice", () => {
    const o = parseBenchArgs([], 2);
    expect(o).toMatchObject({
      modes: [224, 512],
      backends: ['node', 'wasm', 'chromium'],
      runs: 3,
      warmup: 1,
      threads: 2,
      chromiumThreads: [2, 1],
      fp16: true,
      video: true,
      quick: false,
    });
    expect(parseBenchArgs([], 8).chromiumThreads).toEqual([8, 4]);
    expect(parseBenchArgs([], 2)).toMatchObject({ int8: true, int8Only: false });
    expect(parseBenchArgs(['--no-int8'], 2)).toMatchObject({ int8: false, int8Only: false });
    expect(parseBenchArgs(['--int8-only'], 2)).toMatchObject({ int8: true, int8Only: true });
  });

  it('--quick is 224 only, one timed run, no fp16, a short video run; explicit options still win', () => {
    expect(parseBenchArgs(['--quick'], 2)).toMatchObject({
      modes: [224],
      runs: 1,
      fp16: false,
      video: true,
      videoQueries: 2,
      videoRounds: 1,
    });
    expect(parseBenchArgs(['--quick', '--res', '512', '--runs', '2'], 2)).toMatchObject({ modes: [512], runs: 2 });
    expect(parseBenchArgs(['--backends', 'node,wasm', '--no-video', '--chromium-threads', '1'], 2)).toMatchObject({
      backends: ['node', 'wasm'],
      video: false,
      chromiumThreads: [1],
    });
  });

  it('rejects bad values with a one-line usage error', () => {
    expect(() => parseBenchArgs(['--res', '384'])).toThrow(/--res takes 224 and\/or 512/);
    expect(() => parseBenchArgs(['--backends', 'gpu'])).toThrow(/unknown backend 'gpu'/);
    expect(() => parseBenchArgs(['--runs', '0'])).toThrow(/--runs must be an integer >= 1/);
    expect(() => parseBenchArgs(['--bogus'])).toThrow(/see reloc3r bench --help/);
  });
});
