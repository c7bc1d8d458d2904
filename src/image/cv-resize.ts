/**
 * OpenCV's `cv2.resize(img, (w, h))` with the default INTER_LINEAR on 8-bit images, as the reference's ScanNet1500
 * loader applies it (every colour image to 640x480 before the dataset preprocessing). Written from OpenCV's
 * documented algorithm (imgproc resize.cpp semantics), not copied:
 * - source coordinate of output pixel d: f = float((d + 0.5) · in/out − 0.5), s = floor(f), weights 1 − (f − s) and
 *   f − s; at the left/top edge s < 0 becomes s = 0 with weight 1 (columns) or both taps clamped to row 0 (rows);
 *   at the right edge s >= in − 1 becomes s = in − 1 with weight 1;
 * - weights in 11-bit fixed point (round to nearest, ties to even); horizontal pass into int rows; the vertical
 *   pass rounds as OpenCV's x86 SIMD path does: ((b0·(r0 >> 4)) >> 16 + (b1·(r1 >> 4)) >> 16 + 2) >> 2.
 * Same size: a copy. Not checked bit for bit against a cv2 build here (none is installed); builds that take IPP
 * or the scalar path can differ by one level on some pixels.
 */
import { roundHalfEven } from '../common/round-half-even.ts';
import type { Pixels8 } from './pil-resample.ts';

const COEF_BITS = 11;
const COEF_SCALE = 1 << COEF_BITS;

interface Taps {
  first: Int32Array;
  second: Int32Array;
  w0: Int32Array;
  w1: Int32Array;
}

function taps(inSize: number, outSize: number, clampEdges: boolean): Taps {
  const scale = 1 / (outSize / inSize);
  const first = new Int32Array(outSize);
  const second = new Int32Array(outSize);
  const w0 = new Int32Array(outSize);
  const w1 = new Int32Array(outSize);
  for (let d = 0; d < outSize; d++) {
    const f = Math.fround((d + 0.5) * scale - 0.5);
    let s = Math.floor(f);
    let frac = Math.fround(f - s);
    if (clampEdges) {
      if (s < 0) {
        frac = 0;
        s = 0;
      }
      if (s >= inSize - 1) {
        frac = 0;
        s = inSize - 1;
      }
    }
    first[d] = Math.min(Math.max(s, 0), inSize - 1);
    second[d] = Math.min(Math.max(s + 1, 0), inSize - 1);
    w0[d] = roundHalfEven(Math.fround(1 - frac) * COEF_SCALE);
    w1[d] = roundHalfEven(frac * COEF_SCALE);
  }
  return { first, second, w0, w1 };
}

export function cvResizeLinear(src: Pixels8, outWidth: number, outHeight: number): Pixels8 {
  if (!Number.isInteger(outWidth) || !Number.isInteger(outHeight) || outWidth < 1 || outHeight < 1) {
    throw new RangeError(`cvResizeLinear: bad output size ${outWidth}x${outHeight}`);
  }
  const ch = src.channels;
  if (src.data.length !== src.width * src.height * ch) throw new RangeError('cvResizeLinear: data length mismatch');
  if (outWidth === src.width && outHeight === src.height) {
    return { data: Uint8Array.from(src.data), width: src.width, height: src.height, channels: ch };
  }
  const tx = taps(src.width, outWidth, true);
  const ty = taps(src.height, outHeight, false);
  const rowLen = outWidth * ch;
  const cache = new Map<number, Int32Array>();
  const hrow = (y: number): Int32Array => {
    let row = cache.get(y);
    if (row) return row;
    row = new Int32Array(rowLen);
    const base = y * src.width * ch;
    for (let x = 0; x < outWidth; x++) {
      const a = base + tx.first[x] * ch;
      const b = base + tx.second[x] * ch;
      for (let k = 0; k < ch; k++) row[x * ch + k] = src.data[a + k] * tx.w0[x] + src.data[b + k] * tx.w1[x];
    }
    if (cache.size > 4) cache.delete(cache.keys().next().value as number);
    cache.set(y, row);
    return row;
  };
  const out = new Uint8Array(rowLen * outHeight);
  for (let y = 0; y < outHeight; y++) {
    const r0 = hrow(ty.first[y]);
    const r1 = hrow(ty.second[y]);
    const b0 = ty.w0[y];
    const b1 = ty.w1[y];
    const o = y * rowLen;
    for (let i = 0; i < rowLen; i++) {
      const v = (((b0 * (r0[i] >> 4)) >> 16) + ((b1 * (r1[i] >> 4)) >> 16) + 2) >> 2;
      out[o + i] = v < 0 ? 0 : v > 255 ? 255 : v;
    }
  }
  return { data: out, width: outWidth, height: outHeight, channels: ch };
}
