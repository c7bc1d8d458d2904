/**
 * Node: the shared part of `reloc3r visloc` and `reloc3r eval --visloc`: reads the database and the queries,
 * builds the engine (network on onnxruntime-node, or the oracle), runs src/pipeline/visloc.ts.
 *
 * Queries (--queries Q): the database folder itself (its test split for 7 Scenes / Cambridge, else its own
 * images, each localized against the others), another posed folder (its images with their GT), a folder of
 * plain images (no GT), or one image file.
 */
import { readFile, stat } from 'node:fs/promises';
import { resolve } from 'node:path';
import { readPairsFile } from '../../src/geometry/formats/pairs-file.ts';
import { DatabaseError, IMAGE_FILE, type PosedDatabase, type PosedImage } from '../../src/database/posed-database.ts';
import { readPosedDatabase, type ReadDatabaseOptions } from '../../src/database/read-posed-database.ts';
import { oracleVislocEngine } from '../../src/eval/visloc-oracle.ts';
import { decodeImageFile } from '../../src/image/decode-node.ts';
import { preprocessImage, type PreprocessMode } from '../../src/image/preprocess.ts';
import { loadModelNode } from '../../src/model/load-model-node.ts';
import { compareNatural } from '../../src/pipeline/natural-order.ts';
import type { RetrievalSpec } from '../../src/pipeline/retrieval.ts';
import { networkVislocEngine } from '../../src/pipeline/visloc-network.ts';
import {
  createEncodedDatabase,
  localizeQueries,
  releaseDatabase,
  VislocInputError,
  type LocalizedQuery,
  type VislocEngine,
  type VislocImage,
} from '../../src/pipeline/visloc.ts';
import { resolveCheckpointNode } from '../../src/weights/checkpoint-source-node.ts';
import { CliError, log } from '../cli-support.ts';
import { ortRuntimeFor, type CliRuntime } from '../cli-options.ts';
import { progressPrinter } from '../progress.ts';
import { nodeFolder } from './node-folder.ts';

export interface VislocRunOptions {
  db: string;
  queries: string;
  dbOptions?: ReadDatabaseOptions;
  pairs?: string;
  retrieve?: number;
  top?: number;
  robust: boolean;
  /** A --model spec, or null for the oracle. */
  model: string | null;
  res: PreprocessMode;
  threads?: number;
  /** Which ONNX Runtime runs the network (default onnxruntime-node). */
  runtime?: CliRuntime;
  seed?: number;
  onQuery?: (done: number, total: number, q: LocalizedQuery) => void;
}

export interface QueryImage extends VislocImage {
  /** Absolute path. */
  path: string;
}

export interface VislocRun {
  database: PosedDatabase;
  /** Database images with absolute paths. */
  dbImages: (PosedImage & { path: string })[];
  queries: QueryImage[];
  queriesHaveGt: boolean;
  engineName: string;
  results: LocalizedQuery[];
  /** Image size per absolute path (of the images the network read). */
  sizes: Map<string, [number, number]>;
  databaseEncodeMs: number;
}

const message = (e: unknown): string => (e instanceof Error ? e.message : String(e));

/** Reads --db (a folder), every problem as a one-line CliError. */
export async function readDatabase(
  dir: string,
  options?: ReadDatabaseOptions,
): Promise<{ db: PosedDatabase; root: string }> {
  let info;
  try {
    info = await stat(dir);
  } catch {
    throw new CliError(`no such database folder: ${dir}`, 2);
  }
  if (!info.isDirectory())
    throw new CliError(`--db takes a folder (with a COLMAP model, poses JSON, ...), got a file: ${dir}`, 2);
  const folder = await nodeFolder(dir);
  try {
    return { db: await readPosedDatabase(folder, options), root: folder.root };
  } catch (e) {
    if (e instanceof DatabaseError) throw new CliError(`--db ${dir}: ${e.message}`);
    throw e;
  }
}

/** Resolves --queries into images (with GT where the folder is posed). */
export async function readQueries(
  spec: string,
  database: PosedDatabase,
  dbRoot: string,
): Promise<{ queries: QueryImage[]; haveGt: boolean }> {
  const abs = resolve(spec);
  let info;
  try {
    info = await stat(abs);
  } catch {
    throw new CliError(`no such query folder or image: ${spec}`, 2);
  }
  // file = the absolute path: the pipeline leaves a query's own file out of its database.
  const withPath = (root: string) => (im: VislocImage) => ({
    ...im,
    file: resolve(root, im.file),
    path: resolve(root, im.file),
  });
  if (info.isFile()) {
    if (!IMAGE_FILE.test(abs)) throw new CliError(`--queries: ${spec} is not an image file`, 2);
    return { queries: [{ name: abs.split(/[\\/]/).pop() as string, file: abs, path: abs }], haveGt: false };
  }
  if (abs === dbRoot) {
    const list = database.testSplit ?? database.images;
    return { queries: list.map(withPath(dbRoot)), haveGt: true };
  }
  const folder = await nodeFolder(abs);
  try {
    const posed = await readPosedDatabase(folder);
    return { queries: (posed.testSplit ?? posed.images).map(withPath(folder.root)), haveGt: true };
  } catch (e) {
    if (!(e instanceof DatabaseError)) throw e;
  }
  const images = folder.files.filter((f) => IMAGE_FILE.test(f)).sort(compareNatural);
  if (images.length === 0) throw new CliError(`--queries ${spec}: no images in the folder`, 2);
  return {
    queries: images.map((f) => ({ name: f, file: resolve(folder.root, f), path: resolve(folder.root, f) })),
    haveGt: false,
  };
}

async function retrievalSpec(o: VislocRunOptions): Promise<RetrievalSpec> {
  if (o.pairs !== undefined) {
    let text;
    try {
      text = await readFile(o.pairs, 'utf8');
    } catch (e) {
      throw new CliError(
        `cannot read the pairs file ${o.pairs} (${(e as NodeJS.ErrnoException).code ?? message(e)})`,
        2,
      );
    }
    try {
      return { kind: 'pairs', pairs: readPairsFile(text), top: o.top };
    } catch (e) {
      throw new CliError(`--pairs ${o.pairs}: ${message(e)}`, 2);
    }
  }
  if (o.retrieve !== undefined) return { kind: 'tokens', top: o.retrieve };
  return { kind: 'all' };
}

export async function runVisloc(o: VislocRunOptions): Promise<VislocRun> {
  const { db: database, root } = await readDatabase(o.db, o.dbOptions);
  for (const n of database.notes) log(`database: ${n}`);
  const dbImages = database.images.map((im) => ({ ...im, file: resolve(root, im.file), path: resolve(root, im.file) }));
  const { queries, haveGt } = await readQueries(o.queries, database, root);
  if (o.model === null && !haveGt)
    throw new CliError('--oracle needs posed queries (GT): give a posed --queries folder', 2);
  const retrieval = await retrievalSpec(o);
  log(
    `database ${database.name} (${database.format}): ${dbImages.length} images; ${queries.length} queries${haveGt ? ' with GT' : ''}; retrieval ${retrieval.kind === 'pairs' ? `pairs file${o.top ? `, first ${o.top}` : ''}` : retrieval.kind === 'tokens' ? `built-in, top ${retrieval.top}` : 'all database images'}${o.robust ? ', robust' : ''}`,
  );

  const sizes = new Map<string, [number, number]>();
  let engine: VislocEngine<unknown>;
  let dispose = async (): Promise<void> => {};
  if (o.model === null) engine = oracleVislocEngine(o.seed ?? 777) as VislocEngine<unknown>;
  else {
    const checkpoint = await resolveCheckpointNode(o.model, { onProgress: progressPrinter() });
    if (checkpoint.notice) log(checkpoint.notice);
    const loaded = await loadModelNode(checkpoint, {
      runtime: await ortRuntimeFor(o.runtime ?? 'node', o.threads),
      numThreads: o.threads,
    });
    const res = o.res;
    const load = async (im: VislocImage) => {
      const path = (im as QueryImage).path;
      const px = await decodeImageFile(path);
      sizes.set(path, [px.width, px.height]);
      return preprocessImage(px, res);
    };
    engine = networkVislocEngine(
      loaded.model,
      load,
      `${checkpoint.label} (${loaded.model.info.runtime}/${loaded.model.info.backend}, res ${res})`,
    ) as VislocEngine<unknown>;
    dispose = () => loaded.model.dispose();
  }
  const encoded = createEncodedDatabase<unknown>(dbImages);
  const results: LocalizedQuery[] = [];
  try {
    for await (const r of localizeQueries(engine, encoded, queries, {
      retrieval,
      robust: o.robust,
      onQuery: o.onQuery,
      onDatabase: (p) => {
        if (p.done === p.total || p.done % Math.max(1, Math.ceil(p.total / 10)) === 0)
          log(`encoding database ${p.done}/${p.total}`);
      },
    })) {
      results.push(r);
    }
  } catch (e) {
    if (e instanceof VislocInputError) throw new CliError(e.message, 2);
    throw e;
  } finally {
    releaseDatabase(engine, encoded);
    await dispose();
  }
  return {
    database,
    dbImages,
    queries,
    queriesHaveGt: haveGt,
    engineName: engine.name,
    results,
    sizes,
    databaseEncodeMs: encoded.encodeMs,
  };
}
