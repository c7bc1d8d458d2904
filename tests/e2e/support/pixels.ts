/** Reading the app's 3D views from screenshots (PNG buffers, via sharp). */
import sharp from 'sharp';

type RGB = readonly [number, number, number];
export interface Spot {
  x: number;
  y: number;
  count: number;
  /** Bounding box of the matching pixels. */
  box: { x0: number; y0: number; x1: number; y1: number };
}

/**
 * Centroid (CSS px in the element) of the pixels near one of `colours` (per channel within `tol`), optionally
 * only inside `within` (a box widened by `margin` px); null when none match.
 */
export async function colourCentroid(
  png: Buffer,
  colours: readonly RGB[],
  tol: RGB,
  within?: { box: Spot['box']; margin: number },
): Promise<Spot | null> {
  const { data, info } = await sharp(png).removeAlpha().raw().toBuffer({ resolveWithObject: true });
  let [sx, sy, n] = [0, 0, 0];
  const box = { x0: Infinity, y0: Infinity, x1: -Infinity, y1: -Infinity };
  for (let y = 0; y < info.height; y++) {
    for (let x = 0; x < info.width; x++) {
      if (within) {
        const b = within.box;
        const m = within.margin;
        if (x < b.x0 - m || x > b.x1 + m || y < b.y0 - m || y > b.y1 + m) continue;
      }
      const i = (y * info.width + x) * 3;
      const near = colours.some((c) => [0, 1, 2].every((k) => Math.abs(data[i + k] - c[k]) < tol[k]));
      if (!near) continue;
      sx += x;
      sy += y;
      n++;
      box.x0 = Math.min(box.x0, x);
      box.y0 = Math.min(box.y0, y);
      box.x1 = Math.max(box.x1, x);
      box.y1 = Math.max(box.y1, y);
    }
  }
  return n ? { x: sx / n, y: sy / n, count: n, box } : null;
}

/** Centroid of the selection colour (#ffe14d, src/viewer HIGHLIGHT_COLOR) in a screenshot, or null. */
export function highlightCentroid(png: Buffer): Promise<Spot | null> {
  return colourCentroid(png, [[0xff, 0xe1, 0x4d]], [40, 40, 60]);
}
