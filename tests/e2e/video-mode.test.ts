/**
 * The video / image-set mode of the built app in headless Chromium, with the small golden checkpoint opened as
 * local files and the real apple.mp4 (H.264, 50 frames): the reference sampling gives 25 frames; a run streams
 * every frame's pose into the 3D view (canvas pixels) and the table; the JSON export has 25 finite camToWorlds
 * equal to `reloc3r localize` on the same video (ffmpeg + onnxruntime-node, an independent decode and runtime);
 * the TUM and COLMAP exports parse back (src/geometry/formats readers) to the JSON's poses within 1e-6; a run
 * cancelled midway leaves the app usable (the next run completes); HEVC and a non-video give their messages and
 * keep the loaded frames; scrubber, strip and a click on a frustum share one selection, and display settings do
 * not re-run anything; a set of images (name order) runs too; no console errors; no request leaves 127.0.0.1.
 */
import { execFile } from 'node:child_process';
import { readFile } from 'node:fs/promises';
import { join } from 'node:path';
import { promisify } from 'node:util';
import sharp from 'sharp';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { readColmapText } from '../../src/geometry/formats/colmap.ts';
import { readPosesJson, type PoseFrame } from '../../src/geometry/formats/poses-json.ts';
import { readTum } from '../../src/geometry/formats/tum.ts';
import { maxAbsDiff } from '../../src/geometry/mat4.ts';
import { explainMotionAverage } from '../../src/geometry/motion-diagnostics.ts';
import { dataDir, repoRoot, smallModelDir } from '../support/paths.ts';
import { buildAndServe, foreignRequests, launch, type BuiltApp, type Session } from './support/app-harness.ts';
import { openGoldenCheckpoint } from './support/fixtures.ts';
import { highlightCentroid } from './support/pixels.ts';
import { saveScreenshot } from './support/screenshots.ts';

const APPLE = join(dataDir, 'video_cotracker_apple', 'apple.mp4');
const HEVC = join(repoRoot, 'tests', 'fixtures', 'video', 'hevc.mp4');
const TUM_DIR = join(dataDir, 'tum_fr3_long_office', 'rgb_1hz');

interface CliFrame {
  name: string;
  camToWorld: number[][];
}

let app: BuiltApp;
let session: Session;
let cli: { frames: CliFrame[]; keyframes: number[] };
let emptyShot: Buffer;
/** The JSON export's poses of the completed run. */
let jsonPoses: PoseFrame[] = [];

const page = () => session.page;
const framesDrawn = async (): Promise<number> =>
  Number((await page().getByTestId('trajectory-scene').getAttribute('data-frames')) ?? '0');
const status = async (): Promise<string> => (await page().getByTestId('localize-status').textContent()) ?? '';

async function cliLocalize(): Promise<{ frames: CliFrame[]; keyframes: number[] }> {
  const { stdout } = await promisify(execFile)(
    process.execPath,
    [
      join(repoRoot, 'bin/reloc3r.mjs'),
      'localize',
      APPLE,
      '--model',
      smallModelDir,
      '--res',
      '224',
      '--json',
      '--quiet',
    ],
    { cwd: repoRoot, maxBuffer: 8 << 20 },
  );
  return JSON.parse(stdout) as { frames: CliFrame[]; keyframes: number[] };
}

async function waitForStatus(pattern: RegExp, timeout = 90_000): Promise<void> {
  await page().waitForFunction(
    (src) => new RegExp(src).test(document.querySelector('[data-testid=localize-status]')?.textContent ?? ''),
    pattern.source,
    { timeout },
  );
}

async function downloadText(buttonName: string): Promise<{ name: string; bytes: Buffer }> {
  const [download] = await Promise.all([
    page().waitForEvent('download'),
    page().getByRole('button', { name: buttonName }).click(),
  ]);
  return { name: download.suggestedFilename(), bytes: await readFile((await download.path())!) };
}

/** The entries of a ZIP made of STORED entries (what the app writes), read from the local headers. */
function storedZipEntries(zip: Buffer): Map<string, string> {
  const out = new Map<string, string>();
  let at = 0;
  while (zip.readUInt32LE(at) === 0x04034b50) {
    expect(zip.readUInt16LE(at + 8)).toBe(0); // STORED
    const size = zip.readUInt32LE(at + 18);
    const nameLength = zip.readUInt16LE(at + 26);
    const extra = zip.readUInt16LE(at + 28);
    const name = zip.subarray(at + 30, at + 30 + nameLength).toString('utf8');
    const start = at + 30 + nameLength + extra;
    out.set(name, zip.subarray(start, start + size).toString('utf8'));
    at = start + size;
  }
  return out;
}

/** Pixels of a PNG differing from another by more than 30 (sum over RGB), and the distinct quantised colours. */
async function pixelStats(png: Buffer, other: Buffer): Promise<{ differing: number; colours: number }> {
  const [a, b] = await Promise.all([png, other].map((p) => sharp(p).removeAlpha().raw().toBuffer()));
  let differing = 0;
  const colours = new Set<number>();
  for (let i = 0; i < a.length; i += 3) {
    if (Math.abs(a[i] - b[i]) + Math.abs(a[i + 1] - b[i + 1]) + Math.abs(a[i + 2] - b[i + 2]) > 30) differing++;
    colours.add(((a[i] >> 3) << 10) | ((a[i + 1] >> 3) << 5) | (a[i + 2] >> 3));
  }
  return { differing, colours: colours.size };
}

const isFinitePose = (m: number[][]): boolean =>
  m.length === 4 && m.every((r) => r.length === 4 && r.every(Number.isFinite));

beforeAll(async () => {
  [app, cli] = await Promise.all([buildAndServe(), cliLocalize()]);
  session = await launch({ viewport: { width: 1360, height: 1000 } });
  await page().goto(app.url);
  await page().waitForSelector('#app[data-ready="true"]');
  await page()
    .getByRole('tab', { name: /Video \/ image set/ })
    .click();
  await page().waitForFunction(() => document.querySelector('#app')?.getAttribute('data-mode') === 'video');
  await openGoldenCheckpoint(page());
  await page().getByRole('radio', { name: '224', exact: true }).check();
  emptyShot = await page().getByTestId('trajectory-scene').screenshot();
}, 180_000);

afterAll(async () => {
  await session?.close();
  await app?.close();
});

describe('video mode (apple.mp4, small golden checkpoint, 224, WASM)', () => {
  it('HEVC and a non-video give their messages; nothing else changes', async () => {
    const p = page();
    expect(new URL(p.url()).hash).toBe('#video');
    const input = p.getByLabel('Video or images', { exact: true });
    await input.setInputFiles(HEVC);
    await expect
      .poll(() =>
        p
          .getByRole('alert')
          .filter({ hasText: /HEVC\/H\.265 video can't be decoded by this browser; convert to H\.264/ })
          .count(),
      )
      .toBe(1);
    await input.setInputFiles({
      name: 'notes.mp4',
      mimeType: 'video/mp4',
      buffer: Buffer.from('these are not video frames\n'.repeat(40)),
    });
    await expect
      .poll(() =>
        p
          .getByRole('alert')
          .filter({ hasText: /“notes\.mp4” is not a video this app can read/ })
          .count(),
      )
      .toBe(1);
    expect(await p.getByRole('alert').count()).toBe(1); // the newer input message replaced the HEVC one
    expect(await p.getByRole('button', { name: 'Localize frames' }).isDisabled()).toBe(true);
  });

  it('apple.mp4: reference sampling gives 25 frames in the strip, keyframes first and last', async () => {
    const p = page();
    await p.getByLabel('Video or images', { exact: true }).setInputFiles(APPLE);
    await expect.poll(() => p.getByTestId('frame-strip').locator('button').count(), { timeout: 60_000 }).toBe(25);
    expect(await p.getByRole('alert').count()).toBe(0); // a good input clears the input message
    expect(await p.getByTestId('source-info').textContent()).toMatch(
      /apple\.mp4 H\.264 · 1296×720 · 50 frames · 10 fps/,
    );
    expect(await p.getByTestId('sampling-summary').textContent()).toBe('25 of 50 frames used');
    expect(await p.getByLabel('Keyframe A', { exact: true }).inputValue()).toBe('0');
    expect(await p.getByLabel('Keyframe B', { exact: true }).inputValue()).toBe('24');
    expect(await p.getByRole('button', { name: 'Frame 24: frame_0048.png, keyframe B' }).count()).toBe(1);
    // Any two frames can be keyframes; picking the other keyframe's frame swaps them.
    await p.getByLabel('Keyframe B', { exact: true }).selectOption('10');
    expect(await p.getByRole('button', { name: 'Frame 10: frame_0020.png, keyframe B' }).count()).toBe(1);
    await p.getByRole('button', { name: 'Frame 10: frame_0020.png, keyframe B' }).click();
    await p.getByRole('button', { name: 'Selected frame → A' }).click();
    expect([
      await p.getByLabel('Keyframe A', { exact: true }).inputValue(),
      await p.getByLabel('Keyframe B', { exact: true }).inputValue(),
    ]).toEqual(['10', '0']);
    await p.getByLabel('Keyframe A', { exact: true }).selectOption('0');
    await p.getByLabel('Keyframe B', { exact: true }).selectOption('24');
    expect([
      await p.getByLabel('Keyframe A', { exact: true }).inputValue(),
      await p.getByLabel('Keyframe B', { exact: true }).inputValue(),
    ]).toEqual(['0', '24']);
    expect(cli.frames.map((f) => f.name)).toEqual(
      Array.from({ length: 25 }, (_, i) => `frame_${String(2 * i).padStart(4, '0')}.png`),
    );
  });

  it('a run cancelled midway stops, keeps what it localized, and leaves the app usable', async () => {
    const p = page();
    await p.getByRole('button', { name: 'Localize frames' }).click();
    await p.waitForFunction(
      () => Number(document.querySelector('[data-testid=trajectory-scene]')?.getAttribute('data-frames') ?? '0') >= 4,
      null,
      { timeout: 60_000 },
    );
    await p.getByRole('button', { name: 'Cancel localization' }).click();
    await waitForStatus(/^Cancelled after \d+ of 25 frames$/);
    const kept = await framesDrawn();
    expect(kept).toBeGreaterThanOrEqual(4);
    expect(kept).toBeLessThan(25);
    expect(await p.getByRole('alert').count()).toBe(0);
    expect(await p.getByRole('button', { name: 'Localize frames' }).isEnabled()).toBe(true);
    // A HEVC drop after a good one gives its message and keeps the 25 frames already loaded.
    await p.getByLabel('Video or images', { exact: true }).setInputFiles(HEVC);
    await expect.poll(() => p.getByRole('alert').filter({ hasText: /HEVC/ }).count()).toBe(1);
    expect(await p.getByTestId('frame-strip').locator('button').count()).toBe(25);
    await p.getByRole('button', { name: 'Dismiss message' }).click();
  });

  it('the next run completes: 25 finite poses streamed into the view and the table, equal to the CLI', async () => {
    const p = page();
    await p.getByRole('button', { name: 'Localize frames' }).click();
    await expect.poll(status).toMatch(/^Localized|^Encoding/);
    await waitForStatus(/^Done: 25 frames in /);
    expect(await framesDrawn()).toBe(25);
    expect(await p.getByTestId('poses-count').textContent()).toBe('25 of 25 localized');
    expect(await p.getByTestId('poses-runtime').textContent()).toBe('model.safetensors · WASM · fp32 · 224');
    expect(await p.getByTestId('localize-runtime').textContent()).toMatch(
      /^Runs model\.safetensors on WASM \(\d threads?\), fp32, 224 mode$/,
    );
    const rows = p.getByTestId('trajectory-table').locator('tbody tr');
    expect(await rows.count()).toBe(25);
    for (const state of await rows.evaluateAll((trs) => trs.map((tr) => tr.getAttribute('data-state'))))
      expect(state).toMatch(/^(done|degenerate)$/);
    const rate = (await p.getByTestId('poses-rate').textContent()) ?? '';
    console.info(`[e2e video] ${await status()} · ${rate}`);

    const json = await downloadText('Download JSON');
    expect(json.name).toBe('reloc3r-trajectory_apple.json');
    const poses = readPosesJson(json.bytes.toString('utf8')).frames;
    expect(poses).toHaveLength(25);
    for (const f of poses) expect(isFinitePose(f.camToWorld), f.name).toBe(true);
    expect(poses[0].camToWorld).toEqual([
      [1, 0, 0, 0],
      [0, 1, 0, 0],
      [0, 0, 1, 0],
      [0, 0, 0, 1],
    ]);
    expect(poses.map((f) => f.keyframe)).toEqual(poses.map((_, i) => i === 0 || i === 24));
    expect(poses.map((f) => f.name)).toEqual(cli.frames.map((f) => f.name));
    const vsCli = Math.max(...poses.map((f, i) => maxAbsDiff(f.camToWorld, cli.frames[i].camToWorld)));
    console.info(
      `[e2e video] app (WebCodecs decode, Chromium WASM) vs reloc3r localize (ffmpeg, onnxruntime-node): max |diff| camToWorld ${vsCli.toExponential(2)}`,
    );
    expect(vsCli).toBeLessThan(1e-3);
    const doc = JSON.parse(json.bytes.toString('utf8')) as {
      localization: { keyframes: number[]; complete: boolean; backend: string; resolution: number };
    };
    expect(doc.localization).toMatchObject({ keyframes: [0, 24], complete: true, backend: 'wasm', resolution: 224 });
    jsonPoses = poses;
  });

  it('the TUM and COLMAP exports parse back to the same poses as the JSON (1e-6)', async () => {
    const tum = await downloadText('Download TUM');
    expect(tum.name).toBe('reloc3r-trajectory_apple.tum.txt');
    const back = readTum(tum.bytes.toString('utf8'));
    expect(back).toHaveLength(25);
    back.forEach((f, i) => {
      expect(maxAbsDiff(f.camToWorld, jsonPoses[i].camToWorld), jsonPoses[i].name).toBeLessThan(1e-6);
      expect(f.timestamp).toBeCloseTo(jsonPoses[i].timestamp ?? Number.NaN, 9);
    });
    expect(back[1].timestamp).toBeCloseTo(0.2, 9); // frame 2 of a 10 fps clip

    const zip = await downloadText('Download COLMAP (.zip)');
    expect(zip.name).toBe('reloc3r-trajectory_apple_colmap.zip');
    const files = storedZipEntries(zip.bytes);
    const dir = 'reloc3r-trajectory_apple_colmap/';
    expect([...files.keys()]).toEqual([`${dir}cameras.txt`, `${dir}images.txt`, `${dir}points3D.txt`]);
    const model = readColmapText({
      camerasTxt: files.get(`${dir}cameras.txt`)!,
      imagesTxt: files.get(`${dir}images.txt`)!,
    });
    expect(model.cameras).toHaveLength(1);
    expect(model.cameras[0]).toMatchObject({ model: 'PINHOLE', width: 1296, height: 720 });
    expect(model.images.map((im) => im.name)).toEqual(jsonPoses.map((f) => f.name));
    model.images.forEach((im, i) => expect(maxAbsDiff(im.camToWorld, jsonPoses[i].camToWorld)).toBeLessThan(1e-6));
  });

  it('draws the trajectory (canvas pixels); camera size re-renders without re-running', async () => {
    const p = page();
    const canvas = p.getByTestId('trajectory-scene');
    const shot = await canvas.screenshot();
    const drawn = await pixelStats(shot, emptyShot);
    const empty = await pixelStats(emptyShot, emptyShot);
    console.info(
      `[e2e video] trajectory canvas: ${drawn.differing} px differ from the empty scene, ${drawn.colours} colours (empty: ${empty.colours})`,
    );
    expect(drawn.differing).toBeGreaterThan(1500);
    expect(drawn.colours).toBeGreaterThan(empty.colours + 200); // textured frusta add many colours

    const statusBefore = await status();
    await p.getByLabel('Camera size', { exact: true }).fill('0.4');
    await expect.poll(async () => (await pixelStats(await canvas.screenshot(), shot)).differing).toBeGreaterThan(500);
    expect(await status()).toBe(statusBefore);
    expect(await framesDrawn()).toBe(25);
    await p.getByLabel('Camera size', { exact: true }).fill('0.12');
  });

  it('scrubber, strip and a click on a frustum share one selection', async () => {
    const p = page();
    const canvas = p.getByTestId('trajectory-scene');
    await p.getByLabel('Frame scrubber', { exact: true }).fill('7');
    await expect.poll(() => p.getByTestId('frame-title').textContent()).toBe('#7 · frame_0014.png · t = 1.40 s');
    expect(await p.getByRole('button', { name: /^Frame 7: frame_0014\.png/ }).getAttribute('aria-pressed')).toBe(
      'true',
    );
    expect(await p.getByTestId('frame-role').textContent()).toBe('Query');
    expect(await p.getByTestId('frame-centre').textContent()).toMatch(/^\[[−\d.]+, [−\d.]+, [−\d.]+\]$/);

    await p.getByRole('button', { name: 'Frame 0: frame_0000.png, keyframe A, localized' }).click();
    await expect.poll(() => p.getByTestId('frame-title').textContent()).toBe('#0 · frame_0000.png · t = 0.00 s');
    expect(await p.getByLabel('Frame scrubber', { exact: true }).inputValue()).toBe('0');
    expect(await p.getByTestId('frame-role').textContent()).toBe('Keyframe A (world origin)');
    // Keyframe A sits alone at the origin: find its highlighted frustum on screen, select another frame, click it.
    await p.waitForTimeout(200);
    const spot = await highlightCentroid(await canvas.screenshot());
    expect(spot).not.toBeNull();
    await p.getByLabel('Frame scrubber', { exact: true }).fill('12');
    await expect.poll(() => p.getByTestId('frame-title').textContent()).toMatch(/^#12 /);
    await canvas.click({ position: { x: spot!.x, y: spot!.y } });
    await expect.poll(() => p.getByTestId('frame-title').textContent()).toMatch(/^#0 /);
    expect(await p.getByLabel('Frame scrubber', { exact: true }).inputValue()).toBe('0');
    expect(await framesDrawn()).toBe(25);
  });

  it('the explainer shows how the selected frame was averaged: rays and distances equal src/geometry on the export', async () => {
    const p = page();
    await p.getByLabel('Frame scrubber', { exact: true }).fill('7');
    await expect.poll(() => p.getByTestId('frame-title').textContent()).toMatch(/^#7 /);
    const card = p.getByTestId('explain-card');
    await expect.poll(() => card.getByTestId('explain-ray').count()).toBe(2);
    // The export holds the poses (frames) and each frame's database views and raw heads (localization.frames).
    const doc = JSON.parse((await downloadText('Download JSON')).bytes.toString('utf8')) as {
      frames: { camToWorld: number[][] }[];
      localization: { frames: { database: number[]; T_dbFromQuery: number[][][] }[] };
    };
    const f = doc.localization.frames[7];
    expect(f.database).toEqual([0, 24]);
    const e = explainMotionAverage(
      f.database.map((d) => doc.frames[d].camToWorld),
      f.T_dbFromQuery,
    );
    const shown = await card
      .getByTestId('explain-distance')
      .evaluateAll((tds) => tds.map((td) => Number(td.getAttribute('data-value'))));
    expect(shown).toHaveLength(e.rays.length);
    shown.forEach((d, i) => expect(Math.abs(d - e.rays[i].distanceToCentre)).toBeLessThan(1e-9));
    const cells = await card
      .getByTestId('explain-ray')
      .evaluateAll((trs) =>
        trs.map((tr) =>
          [...tr.querySelectorAll('td[data-value]')]
            .slice(0, 2)
            .map((td) => JSON.parse(td.getAttribute('data-value')!) as number[]),
        ),
      );
    cells.forEach(([origin, direction], i) => {
      expect(maxAbsDiff([origin], [e.rays[i].origin])).toBeLessThan(1e-12);
      expect(maxAbsDiff([direction], [e.rays[i].direction])).toBeLessThan(1e-12);
    });
    expect(await card.getByTestId('explain-verdict').textContent()).toBe(e.explanation);
    // The rays are drawn in the 3D view: hiding them changes the picture, showing them brings it back.
    const canvas = p.getByTestId('trajectory-scene');
    await p.waitForTimeout(200);
    const withRays = await canvas.screenshot();
    await p.getByLabel('Show rays in 3D', { exact: true }).uncheck();
    await expect
      .poll(async () => (await pixelStats(await canvas.screenshot(), withRays)).differing)
      .toBeGreaterThan(50);
    await p.getByLabel('Show rays in 3D', { exact: true }).check();
    await p.waitForTimeout(200);
    // The rate (frames/s, ms per query) is wall-clock time of this run.
    await saveScreenshot(p.locator('#panel-video main'), 'video-explainer', [p.getByTestId('poses-rate')]);
  });

  it('the playground: keyboard and pointer (touch) move the query; the baseline flags it as degenerate', async () => {
    const p = page();
    const card = p.getByTestId('playground-card');
    const position = () => card.getByTestId('pg-position').textContent();
    const before = await position();
    await card.getByTestId('playground-query').focus();
    for (let i = 0; i < 4; i++) await p.keyboard.press('ArrowRight');
    expect(await position()).not.toBe(before);
    expect(await position()).toMatch(/^\(0\.700, 1\.500\)$/);
    expect(await card.getByTestId('playground-verdict').textContent()).toMatch(/^Not flagged/);
    // A touch drag on the board (pointer events with pointerType touch).
    const box = (await card.getByTestId('playground-board').boundingBox())!;
    await card.getByTestId('playground-board').evaluate((board, b) => {
      const at = (type: string, x: number, y: number) =>
        board.dispatchEvent(
          new PointerEvent(type, { pointerId: 7, pointerType: 'touch', clientX: x, clientY: y, bubbles: true }),
        );
      at('pointerdown', b.x + b.width * 0.2, b.y + b.height * 0.5);
      at('pointermove', b.x + b.width * 0.25, b.y + b.height * 0.45);
      at('pointerup', b.x + b.width * 0.25, b.y + b.height * 0.45);
    }, box);
    const [x, z] = ((await position()) ?? '')
      .replace(/[()]/g, '')
      .split(', ')
      .map((v) => Number(v.replace('−', '-')));
    expect(x).toBeCloseTo(-1.5 + 0.25 * 4, 1);
    expect(z).toBeCloseTo(-0.6 + 0.55 * 4, 1);
    const rmsFar = Number(await card.getByTestId('pg-rms').textContent());
    await card.getByTestId('playground-collinear').click();
    expect(await card.getByTestId('playground-verdict').textContent()).toMatch(/^Flagged as degenerate/);
    expect(Number(await card.getByTestId('pg-rms').textContent())).toBeGreaterThan(rmsFar);
    await saveScreenshot(card, 'playground');
  });

  it('a set of images runs in name order (files decoded in the worker)', async () => {
    const p = page();
    const names = ['1341847982.730674.png', '1341847980.722988.png', '1341847981.726650.png'];
    await p.getByLabel('Video or images', { exact: true }).setInputFiles(names.map((n) => join(TUM_DIR, n)));
    await expect.poll(() => p.getByTestId('frame-strip').locator('button').count(), { timeout: 30_000 }).toBe(3);
    expect(await p.getByTestId('source-info').textContent()).toContain('3 images · 3 used in name order');
    await p.getByRole('button', { name: 'Localize frames' }).click();
    await waitForStatus(/^Done: 3 frames in /);
    const json = readPosesJson((await downloadText('Download JSON')).bytes.toString('utf8')).frames;
    expect(json.map((f) => f.name)).toEqual([...names].sort());
    for (const f of json) expect(isFinitePose(f.camToWorld)).toBe(true);
    expect(json[0].timestamp).toBe(1341847980.722988);
  });

  it('every control of the video mode has an accessible name', async () => {
    const snapshot = await page().locator('#panel-video').ariaSnapshot();
    const controls = snapshot
      .split('\n')
      .filter((l) => /^\s*- '?(button|checkbox|radio|slider|spinbutton|textbox|combobox|tab)\b/.test(l));
    expect(controls.length).toBeGreaterThan(25); // model card, inputs, radios, selects, scrubber, strip, exports
    const unnamed = controls.filter((l) => !/^\s*- '?\w+ "[^"]+"/.test(l));
    expect(unnamed).toEqual([]);
  });

  it('dropping photos onto the drop zone opens them as a set', async () => {
    const p = page();
    await p.evaluate(async () => {
      const dt = new DataTransfer();
      for (const name of ['tum-fr3-long-office-1341847982.730674.jpg', 'tum-fr3-long-office-1341847980.722988.jpg']) {
        dt.items.add(new File([await (await fetch(`examples/${name}`)).blob()], name, { type: 'image/jpeg' }));
      }
      const zone = document.querySelector('[data-testid=frames-drop]')!;
      zone.dispatchEvent(new DragEvent('dragover', { dataTransfer: dt, bubbles: true, cancelable: true }));
      zone.dispatchEvent(new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true }));
    });
    await expect.poll(() => p.getByTestId('frame-strip').locator('button').count()).toBe(2);
    expect(
      await p
        .getByRole('button', { name: /^Frame 0: tum-fr3-long-office-1341847980\.722988\.jpg, keyframe A$/ })
        .count(),
    ).toBe(1);
    expect(await p.getByTestId('trajectory-scene').getAttribute('data-frames')).toBe('0'); // new frames: the old trajectory is gone
  });

  it('no console errors, and no request left 127.0.0.1', () => {
    expect(session.consoleErrors).toEqual([]);
    expect(foreignRequests(session.requests)).toEqual([]);
  });
});
