/**
 * Preprocessing in Node: the reference `load_images` sizes, and the golden tensors of the reference
 * (../shared/golden/reloc3r-small, the img1/img2 .npy of each case folder) from the golden PNGs through sharp + the TS pipeline.
 */
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import { decodeImageFile } from '../../src/image/decode-node.ts';
import { ImageDecodeError } from '../../src/image/image-errors.ts';
import {
  planPreprocess,
  preprocessImage,
  preprocessOutputShape,
  preprocessToPixels,
  type PreprocessMode,
} from '../../src/image/preprocess.ts';
import { roundHalfEven } from '../../src/common/round-half-even.ts';
import { readNpy } from '../support/npy.ts';
import { smallModelDir } from '../support/paths.ts';
import { LEVEL, levelStats, PREPROCESS_GOLDEN_CASES } from '../support/preprocess-golden.ts';
import { byteDifference } from '../support/byte-difference.ts';

describe('output shapes of load_images', () => {
  it.each([
    // [W, H, mode, [H_out, W_out]]
    [640, 480, 512, [384, 512]], // 4:3
    [4032, 3024, 512, [384, 512]],
    [1296, 968, 512, [368, 512]], // ScanNet: not 384
    [1080, 1920, 512, [512, 288]], // phone portrait
    [3024, 4032, 512, [512, 384]],
    [1920, 1080, 512, [288, 512]], // 16:9
    [640, 360, 512, [288, 512]],
    [3000, 2000, 512, [336, 512]], // 3:2
    [512, 512, 512, [384, 512]], // square -> 512x384 (square_ok False)
    [1000, 1000, 512, [384, 512]],
    [100, 100, 512, [384, 512]], // enlarged square
    [640, 480, 224, [224, 224]],
    [1080, 1920, 224, [224, 224]],
    [1296, 968, 224, [224, 224]],
    [100, 60, 224, [224, 224]],
  ] as [number, number, PreprocessMode, [number, number]][])('%ix%i at %i -> %j', (w, h, mode, [oh, ow]) => {
    expect(preprocessOutputShape(w, h, mode)).toEqual({ height: oh, width: ow });
  });

  it('resizes like _resize_pil_image: per-axis round(side * L / max_side), LANCZOS only when shrinking', () => {
    expect(planPreprocess(640, 480, 224)).toMatchObject({
      resizeWidth: 299,
      resizeHeight: 224,
      filter: 'lanczos',
      cropLeft: 37,
      cropTop: 0,
    });
    expect(planPreprocess(1296, 968, 512)).toMatchObject({
      resizeWidth: 512,
      resizeHeight: 382,
      cropLeft: 0,
      cropTop: 7,
    });
    expect(planPreprocess(1080, 1920, 512)).toMatchObject({ resizeWidth: 288, resizeHeight: 512, filter: 'lanczos' });
    expect(planPreprocess(512, 384, 512)).toMatchObject({ resizeWidth: 512, resizeHeight: 384, filter: 'bicubic' });
    expect(planPreprocess(300, 200, 512)).toMatchObject({
      resizeWidth: 512,
      resizeHeight: 341,
      filter: 'bicubic',
      height: 336,
    });
    expect(planPreprocess(512, 512, 512)).toMatchObject({ cropLeft: 0, cropTop: 64, width: 512, height: 384 });
  });

  it('uses Python rounding (ties to even)', () => {
    expect([0.5, 1.5, 2.5, 3.5, 2.4999, 2.5001].map(roundHalfEven)).toEqual([0, 2, 2, 4, 2, 3]);
    // A tie in the per-axis size: 1024x1000 at 512 gives a height of 1000 * 512 / 1024 = 500 exactly, and
    // 2048x1001 gives 250.25 -> 250; 1024x1001 -> 500.5 -> 500 (Python) where Math.round would give 501.
    expect(planPreprocess(1024, 1001, 512).resizeHeight).toBe(500);
    expect(planPreprocess(1024, 1003, 512).resizeHeight).toBe(502); // 501.5 -> 502
  });

  it('refuses aspect ratios whose crop would be under 16 px', () => {
    expect(() => planPreprocess(16, 600, 512)).toThrow(ImageDecodeError);
    expect(() => planPreprocess(16, 600, 512)).toThrow('16x600; its aspect ratio is too extreme for 512 preprocessing');
    expect(preprocessOutputShape(16, 512, 512)).toEqual({ height: 512, width: 16 });
  });
});

describe('golden tensors of the reference load_images (Node: sharp decode)', () => {
  it.each(PREPROCESS_GOLDEN_CASES)('%s from %s at %i', async (npy, image, mode, [h, w]) => {
    const decoded = await decodeImageFile(join(smallModelDir, 'images', image));
    const out = preprocessImage(decoded, mode);
    const golden = readNpy(join(smallModelDir, npy));
    expect(golden.shape).toEqual([1, 3, h, w]);
    expect([out.height, out.width, out.tensor.length]).toEqual([h, w, 3 * h * w]);
    const { max, mean } = levelStats(out.tensor, golden.data, LEVEL);
    console.log(`[node] ${npy} (${image}, ${mode}): max ${max.toFixed(3)} levels, mean ${mean.toFixed(5)} levels`);
    expect(max).toBeLessThanOrEqual(1 + 1e-4);
    expect(mean).toBeLessThan(0.05);
  });
});

describe('tensor layout and alpha', () => {
  it('is CHW in [-1, 1] with torch float32 normalisation', () => {
    // 16x16 image: R = 0, G = 255, B = 128 everywhere; 224 mode enlarges (BICUBIC keeps constants)
    const data = new Uint8Array(16 * 16 * 3);
    for (let i = 0; i < 256; i++) data.set([0, 255, 128], i * 3);
    const out = preprocessImage({ data, width: 16, height: 16, channels: 3 }, 224);
    const plane = 224 * 224;
    expect(out.tensor[0]).toBe(-1);
    expect(out.tensor[plane]).toBe(1);
    expect(out.tensor[2 * plane + 1000]).toBe(Math.fround(Math.fround(Math.fround(128 / 255) - 0.5) / 0.5));
  });

  it('drops alpha without compositing (convert("RGB"))', () => {
    const w = 40;
    const h = 30;
    const rgb = new Uint8Array(w * h * 3);
    const rgba = new Uint8Array(w * h * 4);
    for (let i = 0; i < w * h; i++) {
      const v = [(i * 7) % 256, (i * 13) % 256, (i * 29) % 256];
      rgb.set(v, i * 3);
      rgba.set([...v, i % 256], i * 4);
    }
    const a = preprocessToPixels({ data: rgb, width: w, height: h, channels: 3 }, 512).pixels.data;
    const b = preprocessToPixels({ data: rgba, width: w, height: h, channels: 4 }, 512).pixels.data;
    expect(byteDifference(Buffer.from(b), Buffer.from(a))).toBeNull();
  });
});
