import type { CliCommand } from '../cli-support.ts';
import { BENCH_USAGE } from '../bench/usage.ts';

/** `reloc3r bench` (= `npm run bench`): the side-by-side backend benchmark in scripts/bench/run.ts, loaded on demand. */
export const command: CliCommand = {
  name: 'bench',
  summary: 'time each pipeline stage on onnxruntime-node, WASM in Node and Chromium WASM; write results/',
  usage: BENCH_USAGE,
  async run(argv) {
    const { runBench } = await import('../bench/run.ts');
    return runBench(argv);
  },
};
