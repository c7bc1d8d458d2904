/**
 * The map mode's Explain view in the built app (headless Chromium, WASM, small golden checkpoint at 224): a
 * poses-JSON database of 8 TUM RGB-D frames and 3 query photos, top 3 by built-in retrieval, robust averaging.
 * Selecting a query (its row) shows its 3 rays named by database image, drawn in the map; the centre, each ray's
 * origin, direction and distance and the inliers equal src/geometry's explainMotionAverage on the app's own JSON
 * export (its database poses and each query's raw heads and inliers), and the centre equals it on
 * `reloc3r visloc --runtime web --json` (the app's onnxruntime-web WASM kernels: 1e-6, as in map-mode.test.ts); the arrow keys select the next
 * query, a click on a query's frustum selects it, the size slider and the rays toggle only re-render; no console
 * errors. Takes the README's map-explainer screenshot (support/screenshots.ts).
 */
import { readFile } from 'node:fs/promises';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { maxAbsDiff, type Mat4Rows } from '../../src/geometry/mat4.ts';
import { explainMotionAverage, type MotionExplanation } from '../../src/geometry/motion-diagnostics.ts';
import { buildAndServe, launch, type BuiltApp, type Session } from './support/app-harness.ts';
import { openMapWithGoldenModel, tumMapFolders, vislocOnFolders, type MapFolders } from './support/map-folders.ts';
import { colourCentroid, highlightCentroid } from './support/pixels.ts';
import { saveScreenshot } from './support/screenshots.ts';

/** src/viewer MAP_COLORS.query and .degenerate as RGB. */
const MAP_QUERY = [0x34, 0xc7, 0x59] as const;
const MAP_DEGENERATE = [0xff, 0x3b, 0x30] as const;
const K = 3;

interface ExportDoc {
  frames: { name: string; camToWorld: Mat4Rows; keyframe?: boolean }[];
  localization: {
    queries: { name: string; database: string[]; T_dbFromQuery: Mat4Rows[]; inliers: number[] | null }[];
  };
}
interface CliQuery {
  name: string;
  database: string[];
  T_dbFromQuery: Mat4Rows[];
  inliers: string[] | null;
}

let app: BuiltApp;
let session: Session;
let dbDir: string;
let queryFiles: string[];
let folders: MapFolders | undefined;
let cli: { queries: CliQuery[] };
let exported: ExportDoc;

const page = () => session.page;
const card = () => page().getByTestId('map-explain-card');
const status = async (): Promise<string> => (await page().getByTestId('map-status').textContent()) ?? '';

/** What the app's card shows: centre, and per ray origin, direction, distance and inlier mark. */
async function shown() {
  const c = card();
  const centre = JSON.parse((await c.getByTestId('explain-centre').getAttribute('data-value'))!) as number[];
  const rays = await c.getByTestId('explain-ray').evaluateAll((trs) =>
    trs.map((tr) => {
      const values = [...tr.querySelectorAll('td[data-value]')].map((td) => td.getAttribute('data-value')!);
      return {
        from: tr.querySelector('th')!.textContent!,
        origin: JSON.parse(values[0]) as number[],
        direction: JSON.parse(values[1]) as number[],
        distance: Number(values[2]),
        inlier: tr.querySelector('[data-testid=explain-inlier]')?.textContent ?? '',
      };
    }),
  );
  return { centre, rays };
}

/** explainMotionAverage in Node from the exported JSON: database poses by name, the query's heads and inliers. */
function fromExport(queryName: string): { e: MotionExplanation; database: string[] } {
  const q = exported.localization.queries.find((x) => x.name === queryName)!;
  const pose = (name: string) => exported.frames.find((f) => f.keyframe && f.name === name)!.camToWorld;
  const e = explainMotionAverage(q.database.map(pose), q.T_dbFromQuery, q.inliers ? { inliers: q.inliers } : {});
  return { e, database: q.database };
}

async function expectShownEquals(queryName: string): Promise<void> {
  const { e, database } = fromExport(queryName);
  await expect.poll(() => card().getByTestId('explain-subject').textContent()).toContain(`Query ${queryName}:`);
  const s = await shown();
  expect(s.rays.map((r) => r.from)).toEqual(database);
  expect(maxAbsDiff([s.centre], [e.centre])).toBeLessThan(1e-12);
  expect(s.rays).toHaveLength(e.rays.length);
  s.rays.forEach((r, i) => {
    expect(maxAbsDiff([r.origin], [e.rays[i].origin])).toBeLessThan(1e-12);
    expect(maxAbsDiff([r.direction], [e.rays[i].direction])).toBeLessThan(1e-12);
    expect(Math.abs(r.distance - e.rays[i].distanceToCentre)).toBeLessThan(1e-9);
    expect(r.inlier).toBe(e.rays[i].inlier ? 'inlier' : 'left out');
  });
  expect(await card().getByTestId('explain-verdict').textContent()).toBe(e.explanation);
  expect(await card().getByTestId('explain-conditioning').textContent()).toContain(
    `conditioning s_min/s_max = ${e.conditioning.toFixed(4)}`,
  );
  expect(await card().getByTestId('explain-conditioning').textContent()).toContain(
    e.degenerate ? 'DEGENERATE' : 'not degenerate',
  );
  expect(await page().getByTestId('map-scene').getAttribute('data-rays')).toBe(String(e.rays.length));
}

beforeAll(async () => {
  folders = tumMapFolders('r3-map-explain-', [0, 2, 4, 6, 8, 10, 12, 14], [3, 9, 13]);
  ({ dbDir, queryFiles } = folders);
  [app, cli] = await Promise.all([
    buildAndServe(),
    vislocOnFolders<typeof cli>(folders, { retrieve: K, robust: true }),
  ]);
  session = await launch({ viewport: { width: 1360, height: 1000 } });
  await openMapWithGoldenModel(page(), app.url);
}, 300_000);

afterAll(async () => {
  await session?.close();
  await app?.close();
  folders?.remove();
});

describe('map mode Explain (8 TUM frames, 3 queries, top 3, robust, small golden checkpoint, 224, WASM)', () => {
  it('before a selection the card says how to select; the run localizes all 3 queries', async () => {
    const p = page();
    await p.getByLabel('Database folder', { exact: true }).setInputFiles(dbDir);
    await expect.poll(() => p.getByTestId('map-scene').getAttribute('data-database')).toBe('8');
    await p.getByLabel('Query photos', { exact: true }).setInputFiles(queryFiles);
    await expect.poll(() => p.getByTestId('map-queries-info').textContent(), { timeout: 30_000 }).toMatch(/^3 photos/);
    await p.getByLabel('K (database images per query)').fill(String(K));
    await p.getByLabel(/Robust averaging/).check();
    expect(await card().textContent()).toMatch(/Select a localized query/);
    await p.getByRole('button', { name: 'Localize queries' }).click();
    await expect.poll(status, { timeout: 180_000 }).toMatch(/^Done: 3 queries/);
    expect(await p.getByTestId('map-scene').getAttribute('data-rays')).toBe('0');
    const [dl] = await Promise.all([
      p.waitForEvent('download'),
      p.getByRole('button', { name: 'Export JSON' }).click(),
    ]);
    exported = JSON.parse(await readFile((await dl.path())!, 'utf8')) as ExportDoc;
    expect(exported.localization.queries.map((q) => q.name)).toEqual(cli.queries.map((q) => q.name));
  });

  it('selecting a row explains that query: its K rays by database image, equal to explainMotionAverage on the export', async () => {
    const p = page();
    await p.getByTestId('map-result-row').nth(0).click();
    const name = cli.queries[0].name;
    await expectShownEquals(name);
    expect((await shown()).rays).toHaveLength(K);
    expect(await p.getByRole('button', { name: `Explain query ${name}` }).getAttribute('aria-pressed')).toBe('true');
    // Every number says what it is and where: the centre and the rays name the world frame and its units.
    expect(await card().getByTestId('explain-centre').textContent()).toMatch(
      /^least-squares centre \(world = the database’s frame; the database’s units\) = \[/,
    );
    expect(await card().getByTestId('explain-rays').locator('caption').textContent()).toMatch(/database’s frame/);
    expect(await card().getByTestId('explain-rotation').count()).toBe(K);
    expect(await card().getByTestId('explain-median').textContent()).toMatch(/^[\d.]+° about \[/);
    // The table's Time column is wall-clock time of this run.
    await saveScreenshot(p.locator('#panel-map main'), 'map-explainer', [
      p.getByTestId('map-result-row').locator('td:last-child'),
    ]);
  });

  it('the app’s heads are the CLI’s: same database images and inliers, centre within 1e-6 m of reloc3r visloc --runtime web --json', async () => {
    for (const q of cli.queries) {
      const app = fromExport(q.name);
      expect(app.database).toEqual(q.database);
      const inliers = q.inliers ? { inliers: q.inliers.map((n) => q.database.indexOf(n)) } : {};
      const fromCli = explainMotionAverage(
        q.database.map((n) => exported.frames.find((f) => f.name === n)!.camToWorld),
        q.T_dbFromQuery,
        inliers,
      );
      expect(app.e.inliers, q.name).toEqual(fromCli.inliers);
      expect(maxAbsDiff([app.e.centre], [fromCli.centre]), q.name).toBeLessThan(1e-6);
    }
  });

  it('the arrow keys select the next and previous query; the explanation follows', async () => {
    const p = page();
    await p.getByRole('button', { name: `Explain query ${cli.queries[0].name}` }).focus();
    await p.keyboard.press('ArrowDown');
    await expectShownEquals(cli.queries[1].name);
    await p.keyboard.press('ArrowDown');
    await expectShownEquals(cli.queries[2].name);
    await p.keyboard.press('ArrowUp');
    await expectShownEquals(cli.queries[1].name);
    expect(await p.evaluate(() => document.activeElement?.getAttribute('aria-label'))).toBe(
      `Explain query ${cli.queries[1].name}`,
    );
  });

  it('a click on a query’s frustum selects it; the size slider and the rays toggle re-render without re-running', async () => {
    const p = page();
    const canvas = p.getByTestId('map-scene');
    const before = await status();
    await p.getByLabel('Show rays in the map', { exact: true }).uncheck();
    await expect.poll(() => canvas.getAttribute('data-rays')).toBe('0');
    // Query 1 is selected: its frustum is drawn in the selection colour (and 1.3x larger). Select query 2, then
    // find query 1's frustum at its normal size, in the query colours near where the highlight was, and click it.
    await p.waitForTimeout(200);
    const highlighted = await highlightCentroid(await canvas.screenshot());
    expect(highlighted).not.toBeNull();
    await p.getByTestId('map-result-row').nth(2).click();
    await expect.poll(() => card().getByTestId('explain-subject').textContent()).toContain(cli.queries[2].name);
    await p.waitForTimeout(200);
    const spot = await colourCentroid(await canvas.screenshot(), [MAP_QUERY, MAP_DEGENERATE], [30, 30, 30], {
      box: highlighted!.box,
      margin: 2,
    });
    expect(spot).not.toBeNull();
    await canvas.click({ position: { x: spot!.x, y: spot!.y } });
    await p.getByLabel('Show rays in the map', { exact: true }).check();
    await expectShownEquals(cli.queries[1].name);
    await p.getByLabel('Map camera size', { exact: true }).fill('0.2');
    await expectShownEquals(cli.queries[1].name);
    expect(await status()).toBe(before);
  });

  it('no console errors', () => {
    expect(session.consoleErrors).toEqual([]);
  });
});
