/**
 * The reference's dataset / evaluation preprocessing (`BaseStereoViewDataset._crop_resize_if_necessary` with
 * reloc3r's `datasets/utils/cropping.py`, spec §3.2), platform-free. Unlike the demo path it needs the intrinsics:
 *
 * 1. crop symmetrically around the rounded principal point: margins min(cx, W - cx), min(cy, H - cy)
 *    (cx, cy = np.round(K[:2, 2]), ties to even);
 * 2. orientation: the target (e.g. 512x384, width >= height) is transposed when the crop is portrait
 *    (H > 1.1 W); a near-square crop (0.9 < H/W < 1.1) gets a random orientation in the reference, from a seeded
 *    numpy rng per pair — here it stays landscape (deterministic; see `nearSquare` in the plan);
 * 3. rescale with PIL LANCZOS so the image just covers the target: s = max(target / size) + 1e-8, sizes floored;
 * 4. centre crop to the exact target, the offset coming from the intrinsics arithmetic of `camera_matrix_of_crop`
 *    and `bbox_from_intrinsics_in_out` (replayed in doubles in the reference's order of operations);
 * 5. ToTensor + Normalize(0.5, 0.5), as the demo path.
 * The intrinsics are carried through every step (`K` of the result is the one for the output tensor).
 * The reference finally transposes portrait views to landscape for its patch embed; this network runs any grid
 * natively, so the natural-orientation tensor is returned (the golden portrait case shows the two agree).
 */
import type { Mat3Rows } from '../geometry/mat4.ts';
import { roundHalfEven } from '../common/round-half-even.ts';
import type { Pixels8 } from './pil-resample.ts';
import { normalizePixels, toRgb, type DecodedPixels, type PreprocessedImage } from './preprocess.ts';
import { cropPixels, resizeThenCrop, type ResizeCropPlan } from './resize-crop.ts';

/** Target [width, height] with width >= height, as the reference's `resolution=(512, 384)`. */
export type DatasetResolution = readonly [number, number];

/** The reference evaluation resolutions per model size (`eval_relpose.sh`: (512,384) and (224,224)). */
export const DATASET_RESOLUTIONS: Readonly<Record<224 | 512, DatasetResolution>> = { 224: [224, 224], 512: [512, 384] };

export class DatasetPreprocessError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'DatasetPreprocessError';
  }
}

/** Step 4's crop (cropLeft, cropTop) is in resized pixels. */
export interface DatasetPreprocessPlan extends ResizeCropPlan {
  inputWidth: number;
  inputHeight: number;
  /** Step 1 crop [left, top, right, bottom] in input pixels. */
  principalCrop: [number, number, number, number];
  /** The target after the orientation choice, [width, height]. */
  target: [number, number];
  /** The crop was near-square (the reference would pick the orientation at random there). */
  nearSquare: boolean;
  /** Step 3: s (the LANCZOS output size is resizeWidth x resizeHeight). */
  scale: number;
  /** Intrinsics of the output tensor. */
  K: Mat3Rows;
}

const copyK = (K: readonly (readonly number[])[]): number[][] => [0, 1, 2].map((r) => [K[r][0], K[r][1], K[r][2]]);

/** Every size decision and the intrinsics through the steps, for an input of `width` x `height` with `K`. */
export function planDatasetPreprocess(
  width: number,
  height: number,
  K: Mat3Rows,
  resolution: DatasetResolution,
): DatasetPreprocessPlan {
  const [tw, th] = resolution;
  if (!(Number.isInteger(tw) && Number.isInteger(th) && tw >= th && th >= 16 && tw % 16 === 0 && th % 16 === 0)) {
    throw new DatasetPreprocessError(`resolution must be [W, H] multiples of 16 with W >= H, got ${tw}x${th}`);
  }
  if (!(K.length === 3 && K.every((row) => row.length === 3 && row.every((x) => Number.isFinite(x))))) {
    throw new DatasetPreprocessError('dataset preprocessing needs a finite 3x3 K');
  }
  // 1. principal-point crop.
  const cx = roundHalfEven(K[0][2]);
  const cy = roundHalfEven(K[1][2]);
  const mx = Math.min(cx, width - cx);
  const my = Math.min(cy, height - cy);
  if (!(mx > 0 && my > 0)) {
    throw new DatasetPreprocessError(
      `principal point (${K[0][2]}, ${K[1][2]}) is not inside the ${width}x${height} image`,
    );
  }
  const principalCrop: [number, number, number, number] = [cx - mx, cy - my, cx + mx, cy + my];
  const k1 = copyK(K);
  k1[0][2] -= principalCrop[0];
  k1[1][2] -= principalCrop[1];
  const w1 = 2 * mx;
  const h1 = 2 * my;
  // 2. orientation.
  let target: [number, number] = [tw, th];
  const nearSquare = 0.9 < h1 / w1 && h1 / w1 < 1.1 && tw !== th;
  if (h1 > 1.1 * w1) target = [th, tw];
  // 3. cover-rescale (cropping.rescale_image): K through camera_matrix_of_crop(K, in, out, scaling=s).
  const scale = Math.max(target[0] / w1, target[1] / h1) + 1e-8;
  const rw = Math.floor(w1 * scale);
  const rh = Math.floor(h1 * scale);
  if (rw < target[0] || rh < target[1])
    throw new DatasetPreprocessError(`internal: rescaled ${rw}x${rh} does not cover ${target[0]}x${target[1]}`);
  const k2 = cropMatrix(k1, [w1, h1], [rw, rh], scale);
  // 4. centre crop: intrinsics2 = camera_matrix_of_crop(K2, (rw, rh), target), bbox from the principal points.
  const k3 = cropMatrix(k2, [rw, rh], target, 1);
  const cropLeft = roundHalfEven(k2[0][2] - k3[0][2]);
  const cropTop = roundHalfEven(k2[1][2] - k3[1][2]);
  if (cropLeft < 0 || cropTop < 0 || cropLeft + target[0] > rw || cropTop + target[1] > rh) {
    throw new DatasetPreprocessError(
      `internal: crop ${cropLeft},${cropTop} ${target[0]}x${target[1]} outside ${rw}x${rh}`,
    );
  }
  const kOut = copyK(k2);
  kOut[0][2] -= cropLeft;
  kOut[1][2] -= cropTop;
  return {
    inputWidth: width,
    inputHeight: height,
    principalCrop,
    target,
    nearSquare,
    scale,
    resizeWidth: rw,
    resizeHeight: rh,
    cropLeft,
    cropTop,
    width: target[0],
    height: target[1],
    K: kOut,
  };
}

/**
 * `camera_matrix_of_crop(K, in_res, out_res, scaling, offset_factor=0.5)`: margins = in·s − out, offset =
 * 0.5·margins; K to COLMAP convention (+0.5 on cx, cy), the first two rows times s, minus the offset, back (−0.5).
 */
function cropMatrix(
  K: number[][],
  inRes: [number, number],
  outRes: readonly [number, number],
  scaling: number,
): number[][] {
  const out = copyK(K);
  out[0][2] += 0.5;
  out[1][2] += 0.5;
  for (let r = 0; r < 2; r++) for (let c = 0; c < 3; c++) out[r][c] *= scaling;
  for (let r = 0; r < 2; r++) {
    const margin = inRes[r] * scaling - outRes[r];
    if (margin < 0) throw new DatasetPreprocessError('internal: negative crop margin');
    out[r][2] -= 0.5 * margin;
    out[r][2] -= 0.5;
  }
  return out;
}

/** Steps 1-4 on pixels: the 8-bit RGB image the reference normalises, and the plan. */
export function datasetPreprocessToPixels(
  px: DecodedPixels,
  K: Mat3Rows,
  resolution: DatasetResolution,
): { pixels: Pixels8; plan: DatasetPreprocessPlan } {
  const plan = planDatasetPreprocess(px.width, px.height, K, resolution);
  const [l, t, r, b] = plan.principalCrop;
  const cropped = cropPixels(toRgb(px), l, t, r - l, b - t);
  return { pixels: resizeThenCrop(cropped, plan, 'lanczos'), plan };
}

/** The evaluation input tensor of one view, with the intrinsics that go with it. */
export function preprocessDatasetImage(
  px: DecodedPixels,
  K: Mat3Rows,
  resolution: DatasetResolution,
): PreprocessedImage & { K: Mat3Rows; plan: DatasetPreprocessPlan } {
  const { pixels, plan } = datasetPreprocessToPixels(px, K, resolution);
  return { ...normalizePixels(pixels), K: plan.K, plan };
}
