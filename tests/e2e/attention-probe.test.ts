/**
 * "What the network looks at" in the built app (example pair, golden small checkpoint, 224 mode): clicking patch
 * (r, c) of photo 1 shows the map whose argmax cell equals the argmax of the head-mean row computed here from the
 * CLI's `reloc3r explain --attention` .npy files (onnxruntime-node, an independent runtime) for the same photos and
 * resolution; the reverse direction (photo 2 queries, q2) too; arrow keys move the query by one patch; soloing a
 * head by keyboard; no console errors. Takes the README's attention-probe screenshot (support/screenshots.ts).
 */
import { mkdtemp, rm } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { planPreprocess } from '../../src/image/preprocess.ts';
import { readNpy, type NpyArray } from '../support/npy.ts';
import { buildAndServe, launch, type BuiltApp, type Session } from './support/app-harness.ts';
import { cliExplainExamplePair, openGoldenCheckpoint } from './support/fixtures.ts';
import { saveScreenshot } from './support/screenshots.ts';

const W = 640;
const H = 480;
// 224 mode on 640x480 (the reference's resize + crop, src/image/preprocess.ts, golden-tested): a 224x224 crop of
// the 299x224 resize, a 14x14 patch grid.
const PLAN = planPreprocess(W, H, 224);
const GRID = { rows: PLAN.height / 16, cols: PLAN.width / 16 };
const SCALE = W / PLAN.resizeWidth;
const CROP_LEFT = PLAN.cropLeft;

interface ProbeShown {
  from: 1 | 2;
  query: { row: number; col: number };
  block: number;
  head: number | 'mean';
  argmax: { row: number; col: number } | null;
  massNearLine: number | null;
  loaded: number[];
}

let app: BuiltApp;
let session: Session;
let dir: string;
let q: [NpyArray, NpyArray];
const page = () => session.page;

/** Argmax cell of the head-summed attention row of query patch `patch` in block position `b` (from the .npy). */
function expectedArgmax(from: 1 | 2, b: number, patch: number): { row: number; col: number } {
  const a = q[from - 1];
  const [, heads, nq, nk] = a.shape;
  const sum = new Float64Array(nk);
  for (let hd = 0; hd < heads; hd++) {
    const base = ((b * heads + hd) * nq + patch) * nk;
    for (let k = 0; k < nk; k++) sum[k] += a.data[base + k];
  }
  let best = 0;
  for (let k = 1; k < nk; k++) if (sum[k] > sum[best]) best = k;
  return { row: Math.floor(best / GRID.cols), col: best % GRID.cols };
}

async function shown(): Promise<ProbeShown> {
  return JSON.parse((await page().getByTestId('attention-probe').getAttribute('data-probe')) ?? 'null') as ProbeShown;
}

async function clickPatch(image: 1 | 2, row: number, col: number): Promise<void> {
  const el = page().getByTestId(`attention-image-${image}`);
  await el.scrollIntoViewIfNeeded();
  const box = (await el.boundingBox())!;
  const x = (CROP_LEFT + (col + 0.5) * 16) * SCALE - 0.5;
  const y = (row + 0.5) * 16 * SCALE - 0.5;
  await page().mouse.click(box.x + ((x + 0.5) / W) * box.width, box.y + ((y + 0.5) / H) * box.height);
}

async function waitForQuery(from: 1 | 2, row: number, col: number): Promise<ProbeShown> {
  await page()
    .waitForFunction(
      ([f, r, c]) => {
        const s = document.querySelector('[data-testid=attention-probe]')?.getAttribute('data-probe');
        if (!s) return false;
        const d = JSON.parse(s) as ProbeShown;
        return d.from === f && d.query.row === r && d.query.col === c && d.argmax !== null;
      },
      [from, row, col] as const,
      { timeout: 60_000 },
    )
    .catch(async (e: unknown) => {
      const status = await page().getByTestId('attention-status').textContent();
      throw new Error(
        `${String(e)}; shown ${JSON.stringify(await shown())}; status "${status}"; console ${JSON.stringify(session.consoleErrors)}`,
      );
    });
  return shown();
}

beforeAll(async () => {
  dir = await mkdtemp(join(tmpdir(), 'attn-e2e-'));
  const cliRun = cliExplainExamplePair('--attention', dir, '--blocks', 'all');
  [app] = await Promise.all([buildAndServe(), cliRun]);
  q = [readNpy(join(dir, 'cross_attn_q1.npy')), readNpy(join(dir, 'cross_attn_q2.npy'))];
  session = await launch({ viewport: { width: 1360, height: 1000 } });
  const p = page();
  await p.goto(app.url);
  await p.waitForSelector('#app[data-ready="true"]');
  await openGoldenCheckpoint(p, 120_000);
  await p.getByRole('button', { name: 'Use example pair' }).click();
  await p.waitForFunction(
    () => (document.querySelector('[data-testid=image-slot-2]')?.textContent ?? '').includes('640×480'),
    null,
    { timeout: 60_000 },
  );
  await p.getByRole('radio', { name: '224', exact: true }).check();
  await p.getByRole('button', { name: /^Run( again)?$/ }).click();
  await p.waitForFunction(() => document.querySelector('[data-testid=numbers]')?.getAttribute('data-result'), null, {
    timeout: 120_000,
  });
  await p.getByRole('button', { name: 'Explain this pair' }).click();
}, 400_000);

afterAll(async () => {
  await session?.close();
  await app?.close();
  if (dir) await rm(dir, { recursive: true, force: true });
});

describe('cross-attention probe in the built app', () => {
  it('the CLI wrote the maps of the 14x14 grid', () => {
    expect(GRID).toEqual({ rows: 14, cols: 14 });
    expect(q[0].shape[2]).toBe(GRID.rows * GRID.cols);
    expect(q[0].shape[3]).toBe(GRID.rows * GRID.cols);
  });

  it('clicking patch (r, c) of photo 1 shows the map whose argmax equals the CLI maps (mean over heads)', async () => {
    const [r, c] = [6, 9];
    await clickPatch(1, r, c);
    const s = await waitForQuery(1, r, c);
    expect(s.head).toBe('mean');
    const expected = expectedArgmax(1, s.block, r * GRID.cols + c);
    console.info(`[e2e attention] block ${s.block} photo-1 patch (${r}, ${c}) -> argmax ${JSON.stringify(s.argmax)}`);
    expect(s.argmax).toEqual(expected);
    expect(s.massNearLine).not.toBeNull();
    expect(await page().getByTestId('attention-readout').textContent()).toContain(`photo-1 patch (row ${r}, col ${c})`);
  });

  it('the reverse direction: a photo-2 patch reads q2', async () => {
    const [r, c] = [3, 11];
    await clickPatch(2, r, c);
    const s = await waitForQuery(2, r, c);
    expect(s.argmax).toEqual(expectedArgmax(2, s.block, r * GRID.cols + c));
  });

  it('arrow keys move the query one patch; its map still equals the CLI; a head solos by keyboard', async () => {
    await page().getByTestId('attention-image-2').focus();
    await page().keyboard.press('ArrowDown');
    await page().keyboard.press('ArrowLeft');
    const s = await waitForQuery(2, 4, 10);
    expect(s.argmax).toEqual(expectedArgmax(2, s.block, 4 * GRID.cols + 10));
    const head = page().locator('.attention-head[data-head="0"]');
    await head.focus();
    await page().keyboard.press('Enter');
    expect((await shown()).head).toBe(0);
    await expect.poll(async () => head.getAttribute('aria-pressed')).toBe('true');
    await page().locator('.attention-head[data-head="mean"]').click();
    expect((await shown()).head).toBe('mean');
  });

  it('screenshot for the README; no console errors', async () => {
    await clickPatch(1, 6, 9);
    await waitForQuery(1, 6, 9);
    await saveScreenshot(page().getByTestId('attention-probe'), 'attention-probe');
    expect(session.consoleErrors).toEqual([]);
  });
});
