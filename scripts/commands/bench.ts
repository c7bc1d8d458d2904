import { CliError, type CliCommand } from '../cli-support.ts';
import {
  BENCH_FOOTPRINT_USAGE,
  BENCH_FULL_SIZE_USAGE,
  BENCH_INT8_MATMUL_USAGE,
  BENCH_INT8_OPS_USAGE,
  BENCH_LOCALIZE_USAGE,
  BENCH_MEMORY_USAGE,
  BENCH_Q8_DEVIATION_USAGE,
  BENCH_USAGE,
  BENCH_VISLOC_USAGE,
} from '../bench/usage.ts';

interface Subcommand {
  usage: string;
  /** Loaded on demand: the runners pull in Vite, Playwright and onnxruntime. */
  run(argv: string[]): Promise<number>;
}

const SUBCOMMANDS: Readonly<Record<string, Subcommand>> = {
  stages: { usage: BENCH_USAGE, run: async (argv) => (await import('../bench/run.ts')).runBench(argv) },
  localize: {
    usage: BENCH_LOCALIZE_USAGE,
    run: async (argv) => (await import('../bench/localize.ts')).runBenchLocalize(argv),
  },
  'full-size': {
    usage: BENCH_FULL_SIZE_USAGE,
    run: async (argv) => (await import('../bench/full-size.ts')).runBenchFullSize(argv),
  },
  footprint: {
    usage: BENCH_FOOTPRINT_USAGE,
    run: async (argv) => (await import('../bench/footprint.ts')).runBenchFootprint(argv),
  },
  memory: { usage: BENCH_MEMORY_USAGE, run: async (argv) => (await import('../bench/memory.ts')).runBenchMemory(argv) },
  visloc: { usage: BENCH_VISLOC_USAGE, run: async (argv) => (await import('../bench/visloc.ts')).runBenchVisloc(argv) },
  'q8-deviation': {
    usage: BENCH_Q8_DEVIATION_USAGE,
    run: async (argv) => (await import('../bench/q8-deviation.ts')).runBenchQ8Deviation(argv),
  },
  'int8-matmul': {
    usage: BENCH_INT8_MATMUL_USAGE,
    run: async (argv) => (await import('../bench/int8-matmul.ts')).runBenchInt8Matmul(argv),
  },
  'int8-ops': {
    usage: BENCH_INT8_OPS_USAGE,
    run: async (argv) => (await import('../bench/int8-ops.ts')).runBenchInt8Ops(argv),
  },
};

/** The subcommand named first (a word, not an option), else `stages`; and the arguments after it. */
function pick(argv: string[]): { sub: Subcommand; rest: string[] } {
  const [first, ...rest] = argv;
  if (first === undefined || first.startsWith('-')) return { sub: SUBCOMMANDS.stages, rest: argv };
  const sub = SUBCOMMANDS[first];
  if (!sub)
    throw new CliError(
      `unknown bench subcommand '${first}' (${Object.keys(SUBCOMMANDS).join(', ')}; see reloc3r bench --help)`,
      2,
    );
  return { sub, rest };
}

/** `reloc3r bench [stages|localize|full-size|memory|visloc|q8-deviation|int8-matmul|int8-ops]` (= `npm run bench`): the measurement entry points. */
export const command: CliCommand = {
  name: 'bench',
  summary:
    'measure: pipeline stages on every backend (default), localize frames/s, full-size runs, memory, visloc, int8 deviation and matmuls',
  usage: BENCH_USAGE,
  usageFor(argv) {
    return pick(argv).sub.usage;
  },
  async run(argv) {
    const { sub, rest } = pick(argv);
    return sub.run(rest);
  },
};
