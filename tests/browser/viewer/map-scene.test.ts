import { describe, expect, it } from 'vitest';
import { userEvent } from 'vitest/browser';
import type { Mat4Rows } from '../../../src/geometry/mat4.ts';
import { MapScene } from '../../../src/viewer/map-scene.ts';
import { findColour, readCanvas, type RGB, sceneTestCanvases } from '../support/canvas-pixels.ts';

const YELLOW: RGB = [0xff, 0xe1, 0x4d]; // the selected query

const pose = (x: number, z: number, yawDeg = 0): Mat4Rows => {
  const a = (yawDeg * Math.PI) / 180;
  return [
    [Math.cos(a), 0, Math.sin(a), x],
    [0, 1, 0, 0],
    [-Math.sin(a), 0, Math.cos(a), z],
    [0, 0, 0, 1],
  ];
};
const database = [pose(0, 0), pose(1, 0, -10), pose(2, 0.2, -20), pose(0.5, -0.6, 5)];
const queries = [pose(0.3, 1, 5), pose(1.6, 1.2, -15), pose(0.9, 0.6, 0)];

const mountCanvas = sceneTestCanvases();

describe('MapScene selection and motion overlay in WebGL (SwiftShader)', () => {
  it('a click or tap on a query frustum selects it and calls onSelect; drags and empty space do not', async () => {
    const selected: number[] = [];
    const c = mountCanvas(360, 270);
    const scene = new MapScene(c, { frustumScale: 0.25, onSelect: (i) => selected.push(i) });
    scene.setDatabase(database);
    queries.forEach((camToWorld, index) => scene.addQuery({ index, camToWorld, database: [0, 1] }));
    scene.renderNow();
    const rect = c.getBoundingClientRect();
    for (let i = 0; i < queries.length; i++) {
      const p = scene.screenPositionOf(i)!;
      expect(scene.queryAt(rect.left + p.x, rect.top + p.y)).toBe(i);
    }
    const p1 = scene.screenPositionOf(1)!;
    await userEvent.click(c, { position: p1 });
    expect(selected).toEqual([1]);
    expect(scene.selectedIndex).toBe(1);
    await userEvent.click(c, { position: { x: 3, y: rect.height - 3 } });
    expect(selected).toEqual([1]);
    // A tap: pointer events typed touch (on the one active pointer id), then the click the browser synthesises.
    const p2 = scene.screenPositionOf(2)!;
    const at = { clientX: rect.left + p2.x, clientY: rect.top + p2.y, button: 0, bubbles: true };
    c.dispatchEvent(new PointerEvent('pointerdown', { ...at, pointerId: 1, pointerType: 'touch', isPrimary: true }));
    c.dispatchEvent(new PointerEvent('pointerup', { ...at, pointerId: 1, pointerType: 'touch', isPrimary: true }));
    c.dispatchEvent(new MouseEvent('click', at));
    expect(selected).toEqual([1, 2]);
    // A press 30 px away then a click here is a drag's end.
    c.dispatchEvent(new PointerEvent('pointerdown', { ...at, clientX: at.clientX + 30, pointerId: 1 }));
    c.dispatchEvent(new MouseEvent('click', { ...at, clientX: rect.left + scene.screenPositionOf(0)!.x }));
    expect(selected).toEqual([1, 2]);
    scene.dispose();
  });

  it('the selected query is drawn in the selection colour; a selection given first applies when it arrives', () => {
    const c = mountCanvas(320, 240);
    const scene = new MapScene(c, { frustumScale: 0.3, background: 0x000000 });
    scene.setDatabase(database);
    scene.selectQuery(0);
    scene.renderNow();
    expect(findColour(readCanvas(c), YELLOW, 10)).toHaveLength(0);
    scene.addQuery({ index: 0, camToWorld: queries[0], database: [0] });
    scene.renderNow();
    expect(findColour(readCanvas(c), YELLOW, 10).length).toBeGreaterThan(20);
    scene.selectQuery(null);
    scene.renderNow();
    expect(findColour(readCanvas(c), YELLOW, 10)).toHaveLength(0);
    scene.dispose();
  });

  it('one motion overlay at a time; clearQueries removes it with the selection', () => {
    const c = mountCanvas(320, 240);
    const scene = new MapScene(c);
    scene.setDatabase(database);
    scene.addQuery({ index: 0, camToWorld: queries[0], database: [0, 1] });
    scene.selectQuery(0);
    const overlay = (n: number) => ({
      rays: database
        .slice(0, n)
        .map((d) => ({ origin: [d[0][3], d[1][3], d[2][3]], direction: [0, 0, 1], color: 0xff0000 })),
      centre: [0.3, 0, 1],
      rotationCandidates: [],
      axesLength: 0.1,
    });
    scene.setMotionOverlay(overlay(2));
    expect(scene.motionOverlay?.drawnRays).toHaveLength(2);
    scene.setMotionOverlay(overlay(3));
    expect(scene.motionOverlay?.drawnRays).toHaveLength(3);
    scene.clearQueries();
    expect(scene.motionOverlay).toBeNull();
    expect(scene.selectedIndex).toBeNull();
    // A pose that is not a finite 4x4 is refused and leaves nothing in the scene (nothing new reaches the GPU).
    scene.addQuery({ index: 0, camToWorld: queries[0], database: [0] });
    scene.renderNow();
    const held = scene.info();
    const nan = queries[1].map((r, i) => (i === 0 ? [Number.NaN, ...r.slice(1)] : r));
    expect(() => scene.addQuery({ index: 1, camToWorld: nan, database: [0] })).toThrow(/non-finite/);
    expect(() => scene.addQuery({ index: 2, camToWorld: [[1]] as unknown as Mat4Rows, database: [0] })).toThrow();
    scene.renderNow();
    expect(scene.queryCount).toBe(1);
    expect([scene.info().geometries, scene.info().textures]).toEqual([held.geometries, held.textures]);
    scene.dispose();
    expect(() => scene.selectQuery(0)).toThrow(/MapScene was disposed/);
  });

  it('re-frames on each change until the user drags the view; resetView re-frames again; dispose stops picking', async () => {
    const selected: number[] = [];
    const c = mountCanvas(360, 270);
    const scene = new MapScene(c, { frustumScale: 0.25, onSelect: (i) => selected.push(i) });
    scene.setDatabase(database);
    scene.addQuery({ index: 0, camToWorld: queries[0], database: [0] });
    scene.renderNow();
    const framedOne = scene.screenPositionOf(0)!;
    scene.addQuery({ index: 1, camToWorld: pose(6, 3), database: [1] }); // far away: the auto-frame zooms out
    scene.renderNow();
    const framedTwo = scene.screenPositionOf(0)!;
    expect(Math.hypot(framedTwo.x - framedOne.x, framedTwo.y - framedOne.y)).toBeGreaterThan(5);
    await userEvent.dragAndDrop(c, c, { sourcePosition: { x: 40, y: 40 }, targetPosition: { x: 120, y: 60 } });
    scene.renderNow();
    const moved = scene.screenPositionOf(0)!;
    expect(Math.hypot(moved.x - framedTwo.x, moved.y - framedTwo.y)).toBeGreaterThan(5);
    scene.addQuery({ index: 2, camToWorld: pose(-6, -3), database: [2] });
    scene.renderNow();
    expect(scene.screenPositionOf(0)).toEqual(moved); // the user's view wins
    scene.resetView();
    scene.renderNow();
    const reframed = scene.screenPositionOf(0)!;
    expect(Math.hypot(reframed.x - moved.x, reframed.y - moved.y)).toBeGreaterThan(5);
    scene.dispose();
    expect(scene.screenPositionOf(0)).toBeNull();
    expect(scene.queryAt(reframed.x, reframed.y)).toBeNull();
    await userEvent.click(c, { position: reframed });
    expect(selected).toEqual([]);
  });
});
