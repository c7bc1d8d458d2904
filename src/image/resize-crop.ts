/** The step both preprocessings end with (demo and dataset): a PIL resize, then a crop of the resized image. */
import { pilResize, type PilFilter, type Pixels8 } from './pil-resample.ts';

/** Sizes of a resize followed by a crop. */
export interface ResizeCropPlan {
  resizeWidth: number;
  resizeHeight: number;
  /** Crop origin in resized-image pixels. */
  cropLeft: number;
  cropTop: number;
  /** Output size: the tensor is [1, 3, height, width]. */
  width: number;
  height: number;
}

/** The `w` x `h` window of `src` at (`left`, `top`), any channel count; the window must lie inside `src`. */
export function cropPixels(src: Pixels8, left: number, top: number, w: number, h: number): Pixels8 {
  const ch = src.channels;
  const out = new Uint8Array(w * h * ch);
  for (let y = 0; y < h; y++) {
    const start = ((y + top) * src.width + left) * ch;
    out.set(src.data.subarray(start, start + w * ch), y * w * ch);
  }
  return { data: out, width: w, height: h, channels: ch };
}

/** PIL `resize` of `src` to the plan's resize size with `filter`, then its crop. */
export function resizeThenCrop(src: Pixels8, plan: ResizeCropPlan, filter: PilFilter): Pixels8 {
  const resized = pilResize(src, plan.resizeWidth, plan.resizeHeight, filter);
  return cropPixels(resized, plan.cropLeft, plan.cropTop, plan.width, plan.height);
}
