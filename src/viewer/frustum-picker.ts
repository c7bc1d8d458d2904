/**
 * Picking camera frusta with the pointer, for the scenes that let the user select a camera: a click is a press and
 * release of the primary button (mouse, pen or a touch tap: pointer events) that moved less than 5 px, so orbit
 * drags don't select; the frustum under it (Raycaster against each frustum's invisible pick hull, nearest first)
 * is reported to onPick with the index it was registered under.
 *
 * API (for scene classes in src/viewer/)
 *   new FrustumPicker(core, onPick)
 *   .add(target, index) / .remove(target)   register / forget a frustum's pickTarget
 *   .at(clientX, clientY): number | null    the index under a viewport point
 *   .dispose()                              removes the canvas listeners
 *   screenPositionOf(core, frustum)         CSS px from the canvas's top-left of its image-plane centre, or null
 */
import { Raycaster, Vector2, type Object3D } from 'three';
import type { CameraFrustum } from './camera-frustum.ts';
import type { ViewerCore } from './orbit-viewer.ts';

const CLICK_SLOP_PX = 5;

/** Where a frustum's image-plane centre is on screen (CSS px from the canvas's top-left); null behind the camera. */
export function screenPositionOf(core: ViewerCore, frustum: CameraFrustum): { x: number; y: number } | null {
  core.camera.updateMatrixWorld();
  const p = frustum.imagePlaneCenter().project(core.camera);
  if (p.z < -1 || p.z > 1) return null;
  return { x: ((p.x + 1) / 2) * core.canvas.clientWidth, y: ((1 - p.y) / 2) * core.canvas.clientHeight };
}

export class FrustumPicker {
  private readonly byTarget = new Map<Object3D, number>();
  private readonly raycaster = new Raycaster();
  private pressedAt: [number, number] | null = null;

  constructor(
    private readonly core: ViewerCore,
    private readonly onPick: (index: number) => void,
  ) {
    core.canvas.addEventListener('pointerdown', this.onPointerDown);
    core.canvas.addEventListener('click', this.onClick);
  }

  add(target: Object3D, index: number): void {
    this.byTarget.set(target, index);
  }

  remove(target: Object3D): void {
    this.byTarget.delete(target);
  }

  at(clientX: number, clientY: number): number | null {
    if (this.byTarget.size === 0) return null;
    const rect = this.core.canvas.getBoundingClientRect();
    if (rect.width === 0 || rect.height === 0) return null;
    const ndc = new Vector2(
      ((clientX - rect.left) / rect.width) * 2 - 1,
      -(((clientY - rect.top) / rect.height) * 2 - 1),
    );
    this.core.camera.updateMatrixWorld();
    this.core.content.updateMatrixWorld(true);
    this.raycaster.setFromCamera(ndc, this.core.camera);
    for (const hit of this.raycaster.intersectObjects([...this.byTarget.keys()], false)) {
      const index = this.byTarget.get(hit.object);
      if (index !== undefined) return index;
    }
    return null;
  }

  dispose(): void {
    this.core.canvas.removeEventListener('pointerdown', this.onPointerDown);
    this.core.canvas.removeEventListener('click', this.onClick);
    this.byTarget.clear();
  }

  private readonly onPointerDown = (e: PointerEvent): void => {
    this.pressedAt = e.button === 0 ? [e.clientX, e.clientY] : null;
  };

  private readonly onClick = (e: MouseEvent): void => {
    const start = this.pressedAt;
    this.pressedAt = null;
    if (!start || Math.hypot(e.clientX - start[0], e.clientY - start[1]) > CLICK_SLOP_PX) return;
    const index = this.at(e.clientX, e.clientY);
    if (index !== null) this.onPick(index);
  };
}
