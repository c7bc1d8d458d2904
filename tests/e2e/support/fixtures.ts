/**
 * e2e inputs: the golden pair, the CLI's poses for it (an independent path: sharp decode + onnxruntime-node), and
 * bad inputs made here (HEIC brand box, a text file, a JPEG with a corrupt frame header, a 10x10 PNG) plus an AVIF.
 */
import { execFile } from 'node:child_process';
import { join } from 'node:path';
import { promisify } from 'node:util';
import type { Page } from 'playwright-core';
import sharp from 'sharp';
import { repoRoot, smallModelDir } from '../../support/paths.ts';

export const goldenImages = {
  view1: join(smallModelDir, 'images', 'view1.png'),
  view2: join(smallModelDir, 'images', 'view2.png'),
};
export const goldenCheckpoint = [join(smallModelDir, 'model.safetensors'), join(smallModelDir, 'config.json')];

/** The app's example pair (public/examples: two TUM fr3 long-office frames, 640x480). */
export const examplePair = [
  'tum-fr3-long-office-1341847980.722988.jpg',
  'tum-fr3-long-office-1341847982.730674.jpg',
].map((n) => join(repoRoot, 'public/examples', n));

/** `reloc3r explain` on the example pair with the small golden model at 224 (onnxruntime-node) plus `args`; stdout. */
export async function cliExplainExamplePair(...args: string[]): Promise<string> {
  const { stdout } = await promisify(execFile)(
    process.execPath,
    [join(repoRoot, 'bin/reloc3r.mjs'), 'explain', ...examplePair, '--model', smallModelDir, '--res', '224', ...args],
    { cwd: repoRoot, maxBuffer: 1 << 22 },
  );
  return stdout;
}

/** Opens the small golden checkpoint as local files in the app's model card and waits until it is ready. */
export async function openGoldenCheckpoint(page: Page, timeoutMs = 90_000): Promise<void> {
  await page.getByRole('radio', { name: /Local checkpoint file/ }).check();
  await page.getByLabel('Checkpoint file', { exact: true }).setInputFiles(goldenCheckpoint);
  await page.waitForFunction(
    () => document.querySelector('[data-testid=model-status]')?.textContent?.includes('ready'),
    null,
    { timeout: timeoutMs },
  );
}

export interface CliPose {
  T_1from2: number[][];
  T_2from1: number[][];
  inputShape1: number[];
  inputShape2: number[];
}

/** `reloc3r pose` on the golden pair with the small golden model (CPU, onnxruntime-node). */
export async function cliPose(resolution: 224 | 512): Promise<CliPose> {
  const { stdout } = await promisify(execFile)(
    process.execPath,
    [
      join(repoRoot, 'bin/reloc3r.mjs'),
      'pose',
      goldenImages.view1,
      goldenImages.view2,
      '--model',
      smallModelDir,
      '--res',
      String(resolution),
      '--json',
    ],
    { cwd: repoRoot, maxBuffer: 1 << 20 },
  );
  return JSON.parse(stdout) as CliPose;
}

export function maxAbsDiff(a: number[][], b: number[][]): number {
  let m = 0;
  for (let r = 0; r < 4; r++) for (let c = 0; c < 4; c++) m = Math.max(m, Math.abs(a[r][c] - b[r][c]));
  return m;
}

export interface FilePayload {
  name: string;
  mimeType: string;
  buffer: Buffer;
}

/** A JPEG whose SOF0 height is 0: the marker structure is whole (not "truncated"), but no decoder accepts it. */
async function corruptJpeg(): Promise<Buffer> {
  const jpeg = await sharp(goldenImages.view2).resize(64, 48).jpeg({ quality: 80, mozjpeg: false }).toBuffer();
  const b = Buffer.from(jpeg);
  for (let i = 2; i + 9 < b.length; i++) {
    if (b[i] === 0xff && b[i + 1] === 0xc0) {
      b[i + 5] = 0; // height, high byte
      b[i + 6] = 0; // height, low byte
      return b;
    }
  }
  throw new Error('no SOF0 marker in the fixture JPEG');
}

export interface BadInput {
  label: string;
  file: FilePayload;
  /** A substring of the message the user must see. */
  expect: RegExp;
}

export async function badInputs(): Promise<BadInput[]> {
  const heic = Buffer.concat([
    Buffer.from([0, 0, 0, 0x18]),
    Buffer.from('ftypheic'),
    Buffer.from([0, 0, 0, 0]),
    Buffer.from('mif1heic'),
    Buffer.alloc(2000, 7),
  ]);
  return [
    {
      label: 'HEIC',
      file: { name: 'IMG_0001.HEIC', mimeType: 'image/heic', buffer: heic },
      expect: /IMG_0001\.HEIC: HEIC\/HEIF images are not supported; convert it to JPEG/,
    },
    {
      label: 'non-image',
      file: { name: 'notes.txt', mimeType: 'text/plain', buffer: Buffer.from('these are not pixels\n'.repeat(20)) },
      expect: /notes\.txt: not an image/,
    },
    {
      label: 'corrupt JPEG',
      file: { name: 'broken.jpg', mimeType: 'image/jpeg', buffer: await corruptJpeg() },
      expect: /broken\.jpg: the image data is corrupt and could not be decoded/,
    },
    {
      label: '10x10 image',
      file: {
        name: 'tiny.png',
        mimeType: 'image/png',
        buffer: await sharp({ create: { width: 10, height: 10, channels: 3, background: '#336699' } })
          .png()
          .toBuffer(),
      },
      expect: /tiny\.png: image is 10x10; both sides must be at least 16 px/,
    },
  ];
}

export async function avifOf(path: string, name: string): Promise<FilePayload> {
  return { name, mimeType: 'image/avif', buffer: await sharp(path).avif({ quality: 70 }).toBuffer() };
}
