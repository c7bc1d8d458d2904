/**
 * The public API in Node (src/node.ts) on the golden small model: poses equal the reference's to 1e-5 from paths,
 * Buffers and raw pixels alike; localize streams A, B, then the queries; every bad input is a Reloc3rError with its
 * code (and which image), before any network pass where it can be; dispose and abort are errors too.
 */
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import sharp from 'sharp';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { poseDifferenceDeg } from '../../src/geometry/pose-summary.ts';
import { Reloc3r, Reloc3rError, type LoadProgress, type Reloc3rErrorCode } from '../../src/node.ts';
import { readNpy } from '../support/npy.ts';
import { smallModelDir } from '../support/paths.ts';

const view1 = join(smallModelDir, 'images/view1.png');
const view2 = join(smallModelDir, 'images/view2.png');

function golden(folder: string, file: string): number[][] {
  const { data } = readNpy(join(smallModelDir, folder, file));
  return [0, 1, 2, 3].map((r) => Array.from(data.subarray(r * 4, r * 4 + 4)));
}

function maxAbsDiff(a: number[][], b: number[][]): number {
  return Math.max(...a.flatMap((row, r) => row.map((x, c) => Math.abs(x - b[r][c]))));
}

async function codeOf(promise: Promise<unknown>): Promise<{ code: Reloc3rErrorCode; imageIndex?: number }> {
  try {
    await promise;
  } catch (e) {
    expect(e).toBeInstanceOf(Reloc3rError);
    const err = e as Reloc3rError;
    expect(err.message.length).toBeGreaterThan(10);
    return { code: err.code, imageIndex: err.imageIndex };
  }
  throw new Error('expected a Reloc3rError');
}

let model: Reloc3r;

beforeAll(async () => {
  model = await Reloc3r.load(smallModelDir, { threads: 1 });
});

afterAll(async () => {
  await model?.dispose();
});

describe('Reloc3r (Node)', () => {
  it('reports what it loaded', () => {
    expect(model.info).toMatchObject({
      device: 'cpu',
      dtype: 'fp32',
      configFrom: 'config.json',
      trainedResolution: null,
      weightsVia: 'hard-link',
    });
  });

  it('gives the reference poses for paths (224) and for a Buffer plus raw RGBA pixels (512)', async () => {
    const r224 = await model.relativePose(view1, view2, { resolution: 224 });
    expect(maxAbsDiff(r224.T_1from2, golden('case-224', 'pose2_view2_head_2to1.npy'))).toBeLessThan(1e-5);
    expect(maxAbsDiff(r224.T_2from1, golden('case-224', 'pose1_view1_head_1to2.npy'))).toBeLessThan(1e-5);
    expect(r224.inputShape1).toEqual([224, 224]);
    expect(r224.headDisagreementDeg.rotationDeg).toBeGreaterThanOrEqual(0);

    const rgba = await sharp(view2).ensureAlpha().raw().toBuffer({ resolveWithObject: true });
    const pixels = {
      data: new Uint8Array(rgba.data),
      width: rgba.info.width,
      height: rgba.info.height,
      channels: 4 as const,
    };
    const r512 = await model.relativePose(readFileSync(view1), pixels, { resolution: 512 });
    expect(maxAbsDiff(r512.T_1from2, golden('case-512x384', 'pose2_view2_head_2to1.npy'))).toBeLessThan(1e-5);
    expect(r512.inputShape2).toEqual([384, 512]);
  });

  it('localizes a sequence: A is the world, then B, then the query', async () => {
    const frames = [view1, join(smallModelDir, 'images/view2_16x9.png'), view2];
    const got = [];
    for await (const f of model.localize(frames, { resolution: 224, baseline: 2 })) got.push(f);
    expect(got.map((f) => [f.index, f.role])).toEqual([
      [0, 'keyframe-a'],
      [2, 'keyframe-b'],
      [1, 'query'],
    ]);
    expect(got[0].camToWorld).toEqual([
      [1, 0, 0, 0],
      [0, 1, 0, 0],
      [0, 0, 1, 0],
      [0, 0, 0, 1],
    ]);
    const b = got[1].camToWorld;
    expect(Math.hypot(b[0][3], b[1][3], b[2][3])).toBeCloseTo(2, 9);
  });

  it('turns every bad input into a Reloc3rError with its code', async () => {
    expect(await codeOf(model.relativePose(join(smallModelDir, 'nope.png'), view2))).toEqual({
      code: 'unreadable',
      imageIndex: 0,
    });
    expect(await codeOf(model.relativePose(view1, join(smallModelDir, 'config.json')))).toEqual({
      code: 'not-an-image',
      imageIndex: 1,
    });
    expect((await codeOf(model.relativePose(view1, { data: new Uint8Array(5), width: 2, height: 2 }))).code).toBe(
      'invalid-argument',
    );
    // @ts-expect-error a resolution the model does not take
    expect((await codeOf(model.relativePose(view1, view2, { resolution: 300 }))).code).toBe('invalid-argument');
    expect((await codeOf(model.localize([view1]).next())).code).toBe('localize-input');
    expect((await codeOf(model.localize([view1, view2], { keyframes: [0, 0] }).next())).code).toBe('localize-input');
    // @ts-expect-error not a dtype
    expect((await codeOf(Reloc3r.load(smallModelDir, { dtype: 'int8' }))).code).toBe('invalid-argument');
    // @ts-expect-error not a device
    expect((await codeOf(Reloc3r.load(smallModelDir, { device: 'gpu' }))).code).toBe('invalid-argument');
    expect((await codeOf(Reloc3r.load(join(smallModelDir, 'missing-folder')))).code).toBe('model-load');
    expect((await codeOf(Reloc3r.load(smallModelDir, { signal: AbortSignal.abort() }))).code).toBe('aborted');
    const controller = new AbortController();
    controller.abort();
    expect((await codeOf(model.relativePose(view1, view2, { signal: controller.signal }))).code).toBe('aborted');
  });

  it("loads dtype 'q8' as a one-time int8 copy in the cache and stays within the q8 budget of the reference", async () => {
    const cacheDir = mkdtempSync(join(tmpdir(), 'reloc3r-api-q8-'));
    try {
      const stages: LoadProgress[] = [];
      const q8 = await Reloc3r.load(smallModelDir, {
        dtype: 'q8',
        threads: 1,
        cacheDir,
        onProgress: (p) => stages.push(p),
      });
      try {
        expect(q8.info.dtype).toBe('q8');
        expect([...q8.info.weightDtypes].sort()).toEqual(['F32', 'I8']);
        expect(stages.some((p) => p.stage === 'convert-q8' && p.bytes?.done)).toBe(true);
        const r = await q8.relativePose(view1, view2, { resolution: 224 });
        const d = poseDifferenceDeg(golden('case-224', 'pose2_view2_head_2to1.npy'), r.T_1from2);
        expect(d.rotationDeg).toBeLessThanOrEqual(2.5);
        expect(d.translationDeg).toBeLessThanOrEqual(1);
      } finally {
        await q8.dispose();
      }
      const again: LoadProgress[] = [];
      await (
        await Reloc3r.load(smallModelDir, { dtype: 'q8', threads: 1, cacheDir, onProgress: (p) => again.push(p) })
      ).dispose();
      expect(again.some((p) => p.stage === 'convert-q8')).toBe(false);
    } finally {
      rmSync(cacheDir, { recursive: true, force: true });
    }
  });

  it('fails with disposed after dispose()', async () => {
    const other = await Reloc3r.load(smallModelDir, { threads: 1 });
    await other.dispose();
    expect((await codeOf(other.relativePose(view1, view2))).code).toBe('disposed');
  });
});
