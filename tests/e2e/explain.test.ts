/**
 * The Explain view of the built app on the example pair (TUM, its shipped ground truth and calibration) with the
 * golden small checkpoint: a click on a known pixel of image 1 draws the line whose endpoints match the line
 * computed here from the shown T_1from2 (independent maths in this file), the depth slider moves the 3D point
 * along the back-projected ray with its image staying on the line, the head toggle switches to inv(T_2from1),
 * the GT errors equal the CLI's `reloc3r explain --gt`, keyboard (arrows) and touch pointer events move the
 * probe, no console errors. Takes the README screenshots of each view (support/screenshots.ts).
 */
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { repoRoot } from '../support/paths.ts';
import { buildAndServe, launch, type BuiltApp, type Session } from './support/app-harness.ts';
import { cliExplainExamplePair, openGoldenCheckpoint } from './support/fixtures.ts';
import { saveScreenshot } from './support/screenshots.ts';

interface ExplainShown {
  probe: {
    image: number;
    point: [number, number];
    segment: [[number, number], [number, number]] | null;
    gtSegment: [[number, number], [number, number]] | null;
    point3D: number[];
    rayEnd: number[];
    marker: [number, number] | null;
  } | null;
  K: number[][];
  errors: { rotationErrorDeg: number; translationErrorDeg: number } | null;
}

const K = { fx: 535.4, fy: 539.2, cx: 320.1, cy: 247.6 };
const W = 640;
const H = 480;

let app: BuiltApp;
let session: Session;
let cli: { gt: { rotationErrorDeg: number; translationErrorDeg: number } };
const page = () => session.page;

/** Line in image 2 of pixel x1: F x1 with F = K⁻ᵀ [t]x R K⁻¹ for T_2from1 = inv(T_1from2), written out here. */
function expectedLine(T_1from2: number[][], x1: [number, number]): number[] {
  const R12 = T_1from2.slice(0, 3).map((r) => r.slice(0, 3));
  const R = [0, 1, 2].map((i) => [0, 1, 2].map((j) => R12[j][i]));
  const c = [T_1from2[0][3], T_1from2[1][3], T_1from2[2][3]];
  const t = R.map((r) => -(r[0] * c[0] + r[1] * c[1] + r[2] * c[2]));
  // Normalised ray of x1 in camera 1, then in camera 2 coordinates: the plane through camera 2's centre, the ray
  // direction R d and the centre of camera 1 (t): normal n = t x (R d); the line is nᵀ K⁻¹ x2 = 0.
  const d = [(x1[0] - K.cx) / K.fx, (x1[1] - K.cy) / K.fy, 1];
  const Rd = R.map((r) => r[0] * d[0] + r[1] * d[1] + r[2] * d[2]);
  const n = [t[1] * Rd[2] - t[2] * Rd[1], t[2] * Rd[0] - t[0] * Rd[2], t[0] * Rd[1] - t[1] * Rd[0]];
  const l = [n[0] / K.fx, n[1] / K.fy, n[2] - (n[0] * K.cx) / K.fx - (n[1] * K.cy) / K.fy];
  const s = Math.hypot(l[0], l[1]);
  return l.map((v) => v / s);
}
const dist = (l: number[], p: number[]) => l[0] * p[0] + l[1] * p[1] + l[2];

async function shown(): Promise<ExplainShown> {
  return JSON.parse((await page().getByTestId('explain').getAttribute('data-explain')) ?? 'null') as ExplainShown;
}
async function shownResult(): Promise<{ T_1from2: number[][]; T_2from1: number[][] }> {
  return JSON.parse((await page().getByTestId('numbers').getAttribute('data-result')) ?? 'null') as {
    T_1from2: number[][];
    T_2from1: number[][];
  };
}
async function lineAttrs(image: number): Promise<number[] | null> {
  const el = page().locator(`[data-testid=explain-image-${image}] [data-kind=epipolar-predicted]`);
  if ((await el.count()) === 0) return null;
  return Promise.all(['x1', 'y1', 'x2', 'y2'].map(async (a) => Number(await el.getAttribute(a))));
}
async function clickPhotoPixel(image: number, x: number, y: number): Promise<void> {
  await page().getByTestId(`explain-image-${image}`).scrollIntoViewIfNeeded();
  const box = (await page().getByTestId(`explain-image-${image}`).boundingBox())!;
  await page().mouse.click(box.x + ((x + 0.5) / W) * box.width, box.y + ((y + 0.5) / H) * box.height);
}

beforeAll(async () => {
  const cliRun = cliExplainExamplePair(
    '--intrinsics',
    `${K.fx},${K.fy},${K.cx},${K.cy}`,
    '--gt',
    join(repoRoot, 'public/examples/tum-fr3-long-office-gt.json'),
    '--json',
  ).then((stdout) => JSON.parse(stdout) as typeof cli);
  [app, cli] = await Promise.all([buildAndServe(), cliRun]);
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
}, 400_000);

afterAll(async () => {
  await session?.close();
  await app?.close();
});

describe('Explain on the example pair', () => {
  it('opens from the result with the example calibration and ground truth, without re-running', async () => {
    const p = page();
    const before = await p.getByTestId('scene').getAttribute('data-pairs');
    await p.getByRole('button', { name: 'Explain this pair' }).click();
    await expect.poll(() => p.getByTestId('gt-status').textContent()).toContain('Known pose: poses JSON');
    expect(await p.getByTestId('intrinsics-1').textContent()).toContain('TUM fr3 calibration');
    expect((await shown()).K).toEqual([
      [K.fx, K.fy, K.cx, K.cy],
      [K.fx, K.fy, K.cx, K.cy],
    ]);
    expect(await p.getByTestId('scene').getAttribute('data-pairs')).toBe(before);
  });

  it('a click on pixel (200, 150) of image 1 draws the line in image 2 whose endpoints match the computed line', async () => {
    await clickPhotoPixel(1, 200, 150);
    const s = await shown();
    expect(s.probe!.image).toBe(1);
    expect(Math.abs(s.probe!.point[0] - 200)).toBeLessThan(1);
    expect(Math.abs(s.probe!.point[1] - 150)).toBeLessThan(1);
    const l = expectedLine((await shownResult()).T_1from2, s.probe!.point);
    const attrs = (await lineAttrs(2))!;
    expect(attrs).not.toBeNull();
    // Both endpoints on the expected line and on the photo's border.
    for (const [x, y] of [attrs.slice(0, 2), attrs.slice(2)]) {
      expect(Math.abs(dist(l, [x, y]))).toBeLessThan(1e-6);
      const onBorder = Math.min(Math.abs(x + 0.5), Math.abs(x - (W - 0.5)), Math.abs(y + 0.5), Math.abs(y - (H - 0.5)));
      expect(onBorder).toBeLessThan(1e-6);
    }
    expect(s.probe!.gtSegment).not.toBeNull();
    await saveScreenshot(page().getByTestId('explain-image-1'), 'explain-image-1');
  });

  it('the depth slider moves the 3D point along the ray and its image along the line (keyboard on the slider)', async () => {
    const p = page();
    const shot = async () => p.getByTestId('explain-scene').screenshot();
    const s0 = await shown();
    const img0 = await shot();
    await p.getByTestId('depth-slider').focus();
    for (let k = 0; k < 40; k++) await p.keyboard.press('ArrowRight');
    const s1 = await shown();
    const ray = [(s0.probe!.point[0] - K.cx) / K.fx, (s0.probe!.point[1] - K.cy) / K.fy, 1];
    for (const s of [s0, s1]) {
      const P = s.probe!.point3D;
      // On the ray through the probe pixel: P = z (K⁻¹ x).
      for (let i = 0; i < 3; i++) expect(Math.abs(P[i] - P[2] * ray[i])).toBeLessThan(1e-9);
    }
    expect(s1.probe!.point3D[2]).toBeGreaterThan(s0.probe!.point3D[2] * 1.1);
    const l = expectedLine((await shownResult()).T_1from2, s0.probe!.point);
    for (const s of [s0, s1]) if (s.probe!.marker) expect(Math.abs(dist(l, s.probe!.marker))).toBeLessThan(1e-6);
    expect(s1.probe!.marker).not.toEqual(s0.probe!.marker);
    // The 3D view redrew (the point moved).
    const img1 = await shot();
    expect(img1.equals(img0)).toBe(false);
    await saveScreenshot(p.getByTestId('explain-scene'), 'explain-3d');
  });

  it('GT errors shown equal the CLI explain --gt errors', async () => {
    const s = await shown();
    const shownText = (await page().getByTestId('gt-errors').textContent()) ?? '';
    expect(shownText).toContain(`Rotation error: ${s.errors!.rotationErrorDeg.toFixed(3)}°`);
    console.info(
      `[e2e explain] GT errors app ${s.errors!.rotationErrorDeg.toFixed(4)}° / ${s.errors!.translationErrorDeg.toFixed(4)}°, CLI ${cli.gt.rotationErrorDeg.toFixed(4)}° / ${cli.gt.translationErrorDeg.toFixed(4)}°`,
    );
    // Same maths on two runtimes (Chromium WASM, onnxruntime-node): measured equal to 1e-4 degrees.
    expect(Math.abs(s.errors!.rotationErrorDeg - cli.gt.rotationErrorDeg)).toBeLessThan(0.01);
    expect(Math.abs(s.errors!.translationErrorDeg - cli.gt.translationErrorDeg)).toBeLessThan(0.01);
  });

  it('arrow keys move the probe by one photo pixel; a touch pointer sets it; the head toggle uses inv(T_2from1)', async () => {
    const p = page();
    const before = (await shown()).probe!.point;
    await p.getByTestId('explain-image-1').focus();
    await p.keyboard.press('ArrowRight');
    await p.keyboard.press('ArrowDown');
    const after = (await shown()).probe!.point;
    expect(after[0] - before[0]).toBeCloseTo(1, 9);
    expect(after[1] - before[1]).toBeCloseTo(1, 9);
    // Touch: a pointerdown with pointerType "touch" on image 2 moves the probe there, the line goes to image 1.
    await p.getByTestId('explain-image-2').scrollIntoViewIfNeeded();
    const box = (await p.getByTestId('explain-image-2').boundingBox())!;
    await p.getByTestId('explain-image-2').dispatchEvent('pointerdown', {
      pointerType: 'touch',
      pointerId: 7,
      isPrimary: true,
      button: 0,
      clientX: box.x + box.width * 0.25,
      clientY: box.y + box.height * 0.5,
    });
    const t = await shown();
    expect(t.probe!.image).toBe(2);
    expect(Math.abs(t.probe!.point[0] - (0.25 * W - 0.5))).toBeLessThan(1.5);
    expect(await lineAttrs(1)).not.toBeNull();
    // Back to image 1, then the other head.
    await clickPhotoPixel(1, 200, 150);
    const pt = (await shown()).probe!.point;
    await p.getByRole('radio', { name: 'inv(T_2from1) (view-1 head)' }).check();
    const T_2from1 = (await shownResult()).T_2from1;
    // inv(T_2from1) written out: [Rᵀ | -Rᵀ t].
    const Rt = [0, 1, 2].map((i) => [0, 1, 2].map((j) => T_2from1[j][i]));
    const tt = [T_2from1[0][3], T_2from1[1][3], T_2from1[2][3]];
    const inv = Rt.map((r) => [...r, -(r[0] * tt[0] + r[1] * tt[1] + r[2] * tt[2])]).concat([[0, 0, 0, 1]]);
    const l = expectedLine(inv, pt);
    const attrs = (await lineAttrs(2))!;
    expect(Math.abs(dist(l, attrs.slice(0, 2)))).toBeLessThan(1e-6);
    expect(Math.abs(dist(l, attrs.slice(2)))).toBeLessThan(1e-6);
    await p.getByRole('radio', { name: 'T_1from2 (view-2 head)' }).check();
  });

  it('stepper, perturb slider and conventions render; screenshots of each view; no console errors', async () => {
    const p = page();
    const sv = (await p.getByTestId('stepper').locator('[data-kind=singular-values]').textContent()) ?? '';
    expect(sv).toMatch(/S = \d/);
    const angle = async () => (await p.locator('[data-kind=angle-ref-gs]').textContent()) ?? '';
    const a0 = await angle();
    await p.getByTestId('perturb-slider').focus();
    for (let k = 0; k < 20; k++) await p.keyboard.press('ArrowRight');
    expect(await angle()).not.toBe(a0);
    await saveScreenshot(p.getByTestId('stepper'), 'explain-stepper');
    await p.getByRole('radio', { name: /three\.js \(x right, y up/ }).check();
    expect(await p.getByTestId('conventions').textContent()).toContain('three.js camera axes');
    await saveScreenshot(p.getByTestId('conventions'), 'explain-conventions');
    await saveScreenshot(p.getByTestId('gt-card'), 'explain-ground-truth');
    expect(session.consoleErrors).toEqual([]);
  });
});
