/**
 * The video-localization view: one frustum per frame (thumbnail textures), streamed in as results arrive, a
 * trajectory line through the camera centres in frame order, keyframes highlighted (orange, larger), degenerate
 * frames marked (red), one selected frame (yellow, larger), and picking (frustum-picker.ts): clicking a frustum
 * selects that frame and calls onSelect(index).
 * Until the user moves the view, every addFrame re-frames the whole trajectory. Renders on demand only.
 *
 * API
 *   new TrajectoryScene(canvas: HTMLCanvasElement, options?: TrajectorySceneOptions)
 *   .addFrame(frame: TrajectoryFrame): void     add, or replace the frame with the same index
 *   .selectFrame(index: number | null): void    highlight one frame (kept if that frame arrives later)
 *   .selectedIndex: number | null
 *   .onSelect: ((index: number) => void) | null called on a click that hits a frustum
 *   .frameAt(clientX, clientY): number | null   the frame under a viewport point (Raycaster), nearest first
 *   .screenPositionOf(index): { x, y } | null   CSS px from the canvas's top-left of a frame's image-plane centre
 *   .frameCount: number
 *   .setFrustumScale(s: number): void           long side of each image plane in world units (default 0.1)
 *   .clear(): void                              remove every frame (and the selection)
 *   .setMotionOverlay(data | null): void        draw (or remove) one frame's rays, centre and rotation candidates
 *   .motionOverlay: MotionOverlay | null        what is drawn (its drawnRays, for tests)
 *   .resetView(): void
 *   .requestRender() / .renderNow() / .resize() / .info() / .dispose()   as in PairScene
 */
import { BufferGeometry, Line, LineBasicMaterial, type Vector3 } from 'three';
import type { Mat4Rows } from '../geometry/mat4.ts';
import { DEFAULT_FRUSTUM_COLOR, type CameraFrustum, type FrustumImage } from './camera-frustum.ts';
import { checkFrustumScale, disposeLine } from './core-scene.ts';
import { SelectableScene, type SelectableSceneOptions } from './selectable-scene.ts';

export interface TrajectoryFrame {
  /** 0-based frame index; the trajectory line follows increasing index. */
  index: number;
  /** OpenCV camera-to-world (world = keyframe A), row-major. */
  camToWorld: Mat4Rows;
  /** A thumbnail is best: every frame holds its own texture. */
  image?: FrustumImage | null;
  /** width / height; default: the image's own size, else 4:3. */
  aspect?: number;
  degenerate?: boolean;
  isKeyframe?: boolean;
}

export type TrajectorySceneOptions = SelectableSceneOptions;

export const TRAJECTORY_COLORS = {
  frame: DEFAULT_FRUSTUM_COLOR,
  keyframe: 0xff9f1a,
  degenerate: 0xff3b30,
  line: 0xe6e8ee,
} as const;
const KEYFRAME_SIZE = 1.5;

interface FrameRecord {
  frustum: CameraFrustum;
  centre: Vector3;
  isKeyframe: boolean;
}

export class TrajectoryScene extends SelectableScene {
  private readonly frames = new Map<number, FrameRecord>();
  private line: Line<BufferGeometry, LineBasicMaterial> | null = null;

  constructor(canvas: HTMLCanvasElement, options: TrajectorySceneOptions = {}) {
    super('TrajectoryScene', canvas, options);
  }

  get frameCount(): number {
    return this.frames.size;
  }

  addFrame(frame: TrajectoryFrame): void {
    this.assertLive();
    if (!Number.isInteger(frame.index) || frame.index < 0)
      throw new Error('frame index must be a non-negative integer');
    const isKeyframe = frame.isKeyframe ?? false;
    const color = frame.degenerate
      ? TRAJECTORY_COLORS.degenerate
      : isKeyframe
        ? TRAJECTORY_COLORS.keyframe
        : TRAJECTORY_COLORS.frame;
    const { frustum, centre } = this.placeFrustum(
      {
        image: frame.image,
        aspect: frame.aspect,
        scale: this.frustumScale * (isKeyframe ? KEYFRAME_SIZE : 1),
        color,
        highlighted: this.selectedIndex === frame.index,
        showAxes: isKeyframe,
      },
      frame.camToWorld,
    );
    this.removeFrame(frame.index);
    this.frames.set(frame.index, { frustum, centre, isKeyframe });
    this.picker.add(frustum.pickTarget, frame.index);
    this.rebuildLine();
    this.contentChanged();
  }

  selectFrame(index: number | null): void {
    this.select(index);
  }

  frameAt(clientX: number, clientY: number): number | null {
    return this.pickAt(clientX, clientY);
  }

  setFrustumScale(scale: number): void {
    this.assertLive();
    checkFrustumScale(scale);
    this.frustumScale = scale;
    for (const r of this.frames.values()) r.frustum.setScale(scale * (r.isKeyframe ? KEYFRAME_SIZE : 1));
    this.core.requestRender();
  }

  clear(): void {
    this.assertLive();
    for (const index of [...this.frames.keys()]) this.removeFrame(index);
    this.select(null);
    this.setMotionOverlay(null);
    this.rebuildLine();
    this.resetView();
  }

  protected frustumOf(index: number): CameraFrustum | undefined {
    return this.frames.get(index)?.frustum;
  }

  protected disposeItems(): void {
    for (const index of [...this.frames.keys()]) this.removeFrame(index);
    this.disposeLine();
  }

  private removeFrame(index: number): void {
    const rec = this.frames.get(index);
    if (!rec) return;
    this.picker.remove(rec.frustum.pickTarget);
    rec.frustum.dispose();
    this.frames.delete(index);
  }

  private rebuildLine(): void {
    this.disposeLine();
    if (this.frames.size < 2) return;
    const points = [...this.frames.entries()].sort((a, b) => a[0] - b[0]).map(([, r]) => r.centre);
    this.line = new Line(
      new BufferGeometry().setFromPoints(points),
      new LineBasicMaterial({ color: TRAJECTORY_COLORS.line }),
    );
    this.core.content.add(this.line);
  }

  private disposeLine(): void {
    if (this.line) disposeLine(this.line);
    this.line = null;
  }
}
