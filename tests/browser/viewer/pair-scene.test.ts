import { describe, expect, it } from 'vitest';
import { PairScene } from '../../../src/viewer/pair-scene.ts';
import {
  centroid,
  distinctColours,
  findColour,
  frames,
  quadrantCanvas,
  readCanvas,
  type RGB,
  sceneTestCanvases,
  solidImageData,
} from '../support/canvas-pixels.ts';
import { yawPose } from '../../support/synthetic-poses.ts';

const TL: RGB = [255, 0, 255];
const TR: RGB = [0, 255, 255];
const BL: RGB = [255, 128, 0];
const BR: RGB = [128, 0, 255];
const CAM2: RGB = [120, 60, 20];

// Camera 2 three units to the right and a little forward, turned 15 deg to the left; the viewer rescales to unit length.
const T_1from2 = yawPose(-15, [3, 0, 0.9]);

const mountCanvas = sceneTestCanvases();

function setup(options: ConstructorParameters<typeof PairScene>[1] = {}): {
  scene: PairScene;
  canvas: HTMLCanvasElement;
} {
  const canvas = mountCanvas(320, 240);
  const scene = new PairScene(canvas, { frustumScale: 0.5, ...options });
  scene.setPair({
    T_1from2,
    image1: quadrantCanvas(64, 48, TL, TR, BL, BR),
    image2: solidImageData(48, 64, CAM2),
  });
  return { scene, canvas };
}

describe('PairScene in WebGL (SwiftShader)', () => {
  it('draws both textured frusta, with camera 1 upright and not mirrored', () => {
    const { scene, canvas } = setup();
    scene.renderNow();
    const px = readCanvas(canvas);
    expect(px.width).toBe(canvas.width);
    expect(distinctColours(px)).toBeGreaterThan(20); // not blank
    const tl = findColour(px, TL);
    const tr = findColour(px, TR);
    const bl = findColour(px, BL);
    const br = findColour(px, BR);
    const cam2 = findColour(px, CAM2);
    for (const found of [tl, tr, bl, br, cam2]) expect(found.length).toBeGreaterThan(30);
    // The view is from behind camera 1: the photo's left is on the screen's left, its top above its bottom.
    const [tlx, tly] = centroid(tl);
    const [trx] = centroid(tr);
    const [, bly] = centroid(bl);
    expect(tlx).toBeLessThan(trx);
    expect(tly).toBeLessThan(bly);
    expect(centroid(br)[0]).toBeGreaterThan(centroid(bl)[0]);
    // Camera 2 is to the right of camera 1 (OpenCV +x stays right).
    expect(centroid(cam2)[0]).toBeGreaterThan(trx);
    scene.dispose();
  });

  it('shows every image source type upright: canvas, ImageBitmap, ImageData, HTMLImageElement', async () => {
    const source = quadrantCanvas(64, 48, TL, TR, BL, BR);
    const ctx = source.getContext('2d');
    if (!ctx) throw new Error('no 2d context');
    const element = new Image();
    element.src = source.toDataURL('image/png');
    await element.decode();
    const sources = {
      canvas: source,
      bitmap: await createImageBitmap(source),
      imageData: ctx.getImageData(0, 0, 64, 48),
      element,
    };
    const canvas = mountCanvas(320, 240);
    const scene = new PairScene(canvas, { frustumScale: 0.5 });
    for (const [name, image1] of Object.entries(sources)) {
      scene.setPair({ T_1from2, image1, image2: null });
      scene.renderNow();
      const px = readCanvas(canvas);
      const tl = centroid(findColour(px, TL));
      const tr = centroid(findColour(px, TR));
      const bl = centroid(findColour(px, BL));
      expect([name, tl[0] < tr[0], tl[1] < bl[1]]).toEqual([name, true, true]);
    }
    expect(scene.info().textures).toBe(1);
    scene.dispose();
    sources.bitmap.close();
  });

  it('renders on demand only: idle costs no frames, several requests make one frame', async () => {
    const { scene } = setup();
    scene.renderNow();
    await frames(2);
    const idle = scene.info().renders;
    await frames(6);
    expect(scene.info().renders).toBe(idle);
    scene.requestRender();
    scene.requestRender();
    scene.requestRender();
    await frames(3);
    expect(scene.info().renders).toBe(idle + 1);
    scene.dispose();
  });

  it('setFrustumScale re-renders bigger image planes at the same poses', async () => {
    const { scene, canvas } = setup({ frustumScale: 0.25 });
    scene.renderNow();
    const before = readCanvas(canvas);
    const smallCount = findColour(before, TL).length + findColour(before, CAM2).length;
    const c2Before = centroid(findColour(before, CAM2));
    const rendersBefore = scene.info().renders;
    scene.setFrustumScale(0.5);
    await frames(2);
    expect(scene.info().renders).toBe(rendersBefore + 1); // the change drew a frame by itself
    scene.renderNow();
    const after = readCanvas(canvas);
    const bigCount = findColour(after, TL).length + findColour(after, CAM2).length;
    expect(bigCount).toBeGreaterThan(smallCount * 2.5); // area grows ~4x
    // Camera 2 did not move: its image-plane centre stays close (it grows about its own camera centre).
    const c2After = centroid(findColour(after, CAM2));
    expect(Math.hypot(c2After[0] - c2Before[0], c2After[1] - c2Before[1])).toBeLessThan(40);
    scene.dispose();
  });

  it('replacing the pair frees the old GPU resources; dispose stops everything without errors', async () => {
    const { scene } = setup();
    scene.renderNow();
    const first = scene.info();
    expect(first.textures).toBe(2);
    scene.setPair({
      T_1from2: yawPose(30, [0, 1, 1]),
      image1: solidImageData(32, 32, CAM2),
      image2: quadrantCanvas(32, 32, TL, TR, BL, BR),
    });
    scene.renderNow();
    const second = scene.info();
    expect(second.textures).toBe(2);
    expect(second.geometries).toBe(first.geometries);
    scene.setPair({ T_1from2, image1: null, image2: null }); // untextured frusta are fine too
    scene.renderNow();
    expect(scene.info().textures).toBe(0);
    scene.requestRender();
    scene.dispose();
    await frames(3); // the pending frame is cancelled, not drawn on a disposed renderer
    scene.dispose(); // idempotent
    scene.renderNow(); // no-op
    expect(() => scene.setFrustumScale(1)).toThrow(/disposed/);
  });

  it('toDataURL shows a non-blank picture when preserveDrawingBuffer is on', async () => {
    const { scene, canvas } = setup({ preserveDrawingBuffer: true });
    scene.renderNow();
    await frames(2); // composited since
    const img = new Image();
    img.src = canvas.toDataURL('image/png');
    await img.decode();
    const c2d = document.createElement('canvas');
    c2d.width = img.width;
    c2d.height = img.height;
    const ctx = c2d.getContext('2d');
    if (!ctx) throw new Error('no 2d context');
    ctx.drawImage(img, 0, 0);
    const data = ctx.getImageData(0, 0, img.width, img.height).data;
    const px = { width: img.width, height: img.height, data: new Uint8Array(data.buffer) };
    expect(findColour(px, TL).length).toBeGreaterThan(30);
    expect(findColour(px, CAM2).length).toBeGreaterThan(30);
    scene.dispose();
  });

  it('rejects a malformed transform without losing the current pair', () => {
    const { scene, canvas } = setup();
    expect(() => scene.setPair({ T_1from2: [[1, 0, 0]] })).toThrow();
    scene.renderNow();
    expect(findColour(readCanvas(canvas), CAM2).length).toBeGreaterThan(30);
    scene.dispose();
  });
});
