import { describe, expect, it } from 'vitest';
import { cropPixels, resizeThenCrop } from '../../src/image/resize-crop.ts';

// 4 x 3 pixels, 2 channels: pixel (x, y) holds [10 * y + x, 100 + 10 * y + x].
const src = {
  data: Uint8Array.from({ length: 24 }, (_, i) => {
    const p = i >> 1;
    const v = 10 * Math.floor(p / 4) + (p % 4);
    return i % 2 === 0 ? v : 100 + v;
  }),
  width: 4,
  height: 3,
  channels: 2,
};

describe('cropPixels', () => {
  it('takes the window at (left, top), row by row, every channel', () => {
    const c = cropPixels(src, 1, 1, 2, 2);
    expect({ width: c.width, height: c.height, channels: c.channels }).toEqual({ width: 2, height: 2, channels: 2 });
    expect([...c.data]).toEqual([11, 111, 12, 112, 21, 121, 22, 122]);
  });
});

describe('resizeThenCrop', () => {
  it('a resize to the same size keeps the pixels, so only the crop remains', () => {
    const plan = { resizeWidth: 4, resizeHeight: 3, cropLeft: 2, cropTop: 0, width: 2, height: 3 };
    for (const filter of ['bicubic', 'lanczos'] as const) {
      expect([...resizeThenCrop(src, plan, filter).data]).toEqual([2, 102, 3, 103, 12, 112, 13, 113, 22, 122, 23, 123]);
    }
  });

  it('a 2x box-like downscale of a flat image stays flat before the crop', () => {
    const flat = { data: new Uint8Array(8 * 6 * 3).fill(77), width: 8, height: 6, channels: 3 };
    const out = resizeThenCrop(
      flat,
      { resizeWidth: 4, resizeHeight: 3, cropLeft: 1, cropTop: 1, width: 2, height: 2 },
      'lanczos',
    );
    expect([...out.data]).toEqual(new Array(12).fill(77));
  });
});
