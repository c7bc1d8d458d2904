/**
 * What TrajectoryScene and MapScene share on top of CoreScene: a set of indexed cameras of which one can be
 * selected (highlighted; a click or tap on its frustum selects it and calls onSelect, frustum-picker.ts), one
 * camera's motion-averaging rays (MotionOverlaySlot), the frustum scale option, and auto-framing: until the user
 * moves the view, every change re-frames everything; resetView() turns it back on.
 *
 * API (for scene classes in src/viewer/)
 *   abstract class SelectableScene(sceneName, canvas, options: SelectableSceneOptions)
 *     .onSelect, .selectedIndex, .motionOverlay, .setMotionOverlay(data | null), .screenPositionOf(index), .resetView()
 *     .frustumOf(index) (protected, abstract)  the frustum shown for an index, if any
 *     .disposeItems() (protected, abstract)    free the scene's own cameras and lines; called once by dispose()
 *     .select(index | null) (protected)        move the highlight; kept for an index that arrives later
 *     .pickAt(clientX, clientY) (protected)    the index under a viewport point, null after dispose
 *     .contentChanged() (protected)            re-frame while auto-framing, else just render
 *     .placeFrustum(options, camToWorld) (protected)  a new frustum in the scene and its centre
 *     .picker, .frustumScale, .autoFrame (protected)
 */
import { Vector3 } from 'three';
import type { Mat4Rows } from '../geometry/mat4.ts';
import { CameraFrustum, type CameraFrustumOptions } from './camera-frustum.ts';
import { CoreScene } from './core-scene.ts';
import { FrustumPicker, screenPositionOf } from './frustum-picker.ts';
import { MotionOverlaySlot, type MotionOverlay, type MotionOverlayData } from './motion-overlay.ts';
import type { ViewerOptions } from './orbit-viewer.ts';

export interface SelectableSceneOptions extends ViewerOptions {
  /** Long side of each image plane in world units (default 0.1). */
  frustumScale?: number;
  onSelect?: (index: number) => void;
}

export abstract class SelectableScene extends CoreScene {
  onSelect: ((index: number) => void) | null;
  protected frustumScale: number;
  protected autoFrame = true;
  protected readonly picker: FrustumPicker;
  private selected: number | null = null;
  private readonly overlay: MotionOverlaySlot;

  constructor(sceneName: string, canvas: HTMLCanvasElement, options: SelectableSceneOptions) {
    super(sceneName, canvas, options);
    this.frustumScale = options.frustumScale ?? 0.1;
    this.onSelect = options.onSelect ?? null;
    this.core.onUserMove(() => {
      this.autoFrame = false;
    });
    this.picker = new FrustumPicker(this.core, (index) => {
      this.select(index);
      this.onSelect?.(index);
    });
    this.overlay = new MotionOverlaySlot(this.core.content);
  }

  get selectedIndex(): number | null {
    return this.selected;
  }

  get motionOverlay(): MotionOverlay | null {
    return this.overlay.current;
  }

  setMotionOverlay(data: MotionOverlayData | null): void {
    this.assertLive();
    this.overlay.set(data);
    this.core.requestRender();
  }

  screenPositionOf(index: number): { x: number; y: number } | null {
    const frustum = this.disposed ? undefined : this.frustumOf(index);
    return frustum ? screenPositionOf(this.core, frustum) : null;
  }

  override resetView(): void {
    this.autoFrame = true;
    super.resetView();
  }

  protected abstract frustumOf(index: number): CameraFrustum | undefined;

  protected abstract disposeItems(): void;

  protected select(index: number | null): void {
    this.assertLive();
    if (index === this.selected) return;
    if (this.selected !== null) this.frustumOf(this.selected)?.setHighlighted(false);
    this.selected = index;
    if (index !== null) this.frustumOf(index)?.setHighlighted(true);
    this.core.requestRender();
  }

  protected pickAt(clientX: number, clientY: number): number | null {
    return this.disposed ? null : this.picker.at(clientX, clientY);
  }

  /** A new frustum at camToWorld, added to the scene; nothing is left behind when camToWorld is refused. */
  protected placeFrustum(
    options: CameraFrustumOptions,
    camToWorld: Mat4Rows,
  ): { frustum: CameraFrustum; centre: Vector3 } {
    const frustum = new CameraFrustum(options);
    try {
      frustum.setCamToWorld(camToWorld);
    } catch (err) {
      frustum.dispose();
      throw err;
    }
    this.core.content.add(frustum.object);
    return { frustum, centre: new Vector3().setFromMatrixPosition(frustum.object.matrix) };
  }

  protected contentChanged(): void {
    if (this.autoFrame) this.core.resetView();
    else this.core.requestRender();
  }

  protected disposeContent(): void {
    this.picker.dispose();
    this.overlay.set(null);
    this.onSelect = null;
    this.disposeItems();
  }
}
