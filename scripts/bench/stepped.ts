/**
 * A backend held open for the whole comparison, one pair per call, so the driver can alternate two backends round
 * by round (load drift on a shared machine then hits both alike). Node backends live in child processes
 * (node-backend.ts); Chromium ones in a page worker (chromium.ts).
 */
import { spawn, type ChildProcessWithoutNullStreams } from 'node:child_process';
import { createInterface } from 'node:readline';
import { join } from 'node:path';
import type { PairRunTimings } from '../../src/bench/stages.ts';
import type { SessionStartSummary } from '../../src/bench/session-start.ts';

export interface SteppedBackend {
  id: string;
  label: string;
  runtime: 'onnxruntime-node' | 'onnxruntime-web';
  backend: 'cpu' | 'wasm' | 'webgpu';
  threads: number | null;
  sessionCreateMs: number;
  weightDtypes: string[];
  pair(mode: 224 | 512): Promise<{ timings: PairRunTimings; finite: boolean }>;
  /** Ends the backend and reports its memory (and the weights' dtypes where only known at the end). */
  finish(): Promise<{ peakMemoryMb: number | null; memoryNote: string; weightDtypes?: string[] }>;
  /** Ends it at once (after a failure). */
  kill(): void;
}

type ChildMessage =
  | {
      type: 'ready';
      sessionCreateMs: number;
      weightDtypes: string[];
      runtime: 'onnxruntime-node' | 'onnxruntime-web';
      backend: 'cpu' | 'wasm';
      /** How the weights reached the sessions (loadModelNode). */
      weightsVia?: string;
      /** With --trace: where the creation's time went. */
      startTrace?: { summary: SessionStartSummary };
    }
  | { type: 'pair'; timings: PairRunTimings; finite: boolean }
  | { type: 'done'; peakMemoryMb: number }
  | { type: 'error'; message: string };

export interface NodeBackendOptions {
  repoRoot: string;
  which: 'node' | 'web';
  checkpoint: string;
  images: string[];
  threads: number;
  id: string;
  label: string;
  log: (line: string) => void;
  /** config.json of a non-official architecture (tests use the small golden model). */
  config?: string;
  /** Time the ORT session creations (node-backend.ts --trace). */
  trace?: boolean;
}

/** Starts node-backend.ts and waits until its sessions exist. */
export function startNodeBackend(
  o: NodeBackendOptions,
): Promise<SteppedBackend & { startTrace: { summary: SessionStartSummary } | null }> {
  const child: ChildProcessWithoutNullStreams = spawn(
    process.execPath,
    [
      '--import',
      'tsx',
      join(o.repoRoot, 'scripts/bench/node-backend.ts'),
      '--runtime',
      o.which,
      '--checkpoint',
      o.checkpoint,
      '--images',
      o.images.join(','),
      '--threads',
      String(o.threads),
      ...(o.config ? ['--config', o.config] : []),
      ...(o.trace ? ['--trace'] : []),
    ],
    { cwd: o.repoRoot, stdio: ['pipe', 'pipe', 'pipe'] },
  );
  createInterface({ input: child.stderr }).on('line', (l) => {
    if (l.trim() && !l.startsWith('npm warn')) o.log(`  ${o.id}: ${l}`);
  });
  const waiting: { resolve: (m: ChildMessage) => void; reject: (e: Error) => void }[] = [];
  let exited: Error | null = null;
  createInterface({ input: child.stdout }).on('line', (line) => {
    let msg: ChildMessage;
    try {
      msg = JSON.parse(line) as ChildMessage;
    } catch {
      return o.log(`  ${o.id}: ${line}`);
    }
    const w = waiting.shift();
    if (!w) return;
    if (msg.type === 'error') w.reject(new Error(`${o.label}: ${msg.message}`));
    else w.resolve(msg);
  });
  child.on('exit', (code) => {
    exited = new Error(`${o.label}: the backend process exited (code ${code})`);
    for (const w of waiting.splice(0)) w.reject(exited);
  });
  const next = (): Promise<ChildMessage> =>
    new Promise((resolve, reject) => (exited ? reject(exited) : waiting.push({ resolve, reject })));
  const ask = (req: object): Promise<ChildMessage> => {
    const reply = next();
    child.stdin.write(`${JSON.stringify(req)}\n`);
    return reply;
  };
  return next().then(
    (ready) => {
      if (ready.type !== 'ready') throw new Error(`${o.label}: unexpected ${ready.type}`);
      return {
        id: o.id,
        label: o.label,
        runtime: ready.runtime,
        backend: ready.backend,
        threads: o.threads,
        sessionCreateMs: ready.sessionCreateMs,
        startTrace: ready.startTrace ?? null,
        weightDtypes: ready.weightDtypes,
        async pair(mode) {
          const m = await ask({ op: 'pair', mode });
          if (m.type !== 'pair') throw new Error(`${o.label}: unexpected ${m.type}`);
          return { timings: m.timings, finite: m.finite };
        },
        async finish() {
          const m = await ask({ op: 'finish' });
          if (m.type !== 'done') throw new Error(`${o.label}: unexpected ${m.type}`);
          const via =
            ready.weightsVia === 'hard-link'
              ? 'graphs by path, weights hard-linked and mapped'
              : 'weights read by byte ranges';
          return { peakMemoryMb: m.peakMemoryMb, memoryNote: `process peak RSS (VmHWM; ${via})` };
        },
        kill() {
          child.kill();
        },
      };
    },
    (e: unknown) => {
      child.kill();
      throw e;
    },
  );
}
