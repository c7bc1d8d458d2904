/** `reloc3r eval --visloc`: runs the visual localization (run-visloc.ts) on posed queries and scores it per scene. */
import { readFile } from 'node:fs/promises';
import { readPairsFile } from '../../src/geometry/formats/pairs-file.ts';
import { median } from '../../src/geometry/statistics.ts';
import {
  overlapProxy,
  poseError,
  retrievalRecall,
  summarizeVisloc,
  thresholdKey,
  VISLOC_THRESHOLDS,
} from '../../src/eval/visloc.ts';
import { nameResolver } from '../../src/pipeline/retrieval.ts';
import { CliError, log, writeJson } from '../cli-support.ts';
import { queryJson, vislocRunOptions } from '../commands/visloc.ts';
import { runVisloc, type VislocRun } from '../visloc/run-visloc.ts';

const mean = (v: readonly number[]): number => v.reduce((a, b) => a + b, 0) / v.length;

/** --reference-pairs: each query's reference list as database indices (names resolved as for --pairs). */
async function readReference(path: string, run: VislocRun): Promise<Map<string, number[]>> {
  let text;
  try {
    text = await readFile(path, 'utf8');
  } catch (e) {
    throw new CliError(
      `cannot read the reference pairs file ${path} (${(e as NodeJS.ErrnoException).code ?? String(e)})`,
      2,
    );
  }
  let lists;
  try {
    lists = readPairsFile(text);
  } catch (e) {
    throw new CliError(`--reference-pairs ${path}: ${e instanceof Error ? e.message : String(e)}`, 2);
  }
  const resolveDb = nameResolver(run.dbImages.map((d) => d.name));
  const resolveQuery = nameResolver(run.queries.map((q) => q.name));
  const out = new Map<string, number[]>();
  for (const entry of lists) {
    const q = resolveQuery(entry.query);
    if (typeof q === 'string') continue;
    out.set(
      run.queries[q].name,
      entry.database.map((name) => {
        const d = resolveDb(name);
        if (typeof d === 'string') throw new CliError(`--reference-pairs ${path}, query ${entry.query}: ${d}`, 2);
        return d;
      }),
    );
  }
  return out;
}

export async function evalVisloc(
  values: Parameters<typeof vislocRunOptions>[0],
  json: boolean,
  referencePairs?: string,
): Promise<number> {
  const options = vislocRunOptions(values, 'eval');
  const t0 = performance.now();
  const run = await runVisloc({
    ...options,
    onQuery: (done, total, q) => log(`query ${done}/${total} ${q.name}: ${q.retrieved.length} views`),
  });
  if (!run.queriesHaveGt)
    throw new CliError('eval --visloc needs posed queries (GT): give a posed --queries folder', 2);
  const gtOf = new Map(run.queries.map((q) => [q.name, q.camToWorld]));
  const errors = run.results.map((r) => ({
    ...poseError(r.camToWorld, gtOf.get(r.name) as number[][]),
    degenerate: r.degenerate,
  }));
  const summary = summarizeVisloc(errors);
  // Retrieval sanity (GT view-overlap proxy): how far, in rotation and centre distance, the images used lie from
  // each query; with a pairs file and built-in retrieval on the same set the two medians can be compared.
  const proxies = run.results.flatMap((r) => {
    const q = gtOf.get(r.name) as number[][];
    return r.retrieved.map((d) => overlapProxy(run.dbImages[d.index].camToWorld, q));
  });
  const retrievedGt = {
    medianRotDeg: median(proxies.map((p) => p.rotDeg)),
    medianDistM: median(proxies.map((p) => p.distM)),
    meanRotDeg: mean(proxies.map((p) => p.rotDeg)),
    meanDistM: mean(proxies.map((p) => p.distM)),
  };
  // Recall of the images used against a reference list's first K (K = the number each query used).
  let reference = null;
  if (referencePairs !== undefined) {
    const lists = await readReference(referencePairs, run);
    const recalls = run.results.map((r) =>
      retrievalRecall(
        r.retrieved.map((d) => d.index),
        lists.get(r.name) ?? [],
      ),
    );
    const scored = recalls.filter((x): x is number => x !== null);
    reference = {
      file: referencePairs,
      meanRecall: scored.length ? mean(scored) : Number.NaN,
      queriesScored: scored.length,
      queriesWithoutReference: recalls.length - scored.length,
    };
  }
  const k = options.pairs
    ? `pairs file${options.top ? ` top ${options.top}` : ''}`
    : options.retrieve
      ? `built-in top ${options.retrieve}`
      : 'all';
  if (json) {
    writeJson({
      scene: run.database.name,
      format: run.database.format,
      source: run.engineName,
      kind: options.model === null ? 'oracle' : 'network',
      retrieval: k,
      robust: options.robust,
      res: options.res,
      databaseImages: run.dbImages.length,
      ...summary,
      retrievedGt,
      ...(reference ? { reference } : {}),
      perQuery: queryJson(run),
      seconds: (performance.now() - t0) / 1000,
    });
    return 0;
  }
  const lines = [
    `visual localization, ${run.database.name} (${run.database.format}): ${summary.queries} queries against ${run.dbImages.length} database images`,
    `source: ${run.engineName}; retrieval: ${k}${options.robust ? '; robust averaging' : ''}`,
    `median error: ${summary.median.t_m.toFixed(3)} m, ${summary.median.r_deg.toFixed(2)} deg (centre distance in data-set units; rotation geodesic)`,
    ...VISLOC_THRESHOLDS.map(
      (th) => `within ${th[0]} m and ${th[1]} deg: ${(100 * summary.within[thresholdKey(th)]).toFixed(1)}%`,
    ),
    `degenerate (near-parallel rays, counted anyway): ${summary.degenerate}`,
    `images used vs each query's GT (retrieval sanity): median ${retrievedGt.medianRotDeg.toFixed(1)} deg apart, ${retrievedGt.medianDistM.toFixed(3)} m apart (mean ${retrievedGt.meanRotDeg.toFixed(1)} deg, ${retrievedGt.meanDistM.toFixed(3)} m)`,
  ];
  if (reference)
    lines.push(
      `recall against ${reference.file} (its first K per query): ${(100 * reference.meanRecall).toFixed(1)}% over ${reference.queriesScored} queries${reference.queriesWithoutReference ? ` (${reference.queriesWithoutReference} without a reference list)` : ''}`,
    );
  process.stdout.write(`${lines.join('\n')}\n`);
  return 0;
}
