/**
 * The map-mode e2e tests' inputs from the shared TUM set: a poses-JSON database folder and query photos in a temp
 * folder (removed by `remove()`), the built app opened on the map tab with the small golden checkpoint at 224, and
 * `reloc3r visloc` on the same folders with the same model, resolution and runtime (the app's reference).
 */
import { copyFileSync, mkdirSync, mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import type { Page } from 'playwright-core';
import { writePosesJson } from '../../../src/geometry/formats/poses-json.ts';
import { dataDir, smallModelDir } from '../../support/paths.ts';
import { camToWorldOf, loadGt } from '../../support/real-gt.ts';
import { runCli } from '../../support/run-cli.ts';
import { openGoldenCheckpoint } from './fixtures.ts';

const TUM = join(dataDir, 'tum_fr3_long_office');
export type TumView = ReturnType<typeof loadGt>['views'][number];

/** The TUM set's 1 Hz RGB views, in time order (the GT file's order). */
export function tumRgbViews(): TumView[] {
  return loadGt('tum_fr3_long_office').views.filter((v) => v.image.startsWith('rgb_1hz/'));
}

const fileName = (v: TumView): string => v.image.split('/')[1];

/** A database folder: the views' images and their GT poses as poses.json; `replace` puts another image's bytes in. */
export function writeTumDatabase(dir: string, views: readonly TumView[], replace?: { at: number; by: string }): void {
  mkdirSync(dir, { recursive: true });
  views.forEach((v, i) => copyFileSync(join(TUM, replace?.at === i ? replace.by : v.image), join(dir, fileName(v))));
  writeFileSync(
    join(dir, 'poses.json'),
    writePosesJson({ frames: views.map((v) => ({ name: fileName(v), camToWorld: camToWorldOf(v) })) }),
  );
}

/** Copies the views' images into `dir`; returns their paths. */
export function copyTumQueries(dir: string, views: readonly TumView[]): string[] {
  mkdirSync(dir, { recursive: true });
  return views.map((v) => {
    const p = join(dir, fileName(v));
    copyFileSync(join(TUM, v.image), p);
    return p;
  });
}

export interface MapFolders {
  tmp: string;
  dbDir: string;
  qDir: string;
  queryFiles: string[];
  remove(): void;
}

/** `office-db` (the views at `dbAt`, poses JSON) and `queries` (the views at `queryAt`) in a new temp folder. */
export function tumMapFolders(prefix: string, dbAt: readonly number[], queryAt: readonly number[]): MapFolders {
  const views = tumRgbViews();
  const tmp = mkdtempSync(join(tmpdir(), prefix));
  const dbDir = join(tmp, 'office-db');
  const qDir = join(tmp, 'queries');
  writeTumDatabase(
    dbDir,
    dbAt.map((i) => views[i]),
  );
  const queryFiles = copyTumQueries(
    qDir,
    queryAt.map((i) => views[i]),
  );
  return { tmp, dbDir, qDir, queryFiles, remove: () => rmSync(tmp, { recursive: true, force: true }) };
}

/** Opens the app's map tab and loads the small golden checkpoint from a local file, at 224. */
export async function openMapWithGoldenModel(page: Page, appUrl: string): Promise<void> {
  await page.goto(`${appUrl}#map`);
  await page.waitForSelector('#app[data-ready="true"]');
  await openGoldenCheckpoint(page);
  await page.getByRole('radio', { name: '224', exact: true }).check();
}

/**
 * `reloc3r visloc --json` on the folders: small golden checkpoint, 224, onnxruntime-web WASM in Node (the app's
 * kernels), top `retrieve` by built-in retrieval; its JSON document, parsed. Throws with the CLI's stderr on failure.
 */
export async function vislocOnFolders<T>(
  folders: MapFolders,
  options: { retrieve: number; robust?: boolean },
): Promise<T> {
  const r = await runCli(
    'visloc',
    '--db',
    folders.dbDir,
    '--queries',
    folders.qDir,
    '--model',
    smallModelDir,
    '--res',
    '224',
    '--retrieve',
    String(options.retrieve),
    ...(options.robust ? ['--robust'] : []),
    '--runtime',
    'web',
    '--json',
  );
  if (r.status !== 0) throw new Error(`reloc3r visloc exited with ${r.status}: ${r.stderr}`);
  return JSON.parse(r.stdout) as T;
}
