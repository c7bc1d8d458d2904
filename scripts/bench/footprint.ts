/**
 * `reloc3r bench footprint`: the browser's footprint and start time of the full-size model, one way of loading
 * it at a time. Per variant: onnxruntime-node CPU creates its sessions and runs a 224 pair (node-backend.ts, its
 * own process), then right after, a fresh headless Chromium does the same on the app's bench page (WASM), so each
 * ratio to onnxruntime-node comes from two runs side by side in one invocation. Reports session creation, the
 * pair, Chromium's process-tree peak PSS and Node's peak RSS. One process at a time (Chromium up to ~5 GB).
 */
import { existsSync, mkdirSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { convertCheckpointToQ8 } from '../../src/checkpoint/convert-q8.ts';
import { openFileSource } from '../../src/checkpoint/file-source-node.ts';
import type { SessionMemoryOptions } from '../../src/model/runtime/types.ts';
import { fileByteWriter } from '../../src/checkpoint/convert-fp16-node.ts';
import type { BenchConfig, BenchStartTrace } from '../../web/bench/protocol.ts';
import type { SessionStartSummary } from '../../src/bench/session-start.ts';
import { CliError, log, parseCommandArgs } from '../cli-support.ts';
import { errorMessage } from '../../src/common/error-message.ts';
import { ensureRandomCheckpoint } from './checkpoint.ts';
import { startChromiumHost } from './chromium.ts';
import { machineInfo } from './machine.ts';
import { machineLine } from './report.ts';
import { startNodeBackend, type SteppedBackend } from './stepped.ts';
import { probeTree, type ProbeSnapshot, type TreeProbe } from './footprint-probe.ts';

const repoRoot = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const IMAGES = ['tum-fr3-long-office-1341847980.722988.jpg', 'tum-fr3-long-office-1341847982.730674.jpg'];

/** The ways of loading that can be measured (`--variants`), each `NAME` or `NAME@fp16` / `NAME@q8`. */
interface Variant {
  what: string;
  loading: BenchConfig['loading'];
  memory?: SessionMemoryOptions;
  encoderParts?: number;
  weightsReading?: BenchConfig['weightsReading'];
  ortBuild?: BenchConfig['ortBuild'];
  /** false: no OrtRuntime.prepare (ORT starts inside the first session's creation). */
  prepare?: boolean;
  /** Chromium reads the file from OPFS (copied there once, a persistent profile), as the app its cached file. */
  opfs?: boolean;
}

const VARIANTS: Record<string, Variant> = {
  'url-whole-file': {
    what: 'whole file by URL to both sessions (the earliest app path)',
    loading: 'url-whole-file',
  },
  ranges: {
    what: "each session's byte ranges staged in JS buffers, freed once it exists, encoder in one session",
    loading: 'app',
    encoderParts: 1,
    weightsReading: 'staged',
  },
  'ranges-prepack': {
    what: 'ranges, MLAS prepacking on',
    loading: 'app',
    memory: { prepacking: true },
    weightsReading: 'staged',
  },
  'ranges-no-prepack': {
    what: 'ranges, MLAS prepacking off (session.disable_prepacking)',
    loading: 'app',
    memory: { prepacking: false },
    weightsReading: 'staged',
  },
  'ranges-arena': {
    what: 'ranges, CPU arena + memory pattern on',
    loading: 'app',
    memory: { cpuArena: true, memPattern: true },
    weightsReading: 'staged',
  },
  'ranges-basic-opt': {
    what: "ranges, graph optimisation 'basic'",
    loading: 'app',
    memory: { optimization: 'basic' },
    weightsReading: 'staged',
  },
  'ranges-split2': {
    what: 'ranges staged, encoder as 2 sessions (blocks 0-11, 12-23) created one after the other (the app before run 6)',
    loading: 'app',
    encoderParts: 2,
    weightsReading: 'staged',
  },
  'ranges-split2-jsep': {
    what: "ranges, encoder as 2 sessions, on onnxruntime-web's default build (JSEP WASM, as the app before)",
    loading: 'app',
    encoderParts: 2,
    ortBuild: 'default',
    weightsReading: 'staged',
  },
  'ranges-split2-cpu': {
    what: 'ranges, encoder as 2 sessions, on the CPU-only build (onnxruntime-web/wasm)',
    loading: 'app',
    encoderParts: 2,
    ortBuild: 'cpu',
    weightsReading: 'staged',
  },
  'opfs-split2-cpu-noprepare': {
    what: 'OPFS file, encoder as 2 sessions, CPU-only build, ORT started by the first session (no OrtRuntime.prepare)',
    loading: 'app',
    encoderParts: 2,
    ortBuild: 'cpu',
    opfs: true,
    prepare: false,
    weightsReading: 'staged',
  },
  'opfs-split2-cpu-basic': {
    what: "OPFS file, encoder as 2 sessions, CPU-only build, graph optimisation 'basic'",
    loading: 'app',
    encoderParts: 2,
    ortBuild: 'cpu',
    memory: { optimization: 'basic' },
    opfs: true,
    weightsReading: 'staged',
  },
  'opfs-split2-cpu-noopt': {
    what: 'OPFS file, encoder as 2 sessions, CPU-only build, graph optimisation disabled',
    loading: 'app',
    encoderParts: 2,
    ortBuild: 'cpu',
    memory: { optimization: 'disabled' },
    opfs: true,
    weightsReading: 'staged',
  },
  'opfs-split2-jsep': {
    what: 'OPFS file, ranges staged from Blob slices, encoder as 2 sessions, default (JSEP) build',
    loading: 'app',
    encoderParts: 2,
    ortBuild: 'default',
    opfs: true,
    weightsReading: 'staged',
  },
  'opfs-split2-cpu': {
    what: 'OPFS file, ranges staged from Blob slices, encoder as 2 sessions, CPU-only build',
    loading: 'app',
    encoderParts: 2,
    ortBuild: 'cpu',
    opfs: true,
    weightsReading: 'staged',
  },
  'ranges-split3': {
    what: 'ranges staged, encoder as 3 sessions (8 blocks each) created one after the other',
    loading: 'app',
    encoderParts: 3,
    weightsReading: 'staged',
  },
  'on-demand': {
    what: 'ORT reads each tensor as it creates the session (OnDemandBytes), encoder in one session',
    loading: 'app',
    encoderParts: 1,
    weightsReading: 'on-demand',
  },
  'on-demand-split2': {
    what: 'on-demand, encoder as 2 sessions',
    loading: 'app',
    encoderParts: 2,
    weightsReading: 'on-demand',
  },
  'on-demand-sah-split2': {
    what: 'on-demand, encoder as 2 sessions, read through OPFS access handles into one scratch buffer',
    loading: 'app',
    encoderParts: 2,
    weightsReading: 'sync-access-handle',
    opfs: true,
  },
  'on-demand-sah': {
    what: "on-demand through OPFS access handles, the app's encoder sessions (fp32: 2, int8: 1)",
    loading: 'app',
    weightsReading: 'sync-access-handle',
    opfs: true,
  },
  'on-demand-split2-jsep': {
    what: "on-demand, encoder as 2 sessions, on onnxruntime-web's default build (JSEP WASM)",
    loading: 'app',
    encoderParts: 2,
    weightsReading: 'on-demand',
    ortBuild: 'default',
  },
  'on-demand-arena': {
    what: 'on-demand, encoder in one session, CPU arena + memory pattern on',
    loading: 'app',
    encoderParts: 1,
    memory: { cpuArena: true, memPattern: true },
    weightsReading: 'on-demand',
  },
};

interface Row {
  variant: string;
  weights: 'fp32' | 'fp16' | 'q8';
  what: string;
  node: Measured | { error: string };
  chromium: Measured | { error: string };
  /** --probe: Chromium's memory per process type at its peak and after each session and pair. */
  probe?: { peak: ProbeSnapshot; marks: ProbeSnapshot[] };
  /** onnxruntime-web WASM in Node (`--node-web`). */
  nodeWeb?: Measured | { error: string };
}

interface Measured {
  sessionCreateMs: number;
  /** Where the creation's time went (Chromium: reads, ORT creates, our JS; node: ORT creates). */
  startTrace?: BenchStartTrace | { summary: SessionStartSummary };
  pairMs: number;
  /** --pair512: one 512x384 pair after the 224 one (as `npm run bench` runs both). */
  pair512Ms?: number;
  finite: boolean;
  peakMemoryMb: number | null;
  memoryNote: string;
}

async function measure(
  start: () => Promise<SteppedBackend & { startTrace?: Measured['startTrace'] | null }>,
  pair512 = false,
): Promise<Measured | { error: string }> {
  let b: (SteppedBackend & { startTrace?: Measured['startTrace'] | null }) | null = null;
  try {
    b = await start();
    const pair = await b.pair(224);
    const big = pair512 ? await b.pair(512) : null;
    const end = await b.finish();
    return {
      sessionCreateMs: b.sessionCreateMs,
      ...(b.startTrace ? { startTrace: b.startTrace } : {}),
      pairMs: pair.timings.pairMs,
      ...(big ? { pair512Ms: big.timings.pairMs } : {}),
      finite: pair.finite,
      peakMemoryMb: end.peakMemoryMb,
      memoryNote: end.memoryNote,
    };
  } catch (e) {
    b?.kill();
    return { error: errorMessage(e) };
  }
}

async function q8File(fp32: string, dir: string): Promise<string> {
  const out = join(dir, 'random-full-official-q8', 'model.safetensors');
  if (existsSync(out)) return out;
  mkdirSync(dirname(out), { recursive: true });
  log(`writing the q8 copy ${out} ...`);
  const src = await openFileSource(fp32);
  try {
    await convertCheckpointToQ8(src, await fileByteWriter(`${out}.partial`));
  } finally {
    await src.close();
  }
  const { rename } = await import('node:fs/promises');
  await rename(`${out}.partial`, out);
  return out;
}

function probeTable(r: Row): string[] {
  const { peak, marks } = r.probe!;
  const all = [...marks, peak];
  const types = [...new Set(all.flatMap((m) => Object.keys(m.byType)))].sort();
  return [
    `${r.variant}@${r.weights}, Chromium PSS per process type (MiB) and the renderer's wasm heap resident (MiB):`,
    '',
    `| moment | ${types.join(' | ')} | tree | wasm heap resident |`,
    `|---|${types.map(() => '---|').join('')}---|---|`,
    ...all.map(
      (m) =>
        `| ${m.what} | ${types.map((t) => m.byType[t] ?? 0).join(' | ')} | ${m.totalMb} | ${m.wasmHeapRssMb ?? ''} |`,
    ),
  ];
}

const s = (ms: number): string => `${(ms / 1000).toFixed(1)} s`;
const ok = (m: Measured | { error: string }): m is Measured => !('error' in m);

function markdown(rows: Row[], header: string): string {
  const lines = [
    header,
    '',
    '| variant | weights | Chromium session create | node session create | ratio | Chromium pair | node pair | ratio | Chromium tree peak PSS | node peak RSS |',
    '|---|---|---|---|---|---|---|---|---|---|',
  ];
  for (const r of rows) {
    const c = r.chromium;
    const n = r.node;
    if (!ok(c) || !ok(n)) {
      lines.push(
        `| ${r.variant} | ${r.weights} | ${ok(c) ? '' : `FAILED: ${c.error}`} | ${ok(n) ? '' : n.error} | | | | | | |`,
      );
      continue;
    }
    lines.push(
      `| ${r.variant} (${r.what}) | ${r.weights} | ${s(c.sessionCreateMs)} | ${s(n.sessionCreateMs)} | ` +
        `${(c.sessionCreateMs / n.sessionCreateMs).toFixed(2)}x | ${s(c.pairMs)} | ${s(n.pairMs)} | ` +
        `${(c.pairMs / n.pairMs).toFixed(2)}x | ${c.peakMemoryMb} MiB | ${n.peakMemoryMb} MiB |`,
    );
  }
  lines.push(
    '',
    ...rows
      .filter((r) => ok(r.chromium))
      .map((r) => {
        const c = r.chromium as Measured;
        const big = c.pair512Ms !== undefined ? `; 512x384 pair ${s(c.pair512Ms)}` : '';
        return `- ${r.variant}@${r.weights}: ${c.memoryNote}${big}`;
      }),
  );
  const traced = rows.flatMap((r) =>
    (['chromium', 'node', 'nodeWeb'] as const).flatMap((side) => {
      const m = r[side];
      if (!m) return [];
      if (!ok(m) || !m.startTrace) return [];
      const how = 'weightsRead' in m.startTrace ? m.startTrace : null;
      const read = how?.weightsRead
        ? `${how.weightsRead}${how.weightsReadFallback ? ` (${how.weightsReadFallback})` : ''}`
        : '';
      return [{ r, side, t: m.startTrace.summary, read }];
    }),
  );
  if (traced.length > 0) {
    lines.push(
      '',
      'Session creation by step (weights read by byte ranges; ORT create = InferenceSession.create; other = our JS: graph build, layout, freeing):',
      '',
      '| variant | weights | runtime | synchronous reads | total | read | ORT create (per session) | other |',
      '|---|---|---|---|---|---|---|---|',
      ...traced.map(
        ({ r, side, t, read }) =>
          `| ${r.variant} | ${r.weights} | ${side} | ${read} | ${s(t.totalMs)} | ${s(t.readMs)} | ${s(t.ortCreateMs)} (` +
          `${t.sessions.map((x) => s(x.ortCreateMs)).join(' + ')}) | ${s(t.otherMs)} |`,
      ),
    );
  }
  for (const r of rows.filter((r) => r.probe)) lines.push('', ...probeTable(r));
  return lines.join('\n');
}

export async function runBenchFootprint(argv: string[]): Promise<number> {
  const { values } = parseCommandArgs('bench footprint', argv, {
    options: {
      variants: { type: 'string', default: 'url-whole-file,ranges,ranges@q8' },
      threads: { type: 'string', default: '2' },
      'ort-log': { type: 'string' },
      'node-web': { type: 'boolean' },
      dir: { type: 'string' },
      out: { type: 'string' },
      probe: { type: 'boolean', default: false },
      source: { type: 'string' },
      pair512: { type: 'boolean', default: false },
    },
  });
  if (values.source !== undefined && values.source !== 'opfs' && values.source !== 'url')
    throw new CliError(`--source is opfs (the app's OPFS File) or url (Range requests), got '${values.source}'`, 2);
  const threads = Number(values.threads);
  if (!Number.isInteger(threads) || threads < 1) throw new CliError(`--threads must be >= 1, got ${values.threads}`, 2);
  const wanted = values.variants.split(',').map((v) => {
    const [name, weights = 'fp32'] = v.trim().split('@');
    if (!VARIANTS[name]) throw new CliError(`unknown variant '${name}' (${Object.keys(VARIANTS).join(', ')})`, 2);
    if (weights !== 'fp32' && weights !== 'fp16' && weights !== 'q8')
      throw new CliError(`variant weights are fp32, fp16 or q8, got '${weights}'`, 2);
    return { name, weights: weights as Row['weights'] };
  });
  const machine = machineInfo(repoRoot);
  const dir = values.dir ?? join(tmpdir(), 'reloc3r-footprint');
  const fp32 = (await ensureRandomCheckpoint({ dir, log })).file;
  const files: Record<Row['weights'], () => Promise<string>> = {
    fp32: async () => fp32,
    fp16: async () => (await ensureRandomCheckpoint({ dir, dtype: 'F16', log })).file,
    q8: () => q8File(fp32, dir),
  };
  const paths = new Map<string, string>();
  for (const w of new Set(wanted.map((v) => v.weights))) paths.set(`${w}.safetensors`, await files[w]());
  let probe: TreeProbe | null = null;
  const host = await startChromiumHost(repoRoot, paths, (line) => {
    const mark = /probe: (.*)$/.exec(line);
    if (mark && probe) probe.mark(mark[1]);
    log(line);
  });
  const profileDir = join(dir, 'chromium-profile');
  const images = IMAGES.map((f) => join(repoRoot, 'public/examples', f));
  const rows: Row[] = [];
  try {
    for (const v of wanted) {
      const spec = VARIANTS[v.name];
      const file = `${v.weights}.safetensors`;
      log(`== ${v.name}@${v.weights}: onnxruntime-node, then Chromium`);
      const node = await measure(
        () =>
          startNodeBackend({
            repoRoot,
            which: 'node',
            checkpoint: paths.get(file)!,
            images,
            threads,
            id: 'node-cpu',
            label: 'onnxruntime-node CPU',
            trace: true,
            log,
          }),
        values.pair512,
      );
      const nodeWeb = values['node-web']
        ? await measure(() =>
            startNodeBackend({
              repoRoot,
              which: 'web',
              checkpoint: paths.get(file)!,
              images,
              threads,
              id: 'node-web',
              label: 'onnxruntime-web WASM in Node',
              trace: true,
              log,
            }),
          )
        : undefined;
      const config: BenchConfig = {
        id: `chromium-${v.name}`,
        label: `Chromium WASM ${v.name}`,
        backend: 'wasm',
        computeType: 'float32',
        threads,
        loading: spec.loading,
        ...(spec.memory ? { sessionMemory: spec.memory } : {}),
        ...(spec.encoderParts ? { encoderParts: spec.encoderParts } : {}),
        ...(spec.weightsReading ? { weightsReading: spec.weightsReading } : {}),
        ...(values.probe ? { memoryProbe: true } : {}),
        ...(spec.ortBuild ? { ortBuild: spec.ortBuild } : {}),
        ...(spec.prepare === false ? { prepare: false } : {}),
        trace: values['ort-log'] ? 'ort-log' : 'steps',
      };
      probe = null;
      const opfs = values.source ? values.source === 'opfs' : spec.opfs === true;
      const chromium = await measure(
        () =>
          host.open({
            config,
            weights: file,
            modelLabel: `random full-size ${v.weights}`,
            ...(opfs ? { weightsFrom: 'opfs' as const, profileDir } : {}),
            onBrowser: (pid) => {
              if (values.probe) probe = probeTree(pid);
            },
          }),
        values.pair512,
      );
      const probed = (probe as TreeProbe | null)?.stop();
      probe = null;
      const logDir = values['ort-log'];
      if (logDir && ok(chromium) && chromium.startTrace && 'ortLog' in chromium.startTrace) {
        mkdirSync(logDir, { recursive: true });
        const logFile = join(logDir, `ort-${v.name}-${v.weights}.log`);
        writeFileSync(logFile, `${chromium.startTrace.ortLog.join('\n')}\n`);
        log(`  ORT log: ${logFile} (${chromium.startTrace.ortLog.length} lines)`);
        chromium.startTrace = { ...chromium.startTrace, ortLog: [] };
      }
      const row: Row = {
        variant: v.name,
        weights: v.weights,
        what: spec.what,
        node,
        chromium,
        ...(probed ? { probe: probed } : {}),
        ...(nodeWeb ? { nodeWeb } : {}),
      };
      log(`  -> ${JSON.stringify(row)}`);
      rows.push(row);
    }
  } finally {
    await host.close();
    // The server's port, hence the origin and its OPFS copy, is new each run: keep no 1.7 GB copies behind.
    rmSync(profileDir, { recursive: true, force: true });
  }
  const header =
    `Machine: ${machineLine(machine)}; load average at start ${machine.loadAverage}. ` +
    `Command: \`reloc3r bench footprint ${argv.join(' ')}\`. ` +
    `Chromium: WASM, ${threads} threads, cross-origin isolated, the app's bench page, weights ${values.source === 'opfs' ? "read from an OPFS copy of the file (the app's path)" : values.source === 'url' ? 'read by Range requests' : "by variant (opfs-*: an OPFS copy, the app's path; others: Range requests)"}; ` +
    `node: onnxruntime-node CPU, ${threads} threads, graphs by path beside a hard link.`;
  const md = markdown(rows, header);
  if (values.out) {
    writeFileSync(resolve(values.out), `${md}\n\n\`\`\`json\n${JSON.stringify(rows, null, 1)}\n\`\`\`\n`);
  }
  process.stdout.write(`${md}\n`);
  return 0;
}
