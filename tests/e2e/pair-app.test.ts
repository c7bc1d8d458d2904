/**
 * The built pair app in headless Chromium, with the golden small checkpoint opened as local files:
 * golden pair -> poses equal to the CLI's (sharp + onnxruntime-node, an independent path) within 5e-3, read from
 * the exported JSON; both heads, shapes, backend and its reason in the UI; the 3D canvas is drawn (pixels) and
 * the frustum slider re-renders without re-running; each bad input (HEIC, text, corrupt JPEG, 10x10) gives its
 * message, keeps the other image, and a run works afterwards; AVIF is accepted; a queued and a running run are
 * cancelled and the app stays usable; no console errors; no request leaves 127.0.0.1.
 */
import { readFile } from 'node:fs/promises';
import sharp from 'sharp';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { buildAndServe, foreignRequests, launch, type BuiltApp, type Session } from './support/app-harness.ts';
import {
  avifOf,
  badInputs,
  cliPose,
  goldenImages,
  maxAbsDiff,
  type CliPose,
  openGoldenCheckpoint,
} from './support/fixtures.ts';

interface ShownResult {
  T_1from2: number[][];
  T_2from1: number[][];
  inputShape1: number[];
  inputShape2: number[];
  backend: string;
  dtype: string;
}

let app: BuiltApp;
let session: Session;
let cli224: CliPose;
let emptySceneShot: Buffer;

const page = () => session.page;
const pairsDrawn = async (): Promise<number> =>
  Number((await page().getByTestId('scene').getAttribute('data-pairs')) ?? '0');

async function runAndWait(): Promise<ShownResult> {
  const before = await pairsDrawn();
  await page()
    .getByRole('button', { name: /^Run( again)?$/ })
    .click();
  await page().waitForFunction(
    (n) => Number(document.querySelector('[data-testid=scene]')?.getAttribute('data-pairs') ?? '0') > n,
    before,
    { timeout: 90_000 },
  );
  return JSON.parse((await page().getByTestId('numbers').getAttribute('data-result')) ?? 'null') as ShownResult;
}

/** Mean absolute deviation from the mean colour and the number of distinct (quantised) colours of a PNG. */
async function pixelStats(png: Buffer): Promise<{ spread: number; colours: number; width: number }> {
  const { data, info } = await sharp(png).removeAlpha().raw().toBuffer({ resolveWithObject: true });
  const n = info.width * info.height;
  const mean = [0, 0, 0];
  for (let i = 0; i < n; i++) for (let c = 0; c < 3; c++) mean[c] += data[i * 3 + c] / n;
  let spread = 0;
  const colours = new Set<number>();
  for (let i = 0; i < n; i++) {
    for (let c = 0; c < 3; c++) spread += Math.abs(data[i * 3 + c] - mean[c]) / (3 * n);
    colours.add(((data[i * 3] >> 3) << 10) | ((data[i * 3 + 1] >> 3) << 5) | (data[i * 3 + 2] >> 3));
  }
  return { spread, colours: colours.size, width: info.width };
}

async function differingPixels(a: Buffer, b: Buffer): Promise<number> {
  const [x, y] = await Promise.all([a, b].map((p) => sharp(p).removeAlpha().raw().toBuffer()));
  let n = 0;
  for (let i = 0; i < x.length; i += 3)
    if (Math.abs(x[i] - y[i]) + Math.abs(x[i + 1] - y[i + 1]) + Math.abs(x[i + 2] - y[i + 2]) > 30) n++;
  return n;
}

beforeAll(async () => {
  [app, cli224] = await Promise.all([buildAndServe(), cliPose(224)]);
  session = await launch();
  await page().goto(app.url);
  await page().waitForSelector('#app[data-ready="true"]');
  await page().waitForFunction(() => document.querySelector('[data-testid=capabilities]')?.textContent !== '');
  emptySceneShot = await page().getByTestId('scene').screenshot();
});

afterAll(async () => {
  await session?.close();
  await app?.close();
});

describe('pair app (local checkpoint file)', () => {
  it('opens the golden checkpoint as local files and says which backend and dtype run, and why', async () => {
    const p = page();
    await openGoldenCheckpoint(p);
    const status = (await p.getByTestId('model-status').textContent()) ?? '';
    expect(status).toContain('model.safetensors ready on WASM');
    expect(status).toContain('fp32');
    // Chromium runs with --enable-unsafe-webgpu: the only adapter is SwiftShader, so 'auto' explains the WASM choice.
    expect(await p.getByTestId('fallback-reason').textContent()).toMatch(
      /WASM because the only WebGPU adapter is a software fallback \(.*swiftshader\)/,
    );
    expect(await p.getByTestId('runtime-badge').textContent()).toBe('model.safetensors · WASM · 1 thread · fp32');
    // the e2e profile sets fp32 and 1 thread (app-harness.ts E2E_SETTINGS): the card says so
    expect(status).toContain('WASM · 1 thread (set in Settings), fp32');
    expect(await p.getByTestId('precision-reason').textContent()).toBe('Precision: fp32: set in Settings');
  });

  it('runs the golden pair: both heads equal the CLI within 5e-3 (exported JSON), and the panel shows them', async () => {
    const p = page();
    await p.getByLabel('Image 1', { exact: true }).setInputFiles(goldenImages.view1);
    await p.getByLabel('Image 2', { exact: true }).setInputFiles(goldenImages.view2);
    await expect.poll(() => p.getByTestId('image-slot-2').textContent()).toContain('view2.png · 640×480 · PNG');
    await p.getByRole('radio', { name: '224', exact: true }).check();
    const shown = await runAndWait();

    const [download] = await Promise.all([
      p.waitForEvent('download'),
      p.getByRole('button', { name: 'Export JSON' }).click(),
    ]);
    expect(download.suggestedFilename()).toBe('reloc3r-pose_view1_view2.json');
    const exported = JSON.parse(await readFile((await download.path())!, 'utf8')) as {
      format: string;
      frames: Array<{ name: string }>;
      pair: ShownResult;
    };
    expect(exported.format).toBe('reloc3r-poses');
    expect(exported.frames.map((f) => f.name)).toEqual(['view1.png', 'view2.png']);
    const d12 = maxAbsDiff(exported.pair.T_1from2, cli224.T_1from2);
    const d21 = maxAbsDiff(exported.pair.T_2from1, cli224.T_2from1);
    console.info(
      `[e2e pair] app (Chromium WASM) vs CLI (onnxruntime-node), 224: max |diff| T_1from2 ${d12.toExponential(2)}, T_2from1 ${d21.toExponential(2)}`,
    );
    expect(d12).toBeLessThanOrEqual(5e-3);
    expect(d21).toBeLessThanOrEqual(5e-3);
    expect(exported.pair.T_1from2).toEqual(shown.T_1from2);
    expect(exported.pair).toMatchObject({ backend: 'wasm', dtype: 'fp32', resolution: 224 });
    expect(shown.inputShape1).toEqual(cli224.inputShape1);
    expect(shown.inputShape2).toEqual(cli224.inputShape2);

    expect(await p.getByTestId('backend').textContent()).toBe('WASM');
    expect(await p.getByTestId('dtype').textContent()).toBe('fp32');
    expect(await p.getByTestId('input-shapes').textContent()).toBe('224×224 and 224×224 (224 mode)');
    expect(await p.getByTestId('encoder-time').textContent()).toMatch(/^\d[\d.]* m?s \+ \d[\d.]* m?s$/);
    expect(await p.getByTestId('decoder-time').textContent()).toMatch(/^\d[\d.]* m?s$/);
    expect(await p.getByTestId('rotation').textContent()).toMatch(/^\d+\.\d\d° about axis \[/);
    expect(await p.getByTestId('disagreement').textContent()).toMatch(/\d+\.\d\d° rotation, \d+\.\d\d° translation/);
    expect(await p.getByLabel('T_2from1 matrix').textContent()).toContain(cli224.T_2from1[0][0].toFixed(3).slice(0, 5));

    // "Copy" puts the 4x4 on the clipboard as text that parses back to the same matrix.
    await session.context.grantPermissions(['clipboard-read', 'clipboard-write'], { origin: new URL(app.url).origin });
    await p.getByRole('button', { name: 'Copy T_1from2 as text' }).click();
    await expect.poll(() => p.getByText('Copied to the clipboard').count()).toBe(1);
    const text = await p.evaluate(() => navigator.clipboard.readText());
    const rows = text
      .trim()
      .split('\n')
      .map((r) => r.trim().split(/\s+/).map(Number));
    expect(maxAbsDiff(rows, shown.T_1from2)).toBeLessThan(1e-7);
  });

  it('draws both cameras (canvas not blank); the frustum slider re-renders without re-running', async () => {
    const p = page();
    const canvas = p.getByTestId('scene');
    const shot = await canvas.screenshot();
    const stats = await pixelStats(shot);
    const empty = await pixelStats(emptySceneShot);
    console.info(
      `[e2e pair] canvas ${stats.width}px wide: spread ${stats.spread.toFixed(1)}, ${stats.colours} colours (empty scene: ${empty.colours})`,
    );
    expect(stats.spread).toBeGreaterThan(3);
    expect(stats.colours).toBeGreaterThan(empty.colours + 200); // the textured image planes add many colours
    expect(await differingPixels(shot, emptySceneShot)).toBeGreaterThan(2000);

    const resultBefore = await p.getByTestId('numbers').getAttribute('data-result');
    const statusBefore = await p.getByTestId('run-status').textContent();
    const pairsBefore = await pairsDrawn();
    await p.getByLabel('Frustum size').fill('0.9');
    await expect.poll(async () => differingPixels(await canvas.screenshot(), shot)).toBeGreaterThan(500);
    expect(await p.getByTestId('numbers').getAttribute('data-result')).toBe(resultBefore);
    expect(await p.getByTestId('run-status').textContent()).toBe(statusBefore);
    expect(await pairsDrawn()).toBe(pairsBefore);
  });

  it('each bad input gives its clear message, keeps both previous images, and a normal run still works', async () => {
    const p = page();
    for (const bad of await badInputs()) {
      const slot = bad.label === 'HEIC' ? 1 : 2;
      await p.getByLabel(`Image ${slot}`, { exact: true }).setInputFiles(bad.file);
      const alert = p.getByRole('alert').filter({ hasText: bad.expect });
      await expect.poll(() => alert.count(), { message: bad.label }).toBe(1);
      expect(await alert.textContent()).toMatch(new RegExp(`^Image ${slot}: `));
      expect(await p.getByTestId('image-slot-1').textContent()).toContain('view1.png · 640×480');
      expect(await p.getByTestId('image-slot-2').textContent()).toContain('view2.png · 640×480');
      const r = await runAndWait();
      expect(maxAbsDiff(r.T_1from2, cli224.T_1from2), bad.label).toBeLessThanOrEqual(5e-3);
      expect(await p.getByRole('alert').count()).toBe(0); // a new run clears the image messages
    }
  });

  it('accepts AVIF', async () => {
    const p = page();
    await p.getByLabel('Image 2', { exact: true }).setInputFiles(await avifOf(goldenImages.view2, 'view2.avif'));
    await expect.poll(() => p.getByTestId('image-slot-2').textContent()).toContain('view2.avif · 640×480 · AVIF');
    const r = await runAndWait();
    // Lossy re-encoding moves the input a little; the pose stays close to the PNG's.
    expect(maxAbsDiff(r.T_1from2, cli224.T_1from2)).toBeLessThan(0.1);
    await p.getByLabel('Image 2', { exact: true }).setInputFiles(goldenImages.view2);
    await expect.poll(() => p.getByTestId('image-slot-2').textContent()).toContain('view2.png');
  });

  it('dropping two files fills both slots; swap exchanges them; the credited example pair loads and runs', async () => {
    const p = page();
    const names = ['tum-fr3-long-office-1341847980.722988.jpg', 'tum-fr3-long-office-1341847982.730674.jpg'];
    await p.evaluate(async (files) => {
      const dt = new DataTransfer();
      for (const name of files)
        dt.items.add(
          new File([await (await fetch(`examples/${name}`)).blob()], `dropped-${name}`, { type: 'image/jpeg' }),
        );
      const zone = document.querySelector('[data-testid=image-slot-2]')!;
      zone.dispatchEvent(new DragEvent('dragover', { dataTransfer: dt, bubbles: true, cancelable: true }));
      zone.dispatchEvent(new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true }));
    }, names);
    // The first dropped file goes where it was dropped, the second into the other slot.
    await expect
      .poll(() => p.getByTestId('image-slot-2').textContent())
      .toContain(`dropped-${names[0]} · 640×480 · JPEG`);
    await expect.poll(() => p.getByTestId('image-slot-1').textContent()).toContain(`dropped-${names[1]}`);
    await p.getByRole('button', { name: 'Swap images' }).click();
    expect(await p.getByTestId('image-slot-1').textContent()).toContain(`dropped-${names[0]}`);
    expect(await p.getByTestId('image-slot-2').textContent()).toContain(`dropped-${names[1]}`);

    await p.getByRole('button', { name: 'Use example pair' }).click();
    await expect.poll(() => p.getByTestId('image-slot-1').textContent()).toContain(`${names[0]} · 640×480`);
    await expect.poll(() => p.getByTestId('image-slot-2').textContent()).toContain(`${names[1]} · 640×480`);
    const r = await runAndWait();
    expect(r.inputShape1).toEqual([224, 224]);
    expect(await p.getByTestId('example-credit').textContent()).toMatch(/TUM RGB-D .*CC BY 4\.0/);
    const attribution = await p.evaluate(async () => (await fetch('examples/ATTRIBUTION.md')).text());
    expect(attribution).toContain('Creative Commons Attribution 4.0');

    await p.getByLabel('Image 1', { exact: true }).setInputFiles(goldenImages.view1);
    await p.getByLabel('Image 2', { exact: true }).setInputFiles(goldenImages.view2);
    await expect.poll(() => p.getByTestId('image-slot-1').textContent()).toContain('view1.png');
    await expect.poll(() => p.getByTestId('image-slot-2').textContent()).toContain('view2.png');
  });

  it('cancel drops a queued run and stops the running one (no result shown); the app stays usable', async () => {
    const p = page();
    await p.getByRole('radio', { name: '512', exact: true }).check(); // slower runs: the cancel lands mid-run
    const pairsBefore = await pairsDrawn();
    const resultBefore = await p.getByTestId('numbers').getAttribute('data-result');
    await p.getByRole('button', { name: 'Run', exact: true }).click();
    await p.getByRole('button', { name: 'Run again' }).click();
    // Cancel while the first run is inside its last network pass (the decoder), with the second one queued.
    await p.waitForFunction(
      () => {
        const t = document.querySelector('[data-testid=run-status]')?.textContent ?? '';
        return t.startsWith('Decoding the pair') && t.endsWith('(1 more queued)');
      },
      null,
      { polling: 10, timeout: 60_000 },
    );
    await p.getByRole('button', { name: 'Cancel run' }).click();
    await expect.poll(() => p.getByTestId('run-status').textContent(), { timeout: 60_000 }).toBe('Run cancelled');
    expect(await pairsDrawn()).toBe(pairsBefore);
    expect(await p.getByTestId('numbers').getAttribute('data-result')).toBe(resultBefore);
    expect(await p.getByRole('button', { name: 'Cancel run' }).isVisible()).toBe(false);

    const r = await runAndWait();
    expect(r.inputShape1).toEqual([384, 512]);
    const cli512 = await cliPose(512);
    expect(maxAbsDiff(r.T_1from2, cli512.T_1from2)).toBeLessThanOrEqual(5e-3);
    expect(maxAbsDiff(r.T_2from1, cli512.T_2from1)).toBeLessThanOrEqual(5e-3);
  });

  it('logged no console errors, and no request left 127.0.0.1 (the photos never leave the device)', () => {
    expect(session.consoleErrors).toEqual([]);
    expect(session.requests.length).toBeGreaterThan(3);
    expect(foreignRequests(session.requests)).toEqual([]);
  });
});
