/**
 * The map mode's persistent token cache in the built app (headless Chromium, WASM, small golden checkpoint, 224):
 * a database of 6 TUM frames (poses JSON) and 2 queries is localized, the page is reloaded, the same folder and
 * queries are opened again: the worker reports 0 database encodes, all 6 from the token cache (OPFS), and the
 * exported query poses are bit-identical to the first run's; a copy of the folder with one image replaced encodes
 * exactly that one. Settings lists the entry with its size; Clear all empties it. No console errors.
 */
import { mkdtempSync, rmSync } from 'node:fs';
import { readFile } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { readPosesJson } from '../../src/geometry/formats/poses-json.ts';
import type { Mat4Rows } from '../../src/geometry/mat4.ts';
import { buildAndServe, launch, type BuiltApp, type Session } from './support/app-harness.ts';
import { copyTumQueries, openMapWithGoldenModel, tumRgbViews, writeTumDatabase } from './support/map-folders.ts';

let app: BuiltApp;
let session: Session;
let dbDir: string;
let changedDbDir: string;
let queryFiles: string[];
let tmp: string | undefined;
let firstPoses: { name: string; camToWorld: Mat4Rows }[];

const page = () => session.page;
const status = async (): Promise<string> => (await page().getByTestId('map-status').textContent()) ?? '';
const tokenLine = async (): Promise<string> => (await page().getByTestId('map-token-cache').textContent()) ?? '';

async function loadModel(): Promise<void> {
  await openMapWithGoldenModel(page(), app.url);
}

/** Opens the folder and the queries, runs with K = 2, returns the exported query poses. */
async function localize(folder: string): Promise<{ name: string; camToWorld: Mat4Rows }[]> {
  const p = page();
  await p.getByLabel('Database folder', { exact: true }).setInputFiles(folder);
  await expect.poll(() => p.getByTestId('map-db-info').textContent()).toMatch(/cache-db: poses JSON, 6 posed images/);
  await p.getByLabel('Query photos', { exact: true }).setInputFiles(queryFiles);
  await expect.poll(() => p.getByTestId('map-queries-info').textContent(), { timeout: 30_000 }).toMatch(/^2 photos/);
  await p.getByLabel('K (database images per query)').fill('2');
  await p.getByRole('button', { name: 'Localize queries' }).click();
  await expect.poll(status, { timeout: 180_000 }).toMatch(/^Done: 2 queries/);
  const [dl] = await Promise.all([p.waitForEvent('download'), p.getByRole('button', { name: 'Export JSON' }).click()]);
  return readPosesJson(await readFile((await dl.path())!, 'utf8'))
    .frames.filter((f) => !f.keyframe)
    .map((f) => ({ name: f.name, camToWorld: f.camToWorld }));
}

beforeAll(async () => {
  tmp = mkdtempSync(join(tmpdir(), 'r3-map-cache-e2e-'));
  const views = tumRgbViews();
  const dbViews = [0, 3, 6, 9, 12, 15].map((i) => views[i]);
  dbDir = join(tmp, 'a', 'cache-db');
  changedDbDir = join(tmp, 'b', 'cache-db');
  writeTumDatabase(dbDir, dbViews);
  // Same folder name and poses, database image 2 holds another frame's bytes.
  writeTumDatabase(changedDbDir, dbViews, { at: 2, by: views[7].image });
  queryFiles = copyTumQueries(
    join(tmp, 'queries'),
    [4, 10].map((i) => views[i]),
  );
  app = await buildAndServe();
  session = await launch({ viewport: { width: 1360, height: 1000 } });
  await loadModel();
}, 300_000);

afterAll(async () => {
  await session?.close();
  await app?.close();
  if (tmp) rmSync(tmp, { recursive: true, force: true });
});

describe('map mode token cache (6 TUM frames, 2 queries, small golden checkpoint, 224, WASM)', () => {
  it('the first run encodes all 6 database images and writes them to the token cache; Settings lists it', async () => {
    firstPoses = await localize(dbDir);
    expect(firstPoses.map((q) => q.name)).toHaveLength(2);
    expect(await tokenLine()).toMatch(
      /^0 database images from the token cache \(\d+\.\d MiB, OPFS\) · 6 database images encoded by this run\.$/,
    );
    const entry = page().getByTestId('token-cache-entry');
    await expect.poll(() => entry.count()).toBe(1);
    expect(await entry.textContent()).toMatch(/cache-db .* · 224 · fp32 · WASM: 6 images, \d+\.\d MiB/);
  }, 240_000);

  it('after a reload the same folder encodes nothing and the poses are bit-identical', async () => {
    await page().reload();
    await loadModel();
    const again = await localize(dbDir);
    expect(await tokenLine()).toMatch(
      /^6 database images from the token cache \(\d+\.\d MiB, OPFS\) · 0 database images encoded by this run\.$/,
    );
    expect(again).toEqual(firstPoses);
  }, 240_000);

  it('one changed image (same name, other bytes) re-encodes exactly that image', async () => {
    await page().reload();
    await loadModel();
    const changed = await localize(changedDbDir);
    expect(await tokenLine()).toMatch(
      /^5 database images from the token cache \(\d+\.\d MiB, OPFS\) · 1 database image encoded by this run\.$/,
    );
    expect(changed).toHaveLength(2);
  }, 240_000);

  it('Clear all token caches empties the list; no console errors', async () => {
    const p = page();
    await expect.poll(() => p.getByTestId('token-cache-entry').count()).toBe(1);
    await p.getByRole('button', { name: 'Clear all token caches' }).click();
    await expect.poll(() => p.getByTestId('token-cache-entry').count()).toBe(0);
    expect(await p.getByTestId('token-cache-size').textContent()).toMatch(/^None yet/);
    expect(session.consoleErrors).toEqual([]);
  });
});
