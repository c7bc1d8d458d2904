/**
 * The map mode of the built app in headless Chromium (WASM), small golden checkpoint at 224: a posed database
 * folder (the app's poses JSON beside 8 TUM RGB-D frames, GT poses) and 3 query photos; a run cancelled at once
 * ends as cancelled and leaves the app usable; the next run shows 8 database frusta and 3 localized query frusta,
 * and its JSON export's query poses equal `reloc3r visloc --runtime web` on the same folders (the CLI's decode and
 * preprocessing, onnxruntime-web's WASM kernels in Node: the app's runtime): every camToWorld entry within 1e-6,
 * the same database images used; no console errors; no request leaves 127.0.0.1; a folder that is no database
 * gives its message and keeps the loaded one.
 */
import { readFile } from 'node:fs/promises';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { readPosesJson } from '../../src/geometry/formats/poses-json.ts';
import { maxAbsDiff, type Mat4Rows } from '../../src/geometry/mat4.ts';
import { dataDir } from '../support/paths.ts';
import { buildAndServe, foreignRequests, launch, type BuiltApp, type Session } from './support/app-harness.ts';
import { openMapWithGoldenModel, tumMapFolders, vislocOnFolders, type MapFolders } from './support/map-folders.ts';

const TUM = join(dataDir, 'tum_fr3_long_office');
let app: BuiltApp;
let session: Session;
let dbDir: string;
let queryFiles: string[];
let folders: MapFolders | undefined;
let cli: { queries: { name: string; camToWorld: Mat4Rows; database: string[] }[] };

const page = () => session.page;
const status = async (): Promise<string> => (await page().getByTestId('map-status').textContent()) ?? '';

beforeAll(async () => {
  folders = tumMapFolders('r3-map-e2e-', [0, 2, 4, 6, 8, 10, 12, 14], [3, 9, 13]);
  ({ dbDir, queryFiles } = folders);
  [app, cli] = await Promise.all([buildAndServe(), vislocOnFolders<typeof cli>(folders, { retrieve: 2 })]);
  session = await launch({ viewport: { width: 1360, height: 1000 } });
  await openMapWithGoldenModel(page(), app.url);
}, 300_000);

afterAll(async () => {
  await session?.close();
  await app?.close();
  folders?.remove();
});

describe('map mode (poses-JSON database of 8 TUM frames, 3 queries, small golden checkpoint, 224, WASM)', () => {
  it('opens the database folder and the query photos; the database frusta appear', async () => {
    const p = page();
    expect(await p.getByRole('tab', { name: /Map/ }).getAttribute('aria-selected')).toBe('true');
    await p.getByLabel('Database folder', { exact: true }).setInputFiles(dbDir);
    await expect
      .poll(() => p.getByTestId('map-db-info').textContent())
      .toMatch(/office-db: poses JSON, 8 posed images/);
    await expect.poll(() => p.getByTestId('map-scene').getAttribute('data-database')).toBe('8');
    await p.getByLabel('Query photos', { exact: true }).setInputFiles(queryFiles);
    await expect
      .poll(() => p.getByTestId('map-queries-info').textContent(), { timeout: 30_000 })
      .toMatch(/^3 photos: .*\(640×480\)/);
    await p.getByLabel('K (database images per query)').fill('2');
  });

  it('a folder that is no database gives one clear message and keeps the loaded one', async () => {
    const p = page();
    await p.getByLabel('Database folder', { exact: true }).setInputFiles(join(TUM, 'rgb_30hz'));
    await expect
      .poll(() =>
        p
          .getByRole('alert')
          .filter({ hasText: /holds no posed database.*previous database .* is kept/ })
          .count(),
      )
      .toBe(1);
    expect(await p.getByTestId('map-db-info').textContent()).toMatch(/office-db: poses JSON, 8 posed images/);
  });

  it('a run cancelled at once ends as cancelled; the next run localizes all 3 queries', async () => {
    const p = page();
    await p.getByRole('button', { name: 'Localize queries' }).click();
    await p.getByRole('button', { name: 'Cancel' }).click();
    await expect.poll(status, { timeout: 60_000 }).toMatch(/^Cancelled after [0-2] queries/);
    await p.getByRole('button', { name: 'Localize queries' }).click();
    await expect.poll(status, { timeout: 180_000 }).toMatch(/^Done: 3 queries/);
    expect(await p.getByTestId('map-scene').getAttribute('data-queries')).toBe('3');
    expect(await p.getByTestId('map-result-row').count()).toBe(3);
  });

  it('the JSON export equals reloc3r visloc --runtime web (1e-6 per entry), same database images used', async () => {
    const p = page();
    const [dl] = await Promise.all([
      p.waitForEvent('download'),
      p.getByRole('button', { name: 'Export JSON' }).click(),
    ]);
    const frames = readPosesJson(await readFile((await dl.path())!, 'utf8')).frames;
    expect(frames.filter((f) => f.keyframe)).toHaveLength(8);
    const queries = frames.filter((f) => !f.keyframe);
    expect(queries.map((q) => q.name)).toEqual(cli.queries.map((q) => q.name));
    const rows = await p.getByTestId('map-result-row').allTextContents();
    cli.queries.forEach((q, i) =>
      q.database.forEach((d) => expect(rows[i], JSON.stringify(cli.queries[i].database)).toContain(d)),
    );
    // Same runtime and kernels (onnxruntime-web WASM) as the app: measured bit-identical here (CLI at 1 or 2
    // threads). Against onnxruntime-node CPU the heads differ in their last float32 bits, which the ray
    // intersection amplifies: 3.3e-7 in rotation, 1.6e-6 m in the centres on these frames.
    const rot = (m: Mat4Rows) => m.slice(0, 3).map((r) => r.slice(0, 3));
    const centre = (m: Mat4Rows) => m.slice(0, 3).map((r) => [r[3]]);
    const diffs = queries.map((q, i) => ({
      name: q.name,
      rotation: maxAbsDiff(rot(q.camToWorld), rot(cli.queries[i].camToWorld)),
      centre: maxAbsDiff(centre(q.camToWorld), centre(cli.queries[i].camToWorld)),
    }));
    for (const d of diffs) {
      expect(d.rotation, JSON.stringify(diffs)).toBeLessThan(1e-6);
      expect(d.centre, JSON.stringify(diffs)).toBeLessThan(1e-6);
    }
  });

  it('no console errors; no request left 127.0.0.1', () => {
    expect(session.consoleErrors).toEqual([]);
    expect(foreignRequests(session.requests)).toEqual([]);
  });
});
