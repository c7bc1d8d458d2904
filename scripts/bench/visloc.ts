/**
 * `reloc3r bench visloc` (= `npm run bench:visloc`): visual localization per query, split into retrieval, the
 * query's encoder pass, the K decoder passes and the motion averaging, for K = 2, 5, 10 (the paper's top-2/5/10;
 * its RTX 4090 figures are 54, 122 and 235 ms per query), on onnxruntime-node CPU or onnxruntime-web WASM in Node.
 *
 * - Model: the random full-size checkpoint of the other benchmarks (official key layout, generated once into
 *   $RELOC3R_BENCH_DIR), --checkpoint FILE, or --small (the golden small model: shows the overheads, not the
 *   network's cost).
 * - Database: ../shared/data/tum_fr3_long_office rgb_1hz (17 posed frames, 640x480), encoded once up front
 *   (built-in retrieval needs every descriptor); queries: the first N of those frames (default 3), each
 *   against the other 16. Images are decoded and preprocessed before timing starts, so "encoder" is the pass.
 * - For each K, every query runs once per round (K values interleaved per round, their order alternating, so
 *   load changes on this shared machine hit all alike); medians over queries x rounds.
 */
import { mkdirSync, writeFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { readPosedDatabase } from '../../src/database/read-posed-database.ts';
import { median } from '../../src/geometry/statistics.ts';
import { decodeImageFile } from '../../src/image/decode-node.ts';
import { preprocessImage, type PreprocessedImage } from '../../src/image/preprocess.ts';
import { loadModelNode } from '../../src/model/load-model-node.ts';
import { networkVislocEngine, type NetworkView } from '../../src/pipeline/visloc-network.ts';
import {
  createEncodedDatabase,
  encodeWholeDatabase,
  localizeQueries,
  releaseDatabase,
  type LocalizedQuery,
} from '../../src/pipeline/visloc.ts';
import { resolveCheckpointNode } from '../../src/weights/checkpoint-source-node.ts';
import { CliError, log, parseCommandArgs } from '../cli-support.ts';
import {
  ortRuntimeFor,
  parsePositiveInt,
  parseRes,
  parseRuntime,
  parseThreads,
  RUNTIME_OPTION,
  THREADS_OPTION,
} from '../cli-options.ts';
import { nodeFolder } from '../visloc/node-folder.ts';
import { ensureRandomCheckpoint } from './checkpoint.ts';
import { machineInfo } from './machine.ts';

const repoRoot = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const KS = [2, 5, 10];
const RUNTIME_LABEL = { node: 'onnxruntime-node CPU', web: 'onnxruntime-web WASM (Node)' } as const;

export async function runBenchVisloc(argv: string[]): Promise<number> {
  const { values: v } = parseCommandArgs('bench visloc', argv, {
    options: {
      checkpoint: { type: 'string' },
      small: { type: 'boolean', default: false },
      res: { type: 'string', default: '224' },
      queries: { type: 'string', default: '3' },
      rounds: { type: 'string', default: '2' },
      ...THREADS_OPTION,
      ...RUNTIME_OPTION,
      out: { type: 'string' },
      'no-write': { type: 'boolean', default: false },
      json: { type: 'boolean', default: false },
    },
  });
  const res = parseRes(v.res);
  const queryCount = parsePositiveInt(v.queries, '--queries') as number;
  const rounds = parsePositiveInt(v.rounds, '--rounds') as number;
  const threads = parseThreads(v.threads);
  const runtime = parseRuntime(v.runtime);
  if (v.small && v.checkpoint !== undefined) throw new CliError('give --small or --checkpoint FILE, not both', 2);

  const machine = machineInfo(repoRoot);
  const dataRoot = join(repoRoot, '../shared/data/tum_fr3_long_office');
  const folder = await nodeFolder(dataRoot);
  const all = (await readPosedDatabase(folder)).images.filter((im) => im.file.startsWith('rgb_1hz/'));
  const db = all.map((im) => ({ ...im, file: join(dataRoot, im.file) }));
  if (queryCount > db.length) throw new CliError(`--queries: the database has ${db.length} images`, 2);
  const queries = db.slice(0, queryCount);
  const pre = new Map<string, PreprocessedImage>();
  for (const im of db) pre.set(im.file, preprocessImage(await decodeImageFile(im.file), res));
  const spec = v.small
    ? join(repoRoot, '../shared/golden/reloc3r-small/model.safetensors')
    : (v.checkpoint ?? (await ensureRandomCheckpoint({ log })).file);
  const loaded = await loadModelNode(await resolveCheckpointNode(spec, {}), {
    runtime: await ortRuntimeFor(runtime, threads),
    numThreads: threads,
  });
  const model = loaded.model;

  const engine = networkVislocEngine(model, async (im) => pre.get(im.file) as PreprocessedImage);
  const encoded = createEncodedDatabase<NetworkView>(db);
  const t0 = performance.now();
  await encodeWholeDatabase(engine, encoded, { onProgress: (p) => log(`database ${p.done}/${p.total}`) });
  const dbMs = performance.now() - t0;
  const tokenBytes = encoded.views[0] ? encoded.views[0].enc.tokens.size * 4 : 0;

  const byK = new Map<number, LocalizedQuery[]>(KS.map((k) => [k, []]));
  // Warm-up: one query at K = 2 (session first-run costs).
  for await (const _ of localizeQueries(engine, encoded, queries.slice(0, 1), {
    retrieval: { kind: 'tokens', top: 2 },
  }))
    void _;
  for (let round = 0; round < rounds; round++) {
    for (const q of queries) {
      for (const k of round % 2 === 0 ? KS : [...KS].reverse()) {
        for await (const r of localizeQueries(engine, encoded, [q], { retrieval: { kind: 'tokens', top: k } })) {
          byK.get(k)?.push(r);
          log(`round ${round + 1}/${rounds} K=${k} ${q.name}: ${r.timingsMs.total.toFixed(0)} ms`);
        }
      }
    }
  }
  releaseDatabase(engine, encoded);
  await model.dispose();

  const rows = KS.map((k) => {
    const rs = byK.get(k) ?? [];
    const t = rs.map((r) => r.timingsMs);
    return {
      K: k,
      samples: rs.length,
      retrievalMs: median(t.map((x) => x.retrieval)),
      encoderMs: median(t.map((x) => x.encode)),
      decoderTotalMs: median(t.map((x) => x.decode.reduce((a, b) => a + b, 0))),
      decoderPerPassMs: median(t.flatMap((x) => x.decode)),
      averagingMs: median(t.map((x) => x.average)),
      totalMs: median(t.map((x) => x.total)),
    };
  });
  const model_ = v.small ? 'golden small model (reloc3r-small)' : 'full-size architecture, random weights';
  const date = new Date().toISOString().slice(0, 10);
  const result = {
    date,
    machine,
    model: model_,
    res,
    runtime: RUNTIME_LABEL[runtime],
    threads: threads ?? 'default',
    queries: queries.length,
    rounds,
    database: { images: db.length, encodeMs: dbMs, tokenBytesPerImage: tokenBytes },
    rows,
  };
  const fmt = (x: number) => (x >= 100 ? x.toFixed(0) : x >= 1 ? x.toFixed(1) : x.toFixed(3));
  const md = [
    `#### Visual localization per query (\`reloc3r bench visloc\`), ${date}`,
    '',
    `${model_}, ${res}x${res === 224 ? 224 : 384} input, ${RUNTIME_LABEL[runtime]}${threads ? ` (${threads} threads)` : ''}, ${machine.cpu} (${machine.logicalCores} logical cores), load average ${machine.loadAverage ?? '?'} at start.`,
    `Database: TUM fr3 rgb_1hz, ${db.length} images, encoded once in ${fmt(dbMs)} ms (${fmt(dbMs / db.length)} ms/image; tokens ${(tokenBytes / 2 ** 20).toFixed(2)} MiB/image kept). Built-in retrieval (token-mean descriptor). Medians over ${queries.length} queries x ${rounds} rounds.`,
    '',
    '| K | Retrieval | Encoder (query) | K decoder passes | per pass | Averaging | Total / query |',
    '| --- | --- | --- | --- | --- | --- | --- |',
    ...rows.map(
      (r) =>
        `| ${r.K} | ${fmt(r.retrievalMs)} ms | ${fmt(r.encoderMs)} ms | ${fmt(r.decoderTotalMs)} ms | ${fmt(r.decoderPerPassMs)} ms | ${fmt(r.averagingMs)} ms | ${fmt(r.totalMs)} ms |`,
    ),
    '',
  ].join('\n');
  if (v.json) process.stdout.write(`${JSON.stringify(result)}\n`);
  else process.stdout.write(md);
  if (v['no-write']) return 0;
  const outDir = resolve(v.out ?? join(repoRoot, 'results'));
  mkdirSync(outDir, { recursive: true });
  const suffix = `${v.small ? '-small' : ''}${runtime === 'web' ? '-web' : ''}`;
  const base = join(outDir, `bench-visloc-${date}${suffix}`);
  writeFileSync(`${base}.md`, md);
  writeFileSync(`${base}.json`, `${JSON.stringify(result, null, 1)}\n`);
  log(`written ${base}.md and .json`);
  return 0;
}
