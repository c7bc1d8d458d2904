/** Reading the app's 3D views from screenshots (PNG buffers, via sharp). */
import sharp from 'sharp';

/** Centroid (CSS px in the element) of the selection colour (#ffe14d) in a screenshot, or null. */
export async function highlightCentroid(png: Buffer): Promise<{ x: number; y: number; count: number } | null> {
  const { data, info } = await sharp(png).removeAlpha().raw().toBuffer({ resolveWithObject: true });
  let sx = 0;
  let sy = 0;
  let n = 0;
  for (let y = 0; y < info.height; y++) {
    for (let x = 0; x < info.width; x++) {
      const i = (y * info.width + x) * 3;
      if (Math.abs(data[i] - 0xff) < 40 && Math.abs(data[i + 1] - 0xe1) < 40 && Math.abs(data[i + 2] - 0x4d) < 60) {
        sx += x;
        sy += y;
        n++;
      }
    }
  }
  return n ? { x: sx / n, y: sy / n, count: n } : null;
}
