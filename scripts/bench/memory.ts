/**
 * `reloc3r bench memory`: peak memory of the full-size graphs. Builds Reloc3rModel from the bench's random
 * checkpoint (or --checkpoint) for one runtime, layout and way of handing over the weights, runs one 224x224
 * pair, and prints one JSON line with the process peak RSS (VmHWM) and RSS after each stage. One configuration
 * per process, so the peaks do not mix. Linux only (reads /proc/self/status).
 */
import { readFileSync } from 'node:fs';
import { stat } from 'node:fs/promises';
import { resolve } from 'node:path';
import { DEFAULT_RELOC3R_CONFIG } from '../../src/model/config.ts';
import type { WeightLayoutKind } from '../../src/model/graph/initializers.ts';
import { Reloc3rModel } from '../../src/model/reloc3r-model.ts';
import { openFileSource } from '../../src/checkpoint/file-source-node.ts';
import { ortNodeRuntime } from '../../src/model/runtime/ort-node.ts';
import { createOrtWebRuntime } from '../../src/model/runtime/ort-web.ts';
import { linkedWeightsRuntime } from '../../src/model/runtime/linked-weights-node.ts';
import { CliError, log, parseCommandArgs } from '../cli-support.ts';
import { ensureRandomCheckpoint, readIndexOfFile } from './checkpoint.ts';
import { peakRssMb, rssMb } from './machine.ts';

const config = { ...DEFAULT_RELOC3R_CONFIG };

type WeightsAs = 'bytes' | 'path' | 'reader';

async function run(path: string, which: 'node' | 'web', layout: WeightLayoutKind, weightsAs: WeightsAs): Promise<void> {
  const asPath = weightsAs === 'path';
  const stages: Record<string, { peakMb: number; rssMb: number; s?: number }> = {
    start: { peakMb: peakRssMb(), rssMb: rssMb() },
  };
  const t0 = performance.now();
  const bytes = weightsAs === 'bytes' ? readFileSync(path) : undefined; // a Buffer is a Uint8Array (no copy)
  const reader = weightsAs === 'reader' ? await openFileSource(path) : undefined;
  const index = await readIndexOfFile(path);
  const { size } = await stat(path);
  stages.fileRead = { peakMb: peakRssMb(), rssMb: rssMb(), s: (performance.now() - t0) / 1000 };
  const base = which === 'node' ? ortNodeRuntime : createOrtWebRuntime({ numThreads: 2 });
  // onnxruntime-node takes a path only as a graph file beside the weights: the CLI's linked load.
  const runtime = asPath && which === 'node' ? linkedWeightsRuntime(ortNodeRuntime) : base;
  const t1 = performance.now();
  const model = await Reloc3rModel.create({
    runtime,
    config,
    index,
    weights: reader ?? (asPath ? path : bytes!),
    layout,
    numThreads: 2,
  });
  await reader?.close();
  stages.sessionsCreated = { peakMb: peakRssMb(), rssMb: rssMb(), s: (performance.now() - t1) / 1000 };
  const img = Float32Array.from({ length: 3 * 224 * 224 }, (_, i) => Math.sin(i * 0.01));
  const t2 = performance.now();
  const e1 = await model.encode(img, 224, 224);
  const e2 = await model.encode(
    img.map((v) => -v),
    224,
    224,
  );
  const t3 = performance.now();
  const out = await model.decode(e1, e2);
  stages.pairRun = { peakMb: peakRssMb(), rssMb: rssMb(), s: (performance.now() - t2) / 1000 };
  console.log(
    JSON.stringify({
      runtime: model.info.runtime,
      layout,
      weightsAs,
      weightDtypes: model.info.weightDtypes,
      sessionCreateS: stages.sessionsCreated.s,
      fileMb: Math.round(size / 2 ** 20),
      stages,
      encodeTwiceS: (t3 - t2) / 1000,
      decodeS: (performance.now() - t3) / 1000,
      finite: [...out.view2.rot9, ...out.view2.t].every(Number.isFinite),
    }),
  );
  await model.dispose();
}

export async function runBenchMemory(argv: string[]): Promise<number> {
  const { values } = parseCommandArgs('bench memory', argv, {
    options: {
      runtime: { type: 'string', default: 'node' },
      layout: { type: 'string', default: 'ranges' },
      'weights-as': { type: 'string', default: 'bytes' },
      checkpoint: { type: 'string' },
      dtype: { type: 'string', default: 'fp32' },
    },
  });
  const { runtime, layout } = values;
  const weightsAs = values['weights-as'];
  if (runtime !== 'node' && runtime !== 'web') throw new CliError('--runtime must be node or web', 2);
  if (layout !== 'ranges' && layout !== 'whole-file') throw new CliError('--layout must be ranges or whole-file', 2);
  if (weightsAs !== 'bytes' && weightsAs !== 'path' && weightsAs !== 'reader')
    throw new CliError('--weights-as must be bytes, path or reader', 2);
  const dtype = new Map([
    ['fp32', 'F32'],
    ['fp16', 'F16'],
    ['q8', 'Q8'],
  ] as const).get(values.dtype as 'fp32');
  if (!dtype) throw new CliError('--dtype must be fp32, fp16 or q8', 2);
  const file = values.checkpoint ? resolve(values.checkpoint) : (await ensureRandomCheckpoint({ dtype, log })).file;
  await run(file, runtime, layout, weightsAs);
  return 0;
}
