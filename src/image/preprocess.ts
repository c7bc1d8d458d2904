/**
 * The reference preprocessing (`reloc3r/utils/image.py: load_images`, spec §3.1), platform-free:
 * decoded 8-bit RGB(A) pixels (EXIF orientation already applied) -> PIL resize -> centre crop -> [-1, 1] CHW tensor.
 *
 * - 224 mode: L = round(224 * max(W/H, H/W)) so the short side ends at 224; each axis -> round(side * L / max_side);
 *   centre square crop of side 2 * min(W//2, H//2).
 * - 512 mode: long side -> 512, centre crop with halfw = ((2*cx)//16)*8, halfh = ((2*cy)//16)*8; a square image is
 *   cropped to 512x384 (the reference's square_ok=False).
 * - LANCZOS when the long side shrinks, BICUBIC otherwise (`_resize_pil_image`), PIL-exact (pil-resample.ts).
 * - ToTensor (/255) then Normalize(0.5, 0.5), in float32 as torch does.
 * Python's `round` (half to even) is used wherever the reference calls it.
 */
import { roundHalfEven } from '../common/round-half-even.ts';
import type { PilFilter, Pixels8 } from './pil-resample.ts';
import { ImageDecodeError } from './image-errors.ts';
import { resizeThenCrop, type ResizeCropPlan } from './resize-crop.ts';

export type PreprocessMode = 224 | 512;

/** Decoded pixels as the platform decoders return them (orientation applied, no colour management). */
export interface DecodedPixels {
  data: Uint8Array | Uint8ClampedArray;
  width: number;
  height: number;
  channels: 3 | 4;
  /** The image's own (oriented) size when it was decoded at reduced scale (decode-size.ts); plans use it. */
  fullWidth?: number;
  fullHeight?: number;
  /** File name for error messages. */
  name?: string;
}

export interface PreprocessedImage {
  /** [1, 3, height, width], values in [-1, 1]. */
  tensor: Float32Array;
  height: number;
  width: number;
}

/** Every size decision of `load_images` for one input size; no pixels needed (the crop: PIL's box after its rounding). */
export interface PreprocessPlan extends ResizeCropPlan {
  mode: PreprocessMode;
  inputWidth: number;
  inputHeight: number;
  filter: PilFilter;
}

/** Largest resized image we agree to build (guards absurd aspect ratios in 224 mode). */
const MAX_RESIZED_PIXELS = 1 << 27;

/** The reference's size logic for an input of `width` x `height` (after EXIF orientation); `name` labels errors. */
export function planPreprocess(width: number, height: number, mode: PreprocessMode, name?: string): PreprocessPlan {
  if (!Number.isInteger(width) || !Number.isInteger(height) || width < 1 || height < 1) {
    throw new RangeError(`planPreprocess: bad image size ${width}x${height}`);
  }
  if (mode !== 224 && mode !== 512)
    throw new RangeError(`planPreprocess: mode must be 224 or 512, got ${String(mode)}`);
  const longEdge = mode === 224 ? roundHalfEven(224 * Math.max(width / height, height / width)) : 512;
  const s = Math.max(width, height);
  const filter: PilFilter = s > longEdge ? 'lanczos' : 'bicubic';
  const resizeWidth = roundHalfEven((width * longEdge) / s);
  const resizeHeight = roundHalfEven((height * longEdge) / s);
  const cx = Math.floor(resizeWidth / 2);
  const cy = Math.floor(resizeHeight / 2);
  let box: [number, number, number, number];
  if (mode === 224) {
    const half = Math.min(cx, cy);
    box = [cx - half, cy - half, cx + half, cy + half];
  } else {
    const halfw = Math.floor((2 * cx) / 16) * 8;
    let halfh = Math.floor((2 * cy) / 16) * 8;
    if (resizeWidth === resizeHeight) halfh = (3 * halfw) / 4;
    box = [cx - halfw, cy - halfh, cx + halfw, cy + halfh];
  }
  const [x0, y0, x1, y1] = box.map(roundHalfEven);
  const outW = x1 - x0;
  const outH = y1 - y0;
  if (outW < 16 || outH < 16 || resizeWidth * resizeHeight > MAX_RESIZED_PIXELS) {
    throw new ImageDecodeError('extreme-aspect', { name, width, height, mode });
  }
  return {
    mode,
    inputWidth: width,
    inputHeight: height,
    filter,
    resizeWidth,
    resizeHeight,
    cropLeft: x0,
    cropTop: y0,
    width: outW,
    height: outH,
  };
}

/** Output [height, width] of `load_images(size=mode)` for an input size (what the UI shows before decoding). */
export function preprocessOutputShape(
  width: number,
  height: number,
  mode: PreprocessMode,
): { height: number; width: number } {
  const plan = planPreprocess(width, height, mode);
  return { height: plan.height, width: plan.width };
}

/** `convert('RGB')`: RGBA drops alpha without compositing. */
export function toRgb(px: DecodedPixels): Pixels8 {
  const n = px.width * px.height;
  if (px.data.length !== n * px.channels) {
    throw new RangeError(`preprocess: data length ${px.data.length} != ${px.width}x${px.height}x${px.channels}`);
  }
  if (px.channels === 3) return { data: px.data, width: px.width, height: px.height, channels: 3 };
  const out = new Uint8Array(n * 3);
  const src = px.data;
  for (let i = 0, j = 0; i < n; i++, j += 4) {
    out[i * 3] = src[j];
    out[i * 3 + 1] = src[j + 1];
    out[i * 3 + 2] = src[j + 2];
  }
  return { data: out, width: px.width, height: px.height, channels: 3 };
}

/** torch: uint8 -> float32 /255, then (x - 0.5) / 0.5 in float32. */
const LEVEL_TO_VALUE = (() => {
  const lut = new Float32Array(256);
  for (let v = 0; v < 256; v++) lut[v] = Math.fround(Math.fround(Math.fround(v / 255) - 0.5) / 0.5);
  return lut;
})();

/** Resize + crop only: the 8-bit RGB image the reference normalises (useful for previews and tests). */
export function preprocessToPixels(px: DecodedPixels, mode: PreprocessMode): { pixels: Pixels8; plan: PreprocessPlan } {
  const plan = planPreprocess(px.fullWidth ?? px.width, px.fullHeight ?? px.height, mode, px.name);
  return { pixels: resizeThenCrop(toRgb(px), plan, plan.filter), plan };
}

/** ToTensor + Normalize(0.5, 0.5) of 8-bit RGB pixels: [1, 3, H, W] float32 in [-1, 1] (also used by preprocess-dataset.ts). */
export function normalizePixels(pixels: Pixels8): PreprocessedImage {
  const { width, height } = pixels;
  if (pixels.channels !== 3) throw new RangeError(`normalizePixels: expected RGB, got ${pixels.channels} channels`);
  const plane = width * height;
  const tensor = new Float32Array(3 * plane);
  const d = pixels.data;
  for (let i = 0; i < plane; i++) {
    tensor[i] = LEVEL_TO_VALUE[d[i * 3]];
    tensor[plane + i] = LEVEL_TO_VALUE[d[i * 3 + 1]];
    tensor[2 * plane + i] = LEVEL_TO_VALUE[d[i * 3 + 2]];
  }
  return { tensor, height, width };
}

/** `load_images([path], size=mode)[0]['img']` from decoded pixels. */
export function preprocessImage(px: DecodedPixels, mode: PreprocessMode): PreprocessedImage {
  return normalizePixels(preprocessToPixels(px, mode).pixels);
}
