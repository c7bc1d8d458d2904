/**
 * One Node backend of `npm run bench`, in its own process so that peak memory (VmHWM) and thread pools don't mix:
 * onnxruntime-node CPU or onnxruntime-web WASM in Node, on a checkpoint file loaded as the CLI loads it
 * (loadModelNode: onnxruntime-node by path beside a hard link, onnxruntime-web by byte ranges).
 * It creates the sessions, then runs one pair per request so the driver can alternate backends round by round.
 *
 *   tsx scripts/bench/node-backend.ts --runtime node|web --checkpoint FILE --images A,B [--threads N] [--config FILE]
 *     [--trace]   (the ready message then has startTrace: the ORT session creations timed)
 *
 * Protocol, one JSON object per line. Out (stdout): {"type":"ready","sessionCreateMs","weightDtypes","runtime",
 * "backend","weightsVia"}, then per request {"type":"pair","timings","finite"}, and {"type":"done","peakMemoryMb"} before it
 * exits; {"type":"error","message"} on failure. In (stdin): {"op":"pair","mode":224|512} and {"op":"finish"}.
 * Progress goes to stderr.
 */
import { readFileSync } from 'node:fs';
import { createInterface } from 'node:readline';
import { parseArgs } from 'node:util';
import { benchPair } from '../../src/bench/stages.ts';
import { decodeImageBytes } from '../../src/image/decode-node.ts';
import type { PreprocessMode } from '../../src/image/preprocess.ts';
import { loadModelNode } from '../../src/model/load-model-node.ts';
import { ortNodeRuntime } from '../../src/model/runtime/ort-node.ts';
import { createOrtWebRuntime } from '../../src/model/runtime/ort-web.ts';
import { peakRssMb } from './machine.ts';
import { SessionStartTrace } from '../../src/bench/session-start.ts';
import { errorMessage } from '../../src/common/error-message.ts';

export type NodeBackendRequest = { op: 'pair'; mode: PreprocessMode } | { op: 'finish' };

const log = (s: string): void => void process.stderr.write(`${s}\n`);
const send = (o: object): void => void process.stdout.write(`${JSON.stringify(o)}\n`);

async function main(): Promise<void> {
  const { values } = parseArgs({
    args: process.argv.slice(2),
    options: {
      runtime: { type: 'string' },
      checkpoint: { type: 'string' },
      config: { type: 'string' },
      threads: { type: 'string' },
      images: { type: 'string' },
      trace: { type: 'boolean' },
    },
  });
  const which = values.runtime;
  if ((which !== 'node' && which !== 'web') || !values.checkpoint || !values.images) {
    throw new Error(
      'usage: node-backend.ts --runtime node|web --checkpoint FILE --images A,B [--threads N] [--config FILE]',
    );
  }
  const threads = values.threads === undefined ? undefined : Number(values.threads);
  const [img1, img2] = values.images.split(',').map((p) => new Uint8Array(readFileSync(p)));
  const config: unknown = values.config ? JSON.parse(readFileSync(values.config, 'utf8')) : null;
  const base = which === 'node' ? ortNodeRuntime : createOrtWebRuntime(threads ? { numThreads: threads } : {});
  // The trace begins a little before loadModelNode's clock (the index read), so its total is the larger.
  const trace = values.trace ? new SessionStartTrace() : null;
  const runtime = trace ? trace.runtime(base) : base;
  const source = { weightsPath: values.checkpoint, configJson: config, label: values.checkpoint, notice: null };
  const loaded = await loadModelNode(source, {
    runtime,
    backend: which === 'node' ? 'cpu' : 'wasm',
    numThreads: threads,
  });
  const { model, weightsVia } = loaded;
  if (loaded.linkFallbackReason) log(`weights read by byte ranges: ${loaded.linkFallbackReason}`);
  const sessionCreateMs = loaded.sessionCreateMs;
  log(`${runtime.name}: sessions created in ${(sessionCreateMs / 1000).toFixed(1)} s, peak RSS ${peakRssMb()} MiB`);
  send({
    type: 'ready',
    sessionCreateMs,
    weightDtypes: model.info.weightDtypes,
    runtime: runtime.name,
    backend: model.info.backend,
    weightsVia,
    ...(trace ? { startTrace: { summary: trace.summary() } } : {}),
  });
  const decode = (i: 0 | 1) => decodeImageBytes(i === 0 ? img1 : img2);
  for await (const line of createInterface({ input: process.stdin })) {
    if (!line.trim()) continue;
    const req = JSON.parse(line) as NodeBackendRequest;
    if (req.op === 'pair') {
      const r = await benchPair({ model, mode: req.mode, runs: 1, warmup: 0, decode });
      send({ type: 'pair', timings: r.runs[0], finite: r.finite });
    } else {
      await model.dispose();
      send({ type: 'done', peakMemoryMb: peakRssMb() });
      return;
    }
  }
}

main().then(
  // onnxruntime-web's thread pool keeps Node alive; everything is written, so leave.
  () => process.exit(0),
  (e: unknown) => {
    send({ type: 'error', message: errorMessage(e) });
    process.stderr.write(`node-backend: ${e instanceof Error ? (e.stack ?? e.message) : String(e)}\n`);
    process.exit(1);
  },
);
