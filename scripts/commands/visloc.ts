import { mkdir, writeFile } from 'node:fs/promises';
import { join } from 'node:path';
import { writePairsFile } from '../../src/geometry/formats/pairs-file.ts';
import { NOMINAL_FOV_DEG } from '../../src/geometry/formats/colmap.ts';
import { vislocColmap, vislocPosesJson, vislocTum } from '../../src/pipeline/visloc-export.ts';
import { translationOf } from '../../src/geometry/mat4.ts';
import { overlapProxy, poseError } from '../../src/eval/visloc.ts';
import { CliError, log, parseCommandArgs, writeJson, type CliCommand } from '../cli-support.ts';
import {
  helpRow,
  MODEL_OPTION,
  parsePositiveInt,
  parseRes,
  parseRuntime,
  parseThreads,
  RES_OPTION,
  RUNTIME_HELP,
  RUNTIME_OPTION,
  THREADS_HELP,
  THREADS_OPTION,
} from '../cli-options.ts';
import { runVisloc, type VislocRun } from '../visloc/run-visloc.ts';

const usage = `reloc3r visloc --db DB --queries Q (--model M | --oracle) [--pairs FILE [--top K] | --retrieve K]
        [--robust] [--res 224|512] [--runtime node|web] [--threads N] [--json] [--tum PATH] [--colmap DIR]
        [--poses-json PATH] [--pairs-out FILE]

Visual localization against a posed database (the paper's top-K protocol): each query is encoded, K database
images are retrieved, one decoder pass per (database, query) pair gives T_dbFromQuery, and motion averaging
over the K gives the query's camToWorld in the database's world (OpenCV axes, the database's units).

  --db DB        a folder with a COLMAP model (cameras/images .txt or .bin, in the root, sparse/ or sparse/0/,
                 images beside it or in images/), a poses JSON (this app's export), a TUM groundtruth.txt with
                 images named by timestamp (or --tum-trajectory FILE), a gt.json (../shared/data), or a 7 Scenes /
                 Cambridge Landmarks scene folder (train split = database)
  --queries Q    the database folder itself (7 Scenes / Cambridge: its test split; else every database image,
                 each against the others), another posed folder, a folder of images, or one image
  --model M      model.safetensors file or folder, URL, or Reloc3r-224 / Reloc3r-512
  --oracle       GT relative poses (needs posed queries): checks the protocol, the poses must equal the GT
Retrieval (default: all database images):
  --pairs FILE   retrieval list, one 'QUERY DATABASE' pair per line, best first (NetVLAD / hloc pairs files
                 as they are); --top K keeps the first K of each query's list
  --retrieve K   built-in retrieval (ours): top K by cosine similarity of the normalised mean encoder token
  --robust       inlier selection over the K candidates before averaging (exhaustive RANSAC on rotations,
                 then on ray intersections; src/geometry/robust-motion-averaging.ts)
  --res          network input: 512 (default) or 224
  --json         one JSON object on stdout: {"queries": [{"name", "camToWorld" (4x4 row-major), "database"
                 (names used, retrieval order), "scores", "inliers", "degenerate", "conditioning",
                 "maxRayAngleDeg", "T_dbFromQuery" (raw head per database image used), "timingsMs", and with GT "error" {"t_m", "r_deg"} and "retrievedGt"
                 [{"rotDeg", "distM"}] per database image used}], "database", ...}
  --tum PATH     queries as TUM text (timestamp from a numeric file name, else the query's position)
  --colmap DIR   queries as a COLMAP text model (nominal intrinsics, ${NOMINAL_FOV_DEG} deg on the long side)
  --poses-json PATH   database (keyframe: true) and queries in the app's poses JSON
  --pairs-out FILE    the database images each query used, as a pairs file (QUERY DATABASE lines, in order)
  --tum-trajectory FILE, --tum-images DIR   a TUM database's trajectory and image folder (inside --db)
${helpRow('--runtime', 13, RUNTIME_HELP)}
${helpRow('--threads N', 13, THREADS_HELP)}`;

/** Options shared with `reloc3r eval --visloc`. */
export const VISLOC_OPTIONS = {
  db: { type: 'string' },
  queries: { type: 'string' },
  ...MODEL_OPTION,
  oracle: { type: 'boolean', default: false },
  pairs: { type: 'string' },
  top: { type: 'string' },
  retrieve: { type: 'string' },
  robust: { type: 'boolean', default: false },
  ...RES_OPTION,
  ...THREADS_OPTION,
  ...RUNTIME_OPTION,
  seed: { type: 'string' },
  'tum-trajectory': { type: 'string' },
  'tum-images': { type: 'string' },
} as const;

type VislocValues = {
  [K in keyof typeof VISLOC_OPTIONS]?: (typeof VISLOC_OPTIONS)[K]['type'] extends 'boolean' ? boolean : string;
};

export function vislocRunOptions(v: VislocValues, command: string) {
  if (!v.db) throw new CliError(`--db DB is required (see reloc3r ${command} --help)`, 2);
  if (!v.queries) throw new CliError(`--queries Q is required (see reloc3r ${command} --help)`, 2);
  if (v.oracle === (v.model !== undefined))
    throw new CliError('give exactly one pose source: --model M or --oracle', 2);
  if (v.pairs !== undefined && v.retrieve !== undefined)
    throw new CliError('give --pairs FILE or --retrieve K, not both', 2);
  if (v.top !== undefined && v.pairs === undefined)
    throw new CliError('--top K applies to a --pairs list (use --retrieve K for built-in retrieval)', 2);
  const runtime = parseRuntime(v.runtime);
  if (v.oracle && runtime !== 'node') throw new CliError('--runtime applies to --model, not --oracle', 2);
  const seed = v.seed === undefined ? 777 : Number(v.seed);
  if (!Number.isInteger(seed) || seed < 0)
    throw new CliError(`--seed must be a non-negative integer, got '${v.seed}'`, 2);
  return {
    db: v.db,
    queries: v.queries,
    dbOptions: { tumTrajectory: v['tum-trajectory'], tumImages: v['tum-images'] },
    pairs: v.pairs,
    top: parsePositiveInt(v.top, '--top'),
    retrieve: parsePositiveInt(v.retrieve, '--retrieve'),
    robust: v.robust === true,
    model: v.model ?? null,
    res: parseRes(v.res ?? '512'),
    threads: parseThreads(v.threads),
    runtime,
    seed,
  };
}

export function queryJson(run: VislocRun) {
  const gtOf = new Map(run.queries.map((q) => [q.name, q.camToWorld]));
  return run.results.map((r) => {
    const gt = run.queriesHaveGt ? gtOf.get(r.name) : undefined;
    return {
      name: r.name,
      camToWorld: r.camToWorld,
      database: r.retrieved.map((d) => d.name),
      scores: r.retrieved.map((d) => d.score),
      inliers: r.inliers === null ? null : r.inliers.map((i) => r.retrieved[i].name),
      degenerate: r.degenerate,
      conditioning: r.conditioning,
      maxRayAngleDeg: r.maxRayAngleDeg,
      signConsistent: r.signConsistent,
      T_dbFromQuery: r.T_dbFromQuery,
      timingsMs: r.timingsMs,
      ...(gt
        ? {
            error: poseError(r.camToWorld, gt),
            retrievedGt: r.retrieved.map((d) => overlapProxy(run.dbImages[d.index].camToWorld, gt)),
          }
        : {}),
    };
  });
}

async function writeExports(
  run: VislocRun,
  v: { tum?: string; colmap?: string; 'poses-json'?: string; 'pairs-out'?: string },
): Promise<void> {
  const write = async (path: string, text: string, what: string) => {
    try {
      await writeFile(path, text);
    } catch (e) {
      throw new CliError(`cannot write the ${what} to ${path} (${(e as NodeJS.ErrnoException).code ?? String(e)})`);
    }
    log(`${what} written to ${path}`);
  };
  if (v.tum) await write(v.tum, vislocTum(run.results, run.database.name), 'TUM trajectory');
  if (v['pairs-out'])
    await write(
      v['pairs-out'],
      writePairsFile(run.results.map((r) => ({ query: r.name, database: r.retrieved.map((d) => d.name) }))),
      'pairs file',
    );
  if (v['poses-json']) await write(v['poses-json'], vislocPosesJson(run.dbImages, run.results), 'poses JSON');
  if (v.colmap) {
    let text;
    try {
      text = vislocColmap(run.results, (q) => run.sizes.get(run.queries[q.index].path) ?? [0, 0]);
    } catch (e) {
      throw new CliError(
        `--colmap: ${e instanceof Error ? e.message : String(e)}${run.sizes.size === 0 ? ' (the oracle reads no images, so their sizes are unknown)' : ''}`,
      );
    }
    await mkdir(v.colmap, { recursive: true });
    for (const [f, t] of [
      ['cameras.txt', text.camerasTxt],
      ['images.txt', text.imagesTxt],
      ['points3D.txt', text.points3DTxt],
    ] as const) {
      await write(join(v.colmap, f), t, `COLMAP ${f}`);
    }
  }
}

export const command: CliCommand = {
  name: 'visloc',
  summary: 'localize query photos against a posed database (top-K retrieval + motion averaging)',
  usage,
  async run(argv) {
    const { values: v } = parseCommandArgs('visloc', argv, {
      allowPositionals: false,
      strict: true,
      options: {
        ...VISLOC_OPTIONS,
        json: { type: 'boolean', default: false },
        tum: { type: 'string' },
        colmap: { type: 'string' },
        'poses-json': { type: 'string' },
        'pairs-out': { type: 'string' },
      },
    });
    const options = vislocRunOptions(v, 'visloc');
    const t0 = performance.now();
    const run = await runVisloc({
      ...options,
      onQuery: (done, total, q) =>
        log(
          `[${done}/${total}] ${q.name}: ${q.retrieved.length} views${q.degenerate ? ', DEGENERATE' : ''}, ${q.timingsMs.total.toFixed(0)} ms`,
        ),
    });
    await writeExports(run, v);
    const queries = queryJson(run);
    if (v.json) {
      writeJson({
        database: {
          name: run.database.name,
          format: run.database.format,
          images: run.dbImages.length,
          notes: run.database.notes,
        },
        source: run.engineName,
        retrieval: options.pairs ? 'pairs' : options.retrieve ? 'tokens' : 'all',
        robust: options.robust,
        res: options.res,
        convention: 'camToWorld: X_world = M X_cam, row-major 4x4, OpenCV camera axes, the database world',
        queries,
        databaseEncodeMs: run.databaseEncodeMs,
        seconds: (performance.now() - t0) / 1000,
      });
      return 0;
    }
    const lines = [
      `${run.database.name} (${run.database.format}), ${run.engineName}: query camToWorld centres (database world)`,
    ];
    for (const q of queries) {
      const c = translationOf(q.camToWorld)
        .map((x) => x.toFixed(4))
        .join(', ');
      const err = 'error' in q && q.error ? `  error ${q.error.t_m.toFixed(3)} m ${q.error.r_deg.toFixed(2)}°` : '';
      lines.push(`${q.name}: centre (${c}) from ${q.database.length} views${q.degenerate ? ' DEGENERATE' : ''}${err}`);
    }
    process.stdout.write(`${lines.join('\n')}\n`);
    return 0;
  },
};
