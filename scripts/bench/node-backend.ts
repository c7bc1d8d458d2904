/**
 * One backend of `npm run bench`, in its own process so that peak memory (VmHWM) and thread pools don't mix:
 * onnxruntime-node CPU or onnxruntime-web WASM in Node, on a checkpoint file read by byte ranges (the CLI's path).
 * Prints one BackendBenchRun as JSON on stdout; progress on stderr.
 *
 *   tsx scripts/bench/node-backend.ts --runtime node|web --checkpoint FILE --res 224,512 --runs 3 --warmup 1
 *                                     [--threads N] [--images A,B] [--create-only] [--id ID] [--label TEXT]
 */
import { readFileSync } from 'node:fs';
import { parseArgs } from 'node:util';
import { benchPair, type BackendBenchRun, type PairBenchResult } from '../../src/model/bench-stages.ts';
import { DEFAULT_RELOC3R_CONFIG, parseReloc3rConfig } from '../../src/model/config.ts';
import { decodeImageBytes } from '../../src/model/image-decode-node.ts';
import type { PreprocessMode } from '../../src/model/preprocess.ts';
import { Reloc3rModel } from '../../src/model/reloc3r-model.ts';
import { ortNodeRuntime } from '../../src/model/runtime/ort-node.ts';
import { createOrtWebRuntime } from '../../src/model/runtime/ort-web.ts';
import { openFileRange } from '../../src/model/weights/cache-node.ts';
import { readWeightIndex, weightIndexAsSafetensorsHeader } from '../../src/model/weights/tensor-index.ts';
import { peakRssMb } from './machine.ts';

const log = (s: string): void => void process.stderr.write(`${s}\n`);

async function main(): Promise<void> {
  const { values } = parseArgs({
    args: process.argv.slice(2),
    options: {
      runtime: { type: 'string' },
      checkpoint: { type: 'string' },
      config: { type: 'string' },
      res: { type: 'string', default: '224' },
      runs: { type: 'string', default: '3' },
      warmup: { type: 'string', default: '1' },
      threads: { type: 'string' },
      images: { type: 'string' },
      'create-only': { type: 'boolean', default: false },
      id: { type: 'string' },
      label: { type: 'string' },
    },
  });
  const which = values.runtime;
  if ((which !== 'node' && which !== 'web') || !values.checkpoint || !values.images) {
    throw new Error('usage: node-backend.ts --runtime node|web --checkpoint FILE --images A,B [--res 224,512] [--runs N]');
  }
  const threads = values.threads === undefined ? null : Number(values.threads);
  const modes = values.res.split(',').map((r) => Number(r) as PreprocessMode);
  const [img1, img2] = values.images.split(',').map((p) => new Uint8Array(readFileSync(p)));
  const config = values.config ? parseReloc3rConfig(JSON.parse(readFileSync(values.config, 'utf8'))) : { ...DEFAULT_RELOC3R_CONFIG };
  const runtime = which === 'node' ? ortNodeRuntime : createOrtWebRuntime(threads ? { numThreads: threads } : {});
  const file = await openFileRange(values.checkpoint);
  const t0 = performance.now();
  let model: Reloc3rModel;
  try {
    const header = weightIndexAsSafetensorsHeader(await readWeightIndex(file.read, file.size));
    model = await Reloc3rModel.create({
      runtime,
      config,
      header,
      weights: file,
      backend: which === 'node' ? 'cpu' : 'wasm',
      numThreads: threads ?? undefined,
    });
  } finally {
    await file.close();
  }
  const sessionCreateMs = performance.now() - t0;
  const peakAfterCreate = peakRssMb();
  log(`${runtime.name}: sessions created in ${(sessionCreateMs / 1000).toFixed(1)} s, peak RSS ${peakAfterCreate} MiB`);
  const results: PairBenchResult[] = [];
  try {
    if (!values['create-only']) {
      for (const mode of modes) {
        const r = await benchPair({
          model,
          mode,
          runs: Number(values.runs),
          warmup: Number(values.warmup),
          decode: (i) => decodeImageBytes(i === 0 ? img1 : img2),
          onProgress: (p) => {
            if (p.stage === 'done' && p.timings) {
              log(`  ${mode}: run ${p.run}/${p.of}${p.warmup ? ' (warm-up)' : ''}: pair ${(p.timings.pairMs / 1000).toFixed(2)} s`);
            }
          },
        });
        results.push(r);
      }
    }
  } finally {
    await model.dispose();
  }
  const out: BackendBenchRun = {
    id: values.id ?? (which === 'node' ? 'node-cpu' : 'node-wasm'),
    label: values.label ?? (which === 'node' ? 'onnxruntime-node CPU' : 'onnxruntime-web WASM (Node)'),
    runtime: runtime.name,
    backend: which === 'node' ? 'cpu' : 'wasm',
    computeType: 'float32',
    weightDtypes: model.info.weightDtypes,
    threads,
    sessionCreateMs,
    peakMemoryMb: peakRssMb(),
    memoryNote: 'process peak RSS (VmHWM)',
    results,
  };
  process.stdout.write(`${JSON.stringify(out)}\n`);
}

main().then(
  // onnxruntime-web's thread pool keeps Node alive; the result is written, so leave.
  () => process.exit(0),
  (e: unknown) => {
    process.stderr.write(`node-backend: ${e instanceof Error ? (e.stack ?? e.message) : String(e)}\n`);
    process.exit(1);
  },
);
